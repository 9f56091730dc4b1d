#include "server/http/http_server.h"

#include <openssl/ssl.h>
#include <openssl/x509.h>
#include <spdlog/spdlog.h>

#include <atomic>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/ssl.hpp>
#include <boost/asio/strand.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/ssl.hpp>
#include <chrono>
#include <deque>
#include <limits>
#include <optional>

#include "core/common/strings.h"

namespace vantage::server::http {

namespace net = boost::asio;
namespace beast = boost::beast;
using tcp = net::ip::tcp;

struct HttpServer::Impl {
  HttpOptions options;
  Handler* handler = nullptr;
  net::io_context ioc;
  std::optional<net::ssl::context> ssl;
  std::optional<tcp::acceptor> acceptor;
  std::atomic<int> connections{0};
  std::atomic<bool> stopping{false};
};

namespace {

std::chrono::milliseconds Ms(int64_t ms) {
  return std::chrono::milliseconds(ms);
}

// "ipv4:203.0.113.9:51234", as gRPC spells peers.
std::string PeerString(const tcp::endpoint& ep) {
  const auto addr = ep.address();
  if (addr.is_v6()) {
    return StrCat("ipv6:[", addr.to_string(), "]:", ep.port());
  }
  return StrCat("ipv4:", addr.to_string(), ":", ep.port());
}

// The subject CN of the client certificate the handshake verified (against
// --tls-client-ca): the first CN entry of the subject as UTF-8, which is
// what gRPC puts in a native caller's x509_common_name property
// (src/core/tsi/ssl_transport_security.cc, ssl_get_x509_common_name), so
// both faces name one certificate's holder alike. Empty without a
// verified certificate or without a CN.
std::string VerifiedClientCn(SSL* ssl) {
  if (SSL_get_verify_result(ssl) != X509_V_OK) return "";
  std::unique_ptr<X509, decltype(&X509_free)> cert(
      SSL_get1_peer_certificate(ssl), X509_free);
  if (cert == nullptr) return "";
  const X509_NAME* subject = X509_get_subject_name(cert.get());
  if (subject == nullptr) return "";
  const int at = X509_NAME_get_index_by_NID(subject, NID_commonName, -1);
  if (at < 0) return "";
  const ASN1_STRING* data =
      X509_NAME_ENTRY_get_data(X509_NAME_get_entry(subject, at));
  unsigned char* utf8 = nullptr;
  const int n = data == nullptr ? -1 : ASN1_STRING_to_UTF8(&utf8, data);
  if (n < 0) return "";
  std::string cn(reinterpret_cast<const char*>(utf8), static_cast<size_t>(n));
  OPENSSL_free(utf8);
  return cn;
}

bool OriginAllowed(const std::string& allowed, std::string_view origin) {
  if (allowed == "*") return true;
  size_t start = 0;
  while (start <= allowed.size()) {
    size_t comma = allowed.find(',', start);
    if (comma == std::string::npos) comma = allowed.size();
    std::string_view one(allowed.data() + start, comma - start);
    while (!one.empty() && one.front() == ' ') one.remove_prefix(1);
    while (!one.empty() && one.back() == ' ') one.remove_suffix(1);
    if (!one.empty() && one == origin) return true;
    start = comma + 1;
  }
  return false;
}

// A request the parser found malformed (bad framing, chunk, field, ...),
// which is answered with 400; not a client that went away or timed out.
bool IsMalformed(beast::error_code ec) {
  return ec.category() ==
             beast_http::make_error_code(beast_http::error::bad_chunk)
                 .category() &&
         ec != beast_http::error::end_of_stream &&
         ec != beast_http::error::partial_message;
}

// Request smuggling: a message whose body length a proxy in front may read
// differently. RFC 9112 section 6.1: Transfer-Encoding in an HTTP/1.0
// request is faulty framing, and a request whose final coding is not
// chunked has no knowable length (both 400, then close); Beast itself
// refuses Content-Length with Transfer-Encoding, repeated or differing
// Content-Lengths and repeated Transfer-Encodings. Codings other than
// chunked are not implemented (501). The reason, or "" when the framing
// is fine.
template <class Parser>
std::pair<beast_http::status, std::string> FramingProblem(
    const RequestHeader& h, const Parser& parser) {
  const auto te = h.find(beast_http::field::transfer_encoding);
  if (te == h.end()) return {beast_http::status::ok, ""};
  if (h.version() < 11) {
    return {beast_http::status::bad_request,
            "Transfer-Encoding in an HTTP/1.0 request"};
  }
  if (!parser.chunked()) {
    return {beast_http::status::bad_request,
            "Transfer-Encoding whose final coding is not chunked: the body "
            "length is unknown"};
  }
  if (!beast::iequals(te->value(), "chunked")) {
    return {beast_http::status::not_implemented,
            "transfer codings other than chunked are not implemented"};
  }
  return {beast_http::status::ok, ""};
}

// One connection: reads requests one after the other (HTTP/1.1 keep-alive,
// no pipelining of responses: the next header is read once the previous
// response is written), hands each to the Handler as an Exchange.
template <class Stream>
class Session final : public Exchange {
 public:
  Session(std::shared_ptr<HttpServer::Impl> srv, Stream stream,
          std::string peer)
      : srv_(std::move(srv)),
        stream_(std::move(stream)),
        peer_(std::move(peer)) {
    srv_->connections.fetch_add(1);
  }
  ~Session() override { srv_->connections.fetch_sub(1); }

