#pragma once

// The job-kind registry: every job type the server runs, in one list
// (registry.cc). Adding a job type is one line there (docs/architecture.md).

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

// docs/job-types.md: every job type's roles and params as Markdown tables,
// from the same tables. A test keeps the file equal to this; regenerate it
// with `vantaged --print-job-types-markdown > docs/job-types.md`.
std::string JobTypesMarkdown();

}  // namespace vantage::server
