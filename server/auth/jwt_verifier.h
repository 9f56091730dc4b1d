#pragma once

// JWT bearer tokens (RFC 7519) checked with libjwt against one configured
// key: a PEM public key (RSA -> RS256, EC P-256 -> ES256) or an HMAC secret
// (HS256). The algorithm allowed is fixed by the key's type, never taken
// from the token: "none" and an HS256 token "signed" with the public key's
// text (key confusion, RFC 8725 section 2.1) are refused. Thread safe
// (Verify is const; libjwt keeps no global state for decoding).

#include <cstdint>
#include <string>
#include <string_view>

#include "absl/status/statusor.h"
#include "server/auth/roles.h"

namespace vantage::server::auth {

struct JwtOptions {
  std::string issuer;    // required "iss"
  std::string audience;  // "aud" must contain it; empty: not checked
  // A PEM public key, or the raw HMAC secret (at least 32 bytes).
  std::string key;
  // Clock skew accepted on exp and nbf, seconds.
  int64_t leeway_s = 30;
};

struct JwtIdentity {
  std::string subject;  // "sub"
  Role role = Role::kNone;
};

class JwtVerifier {
 public:
  // InvalidArgument for a key that is neither a usable public key nor a
  // long enough secret, or a missing issuer.
  static absl::StatusOr<JwtVerifier> Create(JwtOptions options);

  // Unauthenticated with why (never the token) for a bad signature, an
  // algorithm other than the key's, a wrong issuer or audience, expiry,
  // not-yet-valid, no subject, or no known role in "role"/"roles" (the
  // highest listed wins). `now_s`: Unix seconds.
  absl::StatusOr<JwtIdentity> Verify(std::string_view token,
                                     int64_t now_s) const;

  std::string_view algorithm() const { return alg_name_; }

 private:
  JwtVerifier() = default;
  JwtOptions options_;
  int alg_ = 0;  // jwt_alg_t
  std::string alg_name_;
};

}  // namespace vantage::server::auth
