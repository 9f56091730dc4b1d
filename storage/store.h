#pragma once

// The persistence interface of vantage: scenes (metadata; payloads live in a
// BlobStore), jobs with their lease-based queue, per-job events and
// artifacts. storage/sqlite implements it; a PostgreSQL implementation is to
// drop in behind the same interface, so nothing here assumes one process:
// every queue operation is a transaction that is correct with several
// vantaged replicas sharing the store.
//
// Times are milliseconds since the Unix epoch, passed in by the caller (an
// injectable clock). Thread safety: every method may be called from any
// thread concurrently.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace vantage::storage {

enum class SceneKind { kCityModel = 1, kPointCloud = 2, kMesh = 3, kWaypoints = 4 };

struct SceneRecord {
  std::string id;
  std::string name;
  SceneKind kind = SceneKind::kWaypoints;
  std::string format;
  std::string crs;
  int64_t size_bytes = 0;
  std::string sha256;      // payload checksum, lowercase hex
  std::string blob_id;     // key in the BlobStore
  std::string stats_json;  // parser statistics (bbox, counts)
  int64_t created_at_ms = 0;
};

struct ScenePage {
  std::vector<SceneRecord> scenes;
  std::string next_page_token;  // empty on the last page
};

// Values are persisted: never renumber.
enum class JobState { kQueued = 1, kRunning = 2, kSucceeded = 3, kFailed = 4, kCancelled = 5 };

inline bool IsTerminal(JobState s) {
  return s == JobState::kSucceeded || s == JobState::kFailed ||
         s == JobState::kCancelled;
}

struct JobRecord {
  std::string id;
  std::string type;          // "route", ...
  JobState state = JobState::kQueued;
  std::vector<std::string> scene_ids;
  std::string params_json;   // exactly as submitted; never rewritten
  std::string idempotency_key;
  int attempt = 0;           // attempts started
  int max_attempts = 3;
  std::string lease_owner;   // worker holding the lease while RUNNING
  int64_t lease_expires_at_ms = 0;
  bool cancel_requested = false;
  std::string error;
  std::string result_json;
  std::string progress_json;  // newest progress event payload
  int64_t created_at_ms = 0;
  int64_t started_at_ms = 0;
  int64_t finished_at_ms = 0;
  int64_t last_event_seq = 0;
};

struct JobPage {
  std::vector<JobRecord> jobs;
  std::string next_page_token;
};

// Event kinds, persisted by name.
inline constexpr char kEventState[] = "state";
inline constexpr char kEventProgress[] = "progress";
inline constexpr char kEventIntermediate[] = "intermediate";
inline constexpr char kEventResult[] = "result";

struct EventRecord {
  std::string job_id;
  int64_t seq = 0;  // 1, 2, ... per job without gaps
  int64_t time_ms = 0;
  std::string kind;
  std::string payload_json;
};

struct NewJob {
  std::string type;
  std::vector<std::string> scene_ids;
  std::string params_json;
  std::string idempotency_key;  // empty: none
  int max_attempts = 3;
  // Payload of the first (QUEUED) state event.
  std::string queued_event_json;
};

struct SubmitOutcome {
  JobRecord job;
  bool created = false;  // false: idempotency key matched an existing job
};

struct Artifact {
  std::string name;        // e.g. "mission/0"
  std::string media_type;  // e.g. "application/json"
  std::string data;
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

class Store {
 public:
  virtual ~Store() = default;

  // --- scenes ---
  // AlreadyExists if the id is taken.
  virtual absl::Status PutScene(const SceneRecord& scene) = 0;
  virtual absl::StatusOr<SceneRecord> GetScene(const std::string& id) = 0;
  // Newest first. page_size in 1..1000.
  virtual absl::StatusOr<ScenePage> ListScenes(int page_size,
                                               const std::string& token) = 0;
  // Deletes the row and returns it (the caller removes the blob).
  // FailedPrecondition while a QUEUED or RUNNING job uses the scene.
  virtual absl::StatusOr<SceneRecord> DeleteScene(const std::string& id) = 0;
  // All blob ids referenced by scenes (for orphan clean-up at start).
  virtual absl::StatusOr<std::vector<std::string>> ListSceneBlobIds() = 0;

  // --- jobs ---
  // Inserts a QUEUED job and its first event atomically. With an
  // idempotency key that exists, returns that job (created = false).
  // NotFound if a scene id is unknown.
  virtual absl::StatusOr<SubmitOutcome> SubmitJob(const NewJob& job,
                                                  int64_t now_ms) = 0;
  virtual absl::StatusOr<JobRecord> GetJob(const std::string& id) = 0;
  // Newest first; state filter optional.
  virtual absl::StatusOr<JobPage> ListJobs(std::optional<JobState> state,
                                           int page_size,
                                           const std::string& token) = 0;
  // QUEUED -> CANCELLED at once (with event); RUNNING -> cancel_requested.
  // FailedPrecondition if the job already ended.
  virtual absl::StatusOr<JobRecord> RequestCancel(const std::string& id,
                                                  int64_t now_ms) = 0;

  // --- queue (lease protocol) ---
  // Takes the oldest QUEUED job: RUNNING, attempt + 1, leased to `owner`
  // until now + lease_ms, with a state event. nullopt if none is queued.
  virtual absl::StatusOr<std::optional<JobRecord>> LeaseNextJob(
      const std::string& owner, int64_t now_ms, int64_t lease_ms) = 0;
  // Extends the lease; returns whether cancel was requested.
  // FailedPrecondition if `owner` no longer holds the lease (then the worker
  // must stop without writing).
  virtual absl::StatusOr<bool> Heartbeat(const std::string& job_id,
                                         const std::string& owner,
                                         int64_t now_ms, int64_t lease_ms) = 0;
  // Ends a RUNNING job held by `owner`.
  virtual absl::Status CompleteJob(const std::string& job_id,
                                   const std::string& owner,
                                   const JobCompletion& completion,
                                   int64_t now_ms) = 0;
  // Gives a RUNNING job back to the queue (graceful shutdown): the attempt
  // does not count.
  virtual absl::Status ReleaseJob(const std::string& job_id,
                                  const std::string& owner,
                                  const std::string& reason,
                                  int64_t now_ms) = 0;
  // RUNNING jobs whose lease expired: back to QUEUED, or FAILED once they
  // used max_attempts. Returns how many jobs it changed.
  virtual absl::StatusOr<int> ReapExpiredLeases(int64_t now_ms) = 0;

  // --- events ---
  // Appends an event to a job (seq = last + 1). With `owner` non-empty the
  // append only succeeds while that owner holds the lease
  // (FailedPrecondition otherwise). A progress event also updates the job's
  // progress snapshot.
  virtual absl::StatusOr<int64_t> AppendEvent(const std::string& job_id,
                                              const std::string& owner,
                                              const std::string& kind,
                                              const std::string& payload_json,
                                              int64_t now_ms) = 0;
  // Events with seq > after_seq, ascending, at most `limit`.
  virtual absl::StatusOr<std::vector<EventRecord>> ListEvents(
      const std::string& job_id, int64_t after_seq, int limit) = 0;

  // --- artifacts ---
  virtual absl::StatusOr<Artifact> GetArtifact(const std::string& job_id,
                                               const std::string& name) = 0;
  virtual absl::StatusOr<std::vector<std::string>> ListArtifactNames(
      const std::string& job_id) = 0;
};

}  // namespace vantage::storage
