#include "server/auth/static_tokens.h"

#include <openssl/crypto.h>
#include <openssl/evp.h>
#include <openssl/rand.h>

#include <set>

#include "core/common/strings.h"

namespace vantage::server::auth {

namespace {

constexpr size_t kSaltBytes = 16;
constexpr size_t kHashBytes = 32;
constexpr std::string_view kScheme = "sha256:";

std::string Hex(std::string_view raw) {
  static const char* kDigits = "0123456789abcdef";
  std::string out;
  out.reserve(raw.size() * 2);
  for (const char c : raw) {
    const auto b = static_cast<unsigned char>(c);
    out += kDigits[b >> 4];
    out += kDigits[b & 15];
  }
  return out;
}

int HexValue(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

// Raw bytes of exactly `bytes` bytes of hex; false otherwise.
bool Unhex(std::string_view hex, size_t bytes, std::string* out) {
  if (hex.size() != bytes * 2) return false;
  out->clear();
  for (size_t i = 0; i < hex.size(); i += 2) {
    const int hi = HexValue(hex[i]);
    const int lo = HexValue(hex[i + 1]);
    if (hi < 0 || lo < 0) return false;
    *out += static_cast<char>(hi * 16 + lo);
  }
  return true;
}

}  // namespace

bool IsValidPrincipal(std::string_view p) {
  if (p.empty() || p.size() > 64) return false;
  for (const char c : p) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') ||
                    (c >= '0' && c <= '9') || c == '_' || c == '.' ||
                    c == '@' || c == '-';
    if (!ok) return false;
  }
  return true;
}

std::string HashSecret(std::string_view salt, std::string_view secret) {
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int n = 0;
  EVP_MD_CTX* ctx = EVP_MD_CTX_new();
  EVP_DigestInit_ex(ctx, EVP_sha256(), nullptr);
  EVP_DigestUpdate(ctx, salt.data(), salt.size());
  EVP_DigestUpdate(ctx, secret.data(), secret.size());
  EVP_DigestFinal_ex(ctx, md, &n);
  EVP_MD_CTX_free(ctx);
  return std::string(reinterpret_cast<const char*>(md), n);
}

absl::StatusOr<std::vector<StaticToken>> ParseTokenFile(std::string_view text) {
  std::vector<StaticToken> out;
  std::set<std::string> seen;
  int line_no = 0;
  size_t pos = 0;
  while (pos <= text.size()) {
    size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(pos, end - pos);
    pos = end + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    const auto f = SplitWhitespace(line);
    if (f.empty() || f[0].front() == '#') continue;
    const auto bad = [&](std::string_view why) {
      return absl::InvalidArgumentError(
          StrCat("token file line ", line_no, ": ", why));
    };
    if (f.size() != 3) {
      return bad("want 'principal role sha256:<salt>:<hash>' (3 fields)");
    }
    StaticToken t;
    if (!IsValidPrincipal(f[0])) {
      return bad("principal must be 1-64 characters of [A-Za-z0-9_.@-]");
    }
    t.principal = std::string(f[0]);
    auto role = ParseRole(f[1]);
    if (!role.ok()) return bad(std::string(role.status().message()));
    t.role = *role;
    std::string_view h = f[2];
    if (!h.starts_with(kScheme)) return bad("hash must start with 'sha256:'");
    h.remove_prefix(kScheme.size());
    const size_t colon = h.find(':');
    if (colon == std::string_view::npos ||
        !Unhex(h.substr(0, colon), kSaltBytes, &t.salt) ||
        !Unhex(h.substr(colon + 1), kHashBytes, &t.hash)) {
      return bad("hash must be sha256:<32 hex salt>:<64 hex digest>");
    }
    if (!seen.insert(t.principal).second) {
      return bad(StrCat("principal ", t.principal, " appears twice"));
    }
    out.push_back(std::move(t));
    if (end == text.size()) break;
  }
  return out;
}

absl::StatusOr<std::string> TokenFileLine(std::string_view principal, Role role,
                                          std::string_view secret) {
  if (!IsValidPrincipal(principal)) {
    return absl::InvalidArgumentError(
        "principal must be 1-64 characters of [A-Za-z0-9_.@-]");
  }
  if (role == Role::kNone) {
    return absl::InvalidArgumentError("role must be viewer, operator or admin");
  }
  if (secret.size() < 16) {
    return absl::InvalidArgumentError(
        "a secret must be at least 16 characters");
  }
  std::string salt(kSaltBytes, '\0');
  if (RAND_bytes(reinterpret_cast<unsigned char*>(salt.data()),
                 static_cast<int>(salt.size())) != 1) {
    return absl::InternalError("no random bytes from OpenSSL");
  }
  return StrCat(principal, " ", RoleName(role), " ", kScheme, Hex(salt), ":",
                Hex(HashSecret(salt, secret)));
}

std::string NewSecret() {
  unsigned char raw[32];
  RAND_bytes(raw, sizeof(raw));
  static const char* kAlphabet =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789-_";
  // base64url without padding: 256 bits -> 43 characters.
  std::string out = "vt_";
  uint32_t acc = 0;
  int bits = 0;
  for (const unsigned char b : raw) {
    acc = (acc << 8) | b;
    bits += 8;
    while (bits >= 6) {
      bits -= 6;
      out += kAlphabet[(acc >> bits) & 63];
    }
  }
  if (bits > 0) out += kAlphabet[(acc << (6 - bits)) & 63];
  return out;
}

const StaticToken* MatchSecret(const std::vector<StaticToken>& tokens,
                               std::string_view secret) {
  const StaticToken* found = nullptr;
  for (const StaticToken& t : tokens) {
    const std::string h = HashSecret(t.salt, secret);
    if (CRYPTO_memcmp(h.data(), t.hash.data(), kHashBytes) == 0 &&
        found == nullptr) {
      found = &t;
    }
  }
  return found;
}

}  // namespace vantage::server::auth
