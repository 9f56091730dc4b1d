// WorkerPool's wake-ups: push (a change feed) and poll.

#include "server/worker_pool.h"

#include <gtest/gtest.h>
#include <spdlog/sinks/ringbuffer_sink.h>
#include <spdlog/spdlog.h>

#include <atomic>
#include <chrono>
#include <thread>

#include "storage/sqlite/sqlite_store.h"
#include "tests/server/fake_change_feed.h"
#include "tests/support/counting_store.h"
#include "tests/support/temp_dir.h"

namespace vantage::server {
namespace {

using Change = storage::StoreChange;
using std::chrono::milliseconds;

// A store that counts the pool's LeaseNextJob calls and forwards
// everything to a real one.
class LeaseCountingStore final : public storage::Store {
 public:
  explicit LeaseCountingStore(storage::Store* s) : s_(s) {}
  int leases() const { return leases_.load(); }

  absl::StatusOr<std::optional<storage::JobRecord>> LeaseNextJob(
      const std::string& owner, int64_t now_ms, int64_t lease_ms,
      const std::vector<std::string>& types) override {
    ++leases_;
    return s_->LeaseNextJob(owner, now_ms, lease_ms, types);
  }

  absl::Status PutScene(const storage::SceneRecord& scene) override {
    return s_->PutScene(scene);
  }
  absl::StatusOr<storage::SceneRecord> GetScene(
      const std::string& id) override {
    return s_->GetScene(id);
  }
  absl::StatusOr<std::optional<storage::SceneRecord>> FindSceneByIdempotencyKey(
      const std::string& key) override {
    return s_->FindSceneByIdempotencyKey(key);
  }
  absl::StatusOr<storage::ScenePage> ListScenes(
      int page_size, const std::string& token) override {
    return s_->ListScenes(page_size, token);
  }
  absl::StatusOr<storage::SceneRecord> DeleteScene(
      const std::string& id) override {
    return s_->DeleteScene(id);
  }
  absl::StatusOr<std::vector<std::string>> ListSceneBlobIds() override {
    return s_->ListSceneBlobIds();
  }
  absl::StatusOr<storage::SubmitOutcome> SubmitJob(const storage::NewJob& job,
                                                   int64_t now_ms) override {
    return s_->SubmitJob(job, now_ms);
  }
  absl::StatusOr<storage::JobRecord> GetJob(const std::string& id) override {
    return s_->GetJob(id);
  }
  absl::StatusOr<storage::JobPage> ListJobs(const storage::JobFilter& filter,
                                            int page_size,
                                            const std::string& token) override {
    return s_->ListJobs(filter, page_size, token);
  }
  absl::StatusOr<storage::JobRecord> RequestCancel(const std::string& id,
                                                   int64_t now_ms) override {
    return s_->RequestCancel(id, now_ms);
  }
  absl::Status DeleteJob(const std::string& id) override {
    return s_->DeleteJob(id);
  }
  absl::StatusOr<bool> Heartbeat(const std::string& job_id,
                                 const storage::Lease& lease, int64_t now_ms,
                                 int64_t lease_ms) override {
    return s_->Heartbeat(job_id, lease, now_ms, lease_ms);
  }
  absl::Status CompleteJob(const std::string& job_id,
                           const storage::Lease& lease,
                           const storage::JobCompletion& completion,
                           int64_t now_ms) override {
    return s_->CompleteJob(job_id, lease, completion, now_ms);
  }
  absl::Status PutArtifacts(
      const std::string& job_id, const storage::Lease& lease,
      const std::vector<storage::Artifact>& artifacts) override {
    return s_->PutArtifacts(job_id, lease, artifacts);
  }
  absl::Status ReleaseJob(const std::string& job_id,
                          const storage::Lease& lease,
                          const std::string& reason, int64_t now_ms) override {
    return s_->ReleaseJob(job_id, lease, reason, now_ms);
  }
  absl::StatusOr<int> ReapExpiredLeases(int64_t now_ms) override {
    return s_->ReapExpiredLeases(now_ms);
  }
  absl::StatusOr<int64_t> AppendEvent(const std::string& job_id,
                                      const storage::Lease& lease,
                                      const std::string& kind,
                                      const std::string& payload_json,
                                      int64_t now_ms) override {
    return s_->AppendEvent(job_id, lease, kind, payload_json, now_ms);
  }
  absl::StatusOr<std::vector<storage::EventRecord>> ListEvents(
      const std::string& job_id, int64_t after_seq, int limit) override {
    return s_->ListEvents(job_id, after_seq, limit);
  }
  absl::StatusOr<storage::Artifact> GetArtifact(
      const std::string& job_id, const std::string& name) override {
    return s_->GetArtifact(job_id, name);
  }
  absl::StatusOr<std::vector<storage::ArtifactInfo>> ListArtifacts(
      const std::string& job_id) override {
    return s_->ListArtifacts(job_id);
  }

