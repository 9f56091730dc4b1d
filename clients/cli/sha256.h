#pragma once

// Incremental SHA-256 (OpenSSL EVP), for the checksum an upload's finish
// message carries: computed while the file is read, never a second pass.

#include <openssl/evp.h>

#include <memory>
#include <string>
#include <string_view>

namespace vantage::cli {

class Sha256 {
 public:
  Sha256();
  void Update(std::string_view data);
  // Lowercase hex of the digest of everything Update saw. Call once.
  std::string HexDigest();

 private:
  struct Free {
    void operator()(EVP_MD_CTX* ctx) const { EVP_MD_CTX_free(ctx); }
  };
  std::unique_ptr<EVP_MD_CTX, Free> ctx_;
};

}  // namespace vantage::cli
