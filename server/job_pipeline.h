#pragma once

// What a worker hands a job type's pipeline and what it gets back. A
// pipeline is a plain function: inputs, a cancel token and a progress sink
// in; a result and artifacts out. It never touches the store or gRPC.

#include <functional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/common/cancel.h"
#include "core/common/progress.h"
#include "storage/store.h"
#include "vantage/v1/job.pb.h"

namespace vantage::server {

struct JobInput {
  const storage::JobRecord* job = nullptr;
  // One per scene role of the job type, in the role order of its JobKind;
  // payload_paths[i] is the verified payload file of scenes[i] (read-only).
  std::vector<storage::SceneRecord> scenes;
  std::vector<std::string> payload_paths;
};

struct JobOutput {
  v1::JobResult result;
  std::vector<storage::Artifact> artifacts;
};

using JobPipeline = std::function<absl::StatusOr<JobOutput>(
    const JobInput&, const CancelToken&, ProgressSink&)>;

// Artifact name of mission `uav_index` of a job.
inline std::string MissionArtifactName(int uav_index) {
  return "mission/" + std::to_string(uav_index);
}

}  // namespace vantage::server
