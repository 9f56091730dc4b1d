#pragma once

// Jobs and their lease-based queue. Part of the Store union
// (storage/store.h). Every queue operation is one transaction that stays
// correct with several vantaged replicas sharing the store.
//
// Lease protocol: a worker leases the oldest QUEUED job (RUNNING, attempt +
// 1), renews the lease with Heartbeat, and ends it with CompleteJob or
// ReleaseJob; every write it makes checks it still holds the lease: the
// owner AND the fencing token (Lease below) in the same transaction as the
// write. Leases
// that expire are reaped: re-queued, or FAILED after max_attempts. A job
// whose cancel was requested is never re-queued or started again: whichever
// of ReleaseJob, ReapExpiredLeases or LeaseNextJob meets it ends it
// CANCELLED with a state event.
//
// Times are milliseconds since the Unix epoch, passed in by the caller (an
// injectable clock). Thread safety: every method may be called from any
// thread concurrently.

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "storage/artifact_store.h"

namespace vantage::storage {

// Values are persisted: never renumber.
enum class JobState {
  kQueued = 1,
  kRunning = 2,
  kSucceeded = 3,
  kFailed = 4,
  kCancelled = 5
};

inline bool IsTerminal(JobState s) {
  return s == JobState::kSucceeded || s == JobState::kFailed ||
         s == JobState::kCancelled;
}

struct JobRecord {
  std::string id;
  std::string type;  // "route", ...
  JobState state = JobState::kQueued;
  std::vector<std::string> scene_ids;
  std::string params_json;  // exactly as submitted; never rewritten
  std::string idempotency_key;
  // The caller's own keys (e.g. work-order ids), stored and returned as
  // submitted.
  std::map<std::string, std::string> labels;
  int attempt = 0;  // attempts started
  int max_attempts = 3;
  std::string lease_owner;  // worker holding the lease while RUNNING
  int64_t lease_expires_at_ms = 0;
  // Fencing token: bumped by every LeaseNextJob of this job (1 for the first
  // lease), kept after the lease ends. Only the newest lease's token writes.
  int64_t lease_token = 0;
  bool cancel_requested = false;
  std::string error;
  std::string result_json;
  std::string progress_json;  // newest progress event payload
  int64_t created_at_ms = 0;
  int64_t started_at_ms = 0;
  int64_t finished_at_ms = 0;
  int64_t last_event_seq = 0;
};

// What a worker proves on every lease-checked write: who it is and which
// lease it holds. The token is a fencing token (Kleppmann, "How to do
// distributed locking", 2016): a worker whose lease was reaped and re-leased,
// even to the same owner string (a restarted replica with the same host and
// pid prefix, a retried lease), holds an older token and cannot write.
struct Lease {
  std::string owner;
  int64_t token = 0;
};

// The lease a worker holds on a job it just leased.
inline Lease LeaseOf(const JobRecord& job) {
  return Lease{job.lease_owner, job.lease_token};
}

struct JobPage {
  std::vector<JobRecord> jobs;
  std::string next_page_token;  // empty on the last page
};

// Which jobs ListJobs returns; every set field must match.
struct JobFilter {
  std::vector<JobState> states;               // empty: any; else one of them
  std::vector<std::string> types;             // empty: any; else one of them
  std::map<std::string, std::string> labels;  // every pair must match
};

struct NewJob {
  std::string type;
  std::vector<std::string> scene_ids;
  std::string params_json;
  std::string idempotency_key;  // empty: none
  // Keys must be non-empty.
  std::map<std::string, std::string> labels;
  int max_attempts = 3;
  // Payload of the first (QUEUED) state event.
  std::string queued_event_json;
};

struct SubmitOutcome {
  JobRecord job;
  bool created = false;  // false: idempotency key matched an existing job
};

// What a worker writes when its job ends, in one transaction.
struct JobCompletion {
  JobState state = JobState::kSucceeded;  // must be terminal
  std::string error;
  std::string result_json;
  std::vector<Artifact> artifacts;
  // Payloads of the events appended with it (e.g. result, then state).
  std::vector<std::pair<std::string, std::string>> events;  // kind, payload
};

// Builds the payload of a state event: {"state": "...", ...}. Shared so that
// every store writes the same JSON.
std::string StateEventJson(JobState state, int attempt,
                           const std::string& message);
std::string_view JobStateName(JobState state);

class JobQueue {
 public:
  virtual ~JobQueue() = default;