  void Begin() {
    if constexpr (kTls) {
      Lowest().expires_after(Ms(srv_->options.limits.header_timeout_ms));
      stream_.async_handshake(
          net::ssl::stream_base::server, [self = Self()](beast::error_code ec) {
            if (ec) return self->Close();
            if (!self->srv_->options.tls_client_ca.empty()) {
              self->client_cert_cn_ =
                  VerifiedClientCn(self->stream_.native_handle());
            }
            self->ReadHeader();
          });
    } else {
      ReadHeader();
    }
  }

  const RequestHeader& header() const override { return header_; }
  const std::string& body() const override { return body_; }
  const std::string& peer() const override { return peer_; }
  const std::string& client_cert_cn() const override { return client_cert_cn_; }
  net::any_io_executor executor() override { return stream_.get_executor(); }
  bool broken() const override { return broken_; }

  void Reply(Response res) override {
    AddCommonHeaders(res.base());
    res.keep_alive(KeepAlive());
    res.prepare_payload();
    auto msg = std::make_shared<Response>(std::move(res));
    Lowest().expires_after(Ms(srv_->options.limits.write_timeout_ms));
    beast_http::async_write(
        stream_, *msg, [self = Self(), msg](beast::error_code ec, size_t) {
          if (ec) return self->Close();
          if (!msg->keep_alive()) {
            return self->body_consumed_ ? self->Close() : self->LingerClose();
          }
          self->ReadHeader();
        });
  }

  void BeginStream(beast_http::response_header<> h) override {
    AddCommonHeaders(h);
    h.version(11);
    h.set(beast_http::field::transfer_encoding, "chunked");
    h.set(beast_http::field::connection, KeepAlive() ? "keep-alive" : "close");
    std::string head = StrCat(
        "HTTP/1.1 ", static_cast<unsigned>(h.result()), " ",
        std::string(h.reason().empty() ? beast_http::obsolete_reason(h.result())
                                       : h.reason()),
        "\r\n");
    for (const auto& f : h) {
      head += StrCat(std::string(f.name_string()), ": ", std::string(f.value()),
                     "\r\n");
    }
    head += "\r\n";
    stream_keep_alive_ = KeepAlive();
    Queue(std::move(head), nullptr, false);
  }

