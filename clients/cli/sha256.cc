#include "clients/cli/sha256.h"

#include <cstdio>
#include <cstdlib>

namespace vantage::cli {
namespace {

// Only allocation failure makes these fail: nothing sensible is left to do.
void Check(bool ok, const char* what) {
  if (ok) return;
  std::fprintf(stderr, "fatal: OpenSSL %s failed\n", what);
  std::abort();
}

}  // namespace

Sha256::Sha256() : ctx_(EVP_MD_CTX_new()) {
  Check(ctx_ != nullptr, "EVP_MD_CTX_new");
  Check(EVP_DigestInit_ex(ctx_.get(), EVP_sha256(), nullptr) == 1,
        "EVP_DigestInit_ex");
}

void Sha256::Update(std::string_view data) {
  Check(EVP_DigestUpdate(ctx_.get(), data.data(), data.size()) == 1,
        "EVP_DigestUpdate");
}

std::string Sha256::HexDigest() {
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int len = 0;
  Check(EVP_DigestFinal_ex(ctx_.get(), digest, &len) == 1,
        "EVP_DigestFinal_ex");
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out;
  out.reserve(2 * len);
  for (unsigned int i = 0; i < len; ++i) {
    out += kHex[digest[i] >> 4];
    out += kHex[digest[i] & 0xf];
  }
  return out;
}

}  // namespace vantage::cli
