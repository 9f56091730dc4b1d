#pragma once

// A small blocking HTTP/1.1 client for the REST tests (Boost.Beast): one
// connection per request, a deadline on every call, Server-Sent Events read
// frame by frame, and raw sockets for hostile-client tests.

#include <chrono>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace vantage::testing {

struct HttpResult {
  int status = 0;  // 0: no response (connection failed, closed or timed out)
  std::map<std::string, std::string> headers;  // lowercase names
  std::string body;
  std::string error;

  std::string Header(const std::string& name) const {
    auto it = headers.find(name);
    return it == headers.end() ? "" : it->second;
  }
};

struct SseEvent {
  std::string id;
  std::string event;
  std::string data;
};

// HTTPS instead of HTTP: the server must present a certificate `ca_pem`
// signed, valid for "localhost"; `cert_pem` + `key_pem` (PEM text, both or
// neither) are the client certificate.
struct HttpsOptions {
  std::string ca_pem;
  std::string cert_pem;
  std::string key_pem;
};

class HttpClient {
 public:
  explicit HttpClient(int port, std::string token = "",
                      std::optional<HttpsOptions> https = std::nullopt)
      : port_(port), token_(std::move(token)), https_(std::move(https)) {}

  HttpResult Request(
      const std::string& method, const std::string& target,
      const std::string& body = "",
      const std::map<std::string, std::string>& headers = {},
      std::chrono::milliseconds timeout = std::chrono::seconds(60)) const;
  HttpResult Get(const std::string& target,
                 const std::map<std::string, std::string>& headers = {}) const {
    return Request("GET", target, "", headers);
  }

  // A failed TLS handshake (or one the server refuses right after it, as
  // TLS 1.3 tells a client of a refused certificate) is status 0 with
  // `error` set.

  // GET `target` as an event stream (plain HTTP only); reads until the server
  // ends it, `max_events` frames came (0: no limit) or `timeout`. `comments`
  // counts the comment lines (keep-alives). `status` is the response status.
  std::vector<SseEvent> Events(
      const std::string& target,
      const std::map<std::string, std::string>& headers,
      std::chrono::milliseconds timeout, size_t max_events = 0,
      int* status = nullptr, int* comments = nullptr,
      bool* ended = nullptr) const;

  int port() const { return port_; }

 private:
  int port_;
  std::string token_;
  std::optional<HttpsOptions> https_;
};

// A raw TCP connection to 127.0.0.1:port for hostile clients.
class RawConnection {
 public:
  // `receive_buffer`: SO_RCVBUF in bytes before connecting (0: the
  // default), so a client that does not read stalls the server sooner.
  explicit RawConnection(int port, int receive_buffer = 0);
  ~RawConnection();
  RawConnection(const RawConnection&) = delete;
  RawConnection& operator=(const RawConnection&) = delete;
  bool connected() const { return fd_ >= 0; }
  bool Send(const std::string& bytes);
  // Reads until the peer closes or `timeout`; returns what came. `closed`
  // tells whether the peer closed.
  std::string ReadAll(std::chrono::milliseconds timeout, bool* closed);
  void Close();

 private:
  int fd_ = -1;
};

}  // namespace vantage::testing
