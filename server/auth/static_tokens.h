#pragma once

// Static bearer tokens: a file with one principal per line and only a
// salted hash of each secret (docs/security.md, "Token file"):
//
//   # principal role    sha256:<salt, 32 hex>:<SHA-256(salt || secret), 64 hex>
//   alice      operator sha256:9f0c...:5d1e...
//
// Blank lines and lines starting with '#' are ignored. A secret is matched
// against every entry in constant time per entry (CRYPTO_memcmp), so the
// time taken does not tell how much of a hash matched. Values only; thread
// safe when not modified.

#include <string>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "server/auth/roles.h"

namespace vantage::server::auth {

struct StaticToken {
  std::string principal;  // [A-Za-z0-9_.@-]{1,64}
  Role role = Role::kNone;
  std::string salt;  // raw bytes (16)
  std::string hash;  // raw SHA-256 of salt || secret (32 bytes)
};

// InvalidArgument naming the line for a malformed file (bad field count,
// unknown role, bad hash, duplicate principal). Never echoes a hash.
absl::StatusOr<std::vector<StaticToken>> ParseTokenFile(std::string_view text);

// SHA-256(salt || secret), raw 32 bytes.
std::string HashSecret(std::string_view salt, std::string_view secret);

// The file line for `principal` with `role` and `secret` under a fresh
// random salt (what `vantaged hash-token` prints).
absl::StatusOr<std::string> TokenFileLine(std::string_view principal, Role role,
                                          std::string_view secret);

// A fresh random secret, "vt_" and 43 base64url characters (256 bits).
std::string NewSecret();

// The entry whose hash matches `secret`, or nullptr. Every entry is
// hashed and compared (no early exit).
const StaticToken* MatchSecret(const std::vector<StaticToken>& tokens,
                               std::string_view secret);

bool IsValidPrincipal(std::string_view principal);

}  // namespace vantage::server::auth
