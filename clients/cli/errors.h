#pragma once

// How the CLI reports a failure: one shape for a server's grpc::Status (with
// its google.rpc details) and for the CLI's own errors, printed as text or,
// with --json, as one JSON object.

#include <grpcpp/support/status.h>

#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace vantage::cli {

// Exit codes; `vantage --help` and the README list the same.
inline constexpr int kExitOk = 0;
// A job that FAILED, or any error not listed below.
inline constexpr int kExitError = 1;
inline constexpr int kExitCancelled = 2;
// DEADLINE_EXCEEDED or UNAVAILABLE: worth retrying later.
inline constexpr int kExitUnavailable = 3;
// Bad command line (sysexits.h EX_USAGE).
inline constexpr int kExitUsage = 64;

struct FieldViolation {
  std::string field;
  std::string description;
};

struct ErrorReport {
  // The gRPC code's name, "NOT_FOUND".
  std::string code;
  std::string message;
  // google.rpc.ErrorInfo, empty when the server sent none.
  std::string reason;
  std::string domain;
  // google.rpc.BadRequest.
  std::vector<FieldViolation> field_violations;
};

// "NOT_FOUND", "DEADLINE_EXCEEDED", ...
std::string StatusCodeName(grpc::StatusCode code);

// Decodes the status and its grpc-status-details-bin payload (a serialized
// google.rpc.Status). Details that do not parse or are of other types are
// ignored: the code and message alone still say what happened.
ErrorReport DecodeStatus(const grpc::Status& status);

// "CODE: message", then one "  field: description" line per violation and
// "  reason: REASON" when known. No trailing newline.
std::string FormatErrorText(const ErrorReport& report);

// {"code": ..., "message": ..., "reason": ..., "field_violations":
// [{"field": ..., "description": ...}]}; reason and field_violations only
// when present.
nlohmann::json FormatErrorJson(const ErrorReport& report);

// The exit code for a failed call with this code.
int ExitCodeFor(grpc::StatusCode code);

}  // namespace vantage::cli