  // --- jobs ---
  // Inserts a QUEUED job and its first event atomically. NotFound if a
  // scene id is unknown; InvalidArgument for an empty label key. With an
  // idempotency key that exists: the same type, scene_ids, params_json and
  // labels return that job (created = false); anything different is
  // AlreadyExists naming the job that holds the key.
  virtual absl::StatusOr<SubmitOutcome> SubmitJob(const NewJob& job,
                                                  int64_t now_ms) = 0;
  // NotFound if unknown.
  virtual absl::StatusOr<JobRecord> GetJob(const std::string& id) = 0;
  // Newest first. page_size in 1..1000; token from the previous page (with
  // the same filter).
  virtual absl::StatusOr<JobPage> ListJobs(const JobFilter& filter,
                                           int page_size,
                                           const std::string& token) = 0;
  // QUEUED -> CANCELLED at once (with event); RUNNING -> cancel_requested.
  // FailedPrecondition if the job already ended.
  virtual absl::StatusOr<JobRecord> RequestCancel(const std::string& id,
                                                  int64_t now_ms) = 0;
  // Deletes the job's events, artifacts and row (its idempotency key becomes
  // free). NotFound if unknown; FailedPrecondition while RUNNING.
  virtual absl::Status DeleteJob(const std::string& id) = 0;

  // --- queue (lease protocol) ---
  // Takes the oldest QUEUED job of one of `types` (empty: any type):
  // RUNNING, attempt + 1, lease_token + 1, leased to `owner` until now +
  // lease_ms, with a state event; LeaseOf(returned job) is the lease to
  // write with. nullopt if none is queued. A replica passes the job types
  // it can run, so during a rolling update an older one leaves newer job
  // types to the replicas that know them.
  virtual absl::StatusOr<std::optional<JobRecord>> LeaseNextJob(
      const std::string& owner, int64_t now_ms, int64_t lease_ms,
      const std::vector<std::string>& types) = 0;
  // Extends the lease; returns whether cancel was requested.
  // FailedPrecondition if `lease` (owner and token) no longer holds the job
  // (then the worker must stop without writing); nothing is written then.
  // The same holds for CompleteJob and ReleaseJob.
  virtual absl::StatusOr<bool> Heartbeat(const std::string& job_id,
                                         const Lease& lease, int64_t now_ms,
                                         int64_t lease_ms) = 0;
  // Ends a RUNNING job held by `lease`.
  virtual absl::Status CompleteJob(const std::string& job_id,
                                   const Lease& lease,
                                   const JobCompletion& completion,
                                   int64_t now_ms) = 0;
  // Writes (or replaces) artifacts of a RUNNING job held by `lease` before
  // it ends: the inputs a district job hands its sub-jobs
  // (docs/district.md). Same fencing as CompleteJob; a later CompleteJob
  // artifact of the same name replaces it.
  virtual absl::Status PutArtifacts(const std::string& job_id,
                                    const Lease& lease,
                                    const std::vector<Artifact>& artifacts) = 0;
  // Gives a RUNNING job back to the queue (graceful shutdown): the attempt
  // does not count. With cancel requested the job ends CANCELLED instead.
  virtual absl::Status ReleaseJob(const std::string& job_id, const Lease& lease,
                                  const std::string& reason,
                                  int64_t now_ms) = 0;
  // RUNNING jobs whose lease expired: CANCELLED if cancel was requested,
  // else back to QUEUED, or FAILED once they used max_attempts. Returns how
  // many jobs it changed.
  virtual absl::StatusOr<int> ReapExpiredLeases(int64_t now_ms) = 0;
};

}  // namespace vantage::storage
