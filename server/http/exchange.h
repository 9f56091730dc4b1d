#pragma once

// One HTTP request and its response, as the route handlers (gateway.cc) see
// it, whatever the transport (plain TCP or TLS: http_server.cc). Every
// method must be called on the exchange's executor (a strand of the
// connection); callbacks from gRPC threads post there first. An exchange is
// owned by shared_ptr: a handler keeps it alive while it waits on gRPC.
//
// A handler ends the exchange exactly once, with Reply() or, after
// BeginStream(), with EndStream(). Bodies of at most
// HttpLimits::max_body_bytes come read (body()); an upload route instead
// pulls its body with ReadBodyChunk(), so an upload is never held in memory.

#include <boost/asio/any_io_executor.hpp>
#include <boost/beast/http.hpp>
#include <functional>
#include <memory>
#include <string>
#include <string_view>

namespace vantage::server::http {

namespace beast_http = boost::beast::http;

using Response = beast_http::response<beast_http::string_body>;

// Boost 1.74's string_view is Boost's own: to std's.
inline std::string_view Sv(boost::beast::string_view s) {
  return std::string_view(s.data(), s.size());
}
using RequestHeader = beast_http::request_header<>;

class Exchange : public std::enable_shared_from_this<Exchange> {
 public:
  virtual ~Exchange() = default;

  virtual const RequestHeader& header() const = 0;
  // The body of a non-upload request (empty for an upload route).
  virtual const std::string& body() const = 0;
  // "ipv4:203.0.113.9:51234": the HTTP client's address.
  virtual const std::string& peer() const = 0;
  // The subject CN of the client certificate the TLS handshake verified
  // against --tls-client-ca (UTF-8, as gRPC gives a native caller's);
  // empty without one (plain HTTP, no client CA, no CN in the subject).
  virtual const std::string& client_cert_cn() const = 0;
  virtual boost::asio::any_io_executor executor() = 0;

  // Sends `response` (the server adds CORS headers and keep-alive) and ends
  // the exchange.
  virtual void Reply(Response response) = 0;

  // A chunked response of unknown length (downloads, Server-Sent Events):
  // the header now, then Write()s, then EndStream(). `done(false)` when the
  // client went away (or stalled longer than the write timeout): the
  // handler stops its producer; EndStream() is still its last call.
  virtual void BeginStream(beast_http::response_header<> header) = 0;
  // Queued in order; `done` (optional) runs once the bytes are written.
  virtual void Write(std::string data,
                     std::function<void(bool ok)> done = nullptr) = 0;
  virtual void EndStream() = 0;
  // True once a write failed: the client is gone.
  virtual bool broken() const = 0;

  // Upload routes: the next piece of the body (at most `max_bytes`).
  // `last` is true with the final piece (possibly empty); `ok` false when
  // the body broke off, stalled past the idle timeout or exceeded
  // `limit` bytes in all (then `error` says which and the connection is
  // closed after the reply).
  struct BodyPiece {
    bool ok = true;
    bool last = false;
    bool too_large = false;
    std::string data;
    std::string error;
  };
  virtual void ReadBodyChunk(size_t max_bytes,
                             std::function<void(BodyPiece)> done) = 0;
};

}  // namespace vantage::server::http