 private:
  storage::Store* s_;
  std::atomic<int> leases_{0};
};

class WorkerPoolWakeTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto store = storage::OpenSqliteStore(dir_.File("vantage.db"));
    ASSERT_TRUE(store.ok()) << store.status();
    store_ = std::move(*store);
    auto blobs = storage::BlobStore::Open(dir_.path());
    ASSERT_TRUE(blobs.ok()) << blobs.status();
    blobs_ = std::move(*blobs);
  }

  // A job put in the store behind the pool's back, as another replica
  // does: nothing calls pool.Wake(). (A route job without its scene: it
  // fails at once, which is enough to see that it was leased.)
  std::string QueueBehindTheBack() {
    storage::NewJob job;
    job.type = "route";
    job.params_json = "{}";
    job.queued_event_json =
        storage::StateEventJson(storage::JobState::kQueued, 0, "");
    auto out = store_->SubmitJob(job, 1);
    EXPECT_TRUE(out.ok()) << out.status();
    return out.ok() ? out->job.id : "";
  }

  // Milliseconds until the job left QUEUED, or -1 after `timeout`.
  int64_t MsUntilLeased(const std::string& id, milliseconds timeout) {
    const auto t0 = std::chrono::steady_clock::now();
    while (std::chrono::steady_clock::now() - t0 < timeout) {
      auto job = store_->GetJob(id);
      if (job.ok() && job->attempt > 0) {
        return std::chrono::duration_cast<milliseconds>(
                   std::chrono::steady_clock::now() - t0)
            .count();
      }
      std::this_thread::sleep_for(milliseconds(2));
    }
    return -1;
  }

  testing::TempDir dir_;
  std::unique_ptr<storage::Store> store_;
  std::unique_ptr<storage::BlobStore> blobs_;
  EventHub hub_{std::chrono::hours(1)};
};

// Polls an hour apart: only the feed's kJobQueued can wake the idle worker
// in time (the pool without a feed subscription leaves the job queued).
TEST_F(WorkerPoolWakeTest, FeedJobQueuedWakesAnIdleWorker) {
  FakeChangeFeed feed;
  WorkerPoolOptions o;
  o.workers = 2;
  o.poll_ms = 3'600'000;
  o.change_feed = &feed;
  {
    WorkerPool pool(store_.get(), blobs_.get(), &hub_, o);
    pool.Start();
    EXPECT_EQ(feed.subscribers(), 1u);
    std::this_thread::sleep_for(milliseconds(100));  // both idle now
    const std::string id = QueueBehindTheBack();
    feed.Emit({Change::Kind::kJobQueued, id});
    const int64_t ms = MsUntilLeased(id, milliseconds(5000));
    EXPECT_GE(ms, 0);
    EXPECT_LT(ms, 200);
    // A worker that ends a job looks for the next one at once: let the first
    // job end and both workers go idle again before queueing the second.
    for (int i = 0; i < 2500; ++i) {
      auto job = store_->GetJob(id);
      if (job.ok() && storage::IsTerminal(job->state)) break;
      std::this_thread::sleep_for(milliseconds(2));
    }
    std::this_thread::sleep_for(milliseconds(100));
    // An event of some job is no reason to look for work; a resync is.
    const std::string second = QueueBehindTheBack();
    feed.Emit({Change::Kind::kJobEvent, second});
    EXPECT_EQ(MsUntilLeased(second, milliseconds(300)), -1);
    feed.Emit({Change::Kind::kResync, ""});
    EXPECT_GE(MsUntilLeased(second, milliseconds(5000)), 0);
    pool.Stop();
    EXPECT_EQ(feed.subscribers(), 0u);  // unsubscribed before the threads go
  }
}

// One queued job wakes one idle worker, not every one (every replica gets
// every kJobQueued: waking all of them had every idle worker of every
// replica run an empty lease per submit); a burst of N wakes enough
// workers to take all N.
TEST_F(WorkerPoolWakeTest, OneQueuedJobWakesOneIdleWorker) {
  FakeChangeFeed feed;
  LeaseCountingStore counting(store_.get());
  WorkerPoolOptions o;
  o.workers = 4;
  o.poll_ms = 3'600'000;
  o.change_feed = &feed;
  WorkerPool pool(&counting, blobs_.get(), &hub_, o);
  pool.Start();
  // Each worker looks once at start, finds nothing and sleeps.
  const auto wait_leases = [&](int n) {
    for (int i = 0; i < 5000 && counting.leases() < n; ++i) {
      std::this_thread::sleep_for(milliseconds(2));
    }
    return counting.leases();
  };
  ASSERT_EQ(wait_leases(4), 4);
  std::this_thread::sleep_for(milliseconds(50));
  const std::string id = QueueBehindTheBack();
  feed.Emit({Change::Kind::kJobQueued, id});
  EXPECT_GE(MsUntilLeased(id, milliseconds(5000)), 0);
  // The woken worker took the job and, once it ended, looked for the next
  // one: two leases. Every worker woken would be five.
  EXPECT_GE(wait_leases(6), 6);
  std::this_thread::sleep_for(milliseconds(200));
  EXPECT_EQ(counting.leases(), 6);
  // Three at once: all three are taken.
  std::vector<std::string> ids;
  for (int i = 0; i < 3; ++i) ids.push_back(QueueBehindTheBack());
  for (const auto& j : ids) feed.Emit({Change::Kind::kJobQueued, j});
  for (const auto& j : ids) EXPECT_GE(MsUntilLeased(j, milliseconds(5000)), 0);
  pool.Stop();
}

