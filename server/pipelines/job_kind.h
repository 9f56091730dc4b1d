#pragma once

// A job type as the server knows it: its name and enum value, the scenes
// it takes (roles), its params (the core options table) and its pipeline.
// Every job type is one JobKind in pipelines/registry.cc; nothing else in
// the server names a job type.

#include <google/protobuf/message.h>

#include <functional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/common/params.h"
#include "core/common/status_macros.h"
#include "server/convert.h"
#include "server/job_pipeline.h"
#include "server/params_mapper.h"
#include "storage/store.h"
#include "vantage/v1/job.pb.h"

namespace vantage::server {

struct SceneRole {
  std::string name;  // "waypoints", "city_model", ...
  storage::SceneKind kind = storage::SceneKind::kWaypoints;
  std::vector<std::string> formats;  // empty: every format of the kind
  std::string description;
  // Further kinds the role accepts (an obstacle scene: mesh, point cloud or
  // city model).
  std::vector<storage::SceneKind> other_kinds;
  // An optional role may be left out; optional roles come after the
  // required ones, and the pipeline sees only the scenes given, in role
  // order.
  bool optional = false;
  bool Accepts(storage::SceneKind k) const {
    if (k == kind) return true;
    for (const auto o : other_kinds) {
      if (o == k) return true;
    }
    return false;
  }
};

// The number of roles a job of `kind` must be given scenes for.
inline size_t RequiredRoleCount(const std::vector<SceneRole>& roles) {
  size_t n = 0;
  for (const auto& r : roles) n += r.optional ? 0 : 1;
  return n;
}

// One stage of a job type: what its pipeline reports as Progress.stage
// (a solver's own steps inside it come as the stage: core's StepProgress).
struct JobStage {
  std::string name;
  // Relative share of a typical run's time; the kind's weights are scaled
  // to sum to 1 for Progress.overall.
  double weight = 1.0;
};

struct JobKind {
  // Lowercase name ("route"): the store's job type, the CLI's --type, the
  // SubmitJobRequest/Job params oneof field, the OGC process id.
  std::string name;
  v1::JobType type = v1::JOB_TYPE_UNSPECIFIED;
  std::string title;
  std::string description;
  std::vector<SceneRole> roles;
  // The params message (vantage.v1.RouteParams, ...) and its table.
  const google::protobuf::Descriptor* params_message = nullptr;
  std::vector<params::ParamInfo> params;
  // Every stage a job of this kind may report, in the order it runs them
  // (a test runs each kind and checks its reports against this list); a
  // job may skip some.
  std::vector<JobStage> stages;
  // Maps and validates typed params (InvalidArgument naming the field).
  std::function<absl::Status(const google::protobuf::Message&)> validate;
  // Rules across the scenes beyond their roles (e.g. one CRS); scenes in
  // role order. May be empty.
  std::function<absl::Status(const std::vector<storage::SceneRecord>&)>
      check_scenes;
  JobPipeline run;
};

// A pipeline over validated core options.
template <typename Options>
using TypedPipeline = std::function<absl::StatusOr<JobOutput>(
    const JobInput&, const Options&, const CancelToken&, ProgressSink&)>;

// Fills params_message, params, validate and run of `kind` from the params
// message type and the core options type.
template <typename ParamsProto, typename Options>
JobKind WithParams(JobKind kind, TypedPipeline<Options> run) {
  kind.params_message = ParamsProto::descriptor();
  kind.params = params::DescribeParams<Options>();
  kind.validate = [](const google::protobuf::Message& m) {
    return ParamsFromProto<Options>(m).status();
  };
  kind.run = [run = std::move(run)](
                 const JobInput& in, const CancelToken& cancel,
                 ProgressSink& progress) -> absl::StatusOr<JobOutput> {
    ParamsProto p;
    RETURN_IF_ERROR(FromJson(in.job->params_json, &p));
    ASSIGN_OR_RETURN(const Options options, ParamsFromProto<Options>(p));
    return run(in, options, cancel, progress);
  };
  return kind;
}

}  // namespace vantage::server
