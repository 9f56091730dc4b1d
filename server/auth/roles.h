#pragma once

// Roles and the one per-method role table of the vantage.v1 API
// (docs/security.md). Every RPC a vantaged serves is looked up here by its
// full gRPC method name ("/vantage.v1.JobService/SubmitJob"); a method that
// is not in the table is refused (fail closed). Stateless; thread safe.

#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "absl/status/statusor.h"

namespace vantage::server::auth {

// Ordered: a role may call every method of the roles below it.
enum class Role { kNone = 0, kViewer = 1, kOperator = 2, kAdmin = 3 };

std::string_view RoleName(Role role);
// "viewer", "operator", "admin" (case-sensitive); InvalidArgument otherwise.
absl::StatusOr<Role> ParseRole(std::string_view name);

struct MethodRule {
  std::string_view method;  // full name, "/package.Service/Method"
  Role required;
  bool mutating;  // written to the audit log
};

// The whole table, for tests that compare it with the service descriptors.
const std::vector<MethodRule>& MethodRules();
// The rule of `method`; nullopt when it is not in the table.
std::optional<MethodRule> FindMethodRule(std::string_view method);

// grpc.health.v1: always open (probes carry no credentials).
bool IsHealthMethod(std::string_view method);
// grpc.reflection.v1alpha (served only with --reflection; needs viewer).
bool IsReflectionMethod(std::string_view method);

}  // namespace vantage::server::auth
