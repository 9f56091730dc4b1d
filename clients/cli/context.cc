#include "clients/cli/context.h"

#include <fmt/format.h>
#include <grpcpp/support/client_interceptor.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "absl/status/statusor.h"

namespace vantage::cli {
namespace {

absl::StatusOr<std::string> ReadFile(const std::string& path,
                                     std::string_view flag) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    return absl::NotFoundError(fmt::format("{}: cannot read {}", flag, path));
  }
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string Trimmed(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r' ||
                        s.back() == ' ' || s.back() == '\t')) {
    s.pop_back();
  }
  size_t i = 0;
  while (i < s.size() && (s[i] == ' ' || s[i] == '\t')) ++i;
  return s.substr(i);
}

// Adds the authorization metadata to every call of the channel (works on
// plaintext loopback channels too, where gRPC's call credentials are not
// sent).
class BearerInterceptor final : public grpc::experimental::Interceptor {
 public:
  explicit BearerInterceptor(const std::string* value) : value_(value) {}
  void Intercept(grpc::experimental::InterceptorBatchMethods* m) override {
    if (m->QueryInterceptionHookPoint(
            grpc::experimental::InterceptionHookPoints::
                PRE_SEND_INITIAL_METADATA)) {
      m->GetSendInitialMetadata()->emplace("authorization", *value_);
    }
    m->Proceed();
  }

 private:
  const std::string* value_;
};

class BearerFactory final
    : public grpc::experimental::ClientInterceptorFactoryInterface {
 public:
  explicit BearerFactory(const std::string* value) : value_(value) {}
  grpc::experimental::Interceptor* CreateClientInterceptor(
      grpc::experimental::ClientRpcInfo*) override {
    return new BearerInterceptor(value_);
  }

 private:
  const std::string* value_;
};

// absl and gRPC share the canonical code numbers.
grpc::StatusCode ToGrpcCode(absl::StatusCode code) {
  return static_cast<grpc::StatusCode>(static_cast<int>(code));
}

}  // namespace

std::chrono::milliseconds Context::timeout() const {
  return std::chrono::milliseconds(
      static_cast<int64_t>(flags_.timeout_s * 1000));
}

absl::Status Context::Prepare() {
  const bool tls =
      flags_.tls || !flags_.ca_file.empty() || !flags_.cert_file.empty();
  if (flags_.cert_file.empty() != flags_.key_file.empty()) {
    return absl::InvalidArgumentError("--cert and --key go together");
  }
  if (tls) {
    grpc::SslCredentialsOptions ssl;
    if (!flags_.ca_file.empty()) {
      auto ca = ReadFile(flags_.ca_file, "--ca");
      if (!ca.ok()) return ca.status();
      ssl.pem_root_certs = *ca;
    }
    if (!flags_.cert_file.empty()) {
      auto cert = ReadFile(flags_.cert_file, "--cert");
      if (!cert.ok()) return cert.status();
      auto key = ReadFile(flags_.key_file, "--key");
      if (!key.ok()) return key.status();
      ssl.pem_cert_chain = *cert;
      ssl.pem_private_key = *key;
    }
    credentials_ = grpc::SslCredentials(ssl);
  } else {
    credentials_ = grpc::InsecureChannelCredentials();
  }
  std::string token = flags_.token;
  if (token.empty() && !flags_.token_file.empty()) {
    auto t = ReadFile(flags_.token_file, "--token-file");
    if (!t.ok()) return t.status();
    token = *t;
  }
  if (token.empty()) {
    const char* env = std::getenv("VANTAGE_TOKEN");
    if (env != nullptr) token = env;
  }
  token = Trimmed(std::move(token));
  bearer_ = token.empty() ? std::string() : "Bearer " + token;
  return absl::OkStatus();
}

std::shared_ptr<grpc::Channel> Context::channel() {
  if (channel_ == nullptr) {
    if (credentials_ == nullptr) {
      // Prepare() reports errors; a caller that skipped it gets plaintext.
      (void)Prepare();
      if (credentials_ == nullptr)
        credentials_ = grpc::InsecureChannelCredentials();
    }
    grpc::ChannelArguments args;
    // Missions of large jobs exceed gRPC's 4 MiB default.
    args.SetMaxReceiveMessageSize(64 << 20);
    std::vector<
        std::unique_ptr<grpc::experimental::ClientInterceptorFactoryInterface>>
        interceptors;
    if (!bearer_.empty()) {
      interceptors.push_back(std::make_unique<BearerFactory>(&bearer_));
    }
    channel_ = grpc::experimental::CreateCustomChannelWithInterceptors(
        flags_.server, credentials_, args, std::move(interceptors));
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
