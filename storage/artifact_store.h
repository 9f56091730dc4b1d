#pragma once

// Artifacts: named outputs of a job (missions), written with the job's
// completion (JobQueue::CompleteJob) and read back by name. Part of the
// Store union (storage/store.h).
//
// Thread safety: every method may be called from any thread concurrently.

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/statusor.h"

namespace vantage::storage {

struct Artifact {
  std::string name;        // e.g. "mission/0"
  std::string media_type;  // e.g. "application/json"
  std::string data;
};

// An artifact without its data.
struct ArtifactInfo {
  std::string name;
  std::string media_type;
  int64_t size_bytes = 0;
};

class ArtifactStore {
 public:
  virtual ~ArtifactStore() = default;

  // NotFound if the job has no artifact of that name.
  virtual absl::StatusOr<Artifact> GetArtifact(const std::string& job_id,
                                               const std::string& name) = 0;
  // Name, media type and size of every artifact of a job, by name; no data.
  // NotFound for an unknown job (an empty list means a known job without
  // artifacts).
  virtual absl::StatusOr<std::vector<ArtifactInfo>> ListArtifacts(
      const std::string& job_id) = 0;
};

}  // namespace vantage::storage
