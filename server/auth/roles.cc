#include "server/auth/roles.h"

#include "core/common/strings.h"

namespace vantage::server::auth {

std::string_view RoleName(Role role) {
  switch (role) {
    case Role::kNone:
      return "none";
    case Role::kViewer:
      return "viewer";
    case Role::kOperator:
      return "operator";
    case Role::kAdmin:
      return "admin";
  }
  return "none";
}

absl::StatusOr<Role> ParseRole(std::string_view name) {
  if (name == "viewer") return Role::kViewer;
  if (name == "operator") return Role::kOperator;
  if (name == "admin") return Role::kAdmin;
  return absl::InvalidArgumentError(
      StrCat("unknown role '", EscapeForLog(std::string(name.substr(0, 32))),
             "' (viewer, operator or admin)"));
}

const std::vector<MethodRule>& MethodRules() {
  // viewer: reads and downloads; operator: + submit, cancel, upload;
  // admin: + delete and server info (issue 10, "Security").
  static const std::vector<MethodRule> kRules = {
      {"/vantage.v1.SceneService/UploadScene", Role::kOperator, true},
      {"/vantage.v1.SceneService/GetScene", Role::kViewer, false},
      {"/vantage.v1.SceneService/ListScenes", Role::kViewer, false},
      {"/vantage.v1.SceneService/DeleteScene", Role::kAdmin, true},
      {"/vantage.v1.SceneService/GetSceneFootprints", Role::kViewer, false},
      {"/vantage.v1.JobService/SubmitJob", Role::kOperator, true},
      {"/vantage.v1.JobService/GetJob", Role::kViewer, false},
      {"/vantage.v1.JobService/ListJobs", Role::kViewer, false},
      {"/vantage.v1.JobService/CancelJob", Role::kOperator, true},
      {"/vantage.v1.JobService/DeleteJob", Role::kAdmin, true},
      {"/vantage.v1.JobService/WatchJob", Role::kViewer, false},
      {"/vantage.v1.JobService/GetJobArtifact", Role::kViewer, false},
      {"/vantage.v1.JobService/DescribeJobTypes", Role::kViewer, false},
      {"/vantage.v1.MissionService/GetMission", Role::kViewer, false},
      {"/vantage.v1.MissionService/ExportMission", Role::kViewer, false},
      {"/vantage.v1.MissionService/GetMissionPreview", Role::kViewer, false},
      {"/vantage.v1.ServerService/GetServerInfo", Role::kAdmin, false},
  };
  return kRules;
}

std::optional<MethodRule> FindMethodRule(std::string_view method) {
  for (const MethodRule& r : MethodRules()) {
    if (r.method == method) return r;
  }
  return std::nullopt;
}

bool IsHealthMethod(std::string_view method) {
  return method.starts_with("/grpc.health.v1.Health/");
}

bool IsReflectionMethod(std::string_view method) {
  return method.starts_with("/grpc.reflection.v1alpha.ServerReflection/") ||
         method.starts_with("/grpc.reflection.v1.ServerReflection/");
}

}  // namespace vantage::server::auth
