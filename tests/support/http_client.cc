#include "tests/support/http_client.h"

#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/ssl.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/ssl.hpp>
#include <cctype>
#include <limits>

namespace vantage::testing {

namespace beast = boost::beast;
namespace http = beast::http;
namespace net = boost::asio;
using tcp = net::ip::tcp;

namespace {

std::string LowerName(beast::string_view s) {
  std::string out(s.data(), s.size());
  for (char& c : out) c = static_cast<char>(std::tolower(c));
  return out;
}

http::verb VerbOf(const std::string& m) {
  return http::string_to_verb(beast::string_view(m.data(), m.size()));
}

tcp::endpoint Loopback(int port) {
  return tcp::endpoint(net::ip::make_address("127.0.0.1"),
                       static_cast<uint16_t>(port));
}

// One request and its response over a connected `stream` (TCP or TLS).
template <class Stream>
void Exchange(Stream& stream, const std::string& method,
              const std::string& target, const std::string& body,
              const std::map<std::string, std::string>& headers,
              const std::string& token, HttpResult* out) {
  http::request<http::string_body> req{VerbOf(method), target, 11};
  req.set(http::field::host, "127.0.0.1");
  if (!token.empty()) req.set(http::field::authorization, "Bearer " + token);
  for (const auto& [k, v] : headers) req.set(k, v);
  req.body() = body;
  req.prepare_payload();
  if (!body.empty() && headers.find("Content-Type") == headers.end()) {
    req.set(http::field::content_type, "application/json");
  }
  // A server may answer (413) before it reads the body and then stop
  // reading: a failed write is not the end, the answer may be there.
  beast::error_code write_ec;
  http::write(stream, req, write_ec);
  beast::flat_buffer buffer;
  http::response_parser<http::string_body> parser;
  parser.body_limit(256 << 20);
  if (method == "HEAD") parser.skip(true);
  http::read(stream, buffer, parser);
  const auto& res = parser.get();
  out->status = static_cast<int>(res.result_int());
  for (const auto& f : res) {
    out->headers[LowerName(f.name_string())] =
        std::string(f.value().data(), f.value().size());
  }
  out->body = res.body();
}

}  // namespace

HttpResult HttpClient::Request(
    const std::string& method, const std::string& target,
    const std::string& body, const std::map<std::string, std::string>& headers,
    std::chrono::milliseconds timeout) const {
  HttpResult out;
  try {
    net::io_context ioc;
    if (!https_) {
      beast::tcp_stream stream(ioc);
      stream.expires_after(timeout);
      stream.connect(Loopback(port_));
      Exchange(stream, method, target, body, headers, token_, &out);
      beast::error_code ec;
      stream.socket().shutdown(tcp::socket::shutdown_both, ec);
      return out;
    }
    net::ssl::context ctx(net::ssl::context::tls_client);
    ctx.add_certificate_authority(net::buffer(https_->ca_pem));
    if (!https_->cert_pem.empty()) {
      ctx.use_certificate_chain(net::buffer(https_->cert_pem));
      ctx.use_private_key(net::buffer(https_->key_pem), net::ssl::context::pem);
    }
    ctx.set_verify_mode(net::ssl::verify_peer);
    beast::ssl_stream<beast::tcp_stream> stream(ioc, ctx);
    stream.set_verify_callback(net::ssl::host_name_verification("localhost"));
    beast::get_lowest_layer(stream).expires_after(timeout);
    beast::get_lowest_layer(stream).connect(Loopback(port_));
    stream.handshake(net::ssl::stream_base::client);
    Exchange(stream, method, target, body, headers, token_, &out);
    beast::error_code ec;
    stream.shutdown(ec);
  } catch (const std::exception& e) {
    out.error = e.what();
  }
  return out;
}

std::vector<SseEvent> HttpClient::Events(
    const std::string& target,
    const std::map<std::string, std::string>& headers,
    std::chrono::milliseconds timeout, size_t max_events, int* status,
    int* comments, bool* ended) const {
  std::vector<SseEvent> events;
  if (status) *status = 0;
  if (comments) *comments = 0;
  if (ended) *ended = false;
  try {
    net::io_context ioc;
    beast::tcp_stream stream(ioc);
    stream.expires_after(timeout);
    stream.connect(Loopback(port_));
    http::request<http::empty_body> req{http::verb::get, target, 11};
    req.set(http::field::host, "127.0.0.1");
    req.set(http::field::accept, "text/event-stream");
    if (!token_.empty())
      req.set(http::field::authorization, "Bearer " + token_);
    for (const auto& [k, v] : headers) req.set(k, v);
    http::write(stream, req);
    beast::flat_buffer buffer;
    http::response_parser<http::string_body> parser;
    parser.body_limit(std::numeric_limits<uint64_t>::max());
    http::read_header(stream, buffer, parser);
    if (status) *status = static_cast<int>(parser.get().result_int());
    std::string pending;
    SseEvent cur;
    auto on_chunk = [&](uint64_t, beast::string_view body,
                        beast::error_code&) -> size_t {
      pending.append(body.data(), body.size());
      size_t nl;
      while ((nl = pending.find('\n')) != std::string::npos) {
        std::string line = pending.substr(0, nl);
        pending.erase(0, nl + 1);
        if (line.empty()) {
          if (!cur.data.empty() || !cur.id.empty()) events.push_back(cur);
          cur = SseEvent();
          continue;
        }
        if (line[0] == ':') {
          if (comments) ++*comments;
          continue;
        }
        const size_t colon = line.find(':');
        const std::string name = line.substr(0, colon);
        std::string value =
            colon == std::string::npos ? "" : line.substr(colon + 1);
        if (!value.empty() && value[0] == ' ') value.erase(0, 1);
        if (name == "id") cur.id = value;
        if (name == "event") cur.event = value;
        if (name == "data") cur.data += value;
      }
      return body.size();
    };
    parser.on_chunk_body(on_chunk);
    if (parser.get().result_int() != 200) {
      http::read(stream, buffer, parser);
      return events;
    }
    while (!parser.is_done()) {
      if (max_events > 0 && events.size() >= max_events) break;
      beast::error_code ec;
      http::read_some(stream, buffer, parser, ec);
      if (ec) break;
    }
    if (ended) *ended = parser.is_done();
  } catch (const std::exception&) {
  }
  return events;
}

RawConnection::RawConnection(int port, int receive_buffer) {
  fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
  if (receive_buffer > 0) {
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &receive_buffer,
                 sizeof(receive_buffer));
  }
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<uint16_t>(port));
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) != 0) {
    ::close(fd_);
    fd_ = -1;
  }
}

RawConnection::~RawConnection() { Close(); }

void RawConnection::Close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

bool RawConnection::Send(const std::string& bytes) {
  size_t off = 0;
  while (off < bytes.size()) {
    const ssize_t n =
        ::send(fd_, bytes.data() + off, bytes.size() - off, MSG_NOSIGNAL);
    if (n <= 0) return false;
    off += static_cast<size_t>(n);
  }
  return true;
}

std::string RawConnection::ReadAll(std::chrono::milliseconds timeout,
                                   bool* closed) {
  std::string out;
  *closed = false;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (true) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) return out;
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, static_cast<int>(left.count())) <= 0) return out;
    char buf[4096];
    const ssize_t n = ::recv(fd_, buf, sizeof(buf), 0);
    if (n <= 0) {
      *closed = true;
      return out;
    }
    out.append(buf, static_cast<size_t>(n));
  }
}

}  // namespace vantage::testing
