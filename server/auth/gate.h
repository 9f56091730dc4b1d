#pragma once

// The one place every vantage.v1 call is authorized.
//
// gRPC 1.51's server interceptors cannot finish a call with a status of
// their choosing, so the work is split: the interceptor (one per call, made
// by the factory below) authenticates the caller from the call's metadata
// and TLS peer (for a call of the HTTP gateway, the HTTPS client's
// verified certificate CN that the gateway passes on: call_peer.h), looks
// the method up in the role table (roles.h) and records
// the decision for the call; every handler's first step is Authorize(),
// which returns that decision (UNAUTHENTICATED / PERMISSION_DENIED, or the
// caller's identity). What cannot pass through Authorize is closed by the
// interceptor itself: a method missing from the table, or reflection for a
// caller without viewer, is cancelled at once, and a vantage.v1 call that
// ends without its handler having asked Authorize gets PERMISSION_DENIED in
// place of its status (and an error in the log: a handler bug).
//
// The interceptor also writes the audit log: every mutating call (and
// every refused one) once, with peer, principal, method and outcome. The
// bearer token is never logged.
//
// Thread safe. The Gate must outlive the gRPC server it is installed in.

#include <grpcpp/grpcpp.h>
#include <grpcpp/support/server_interceptor.h>

#include <memory>
#include <mutex>
#include <string>
#include <unordered_map>

#include "absl/status/statusor.h"
#include "server/auth/authenticator.h"

namespace vantage::server::auth {

class Gate {
 public:
  // `authenticator` is not owned and must outlive the Gate.
  Gate(Authenticator* authenticator, bool reflection_enabled);

  std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface>
  NewInterceptorFactory();

  // The caller's identity when the role table lets it call this call's
  // method; UNAUTHENTICATED or PERMISSION_DENIED (with why) otherwise, and
  // PERMISSION_DENIED for a call the interceptor did not see.
  absl::StatusOr<Identity> Authorize(const grpc::ServerContextBase* ctx);

  Authenticator* authenticator() const { return authenticator_; }

 private:
  friend class AuthInterceptor;
  struct Call {
    std::string method;
    absl::StatusOr<Identity> decision = absl::UnknownError("not decided");
    std::string principal;  // when authenticated, also if then refused
    bool consulted = false;
  };
  // The decision for `method` from the metadata value and the peer's CN.
  absl::StatusOr<Identity> Decide(std::string_view method,
                                  std::string_view authorization,
                                  size_t authorization_count,
                                  std::string_view cert_cn,
                                  std::string* principal);
  void Attach(const grpc::ServerContextBase* ctx, std::shared_ptr<Call> call);
  void Detach(const grpc::ServerContextBase* ctx);

  Authenticator* const authenticator_;
  const bool reflection_enabled_;
  std::mutex mu_;
  std::unordered_map<const grpc::ServerContextBase*, std::shared_ptr<Call>>
      calls_;
};

}  // namespace vantage::server::auth
