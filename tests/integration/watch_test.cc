// WatchJob fan-out against a real vantaged (server/watch_fanout.h): many
// streams of one job see the identical complete sequence, streams joining
// mid-job with after_seq see exactly what follows it, and a client that
// does not read holds up nobody. (The store reads per event are counted in
// tests/server/watch_fanout_test.cc, where the store can be wrapped.)

#include <gtest/gtest.h>

#include <chrono>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "tests/integration/client.h"
#include "tests/integration/daemon_test.h"

namespace vantage::testing {
namespace {

using Clock = std::chrono::steady_clock;

class WatchFanoutTest : public DaemonTest {
 protected:
  void SetUp() override {
    StartDaemon({"--workers", "2"});
    v1::Scene scene;
    const auto st =
        client_->Upload(RandomWaypointsCsv(60, 7), v1::SCENE_KIND_WAYPOINTS,
                        "EPSG:28992", "w.csv", &scene);
    ASSERT_TRUE(st.ok()) << st.error_message();
    scene_ = scene.id();
  }
  // A route job that runs for `seconds` and reports progress meanwhile.
  std::string SubmitLong(double seconds) {
    v1::RouteParams p;
    p.set_time_budget_s(seconds);
    p.set_max_iterations(1'000'000'000);
    p.set_seed(5);
    return client_->SubmitRoute(scene_, p);
  }
  static std::vector<int64_t> Seqs(const std::vector<v1::JobEvent>& events) {
    std::vector<int64_t> out;
    for (const auto& e : events) out.push_back(e.seq());
    return out;
  }
  // The job's whole log, read after it ended (the reference sequence).
  std::vector<v1::JobEvent> Replay(const std::string& id) {
    std::vector<v1::JobEvent> all;
    const auto st = client_->Watch(id, 0, &all);
    EXPECT_TRUE(st.ok()) << st.error_message();
    return all;
  }
  std::string scene_;
};

// Events as the client got them, compared byte for byte.
std::vector<std::string> Bytes(const std::vector<v1::JobEvent>& events) {
  std::vector<std::string> out;
  for (const auto& e : events) out.push_back(e.SerializeAsString());
  return out;
}

TEST_F(WatchFanoutTest, ManyStreamsOfOneJobReceiveTheIdenticalSequence) {
  const std::string id = SubmitLong(2.5);
  ASSERT_FALSE(id.empty());
  constexpr int kStreams = 40;
  std::vector<std::vector<v1::JobEvent>> got(kStreams);
  std::vector<grpc::Status> status(kStreams);
  std::vector<std::thread> threads;
  for (int i = 0; i < kStreams; ++i) {
    threads.emplace_back([&, i] {
      Client c(daemon_->Channel());
      status[i] = c.Watch(id, 0, &got[i], SIZE_MAX, std::chrono::seconds(60));
    });
  }
  for (auto& t : threads) t.join();
  const auto all = Replay(id);
  ASSERT_GE(all.size(), 5u);  // queued, running, progress..., result, state
  EXPECT_EQ(all.back().state().state(), v1::JOB_STATE_SUCCEEDED);
  for (int64_t i = 0; i < static_cast<int64_t>(all.size()); ++i)
    EXPECT_EQ(all[static_cast<size_t>(i)].seq(), i + 1);
  for (int i = 0; i < kStreams; ++i) {
    EXPECT_TRUE(status[i].ok()) << i << ": " << status[i].error_message();
    EXPECT_EQ(Bytes(got[i]), Bytes(all)) << "stream " << i;
  }
}

TEST_F(WatchFanoutTest, StreamsJoiningMidJobGetExactlyTheEventsAfterTheirSeq) {
  const std::string id = SubmitLong(3);
  ASSERT_FALSE(id.empty());
  v1::Job job;
  ASSERT_TRUE(client_->WaitFor(
      id, [](const v1::Job& j) { return j.last_event_seq() >= 5; },
      std::chrono::milliseconds(20'000), &job));
  // One stream from the start keeps the job's channel open; the others
  // join at different points, one past the newest event.
  const int64_t now = job.last_event_seq();
  const std::vector<int64_t> afters = {0, 1, now - 2, now, now + 1};
  std::vector<std::vector<v1::JobEvent>> got(afters.size());
  std::vector<grpc::Status> status(afters.size());
  std::vector<std::thread> threads;
  for (size_t i = 0; i < afters.size(); ++i) {
    threads.emplace_back([&, i] {
      Client c(daemon_->Channel());
      status[i] =
          c.Watch(id, afters[i], &got[i], SIZE_MAX, std::chrono::seconds(60));
    });
  }
  for (auto& t : threads) t.join();
  const auto all = Replay(id);
  for (size_t i = 0; i < afters.size(); ++i) {
    EXPECT_TRUE(status[i].ok()) << status[i].error_message();
    std::vector<v1::JobEvent> want;
    for (const auto& e : all)
      if (e.seq() > afters[i]) want.push_back(e);
    EXPECT_EQ(Bytes(got[i]), Bytes(want)) << "after_seq " << afters[i];
  }
}

// A client that opens a stream and never reads must not slow the job's
// other streams; when it reads at last, it gets every event, in order.
TEST_F(WatchFanoutTest, AStalledClientDoesNotDelayTheOtherStreams) {
  // Its own connection with a small receive window, so the server's
  // writes to it stop once the window is full.
  grpc::ChannelArguments args;
  args.SetInt(GRPC_ARG_USE_LOCAL_SUBCHANNEL_POOL, 1);
  args.SetInt(GRPC_ARG_HTTP2_BDP_PROBE, 0);
  args.SetInt(GRPC_ARG_HTTP2_STREAM_LOOKAHEAD_BYTES, 1024);
  auto stalled_channel = grpc::CreateCustomChannel(
      daemon_->address(), grpc::InsecureChannelCredentials(), args);
  auto stalled_stub = v1::JobService::NewStub(stalled_channel);

  const std::string id = SubmitLong(2.5);
  ASSERT_FALSE(id.empty());
  grpc::ClientContext stalled_ctx;
  stalled_ctx.set_deadline(std::chrono::system_clock::now() +
                           std::chrono::seconds(120));
  v1::WatchJobRequest req;
  req.set_job_id(id);
  auto stalled = stalled_stub->WatchJob(&stalled_ctx, req);

  const auto t0 = Clock::now();
  constexpr int kStreams = 8;
  std::vector<std::vector<v1::JobEvent>> got(kStreams);
  std::vector<double> ended_s(kStreams);
  std::vector<std::thread> threads;
  for (int i = 0; i < kStreams; ++i) {
    threads.emplace_back([&, i] {
      Client c(daemon_->Channel());
      EXPECT_TRUE(
          c.Watch(id, 0, &got[i], SIZE_MAX, std::chrono::seconds(60)).ok());
      ended_s[i] = std::chrono::duration<double>(Clock::now() - t0).count();
    });
  }
  for (auto& t : threads) t.join();
  const auto all = Replay(id);
  for (int i = 0; i < kStreams; ++i) {
    EXPECT_EQ(Bytes(got[i]), Bytes(all)) << "stream " << i;
    // The job runs 2.5 s; its streams end with it, not when the stalled
    // client reads (it has not read anything yet).
    EXPECT_LT(ended_s[i], 20.0) << "stream " << i;
  }
  std::vector<v1::JobEvent> late;
  v1::JobEvent e;
  while (stalled->Read(&e)) late.push_back(e);
  const grpc::Status st = stalled->Finish();
  EXPECT_TRUE(st.ok()) << st.error_message();
  EXPECT_EQ(Bytes(late), Bytes(all));
}

}  // namespace
}  // namespace vantage::testing
