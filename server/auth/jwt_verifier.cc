#include "server/auth/jwt_verifier.h"

#include <jwt.h>
#include <openssl/bio.h>
#include <openssl/evp.h>
#include <openssl/pem.h>

#include <cstdlib>
#include <memory>
#include <nlohmann/json.hpp>

#include "core/common/strings.h"

namespace vantage::server::auth {

namespace {

// Larger tokens are refused before parsing (a JWT with a role claim is a
// few hundred bytes).
constexpr size_t kMaxTokenBytes = 8192;

absl::Status Unauth(std::string_view why) {
  return absl::UnauthenticatedError(StrCat("JWT refused: ", why));
}

// The role of a "role" string or the highest known one of a "roles" array.
Role RoleFromClaims(const nlohmann::json& claims) {
  Role best = Role::kNone;
  const auto consider = [&best](const nlohmann::json& v) {
    if (!v.is_string()) return;
    auto r = ParseRole(v.get<std::string>());
    if (r.ok() && *r > best) best = *r;
  };
  if (auto it = claims.find("role"); it != claims.end()) consider(*it);
  if (auto it = claims.find("roles"); it != claims.end() && it->is_array()) {
    for (const auto& v : *it) consider(v);
  }
  return best;
}

// A NumericDate claim (RFC 7519 section 2): a number of seconds.
bool NumericClaim(const nlohmann::json& claims, const char* name,
                  int64_t* out) {
  auto it = claims.find(name);
  if (it == claims.end() || !it->is_number()) return false;
  *out = static_cast<int64_t>(it->get<double>());
  return true;
}

}  // namespace

absl::StatusOr<JwtVerifier> JwtVerifier::Create(JwtOptions options) {
  if (options.issuer.empty()) {
    return absl::InvalidArgumentError("--jwt-issuer is required with JWTs");
  }
  if (options.leeway_s < 0 || options.leeway_s > 300) {
    return absl::InvalidArgumentError("JWT leeway must be in 0..300 s");
  }
  JwtVerifier v;
  const std::string& key = options.key;
  if (key.find("-----BEGIN") != std::string::npos) {
    if (key.find("PRIVATE KEY") != std::string::npos) {
      return absl::InvalidArgumentError(
          "--jwt-key holds a private key; give the issuer's public key");
    }
    std::unique_ptr<BIO, decltype(&BIO_free)> bio(
        BIO_new_mem_buf(key.data(), static_cast<int>(key.size())), BIO_free);
    std::unique_ptr<EVP_PKEY, decltype(&EVP_PKEY_free)> pkey(
        PEM_read_bio_PUBKEY(bio.get(), nullptr, nullptr, nullptr),
        EVP_PKEY_free);
    if (pkey == nullptr) {
      return absl::InvalidArgumentError(
          "--jwt-key: not a PEM public key (BEGIN PUBLIC KEY)");
    }
    switch (EVP_PKEY_base_id(pkey.get())) {
      case EVP_PKEY_RSA:
        if (EVP_PKEY_bits(pkey.get()) < 2048) {
          return absl::InvalidArgumentError(
              "--jwt-key: RSA keys must have at least 2048 bits");
        }
        v.alg_ = JWT_ALG_RS256;
        v.alg_name_ = "RS256";
        break;
      case EVP_PKEY_EC:
        v.alg_ = JWT_ALG_ES256;
        v.alg_name_ = "ES256";
        break;
      default:
        return absl::InvalidArgumentError(
            "--jwt-key: only RSA (RS256) and EC P-256 (ES256) public keys");
    }
  } else {
    if (key.size() < 32) {
      return absl::InvalidArgumentError(
          "--jwt-key: an HS256 secret must be at least 32 bytes");
    }
    v.alg_ = JWT_ALG_HS256;
    v.alg_name_ = "HS256";
  }
  v.options_ = std::move(options);
  return v;
}

absl::StatusOr<JwtIdentity> JwtVerifier::Verify(std::string_view token,
                                                int64_t now_s) const {
  if (token.size() > kMaxTokenBytes) return Unauth("longer than 8 KiB");
  const std::string t(token);
  jwt_t* raw = nullptr;
  // jwt_decode verifies the signature with the key when the header names
  // a signing algorithm; the algorithm is checked against ours below
  // before anything in the token is trusted.
  const int rc =
      jwt_decode(&raw, t.c_str(),
                 reinterpret_cast<const unsigned char*>(options_.key.data()),
                 static_cast<int>(options_.key.size()));
  std::unique_ptr<jwt_t, decltype(&jwt_free)> jwt(raw, jwt_free);
  if (rc != 0 || jwt == nullptr) return Unauth("malformed or bad signature");
  if (static_cast<int>(jwt_get_alg(jwt.get())) != alg_) {
    return Unauth(StrCat("algorithm is not ", alg_name_));
  }
  char* grants = jwt_get_grants_json(jwt.get(), nullptr);
  if (grants == nullptr) return Unauth("no claims");
  nlohmann::json claims =
      nlohmann::json::parse(grants, nullptr, /*allow_exceptions=*/false);
  free(grants);  // libjwt allocates with malloc unless jwt_set_alloc is used
  if (!claims.is_object()) return Unauth("claims are not a JSON object");

  const auto iss = claims.find("iss");
  if (iss == claims.end() || !iss->is_string() ||
      iss->get<std::string>() != options_.issuer) {
    return Unauth("wrong issuer");
  }
  if (!options_.audience.empty()) {
    bool ok = false;
    if (auto aud = claims.find("aud"); aud != claims.end()) {
      if (aud->is_string()) ok = aud->get<std::string>() == options_.audience;
      if (aud->is_array()) {
        for (const auto& a : *aud)
          ok |= a.is_string() && a.get<std::string>() == options_.audience;
      }
    }
    if (!ok) return Unauth("wrong audience");
  }
  int64_t exp = 0;
  if (!NumericClaim(claims, "exp", &exp)) return Unauth("no exp");
  if (now_s > exp + options_.leeway_s) return Unauth("expired");
  if (int64_t nbf = 0;
      NumericClaim(claims, "nbf", &nbf) && now_s + options_.leeway_s < nbf) {
    return Unauth("not valid yet (nbf)");
  }
  JwtIdentity id;
  if (auto sub = claims.find("sub"); sub != claims.end() && sub->is_string()) {
    id.subject = sub->get<std::string>();
  }
  if (id.subject.empty() || id.subject.size() > 128) {
    return Unauth("no subject (sub) or longer than 128 characters");
  }
  id.role = RoleFromClaims(claims);
  if (id.role == Role::kNone) {
    return Unauth("no known role in 'role' or 'roles'");
  }
  return id;
}

}  // namespace vantage::server::auth