  void Write(std::string data, std::function<void(bool)> done) override {
    if (data.empty()) {
      if (done) net::post(executor(), [done, ok = !broken_] { done(ok); });
      return;
    }
    char size[32];
    std::snprintf(size, sizeof(size), "%zx\r\n", data.size());
    Queue(StrCat(size, data, "\r\n"), std::move(done), false);
  }

  void EndStream() override { Queue("0\r\n\r\n", nullptr, true); }

  void ReadBodyChunk(size_t max_bytes,
                     std::function<void(BodyPiece)> done) override {
    if (!upload_) {
      BodyPiece p;
      p.last = true;
      return done(std::move(p));
    }
    if (upload_->is_done()) {
      BodyPiece p;
      p.last = true;
      body_consumed_ = true;
      return done(std::move(p));
    }
    if (NeedsContinue()) {
      continue_sent_ = true;
      auto msg = std::make_shared<std::string>("HTTP/1.1 100 Continue\r\n\r\n");
      Lowest().expires_after(Ms(srv_->options.limits.write_timeout_ms));
      net::async_write(
          stream_, net::buffer(*msg),
          [self = Self(), msg, max_bytes, done](beast::error_code ec, size_t) {
            if (ec) {
              BodyPiece p;
              p.ok = false;
              p.error = "connection lost";
              self->broken_ = true;
              return done(std::move(p));
            }
            self->ReadBodyChunk(max_bytes, done);
          });
      return;
    }
    piece_.resize(max_bytes);
    auto& body = upload_->get().body();
    body.data = piece_.data();
    body.size = piece_.size();
    Lowest().expires_after(Ms(srv_->options.limits.idle_timeout_ms));
    beast_http::async_read(
        stream_, buffer_, *upload_,
        [self = Self(), max_bytes, done](beast::error_code ec, size_t) {
          if (ec == beast_http::error::need_buffer) ec = {};
          BodyPiece p;
          if (ec) {
            p.ok = false;
            p.too_large = ec == beast_http::error::body_limit;
            p.error = p.too_large ? "the body is larger than the limit"
                      : ec == beast::error::timeout
                          ? "the body stalled past the idle timeout"
                          : StrCat("the body broke off (", ec.message(), ")");
            self->broken_ = !p.too_large;
            return done(std::move(p));
          }
          const size_t n = max_bytes - self->upload_->get().body().size;
          p.data.assign(self->piece_.data(), n);
          p.last = self->upload_->is_done();
          if (p.last) self->body_consumed_ = true;
          if (n == 0 && !p.last) return self->ReadBodyChunk(max_bytes, done);
          done(std::move(p));
        });
  }

 private:
  static constexpr bool kTls =
      std::is_same_v<Stream, beast::ssl_stream<beast::tcp_stream>>;

  std::shared_ptr<Session> Self() {
    return std::static_pointer_cast<Session>(shared_from_this());
  }
  beast::tcp_stream& Lowest() { return beast::get_lowest_layer(stream_); }

  bool KeepAlive() const {
    return keep_alive_ && body_consumed_ && !srv_->stopping.load();
  }
  bool NeedsContinue() const {
    if (continue_sent_ || header_.version() < 11) return false;
    const auto it = header_.find(beast_http::field::expect);
    return it != header_.end() && beast::iequals(it->value(), "100-continue");
  }

  void AddCommonHeaders(beast_http::response_header<>& h) {
    h.set(beast_http::field::server, "vantaged");
    const std::string& allowed = srv_->options.cors_origin;
    if (allowed.empty()) return;
    const auto origin = header_.find(beast_http::field::origin);
    if (origin == header_.end() ||
        !OriginAllowed(allowed, Sv(origin->value()))) {
      return;
    }
    h.set(beast_http::field::access_control_allow_origin,
          allowed == "*" ? std::string("*") : std::string(Sv(origin->value())));
    if (allowed != "*") h.set(beast_http::field::vary, "Origin");
    h.set(beast_http::field::access_control_expose_headers,
          "Location, Content-Disposition, Preference-Applied");
  }

