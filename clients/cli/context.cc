#include "clients/cli/context.h"

#include <fmt/format.h>

#include <cstdio>

namespace vantage::cli {
namespace {

// absl and gRPC share the canonical code numbers.
grpc::StatusCode ToGrpcCode(absl::StatusCode code) {
  return static_cast<grpc::StatusCode>(static_cast<int>(code));
}

}  // namespace

std::chrono::milliseconds Context::timeout() const {
  return std::chrono::milliseconds(
      static_cast<int64_t>(flags_.timeout_s * 1000));
}

std::shared_ptr<grpc::Channel> Context::channel() {
  if (channel_ == nullptr) {
    grpc::ChannelArguments args;
    // Missions of large jobs exceed gRPC's 4 MiB default.
    args.SetMaxReceiveMessageSize(64 << 20);
    channel_ = grpc::CreateCustomChannel(
        flags_.server, grpc::InsecureChannelCredentials(), args);
  }
  return channel_;
}

int Context::Fail(const grpc::Status& status) const {
  return Report(DecodeStatus(status), ExitCodeFor(status.error_code()));
}

int Context::FailLocal(const absl::Status& status) const {
  ErrorReport report;
  report.code = StatusCodeName(ToGrpcCode(status.code()));
  report.message = std::string(status.message());
  return Report(report, kExitError);
}

int Context::Usage(std::string_view message) const {
  ErrorReport report;
  report.code = StatusCodeName(grpc::StatusCode::INVALID_ARGUMENT);
  report.message = std::string(message);
  report.reason = "USAGE";
  if (flags_.json) return Report(report, kExitUsage);
  fmt::print(stderr, "error: {}\nRun with --help for more information.\n",
             message);
  return kExitUsage;
}

void Context::Note(std::string_view text) const {
  if (!flags_.json) fmt::print(stderr, "{}\n", text);
}

int Context::Report(const ErrorReport& report, int exit_code) const {
  std::fflush(stdout);
  if (flags_.json) {
    fmt::print(stderr, "{}\n",
               FormatErrorJson(report).dump(
                   -1, ' ', false, nlohmann::json::error_handler_t::replace));
  } else {
    fmt::print(stderr, "{}\n", FormatErrorText(report));
  }
  return exit_code;
}

}  // namespace vantage::cli
