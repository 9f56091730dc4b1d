#pragma once

// Who is calling: a bearer token (static, from the tokens file, or a JWT),
// or a verified TLS client certificate's subject CN, or nobody. With no
// credential source configured authentication is off and every caller is
// the one principal "anonymous" with every role (allowed on loopback only;
// server.cc). Thread safe.

#include <sys/types.h>

#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "server/auth/jwt_verifier.h"
#include "server/auth/roles.h"
#include "server/auth/static_tokens.h"

namespace vantage::server::auth {

inline constexpr std::string_view kAnonymous = "anonymous";

struct Identity {
  std::string principal;
  Role role = Role::kNone;
  std::string via;  // "token", "jwt", "cert" or "none" (auth off)
};

struct AuthOptions {
  std::string tokens_file;        // empty: no static tokens
  std::optional<JwtOptions> jwt;  // nullopt: no JWTs
  // The role of a caller known by its verified client certificate alone
  // (mTLS, no token); kNone: such a caller must still send a token.
  Role client_cert_role = Role::kNone;
};

class Authenticator {
 public:
  // InvalidArgument / NotFound for an unreadable or malformed tokens file
  // or JWT key.
  static absl::StatusOr<std::unique_ptr<Authenticator>> Create(
      AuthOptions options);

  // False: auth is off (anonymous admin for everyone).
  bool enabled() const { return enabled_; }

  // `authorization`: the metadata value ("Bearer <token>"), empty if none
  // was sent; `cert_cn`: a verified client certificate's subject CN, empty
  // if none. Unauthenticated with why (never the token) otherwise.
  // `now_s`: Unix seconds (JWT expiry).
  absl::StatusOr<Identity> Authenticate(std::string_view authorization,
                                        std::string_view cert_cn,
                                        int64_t now_s);

  // Re-reads the tokens file if its mtime or size changed (checked at most
  // once a second from Authenticate; also on SIGHUP via main.cc). A file
  // that no longer parses keeps the previous tokens and returns the error.
  absl::Status ReloadIfChanged();

 private:
  Authenticator() = default;
  absl::Status LoadTokens();

  AuthOptions options_;
  bool enabled_ = false;
  std::optional<JwtVerifier> jwt_;
  std::mutex mu_;
  std::shared_ptr<const std::vector<StaticToken>> tokens_;
  int64_t tokens_mtime_ns_ = -1;
  int64_t tokens_size_ = -1;
  int64_t last_check_s_ = 0;
};

}  // namespace vantage::server::auth
