#pragma once

// vantaged's HTTP listener (--http-listen, docs/rest.md): Boost.Beast on a
// small fixed pool of io_context threads, every connection and stream
// asynchronous (no thread per connection, per upload or per Server-Sent
// Events stream). Plain TCP or TLS from the same PEM files as gRPC.
//
// What a hostile client can hold is bounded: a request header must arrive
// whole within header_timeout_ms and be at most max_header_bytes; a body
// (other than an upload) at most max_body_bytes, refused with 413 from its
// Content-Length before a byte of it is read; an upload is read piece by
// piece and passed on as it comes (never held whole), and a body or a
// keep-alive connection that sends nothing for idle_timeout_ms is closed; a
// response the client does not read for write_timeout_ms is dropped; at
// most max_connections at once (more are closed at accept).
//
// The routes are the Handler's (gateway.h). Thread safe: Start, port and
// Shutdown from any one thread.

#include <boost/asio/io_context.hpp>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "absl/status/statusor.h"
#include "server/http/exchange.h"

namespace vantage::server::http {

struct HttpLimits {
  size_t max_header_bytes = 16 << 10;
  size_t max_body_bytes = 1 << 20;
  // Upload bodies in all (the gRPC side enforces --max-upload-mb too).
  uint64_t max_upload_bytes = uint64_t{1024} << 20;
  int64_t header_timeout_ms = 10'000;
  int64_t idle_timeout_ms = 60'000;
  int64_t write_timeout_ms = 30'000;
  int max_connections = 4096;
};

struct HttpOptions {
  // host:port; port 0 picks a free one.
  std::string listen;
  // PEM files: TLS when set (both or neither). With tls_client_ca every
  // client must present a certificate that CA signed (as on the gRPC
  // port); its subject CN is the exchange's client_cert_cn().
  std::string tls_cert;
  std::string tls_key;
  std::string tls_client_ca;
  // Allowed browser origins for CORS ("*" or a comma-separated list of
  // origins such as "https://gis.example.org"); empty: no CORS headers.
  std::string cors_origin;
  int threads = 2;
  HttpLimits limits;
};

// The routes: called on the exchange's executor for every request whose
// header was read (and, unless StreamsBody, whose body was read too).
class Handler {
 public:
  virtual ~Handler() = default;
  // True for a route that pulls its body with ReadBodyChunk (uploads).
  virtual bool StreamsBody(const RequestHeader& header) const = 0;
  virtual void Handle(std::shared_ptr<Exchange> exchange) = 0;
};

class HttpServer {
 public:
  // `handler` is not owned and must outlive the server. InvalidArgument for
  // bad options or TLS files, Unavailable if the address cannot be bound.
  static absl::StatusOr<std::unique_ptr<HttpServer>> Start(
      const HttpOptions& options, Handler* handler);
  ~HttpServer();

  int port() const { return port_; }
  // Stops accepting and closes idle connections; streams end when their
  // handlers end them. Then Join() waits for `drained` (the handler has no
  // call in flight: it may post to the connections) or `grace_ms`, stops
  // the io threads and closes every connection.
  void StopAccepting();
  void Join(const std::function<bool()>& drained, int64_t grace_ms);

  struct Impl;

 private:
  HttpServer() = default;
  std::shared_ptr<Impl> impl_;
  std::vector<std::thread> threads_;
  int port_ = 0;
  bool joined_ = false;
};

}  // namespace vantage::server::http
