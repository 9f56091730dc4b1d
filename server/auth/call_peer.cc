#include "server/auth/call_peer.h"

#include <openssl/crypto.h>
#include <openssl/rand.h>

#include <cstdlib>

namespace vantage::server::auth {

const std::string& GatewaySecret() {
  static const std::string secret = [] {
    unsigned char raw[32];
    // Without randomness no gateway call can prove itself: fail loudly
    // rather than trust a predictable value.
    if (RAND_bytes(raw, sizeof(raw)) != 1) std::abort();
    static const char kHex[] = "0123456789abcdef";
    std::string hex;
    for (unsigned char b : raw) {
      hex.push_back(kHex[b >> 4]);
      hex.push_back(kHex[b & 15]);
    }
    return hex;
  }();
  return secret;
}

std::optional<std::string> FromGateway(const ClientMetadata& md,
                                       std::string_view key) {
  const auto secret = md.find(grpc::string_ref(kGatewaySecretHeader.data(),
                                               kGatewaySecretHeader.size()));
  const auto value = md.find(grpc::string_ref(key.data(), key.size()));
  if (secret == md.end() || value == md.end()) return std::nullopt;
  const std::string& want = GatewaySecret();
  // Constant time, so the secret cannot be guessed byte by byte.
  if (secret->second.size() != want.size() ||
      CRYPTO_memcmp(secret->second.data(), want.data(), want.size()) != 0) {
    return std::nullopt;
  }
  return std::string(value->second.data(), value->second.size());
}

std::string CallPeer(const grpc::ServerContextBase* ctx) {
  auto peer = FromGateway(ctx->client_metadata(), kHttpPeerHeader);
  return peer ? "http:" + *peer : ctx->peer();
}

}  // namespace vantage::server::auth
