#pragma once

// The job-kind registry: every job type the server runs, in one list
// (registry.cc). Adding a job type is one line there (docs/architecture.md).

#include <optional>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "server/pipelines/job_kind.h"

namespace vantage::server {

// All job kinds, in JobType order. Immutable; safe from any thread.
const std::vector<JobKind>& JobKinds();

// Job kinds the server submits itself (a district repair's `repair_tile`
// sub-jobs, docs/district.md): run by every worker, found by name, but not
// submittable by clients, not in DescribeJobTypes nor docs/job-types.md.
const std::vector<JobKind>& InternalJobKinds();

// InvalidArgument naming the known types when there is none.
absl::StatusOr<const JobKind*> FindJobKind(v1::JobType type);
// nullptr when unknown (e.g. a job stored by a newer server); internal
// kinds included.
const JobKind* FindJobKind(std::string_view name);

// Orders `scenes` by the kind's roles: InvalidArgument for a wrong count,
// FailedPrecondition for a scene whose kind or format fits no role, then
// the kind's own check_scenes. Roles of different kinds match in any order;
// roles of one kind in the order given.
absl::StatusOr<std::vector<storage::SceneRecord>> AssignSceneRoles(
    const JobKind& kind, std::vector<storage::SceneRecord> scenes);

// The typed params of a submit request for `kind` (its default instance
// when none are set); InvalidArgument if another job type's params are set.
absl::StatusOr<const google::protobuf::Message*> SubmittedParams(
    const v1::SubmitJobRequest& request, const JobKind& kind);

// Fills the params oneof of `job` from the stored params JSON.
absl::Status SetJobParams(const JobKind& kind, const std::string& params_json,
                          v1::Job* job);

void Describe(const JobKind& kind, v1::JobTypeDescription* out);

// The most Progress.overall reaches before the job has succeeded (its
// results are still being stored).
inline constexpr double kMaxRunningOverall = 0.99;

// Progress.overall of one attempt of a job of `kind`, from its progress
// reports in the order the job makes them. A stage's share is its weight
// over the weights of the kind's stages; in stage order without skips the
// overall is the shares of the stages before plus `fraction` of its own.
// A stage the job skips (no obstacle scene; `tiles` of a job that is not
// a district) or leaves before fraction 1 gives what it did not use to the
// stages after it, in proportion to their weights, so the overall never
// jumps. It never decreases: a stage reported again at a lower fraction,
// an earlier stage or one the kind does not list holds it. At most
// kMaxRunningOverall. Thread safety: one job's thread; `kind` must
// outlive it.
class OverallProgress {
 public:
  explicit OverallProgress(const JobKind& kind) : kind_(kind) {}
  // The overall after `stage` reported `fraction` (0..1, clamped; not a
  // number reads as 0).
  double Report(std::string_view stage, double fraction);
  double value() const { return overall_; }

 private:
  const JobKind& kind_;
  size_t stage_ = SIZE_MAX;  // index of the current stage; none yet
  double base_ = 0;          // the overall when the current stage began
  double scale_ = 0;         // overall per unit of weight from there on
  double overall_ = 0;
};

// docs/job-types.md: every job type's roles and params as Markdown tables,
// from the same tables. A test keeps the file equal to this; regenerate it
// with `vantaged --print-job-types-markdown > docs/job-types.md`.
std::string JobTypesMarkdown();

}  // namespace vantage::server
