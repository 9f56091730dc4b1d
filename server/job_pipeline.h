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

// What a pipeline may do with other jobs: the fan-out of a district job
// into sub-jobs and its fan-in (docs/district.md). The worker pool gives
// one to the job it runs; every call goes through the store's job queue,
// so sub-jobs are seen and run by every replica sharing the store.
// Thread safety: used by the job's own thread only.
class SubJobs {
 public:
  virtual ~SubJobs() = default;
  // Submits a sub-job; with an idempotency key that exists, re-finds it
  // (created = false): a re-run parent does not duplicate its children.
  virtual absl::StatusOr<storage::SubmitOutcome> Submit(
      const storage::NewJob& job) = 0;
  virtual absl::StatusOr<storage::JobRecord> Get(const std::string& id) = 0;
  virtual absl::StatusOr<storage::Artifact> GetArtifact(
      const std::string& job_id, const std::string& name) = 0;
  // Writes artifacts of the running job itself before it ends (under its
  // lease; storage::JobQueue::PutArtifacts): the inputs its sub-jobs read
  // with GetArtifact(parent id, name). FailedPrecondition once the lease is
  // lost.
  virtual absl::Status PutOwnArtifacts(
      const std::vector<storage::Artifact>& artifacts) = 0;
  // QUEUED: CANCELLED at once; RUNNING: cancel requested (its worker
  // stops within a heartbeat). OK if the job already ended.
  virtual absl::Status Cancel(const std::string& id) = 0;
  // Work stealing: leases one QUEUED job of `types` and runs it to its end
  // on the calling thread, as a worker would. False when none is queued
  // (or the pool is stopping). A parent that waits for its children runs
  // them itself instead of holding a worker idle, so a pool of one worker
  // cannot deadlock on a parent.
  virtual bool RunOneQueued(const std::vector<std::string>& types) = 0;
  // Sleeps up to `ms`, less when the pool stops.
  virtual void Wait(int64_t ms) = 0;
};

struct JobInput {
  const storage::JobRecord* job = nullptr;
  // One per scene role of the job type, in the role order of its JobKind;
  // payload_paths[i] is the verified payload file of scenes[i] (read-only).
  std::vector<storage::SceneRecord> scenes;
  std::vector<std::string> payload_paths;
  // Sub-job access for the job being run (nullptr outside a worker).
  SubJobs* sub_jobs = nullptr;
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
