// WatchFanout: one store read per job and wake-up shared by every stream,
// against a real SQLite store (wrapped to count its reads) and a real
// EventHub. The "streams" here pull from their Watch in the wake-up, as
// WatchReactor does, minus gRPC.

#include "server/watch_fanout.h"

#include <gtest/gtest.h>

#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "storage/sqlite/sqlite_store.h"
#include "tests/support/counting_store.h"
#include "tests/support/temp_dir.h"

namespace vantage::server {
namespace {

using std::chrono::milliseconds;
using Kind = WatchFanout::Watch::Step::Kind;

// A stream that writes everything it is given at once, unless stalled (a
// client that does not read: it takes nothing until released).
class Stream {
 public:
  std::function<void()> Waker() {
    return [this] { Drain(); };
  }
  void Attach(std::unique_ptr<WatchFanout::Watch> watch) {
    {
      std::lock_guard<std::mutex> lock(mu_);
      watch_ = std::move(watch);
    }
    Drain();
  }
  void Drain() {
    std::lock_guard<std::mutex> lock(mu_);
    if (!watch_ || ended_ || stalled_) return;
    for (;;) {
      auto step = watch_->Next();
      if (step.kind == Kind::kWait) return;
      if (step.kind == Kind::kEnd) {
        ended_ = true;
        status_ = step.status;
        cv_.notify_all();
        return;
      }
      seqs_.push_back(step.event->seq());
      cv_.notify_all();
    }
  }
  void Stall(bool on) {
    {
      std::lock_guard<std::mutex> lock(mu_);
      stalled_ = on;
    }
    if (!on) Drain();
  }
  bool WaitEnded(milliseconds timeout = milliseconds(10'000)) {
    std::unique_lock<std::mutex> lock(mu_);
    return cv_.wait_for(lock, timeout, [this] { return ended_; });
  }
  bool WaitFor(size_t n, milliseconds timeout = milliseconds(10'000)) {
    std::unique_lock<std::mutex> lock(mu_);
    return cv_.wait_for(lock, timeout, [&] { return seqs_.size() >= n; });
  }
  void Close() {
    WatchFanout::Watch* w = nullptr;
    {
      std::lock_guard<std::mutex> lock(mu_);
      w = watch_.get();
    }
    if (w != nullptr) w->Close();  // not under mu_: a wake-up may hold it
  }
  std::vector<int64_t> seqs() {
    std::lock_guard<std::mutex> lock(mu_);
    return seqs_;
  }
  absl::Status status() {
    std::lock_guard<std::mutex> lock(mu_);
    return status_;
  }
  bool ended() {
    std::lock_guard<std::mutex> lock(mu_);
    return ended_;
  }

 private:
  std::mutex mu_;
  std::condition_variable cv_;
  std::unique_ptr<WatchFanout::Watch> watch_;
  std::vector<int64_t> seqs_;
  bool ended_ = false;
  bool stalled_ = false;
  absl::Status status_;
};

std::vector<int64_t> Range(int64_t after, int64_t last) {
  std::vector<int64_t> out;
  for (int64_t s = after + 1; s <= last; ++s) out.push_back(s);
  return out;
}

class WatchFanoutTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto store = storage::OpenSqliteStore(dir_.File("vantage.db"));
    ASSERT_TRUE(store.ok()) << store.status();
    store_ = std::make_unique<testing::CountingStore>(std::move(*store));
  }
  void TearDown() override {
    // Every Watch closed before its fan-out goes.
    for (auto& s : streams_) s->Close();
    fanout_.reset();
  }
  WatchFanout& NewFanout(WatchFanout::Options o = {}) {
    for (auto& s : streams_) s->Close();
    fanout_ = std::make_unique<WatchFanout>(store_.get(), &hub_, o);
    return *fanout_;
  }