  void ReadHeader() {
    if (srv_->stopping.load()) return Close();
    header_parser_.emplace();
    header_parser_->header_limit(
        static_cast<uint32_t>(srv_->options.limits.max_header_bytes));
    // No limit yet (the route sets one); Beast 1.74 compares an empty
    // optional limit as exceeded, so the largest value.
    header_parser_->body_limit(std::numeric_limits<uint64_t>::max());
    body_parser_.reset();
    upload_.reset();
    body_.clear();
    continue_sent_ = false;
    body_consumed_ = false;
    broken_ = false;
    // The whole header within the limit: a client trickling bytes
    // (slowloris) is cut off; a keep-alive connection waits at most the
    // idle timeout for its next request.
    Lowest().expires_after(Ms(requests_ == 0
                                  ? srv_->options.limits.header_timeout_ms
                                  : srv_->options.limits.idle_timeout_ms));
    beast_http::async_read_header(
        stream_, buffer_, *header_parser_,
        [self = Self()](beast::error_code ec, size_t) { self->OnHeader(ec); });
  }

  void OnHeader(beast::error_code ec) {
    if (ec == beast_http::error::header_limit) {
      return Fail(beast_http::status::request_header_fields_too_large,
                  "request header too large");
    }
    if (ec) {
      if (ec != beast_http::error::end_of_stream &&
          ec != beast::error::timeout && ec != net::error::eof &&
          ec != net::error::operation_aborted) {
        // A malformed request line or header: say so, then close.
        return Fail(beast_http::status::bad_request,
                    StrCat("malformed request: ", ec.message()));
      }
      return Close();
    }
    ++requests_;
    header_ = header_parser_->get().base();
    keep_alive_ = header_parser_->keep_alive();
    if (auto [status, why] = FramingProblem(header_, *header_parser_);
        !why.empty()) {
      // Before any handler, so no byte of the body can be taken for the
      // next request.
      return Fail(status, why);
    }
    if (header_parser_->is_done()) {
      body_consumed_ = true;
      return srv_->handler->Handle(shared_from_this());
    }
    const auto length = header_parser_->content_length();
    if (srv_->handler->StreamsBody(header_)) {
      if (length && *length > srv_->options.limits.max_upload_bytes) {
        return Fail(beast_http::status::payload_too_large,
                    StrCat("the upload (", *length,
                           " bytes) is larger than "
                           "the limit of ",
                           srv_->options.limits.max_upload_bytes, " bytes"));
      }
      upload_.emplace(std::move(*header_parser_));
      upload_->body_limit(srv_->options.limits.max_upload_bytes);
      return srv_->handler->Handle(shared_from_this());
    }
    if (length && *length > srv_->options.limits.max_body_bytes) {
      // Refused before a byte is read, so a huge Content-Length holds
      // nothing; the connection closes since the body is left unread.
      return Fail(beast_http::status::payload_too_large,
                  StrCat("the body (", *length,
                         " bytes) is larger than the "
                         "limit of ",
                         srv_->options.limits.max_body_bytes, " bytes"));
    }
    body_parser_.emplace(std::move(*header_parser_));
    body_parser_->body_limit(srv_->options.limits.max_body_bytes);
    if (NeedsContinue()) {
      continue_sent_ = true;
      auto msg = std::make_shared<std::string>("HTTP/1.1 100 Continue\r\n\r\n");
      Lowest().expires_after(Ms(srv_->options.limits.write_timeout_ms));
      net::async_write(stream_, net::buffer(*msg),
                       [self = Self(), msg](beast::error_code ec, size_t) {
                         if (ec) return self->Close();
                         self->ReadBody();
                       });
      return;
    }
    ReadBody();
  }

