#pragma once

// Who is at the other end of a call, for the audit log and the per-host
// limits: the transport's peer ("ipv4:10.0.0.7:51234"), or, for a call the
// HTTP gateway (server/http/, docs/rest.md) makes on the in-process channel
// on behalf of an HTTP client, that client's address.
//
// The gateway names its client in metadata kHttpPeerHeader and proves it is
// the gateway with kGatewaySecretHeader = GatewaySecret(), a random value
// made once per process and never sent over the network (the in-process
// channel has no socket). A network client sending those headers cannot know
// the secret, so it is still known by its transport peer.
//
// Thread safe.

#include <grpcpp/grpcpp.h>

#include <map>
#include <optional>
#include <string>
#include <string_view>

namespace vantage::server::auth {

inline constexpr std::string_view kHttpPeerHeader = "x-vantage-http-peer";
inline constexpr std::string_view kGatewaySecretHeader =
    "x-vantage-gateway-secret";
// Binary metadata ("-bin"), so a UTF-8 CN passes byte for byte, as gRPC's
// own x509_common_name property gives it for a native caller.
inline constexpr std::string_view kHttpClientCnHeader =
    "x-vantage-http-client-cn-bin";

using ClientMetadata = std::multimap<grpc::string_ref, grpc::string_ref>;

// 32 random bytes as hex, the same for the life of the process.
const std::string& GatewaySecret();

// The value of metadata `key` when the call is the gateway's (it carries
// kGatewaySecretHeader = GatewaySecret(), compared in constant time);
// nullopt for every other caller, whatever it sends.
std::optional<std::string> FromGateway(const ClientMetadata& md,
                                       std::string_view key);

// The HTTP client's address ("http:ipv4:10.0.0.7:51234") for a gateway call
// with the right secret; ctx->peer() otherwise.
std::string CallPeer(const grpc::ServerContextBase* ctx);

}  // namespace vantage::server::auth