  // A job leased by a worker "w": seq 1 is QUEUED, seq 2 RUNNING.
  std::string RunningJob() {
    storage::NewJob job;
    job.type = "route";
    job.params_json = "{}";
    job.queued_event_json =
        storage::StateEventJson(storage::JobState::kQueued, 0, "");
    auto out = store_->SubmitJob(job, 1);
    EXPECT_TRUE(out.ok()) << out.status();
    auto leased = store_->LeaseNextJob("w", 2, 600'000, {"route"});
    EXPECT_TRUE(leased.ok() && leased->has_value());
    lease_ = storage::LeaseOf(**leased);
    return out->job.id;
  }
  // Appends `n` progress events (notifying the hub after each, as the
  // workers' progress sink does) and returns the last seq.
  int64_t Progress(const std::string& id, int n,
                   const std::string& kind = storage::kEventProgress) {
    int64_t seq = 0;
    for (int i = 0; i < n; ++i) {
      auto s = store_->AppendEvent(id, lease_, kind,
                                   R"({"fraction":0.5,"stage":"route"})", 3);
      EXPECT_TRUE(s.ok()) << s.status();
      seq = *s;
      hub_.Notify(id);
    }
    return seq;
  }
  int64_t Succeed(const std::string& id) {
    storage::JobCompletion done;
    done.state = storage::JobState::kSucceeded;
    done.result_json = "{}";
    done.events.emplace_back(
        storage::kEventState,
        storage::StateEventJson(storage::JobState::kSucceeded, 1, ""));
    EXPECT_TRUE(store_->CompleteJob(id, lease_, done, 4).ok());
    hub_.Notify(id);
    return store_->GetJob(id)->last_event_seq;
  }
  // A stalled stream takes nothing, not even at open, until Stall(false).
  Stream* Open(WatchFanout& fanout, const std::string& id, int64_t after,
               bool stalled = false) {
    streams_.push_back(std::make_unique<Stream>());
    Stream* s = streams_.back().get();
    if (stalled) s->Stall(true);
    auto watch = fanout.Open(id, after, s->Waker());
    EXPECT_TRUE(watch.ok()) << watch.status();
    if (watch.ok()) s->Attach(std::move(*watch));
    return s;
  }

  testing::TempDir dir_;
  std::unique_ptr<testing::CountingStore> store_;
  // No ticker wake-ups during a test: only Notify wakes.
  EventHub hub_{std::chrono::hours(1)};
  storage::Lease lease_;
  std::vector<std::unique_ptr<Stream>> streams_;
  std::unique_ptr<WatchFanout> fanout_;
};

TEST_F(WatchFanoutTest, ManyStreamsReceiveTheIdenticalCompleteSequence) {
  WatchFanout& fanout = NewFanout();
  const std::string id = RunningJob();
  std::vector<Stream*> streams;
  for (int i = 0; i < 50; ++i) streams.push_back(Open(fanout, id, 0));
  EXPECT_EQ(fanout.channels(), 1u);
  Progress(id, 150);
  const int64_t last = Succeed(id);
  for (Stream* s : streams) {
    ASSERT_TRUE(s->WaitEnded());
    EXPECT_TRUE(s->status().ok()) << s->status();
    EXPECT_EQ(s->seqs(), Range(0, last));
  }
}

// The claim of the fan-out: a wake-up costs the same store reads whether
// one stream or 200 watch the job (before: one GetJob + ListEvents each).
TEST_F(WatchFanoutTest, StoreReadsPerEventDoNotGrowWithTheStreams) {
  auto reads_per_event = [&](int n_streams) {
    WatchFanout& fanout = NewFanout();
    const std::string id = RunningJob();
    std::vector<Stream*> streams;
    for (int i = 0; i < n_streams; ++i) streams.push_back(Open(fanout, id, 2));
    const int64_t before = store_->reads();
    constexpr int kEvents = 40;
    Progress(id, kEvents);
    for (Stream* s : streams) EXPECT_TRUE(s->WaitFor(kEvents));
    const double per_event =
        static_cast<double>(store_->reads() - before) / kEvents;
    for (Stream* s : streams) EXPECT_EQ(s->seqs(), Range(2, 2 + kEvents));
    for (Stream* s : streams) s->Close();
    return per_event;
  };
  const double one = reads_per_event(1);
  const double many = reads_per_event(200);
  // One GetJob + one ListEvents per Notify, whatever the streams.
  EXPECT_LE(one, 2.0);
  EXPECT_LE(many, 2.0);
}

TEST_F(WatchFanoutTest, StreamsJoiningMidJobGetExactlyTheEventsAfterTheirSeq) {
  WatchFanout::Options o;
  o.tail_events = 8;  // joiners far behind replay from the store
  o.batch = 5;
  WatchFanout& fanout = NewFanout(o);
  const std::string id = RunningJob();
  Stream* first = Open(fanout, id, 0);
  const int64_t mid = Progress(id, 30);
  std::vector<std::pair<int64_t, Stream*>> joiners;
  for (int64_t after :
       {int64_t{0}, int64_t{1}, int64_t{7}, mid - 3, mid, mid + 5}) {
    joiners.emplace_back(after, Open(fanout, id, after));
  }
  Progress(id, 30);
  const int64_t last = Succeed(id);
  ASSERT_TRUE(first->WaitEnded());
  EXPECT_EQ(first->seqs(), Range(0, last));
  for (auto& [after, s] : joiners) {
    ASSERT_TRUE(s->WaitEnded()) << "after_seq " << after;
    EXPECT_TRUE(s->status().ok()) << s->status();
    EXPECT_EQ(s->seqs(), Range(after, last)) << "after_seq " << after;
  }
}

TEST_F(WatchFanoutTest, AStalledStreamDoesNotDelayTheOthersAndCatchesUpLater) {
  WatchFanout::Options o;
  o.tail_events = 16;
  WatchFanout& fanout = NewFanout(o);
  const std::string id = RunningJob();
  // From seq 2 on, like the fast one: it holds the tail back until the
  // tail is full, then falls behind it.
  Stream* stalled = Open(fanout, id, 2, /*stalled=*/true);
  Stream* fast = Open(fanout, id, 0);
  const int64_t before = store_->reads();
  const int64_t mid = Progress(id, 300);
  ASSERT_TRUE(fast->WaitFor(static_cast<size_t>(mid)));
  EXPECT_EQ(fast->seqs(), Range(0, mid));
  EXPECT_TRUE(stalled->seqs().empty());
  // The fast stream cost the channel's reads only: the stalled one did not
  // make anyone re-read.
  EXPECT_LE(store_->reads() - before, 2 * 300);
  // Released, it replays what the tail no longer holds from the store.
  stalled->Stall(false);
  const int64_t last = Succeed(id);
  ASSERT_TRUE(stalled->WaitEnded());
  ASSERT_TRUE(fast->WaitEnded());
  EXPECT_EQ(stalled->seqs(), Range(2, last));
  EXPECT_EQ(fast->seqs(), Range(0, last));
}

TEST_F(WatchFanoutTest, AnEventThatCannotBeConvertedIsSkippedByEveryStream) {
  WatchFanout& fanout = NewFanout();
  const std::string id = RunningJob();
  Stream* a = Open(fanout, id, 0);
  Stream* b = Open(fanout, id, 0);
  Progress(id, 2);
  const int64_t bad = Progress(id, 1, "no-such-kind");
  Progress(id, 2);
  const int64_t last = Succeed(id);
  std::vector<int64_t> want = Range(0, last);
  want.erase(std::find(want.begin(), want.end(), bad));
  for (Stream* s : {a, b}) {
    ASSERT_TRUE(s->WaitEnded());
    EXPECT_EQ(s->seqs(), want);
  }
  // A late stream replaying from the store skips it too.
  Stream* late = Open(fanout, id, 0);
  ASSERT_TRUE(late->WaitEnded());
  EXPECT_EQ(late->seqs(), want);
}

TEST_F(WatchFanoutTest, UnknownJobIsNotFoundAndDeletedJobEndsTheStreams) {
  WatchFanout& fanout = NewFanout();
  auto none = fanout.Open("job-unknown", 0, [] {});
  EXPECT_TRUE(absl::IsNotFound(none.status())) << none.status();
  EXPECT_EQ(fanout.channels(), 0u);

  const std::string id = RunningJob();
  Progress(id, 3);
  const int64_t last = Succeed(id);
  Stream* done = Open(fanout, id, 0);  // a finished job: replay, then OK
  ASSERT_TRUE(done->WaitEnded());
  EXPECT_TRUE(done->status().ok());
  EXPECT_EQ(done->seqs(), Range(0, last));
  Stream* waiting = Open(fanout, id, last + 10);  // after_seq past the end
  ASSERT_TRUE(waiting->WaitEnded());
  EXPECT_TRUE(waiting->status().ok());
  EXPECT_TRUE(waiting->seqs().empty());

  // A stream open on a job being deleted ends with NotFound.
  const std::string other = RunningJob();
  Stream* open = Open(fanout, other, 0);
  Succeed(other);
  ASSERT_TRUE(open->WaitEnded());
  Stream* stalled = Open(fanout, other, 0, /*stalled=*/true);
  ASSERT_TRUE(store_->DeleteJob(other).ok());
  hub_.Notify(other);
  stalled->Stall(false);
  ASSERT_TRUE(stalled->WaitEnded());
  EXPECT_TRUE(absl::IsNotFound(stalled->status())) << stalled->status();
  auto gone = fanout.Open(other, 0, [] {});
  EXPECT_TRUE(absl::IsNotFound(gone.status())) << gone.status();
}

TEST_F(WatchFanoutTest, ClosedStreamsAreNeverWokenAndTheChannelGoes) {
  WatchFanout& fanout = NewFanout();
  const std::string id = RunningJob();
  int woken = 0;
  auto watch = fanout.Open(id, 0, [&] { ++woken; });
  ASSERT_TRUE(watch.ok());
  EXPECT_EQ(fanout.channels(), 1u);
  EXPECT_EQ(hub_.size(), 1u);
  Progress(id, 1);
  const int seen = woken;
  EXPECT_GE(seen, 1);
  (*watch)->Close();
  EXPECT_EQ(fanout.channels(), 0u);
  EXPECT_EQ(hub_.size(), 0u);  // unsubscribed: no more reads for this job
  Progress(id, 3);
  EXPECT_EQ(woken, seen);
}

}  // namespace
}  // namespace vantage::server
