#include "clients/cli/errors.h"

#include "google/rpc/error_details.pb.h"
#include "google/rpc/status.pb.h"

namespace vantage::cli {

std::string StatusCodeName(grpc::StatusCode code) {
  switch (code) {
    case grpc::StatusCode::OK:
      return "OK";
    case grpc::StatusCode::CANCELLED:
      return "CANCELLED";
    case grpc::StatusCode::UNKNOWN:
      return "UNKNOWN";
    case grpc::StatusCode::INVALID_ARGUMENT:
      return "INVALID_ARGUMENT";
    case grpc::StatusCode::DEADLINE_EXCEEDED:
      return "DEADLINE_EXCEEDED";
    case grpc::StatusCode::NOT_FOUND:
      return "NOT_FOUND";
    case grpc::StatusCode::ALREADY_EXISTS:
      return "ALREADY_EXISTS";
    case grpc::StatusCode::PERMISSION_DENIED:
      return "PERMISSION_DENIED";
    case grpc::StatusCode::RESOURCE_EXHAUSTED:
      return "RESOURCE_EXHAUSTED";
    case grpc::StatusCode::FAILED_PRECONDITION:
      return "FAILED_PRECONDITION";
    case grpc::StatusCode::ABORTED:
      return "ABORTED";
    case grpc::StatusCode::OUT_OF_RANGE:
      return "OUT_OF_RANGE";
    case grpc::StatusCode::UNIMPLEMENTED:
      return "UNIMPLEMENTED";
    case grpc::StatusCode::INTERNAL:
      return "INTERNAL";
    case grpc::StatusCode::UNAVAILABLE:
      return "UNAVAILABLE";
    case grpc::StatusCode::DATA_LOSS:
      return "DATA_LOSS";
    case grpc::StatusCode::UNAUTHENTICATED:
      return "UNAUTHENTICATED";
    default:
      return "CODE_" + std::to_string(static_cast<int>(code));
  }
}

ErrorReport DecodeStatus(const grpc::Status& status) {
  ErrorReport report;
  report.code = StatusCodeName(status.error_code());
  report.message = status.error_message();
  if (status.error_details().empty()) return report;
  google::rpc::Status rich;
  if (!rich.ParseFromString(status.error_details())) return report;
  for (const auto& any : rich.details()) {
    if (google::rpc::ErrorInfo info; any.UnpackTo(&info)) {
      report.reason = info.reason();
      report.domain = info.domain();
    } else if (google::rpc::BadRequest bad; any.UnpackTo(&bad)) {
      for (const auto& v : bad.field_violations()) {
        report.field_violations.push_back({v.field(), v.description()});
      }
    }
  }
  return report;
}

std::string FormatErrorText(const ErrorReport& report) {
  std::string out = report.code + ": " + report.message;
  for (const auto& v : report.field_violations) {
    out += "\n  " + v.field + ": " + v.description;
  }
  if (!report.reason.empty()) out += "\n  reason: " + report.reason;
  return out;
}

nlohmann::json FormatErrorJson(const ErrorReport& report) {
  nlohmann::json j = {{"code", report.code}, {"message", report.message}};
  if (!report.reason.empty()) {
    j["reason"] = report.reason;
    if (!report.domain.empty()) j["domain"] = report.domain;
  }
  if (!report.field_violations.empty()) {
    nlohmann::json violations = nlohmann::json::array();
    for (const auto& v : report.field_violations) {
      violations.push_back(
          {{"field", v.field}, {"description", v.description}});
    }
    j["field_violations"] = std::move(violations);
  }
  return j;
}

int ExitCodeFor(grpc::StatusCode code) {
  switch (code) {
    case grpc::StatusCode::OK:
      return kExitOk;
    case grpc::StatusCode::DEADLINE_EXCEEDED:
    case grpc::StatusCode::UNAVAILABLE:
      return kExitUnavailable;
    default:
      return kExitError;
  }
}

}  // namespace vantage::cli