  void ReadBody() {
    Lowest().expires_after(Ms(srv_->options.limits.idle_timeout_ms));
    beast_http::async_read(
        stream_, buffer_, *body_parser_,
        [self = Self()](beast::error_code ec, size_t) {
          if (ec == beast_http::error::body_limit) {
            return self->Fail(beast_http::status::payload_too_large,
                              "the body is larger than the limit");
          }
          if (IsMalformed(ec)) {
            // A bad chunk size (one past 64 bits included) or chunk line.
            return self->Fail(beast_http::status::bad_request,
                              StrCat("malformed body: ", ec.message()));
          }
          if (ec) return self->Close();
          self->body_ = std::move(self->body_parser_->get().body());
          self->body_consumed_ = true;
          self->srv_->handler->Handle(self->shared_from_this());
        });
  }

  // An error the transport layer answers itself (before any handler), as
  // RFC 7807 problem details; the connection closes after it.
  void Fail(beast_http::status status, const std::string& detail) {
    keep_alive_ = false;
    Response res{status, 11};
    res.set(beast_http::field::content_type, "application/problem+json");
    res.body() = StrCat("{\"type\":\"about:blank\",\"title\":\"",
                        std::string(beast_http::obsolete_reason(status)),
                        "\",\"status\":", static_cast<unsigned>(status),
                        ",\"detail\":\"", detail, "\"}");
    Reply(std::move(res));
  }

  void Queue(std::string bytes, std::function<void(bool)> done, bool last) {
    out_.push_back({std::move(bytes), std::move(done), last});
    if (!writing_) WriteNext();
  }

  void WriteNext() {
    if (out_.empty()) {
      writing_ = false;
      return;
    }
    writing_ = true;
    if (broken_) {
      // The client is gone: fail what is queued without writing.
      Out o = std::move(out_.front());
      out_.pop_front();
      if (o.done) o.done(false);
      if (o.last) return Close();
      return WriteNext();
    }
    Lowest().expires_after(Ms(srv_->options.limits.write_timeout_ms));
    net::async_write(stream_, net::buffer(out_.front().bytes),
                     [self = Self()](beast::error_code ec, size_t) {
                       Out o = std::move(self->out_.front());
                       self->out_.pop_front();
                       if (ec) self->broken_ = true;
                       if (o.done) o.done(!ec);
                       if (o.last) {
                         self->writing_ = false;
                         if (self->broken_) return self->Close();
                         if (!self->stream_keep_alive_) {
                           return self->body_consumed_ ? self->Close()
                                                       : self->LingerClose();
                         }
                         return self->ReadHeader();
                       }
                       self->WriteNext();
                     });
  }

  // The answer went out before the client's body was read (a refused
  // Content-Length, a body over the limit): closing now would make the
  // kernel answer the unread bytes with RST, and an RST throws away the
  // response still in the client's receive buffer. So stop sending, read
  // and drop what the client is still sending for a bounded time and
  // number of bytes (nginx's lingering close), then close.
  void LingerClose() {
    if (closed_) return;
    beast::error_code ignored;
    Lowest().socket().shutdown(tcp::socket::shutdown_send, ignored);
    linger_left_ = kLingerBytes;
    Lowest().expires_after(Ms(kLingerMs));
    LingerRead();
  }

  void LingerRead() {
    linger_buf_.resize(64 << 10);
    Lowest().async_read_some(net::buffer(linger_buf_),
                             [self = Self()](beast::error_code ec, size_t n) {
                               if (ec || n >= self->linger_left_)
                                 return self->Close();
                               self->linger_left_ -= n;
                               self->LingerRead();
                             });
  }

  void Close() {
    if (closed_) return;
    closed_ = true;
    beast::error_code ignored;
    Lowest().socket().shutdown(tcp::socket::shutdown_both, ignored);
    Lowest().close();
  }

  struct Out {
    std::string bytes;
    std::function<void(bool)> done;
    bool last = false;
  };

