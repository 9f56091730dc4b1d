#pragma once

#include <atomic>
#include <condition_variable>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "core/common/cancel.h"
#include "server/clock.h"
#include "server/event_hub.h"
#include "server/job_pipeline.h"
#include "storage/blob_store.h"
#include "storage/store.h"

namespace vantage::server {

struct WorkerPoolOptions {
  int workers = 2;
  // A running job's lease; renewed every lease_ms / 3. A replica that dies
  // loses its jobs to another worker after at most this long.
  int64_t lease_ms = 30000;
  // How often idle workers look for queued jobs submitted elsewhere, and
  // how often expired leases are reaped.
  int64_t poll_ms = 500;
  // Push wake-ups (storage/change_feed.h; may be null, not owned, must
  // outlive the pool): a kJobQueued or kResync from any replica wakes the
  // idle workers at once. Then idle workers need to look for work only this
  // often, as a safety net (0: poll_ms); expired leases are still reaped
  // every poll_ms, since nothing announces a lease running out.
  storage::ChangeFeed* change_feed = nullptr;
  int64_t idle_poll_ms = 0;
  // Progress events of one job are persisted at most this often (stage
  // changes and the end of a stage always are).
  int64_t progress_interval_ms = 200;
  // Identifies this process in leases (host:pid:random by default).
  std::string owner_prefix;
  // An intermediate result larger than this is replaced by a note (the
  // full data is in the job's artifacts): every event stays readable by a
  // stock 4 MiB client.
  size_t max_intermediate_bytes = 256 * 1024;
};

// Runs queued jobs on N threads with the store's lease protocol:
// lease -> heartbeat while running -> complete (or release on shutdown). A
// heartbeat thread renews leases, forwards cancel requests made through any
// replica, and re-queues jobs whose lease expired (a crashed worker's).
//
// Thread safety: all public methods may be called from any thread.
class WorkerPool {
 public:
  // Jobs run the pipeline of their JobKind (pipelines/registry.h).
  WorkerPool(storage::Store* store, storage::BlobStore* blobs, EventHub* hub,
             WorkerPoolOptions options, Clock clock = SystemNowMs);
  ~WorkerPool();  // Stop()

  void Start();
  // Wakes an idle worker (a job was just submitted).
  void Wake();
  // Wakes every idle worker (jobs were queued elsewhere, or may have been).
  void WakeAll();
  // Cancels a job running in this process at once; true if it was here.
  bool CancelLocal(const std::string& job_id);
  // Stops taking jobs, interrupts running ones and gives them back to the
  // queue (their attempt does not count), then joins every thread.
  void Stop();

 private:
  struct Running {
    storage::Lease lease;  // owner and fencing token of every write
    // The job whose thread runs this one (work stealing, SubJobs): a
    // cancel requested for that job cancels this one at once.
    std::string parent_job;
    CancelToken cancel;
    std::atomic<bool> lease_lost{false};
    // Held by the heartbeat while it renews this lease; `ended` is set
    // under it once the pipeline returned, so no heartbeat runs against a
    // lease the completion is about to release (it would fail and log a
    // "lost" lease for a job that just SUCCEEDED).
    std::mutex beat_mu;
    bool ended = false;  // guarded by beat_mu
  };

  class PoolSubJobs;
  void WorkerLoop(int index);
  // The lease types of this build: every job kind, internal ones included.
  static std::vector<std::string> LeaseTypes();
  void HeartbeatLoop();
  void RunJob(storage::JobRecord job, const std::string& parent_job = "");
  // Cancels the jobs running inline in `job_id`'s thread; mu_ held.
  void CancelNestedLocked(const std::string& job_id);

  storage::Store* store_;
  storage::BlobStore* blobs_;
  EventHub* hub_;
  WorkerPoolOptions options_;
  Clock clock_;
  std::string owner_prefix_;

  std::mutex mu_;
  std::condition_variable cv_;
  bool stopping_ = false;
  int wake_tokens_ = 0;
  std::map<std::string, std::shared_ptr<Running>> running_;
  std::vector<std::thread> threads_;
  std::thread heartbeat_;
  uint64_t feed_token_ = 0;
  bool subscribed_ = false;
};

}  // namespace vantage::server
