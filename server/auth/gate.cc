#include "server/auth/gate.h"

#include <spdlog/spdlog.h>

#include <chrono>

#include "core/common/strings.h"
#include "server/auth/call_peer.h"

namespace vantage::server::auth {

namespace {

using grpc::experimental::InterceptionHookPoints;

int64_t NowSeconds() {
  return std::chrono::duration_cast<std::chrono::seconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

std::string CodeName(grpc::StatusCode code) {
  static const char* kNames[] = {"OK",
                                 "CANCELLED",
                                 "UNKNOWN",
                                 "INVALID_ARGUMENT",
                                 "DEADLINE_EXCEEDED",
                                 "NOT_FOUND",
                                 "ALREADY_EXISTS",
                                 "PERMISSION_DENIED",
                                 "RESOURCE_EXHAUSTED",
                                 "FAILED_PRECONDITION",
                                 "ABORTED",
                                 "OUT_OF_RANGE",
                                 "UNIMPLEMENTED",
                                 "INTERNAL",
                                 "UNAVAILABLE",
                                 "DATA_LOSS",
                                 "UNAUTHENTICATED"};
  const int c = static_cast<int>(code);
  return c >= 0 && c <= 16 ? kNames[c] : StrCat("CODE_", c);
}

}  // namespace

// One per call; gRPC destroys it with the call's server context.
class AuthInterceptor final : public grpc::experimental::Interceptor {
 public:
  AuthInterceptor(Gate* gate, grpc::experimental::ServerRpcInfo* info)
      : gate_(gate),
        ctx_(info->server_context()),
        method_(info->method() != nullptr ? info->method() : ""),
        rule_(FindMethodRule(method_)) {}

  ~AuthInterceptor() override {
    if (call_ == nullptr) return;
    if (!logged_ && ShouldAudit()) Audit("CANCELLED (no status sent)");
    gate_->Detach(ctx_);
  }

  void Intercept(grpc::experimental::InterceptorBatchMethods* m) override {
    if (m->QueryInterceptionHookPoint(
            InterceptionHookPoints::POST_RECV_INITIAL_METADATA)) {
      OnMetadata(m);
    }
    if (m->QueryInterceptionHookPoint(
            InterceptionHookPoints::PRE_SEND_STATUS)) {
      OnStatus(m);
    }
    m->Proceed();
  }

 private:
  void OnMetadata(grpc::experimental::InterceptorBatchMethods* m) {
    if (IsHealthMethod(method_)) return;  // open, not recorded
    std::string authorization;
    size_t count = 0;
    if (auto* md = m->GetRecvInitialMetadata()) {
      auto [begin, end] = md->equal_range("authorization");
      for (auto it = begin; it != end; ++it) {
        ++count;
        authorization.assign(it->second.data(), it->second.size());
      }
    }
    std::string cn;
    if (auto ac = ctx_->auth_context(); ac && ac->IsPeerAuthenticated()) {
      const auto values = ac->FindPropertyValues("x509_common_name");
      if (!values.empty()) cn.assign(values[0].data(), values[0].size());
    } else if (auto* md = m->GetRecvInitialMetadata()) {
      // An HTTPS caller of the gateway: the CN of the certificate its TLS
      // handshake verified against the same --tls-client-ca, believed only
      // with the gateway's secret (call_peer.h).
      cn = FromGateway(*md, kHttpClientCnHeader).value_or("");
    }
    call_ = std::make_shared<Gate::Call>();
    call_->method = method_;
    call_->decision =
        gate_->Decide(method_, authorization, count, cn, &call_->principal);
    authorization.assign(authorization.size(), '\0');
    gate_->Attach(ctx_, call_);
    // No handler of ours will ask Authorize for these: refuse here
    // (reflection without --reflection is not served at all: UNIMPLEMENTED).
    const bool unserved_reflection =
        IsReflectionMethod(method_) && !gate_->reflection_enabled_;
    if (!rule_ && !call_->decision.ok() && !unserved_reflection) {
      Audit(CodeName(
          static_cast<grpc::StatusCode>(call_->decision.status().code())));
      const_cast<grpc::ServerContextBase*>(ctx_)->TryCancel();
    }
  }