  std::shared_ptr<HttpServer::Impl> srv_;
  Stream stream_;
  std::string peer_;
  // Fixed at the handshake: renegotiation is off (Start), so the
  // connection cannot change its certificate later.
  std::string client_cert_cn_;
  beast::flat_buffer buffer_;
  std::optional<beast_http::request_parser<beast_http::empty_body>>
      header_parser_;
  std::optional<beast_http::request_parser<beast_http::string_body>>
      body_parser_;
  std::optional<beast_http::request_parser<beast_http::buffer_body>> upload_;
  std::vector<char> piece_;
  RequestHeader header_;
  std::string body_;
  std::deque<Out> out_;
  int requests_ = 0;
  bool keep_alive_ = false;
  bool stream_keep_alive_ = false;
  static constexpr uint64_t kLingerBytes = uint64_t{64} << 20;
  static constexpr int64_t kLingerMs = 2000;
  uint64_t linger_left_ = 0;
  std::vector<char> linger_buf_;
  bool body_consumed_ = false;
  bool continue_sent_ = false;
  bool writing_ = false;
  bool broken_ = false;
  bool closed_ = false;
};

void Accept(std::shared_ptr<HttpServer::Impl> srv) {
  srv->acceptor->async_accept(
      net::make_strand(srv->ioc),
      [srv](beast::error_code ec, tcp::socket socket) {
        if (ec == net::error::operation_aborted || srv->stopping.load()) {
          return;
        }
        if (!ec) {
          if (srv->connections.load() >= srv->options.limits.max_connections) {
            // Over the limit: closed at once, holding nothing.
            beast::error_code ignored;
            socket.close(ignored);
          } else {
            beast::error_code pe;
            const auto ep = socket.remote_endpoint(pe);
            const std::string peer = pe ? "unknown" : PeerString(ep);
            if (srv->ssl) {
              std::make_shared<Session<beast::ssl_stream<beast::tcp_stream>>>(
                  srv,
                  beast::ssl_stream<beast::tcp_stream>(
                      beast::tcp_stream(std::move(socket)), *srv->ssl),
                  peer)
                  ->Begin();
            } else {
              std::make_shared<Session<beast::tcp_stream>>(
                  srv, beast::tcp_stream(std::move(socket)), peer)
                  ->Begin();
            }
          }
        }
        Accept(srv);
      });
}

absl::StatusOr<tcp::endpoint> ParseListen(const std::string& listen) {
  const size_t colon = listen.rfind(':');
  if (colon == std::string::npos || colon + 1 == listen.size()) {
    return absl::InvalidArgumentError(
        StrCat("--http-listen takes HOST:PORT, got '", listen, "'"));
  }
  std::string host = listen.substr(0, colon);
  if (host.size() >= 2 && host.front() == '[' && host.back() == ']') {
    host = host.substr(1, host.size() - 2);
  }
  if (host.empty() || host == "*") host = "0.0.0.0";
  if (host == "localhost") host = "127.0.0.1";
  int port = -1;
  try {
    port = std::stoi(listen.substr(colon + 1));
  } catch (...) {
  }
  if (port < 0 || port > 65535) {
    return absl::InvalidArgumentError(
        StrCat("--http-listen: bad port in '", listen, "'"));
  }
  beast::error_code ec;
  const auto addr = net::ip::make_address(host, ec);
  if (ec) {
    return absl::InvalidArgumentError(
        StrCat("--http-listen: '", host, "' is not an IP address"));
  }
  return tcp::endpoint(addr, static_cast<uint16_t>(port));
}

}  // namespace

absl::StatusOr<std::unique_ptr<HttpServer>> HttpServer::Start(
    const HttpOptions& options, Handler* handler) {
  if (options.threads < 1 || options.threads > 64) {
    return absl::InvalidArgumentError("--http-threads must be in 1..64");
  }
  if (options.tls_cert.empty() != options.tls_key.empty()) {
    return absl::InvalidArgumentError(
        "--tls-cert and --tls-key must be given together");
  }
  auto impl = std::make_shared<Impl>();
  impl->options = options;
  impl->handler = handler;
  if (!options.tls_cert.empty()) {
    impl->ssl.emplace(net::ssl::context::tls_server);
    auto& ctx = *impl->ssl;
    ctx.set_options(net::ssl::context::default_workarounds |
                    net::ssl::context::no_sslv2 | net::ssl::context::no_sslv3 |
                    net::ssl::context::no_tlsv1 |
                    net::ssl::context::no_tlsv1_1);
    // No TLS 1.2 renegotiation: a client could otherwise swap its
    // certificate after the CN was taken, and renegotiation costs the
    // server a handshake per request of a hostile client.
    SSL_CTX_set_options(ctx.native_handle(), SSL_OP_NO_RENEGOTIATION);
    beast::error_code ec;
    ctx.use_certificate_chain_file(options.tls_cert, ec);
    if (ec) {
      return absl::InvalidArgumentError(
          StrCat("--tls-cert ", options.tls_cert, ": ", ec.message()));
    }
    ctx.use_private_key_file(options.tls_key, net::ssl::context::pem, ec);
    if (ec) {
      return absl::InvalidArgumentError(
          StrCat("--tls-key ", options.tls_key, ": ", ec.message()));
    }
    if (!options.tls_client_ca.empty()) {
      ctx.load_verify_file(options.tls_client_ca, ec);
      if (ec) {
        return absl::InvalidArgumentError(StrCat(
            "--tls-client-ca ", options.tls_client_ca, ": ", ec.message()));
      }
      // Required and verified, exactly as gRPC's server credentials do
      // with the same CA (server.cc: ListenCredentials,
      // GRPC_SSL_REQUEST_AND_REQUIRE_CLIENT_CERTIFICATE_AND_VERIFY): a
      // client without a certificate that CA signed fails the handshake.
      ctx.set_verify_mode(net::ssl::verify_peer |
                          net::ssl::verify_fail_if_no_peer_cert);
    }
  }
  auto endpoint = ParseListen(options.listen);
  if (!endpoint.ok()) return endpoint.status();
  beast::error_code ec;
  impl->acceptor.emplace(impl->ioc);
  impl->acceptor->open(endpoint->protocol(), ec);
  if (!ec)
    impl->acceptor->set_option(net::socket_base::reuse_address(true), ec);
  if (!ec) impl->acceptor->bind(*endpoint, ec);
  if (!ec) impl->acceptor->listen(net::socket_base::max_listen_connections, ec);
  if (ec) {
    return absl::UnavailableError(StrCat("cannot listen for HTTP on ",
                                         options.listen, ": ", ec.message()));
  }
  std::unique_ptr<HttpServer> s(new HttpServer());
  s->port_ = impl->acceptor->local_endpoint().port();
  s->impl_ = impl;
  Accept(impl);
  for (int i = 0; i < options.threads; ++i) {
    s->threads_.emplace_back([impl] { impl->ioc.run(); });
  }
  return s;
}

void HttpServer::StopAccepting() {
  if (!impl_ || impl_->stopping.exchange(true)) return;
  net::post(impl_->ioc, [impl = impl_] {
    beast::error_code ignored;
    if (impl->acceptor) impl->acceptor->close(ignored);
  });
}

void HttpServer::Join(const std::function<bool()>& drained, int64_t grace_ms) {
  if (joined_ || !impl_) return;
  joined_ = true;
  StopAccepting();
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::milliseconds(grace_ms);
  while (!drained() && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  const bool clean = drained();
  impl_->ioc.stop();
  for (auto& t : threads_) t.join();
  threads_.clear();
  if (!clean) {
    // A gRPC call still in flight would post into a destroyed io_context:
    // leave it (and its connections) to the process' exit instead.
    spdlog::warn("http: calls still in flight at shutdown; leaving them");
    new std::shared_ptr<Impl>(impl_);
  }
}

HttpServer::~HttpServer() {
  Join([] { return true; }, 0);
}

}  // namespace vantage::server::http