// Without a feed (SQLite) idle workers find other replicas' jobs by
// polling, as before.
TEST_F(WorkerPoolWakeTest, WithoutAFeedIdleWorkersPoll) {
  WorkerPoolOptions o;
  o.workers = 1;
  o.poll_ms = 50;
  WorkerPool pool(store_.get(), blobs_.get(), &hub_, o);
  pool.Start();
  std::this_thread::sleep_for(milliseconds(100));
  const std::string id = QueueBehindTheBack();
  EXPECT_GE(MsUntilLeased(id, milliseconds(5000)), 0);
}

// With a feed the idle poll can be slow (idle_poll_ms) while expired
// leases are still reaped every poll_ms.
TEST_F(WorkerPoolWakeTest, SlowIdlePollStillFindsWorkEventually) {
  FakeChangeFeed feed;
  WorkerPoolOptions o;
  o.workers = 1;
  o.poll_ms = 20;
  o.idle_poll_ms = 300;
  o.change_feed = &feed;
  WorkerPool pool(store_.get(), blobs_.get(), &hub_, o);
  pool.Start();
  std::this_thread::sleep_for(milliseconds(50));
  const std::string id = QueueBehindTheBack();  // and no notification
  const int64_t ms = MsUntilLeased(id, milliseconds(5000));
  EXPECT_GE(ms, 0);
}

// The heartbeat and a job's completion used to race: the heartbeat thread
// took the running jobs, the job ended and released its lease, then the
// heartbeat renewed it, failed and logged "[job ..] heartbeat: lease on job
// .. lost" for a job that had just ended normally. The store's delays make
// that window wide (a heartbeat 30 ms, every 20 ms; jobs end 60 ms in).
TEST(WorkerPoolHeartbeat, NoLeaseLostWarningForAJobThatEnded) {
  testing::TempDir dir;
  auto sqlite = storage::OpenSqliteStore(dir.File("vantage.db"));
  ASSERT_TRUE(sqlite.ok()) << sqlite.status();
  testing::CountingStore store(std::move(*sqlite));
  auto blobs = storage::BlobStore::Open(dir.path());
  ASSERT_TRUE(blobs.ok()) << blobs.status();
  store.set_heartbeat_delay(milliseconds(30));
  store.set_get_scene_delay(milliseconds(60));
  EventHub hub{std::chrono::hours(1)};

  auto sink = std::make_shared<spdlog::sinks::ringbuffer_sink_mt>(4096);
  const auto previous = spdlog::default_logger();
  auto logger = std::make_shared<spdlog::logger>("heartbeat-test", sink);
  logger->set_level(spdlog::level::trace);
  spdlog::set_default_logger(logger);

  std::vector<std::string> ids;
  {
    WorkerPoolOptions o;
    o.workers = 2;
    o.lease_ms = 3000;  // never expires here; the beat runs every poll_ms
    o.poll_ms = 20;
    WorkerPool pool(&store, blobs->get(), &hub, o);
    pool.Start();
    // A scene whose payload is missing: a job on it reads the scene (60 ms)
    // and then fails its checksum.
    storage::SceneRecord scene;
    scene.id = "scene-no-payload";
    scene.crs = "EPSG:28992";
    scene.sha256 = std::string(64, '0');
    scene.blob_id = "blob-missing";
    ASSERT_TRUE(store.PutScene(scene).ok());
    for (int i = 0; i < 12; ++i) {
      storage::NewJob job;
      job.type = "route";
      job.params_json = "{}";
      job.scene_ids = {scene.id};
      job.queued_event_json =
          storage::StateEventJson(storage::JobState::kQueued, 0, "");
      auto out = store.SubmitJob(job, 1);
      ASSERT_TRUE(out.ok()) << out.status();
      ids.push_back(out->job.id);
      pool.Wake();
    }
    const auto deadline =
        std::chrono::steady_clock::now() + std::chrono::seconds(30);
    for (const auto& id : ids) {
      for (;;) {
        auto job = store.GetJob(id);
        ASSERT_TRUE(job.ok()) << job.status();
        if (storage::IsTerminal(job->state)) break;
        ASSERT_LT(std::chrono::steady_clock::now(), deadline) << id;
        std::this_thread::sleep_for(milliseconds(5));
      }
    }
  }
  spdlog::set_default_logger(previous);
  int ended = 0;
  for (const std::string& line : sink->last_formatted()) {
    EXPECT_EQ(line.find("lost"), std::string::npos) << line;
    ended += line.find("failed") != std::string::npos ||
             line.find("FAILED") != std::string::npos;
  }
  EXPECT_GT(ended, 0) << "the jobs' log lines were not captured";
}

}  // namespace
}  // namespace vantage::server
