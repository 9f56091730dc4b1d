#pragma once

// Per-job event log: state changes, progress, intermediate and final
// results, numbered 1, 2, ... per job without gaps so that a watcher can
// resume after the last seq it saw. Part of the Store union
// (storage/store.h).
//
// Thread safety: every method may be called from any thread concurrently.

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "storage/job_queue.h"

namespace vantage::storage {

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

class EventLog {
 public:
  virtual ~EventLog() = default;

  // Appends an event to a job (seq = last + 1). With `lease.owner`
  // non-empty the append only succeeds while that lease (owner and token)
  // holds the job (FailedPrecondition otherwise, and nothing is written);
  // an empty owner appends unchecked (the server's own events). A progress
  // event also updates the job's progress snapshot. NotFound for an unknown
  // job.
  virtual absl::StatusOr<int64_t> AppendEvent(const std::string& job_id,
                                              const Lease& lease,
                                              const std::string& kind,
                                              const std::string& payload_json,
                                              int64_t now_ms) = 0;
  // Events with seq > after_seq, ascending, at most `limit`.
  virtual absl::StatusOr<std::vector<EventRecord>> ListEvents(
      const std::string& job_id, int64_t after_seq, int limit) = 0;
};

}  // namespace vantage::storage