  void OnStatus(grpc::experimental::InterceptorBatchMethods* m) {
    if (call_ == nullptr) return;
    grpc::Status status = m->GetSendStatus();
    bool consulted = false;
    {
      std::lock_guard<std::mutex> lock(gate_->mu_);
      consulted = call_->consulted;
    }
    if (rule_ && !consulted && status.ok()) {
      // A handler that never asked Authorize: a bug; fail closed.
      spdlog::error("{} answered without authorizing the call; refused",
                    method_);
      status = grpc::Status(grpc::StatusCode::PERMISSION_DENIED,
                            "the call was not authorized");
      m->ModifySendStatus(status);
    }
    if (ShouldAudit()) {
      std::string outcome = CodeName(status.error_code());
      if (!status.ok() && !call_->decision.ok()) {
        outcome += StrCat(" (", call_->decision.status().message(), ")");
      }
      Audit(outcome);
    }
  }

  bool ShouldAudit() const {
    return (rule_ && rule_->mutating) || !call_->decision.ok();
  }

  void Audit(std::string_view outcome) {
    logged_ = true;
    const std::string principal =
        call_->principal.empty() ? "-" : call_->principal;
    spdlog::info("audit: peer={} principal={} method={} outcome={}",
                 CallPeer(ctx_), EscapeForLog(principal), method_,
                 EscapeForLog(outcome));
  }

  Gate* const gate_;
  const grpc::ServerContextBase* const ctx_;
  const std::string method_;
  const std::optional<MethodRule> rule_;
  std::shared_ptr<Gate::Call> call_;
  bool logged_ = false;
};

namespace {

class AuthInterceptorFactory final
    : public grpc::experimental::ServerInterceptorFactoryInterface {
 public:
  explicit AuthInterceptorFactory(Gate* gate) : gate_(gate) {}
  grpc::experimental::Interceptor* CreateServerInterceptor(
      grpc::experimental::ServerRpcInfo* info) override {
    return new AuthInterceptor(gate_, info);
  }

 private:
  Gate* const gate_;
};

}  // namespace

Gate::Gate(Authenticator* authenticator, bool reflection_enabled)
    : authenticator_(authenticator), reflection_enabled_(reflection_enabled) {}

std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface>
Gate::NewInterceptorFactory() {
  return std::make_unique<AuthInterceptorFactory>(this);
}

absl::StatusOr<Identity> Gate::Decide(std::string_view method,
                                      std::string_view authorization,
                                      size_t authorization_count,
                                      std::string_view cert_cn,
                                      std::string* principal) {
  Role required = Role::kAdmin;
  if (auto rule = FindMethodRule(method)) {
    required = rule->required;
  } else if (IsReflectionMethod(method) && reflection_enabled_) {
    required = Role::kViewer;
  } else {
    return absl::PermissionDeniedError(
        StrCat("method ", EscapeForLog(method, 120),
               " is not in the server's role table"));
  }
  if (authorization_count > 1) {
    return absl::UnauthenticatedError("more than one authorization header");
  }
  auto id = authenticator_->Authenticate(authorization, cert_cn, NowSeconds());
  if (!id.ok()) return id.status();
  *principal = id->principal;
  if (id->role < required) {
    return absl::PermissionDeniedError(StrCat(
        EscapeForLog(id->principal), " has role ", RoleName(id->role), "; ",
        method.substr(method.rfind('/') + 1), " needs ", RoleName(required)));
  }
  return id;
}

absl::StatusOr<Identity> Gate::Authorize(const grpc::ServerContextBase* ctx) {
  std::lock_guard<std::mutex> lock(mu_);
  auto it = calls_.find(ctx);
  if (it == calls_.end()) {
    return absl::PermissionDeniedError(
        "the call was not seen by the authentication interceptor");
  }
  it->second->consulted = true;
  return it->second->decision;
}

void Gate::Attach(const grpc::ServerContextBase* ctx,
                  std::shared_ptr<Call> call) {
  std::lock_guard<std::mutex> lock(mu_);
  calls_[ctx] = std::move(call);
}

void Gate::Detach(const grpc::ServerContextBase* ctx) {
  std::lock_guard<std::mutex> lock(mu_);
  calls_.erase(ctx);
}

}  // namespace vantage::server::auth
