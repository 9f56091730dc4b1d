// WorkerPool's wake-ups: push (a change feed) and poll.

#include "server/worker_pool.h"

#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "storage/sqlite/sqlite_store.h"
#include "tests/server/fake_change_feed.h"
#include "tests/support/temp_dir.h"

namespace vantage::server {
namespace {

using Change = storage::StoreChange;
using std::chrono::milliseconds;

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

}  // namespace
}  // namespace vantage::server
