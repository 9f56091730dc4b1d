#include "server/http/gateway.h"

#include <google/protobuf/util/json_util.h>
#include <google/protobuf/util/time_util.h>
#include <openssl/evp.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <boost/asio/post.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/beast/core/string.hpp>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include "absl/strings/numbers.h"
#include "clients/cli/params.h"
#include "core/common/strings.h"
#include "google/rpc/error_details.pb.h"
#include "google/rpc/status.pb.h"
#include "server/auth/call_peer.h"
#include "server/http/footprints_geojson.h"
#include "server/http/openapi.h"

namespace vantage::server::http {

namespace net = boost::asio;
using Json = nlohmann::json;
using beast_http::field;
using beast_http::status;

// ---------------------------------------------------------------- helpers
namespace {

constexpr char kOgcExceptions[] =
    "http://www.opengis.net/def/exceptions/ogcapi-processes-1/1.0/";

std::string Lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(c));
  return out;
}

std::string Upper(std::string_view s) {
  std::string out(s);
  for (char& c : out) {
    c = c == '-' ? '_' : static_cast<char>(std::toupper(c));
  }
  return out;
}

int HexValue(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

// RFC 3986 percent-decoding; '+' is a space in a query. nullopt for a bad
// escape or a NUL byte.
std::optional<std::string> PercentDecode(std::string_view s, bool query) {
  std::string out;
  out.reserve(s.size());
  for (size_t i = 0; i < s.size(); ++i) {
    char c = s[i];
    if (c == '%') {
      if (i + 2 >= s.size()) return std::nullopt;
      const int hi = HexValue(s[i + 1]);
      const int lo = HexValue(s[i + 2]);
      if (hi < 0 || lo < 0) return std::nullopt;
      c = static_cast<char>(hi * 16 + lo);
      i += 2;
    } else if (query && c == '+') {
      c = ' ';
    }
    if (c == '\0') return std::nullopt;
    out.push_back(c);
  }
  return out;
}

std::string PercentEncode(std::string_view s) {
  static const char kHex[] = "0123456789ABCDEF";
  std::string out;
  for (unsigned char c : s) {
    if (std::isalnum(c) || c == '-' || c == '_' || c == '.' || c == '~') {
      out.push_back(static_cast<char>(c));
    } else {
      out.push_back('%');
      out.push_back(kHex[c >> 4]);
      out.push_back(kHex[c & 15]);
    }
  }
  return out;
}

struct Target {
  std::string path;
  std::vector<std::string> segments;
  std::vector<std::pair<std::string, std::string>> query;
  bool ok = true;

  std::optional<std::string> Param(std::string_view name) const {
    for (const auto& [k, v] : query) {
      if (k == name) return v;
    }
    return std::nullopt;
  }
  std::vector<std::string> All(std::string_view name) const {
    std::vector<std::string> out;
    for (const auto& [k, v] : query) {
      if (k == name) out.push_back(v);
    }
    return out;
  }
  // An OGC array parameter: `name=a,b` and/or `name=a&name=b`, in order
  // (empty parts kept, for the caller to refuse).
  std::vector<std::string> List(std::string_view name) const {
    std::vector<std::string> out;
    for (const std::string& v : All(name)) {
      size_t start = 0;
      while (true) {
        const size_t comma = v.find(',', start);
        out.push_back(v.substr(start, comma == std::string::npos
                                          ? std::string::npos
                                          : comma - start));
        if (comma == std::string::npos) break;
        start = comma + 1;
      }
    }
    return out;
  }
};

Target ParseTarget(std::string_view target) {
  Target t;
  const size_t q = target.find('?');
  const std::string_view path = target.substr(0, q);
  auto decoded = PercentDecode(path, false);
  if (!decoded || path.empty() || path.front() != '/') {
    t.ok = false;
    return t;
  }
  t.path = *decoded;
  size_t start = 1;
  while (start <= path.size()) {
    size_t slash = path.find('/', start);
    if (slash == std::string_view::npos) slash = path.size();
    if (slash > start) {
      auto seg = PercentDecode(path.substr(start, slash - start), false);
      if (!seg) {
        t.ok = false;
        return t;
      }
      t.segments.push_back(*seg);
    }
    start = slash + 1;
  }
  if (q != std::string_view::npos) {
    std::string_view rest = target.substr(q + 1);
    while (!rest.empty()) {
      size_t amp = rest.find('&');
      const std::string_view pair = rest.substr(0, amp);
      rest = amp == std::string_view::npos ? "" : rest.substr(amp + 1);
      if (pair.empty()) continue;
      const size_t eq = pair.find('=');
      auto k = PercentDecode(pair.substr(0, eq), true);
      auto v = PercentDecode(
          eq == std::string_view::npos ? "" : pair.substr(eq + 1), true);
      if (!k || !v) {
        t.ok = false;
        return t;
      }
      t.query.emplace_back(*k, *v);
    }
  }
  return t;
}

Json ProtoToJson(const google::protobuf::Message& m) {
  google::protobuf::util::JsonPrintOptions opts;
  opts.preserve_proto_field_names = true;
  std::string out;
  (void)google::protobuf::util::MessageToJsonString(m, &out, opts);
  Json j = Json::parse(out, nullptr, false);
  return j.is_discarded() ? Json::object() : j;
}

bool IsSet(const google::protobuf::Timestamp& ts) {
  return ts.seconds() != 0 || ts.nanos() != 0;
}

std::string Rfc3339(const google::protobuf::Timestamp& ts) {
  return google::protobuf::util::TimeUtil::ToString(ts);
}

Response JsonResponse(status st, const Json& body,
                      std::string_view type = "application/json") {
  Response res{st, 11};
  res.set(field::content_type, std::string(type));
  res.set(field::cache_control, "no-store");
  res.body() = body.dump(-1, ' ', false, Json::error_handler_t::replace);
  return res;
}

Response Problem(status st, std::string type, std::string title,
                 std::string detail, Json extra = Json::object()) {
  Json p = {{"type", std::move(type)},
            {"title", std::move(title)},
            {"status", static_cast<unsigned>(st)},
            {"detail", std::move(detail)}};
  for (auto& [k, v] : extra.items()) p[k] = v;
  Response res = JsonResponse(st, p, "application/problem+json");
  if (st == status::unauthorized) {
    res.set(field::www_authenticate, "Bearer realm=\"vantage\"");
  }
  return res;
}

Response BadRequest(std::string detail, std::string reason = "BAD_REQUEST") {
  return Problem(status::bad_request, "urn:vantage:problem:" + reason,
                 "Bad Request", std::move(detail), {{"reason", reason}});
}

// The problem for a failed gRPC call: the HTTP status of its code, the
// ErrorInfo reason and the BadRequest field violations of its details.
// `not_found_type` is the OGC exception for NOT_FOUND on this route.
Response ProblemFromGrpc(const grpc::Status& s,
                         std::string_view not_found_type = "") {
  std::string reason = Upper(
      absl::StatusCodeToString(static_cast<absl::StatusCode>(s.error_code())));
  Json violations = Json::array();
  google::rpc::Status details;
  if (!s.error_details().empty() &&
      details.ParseFromString(s.error_details())) {
    for (const auto& any : details.details()) {
      google::rpc::ErrorInfo info;
      google::rpc::BadRequest bad;
      if (any.UnpackTo(&info) && !info.reason().empty()) {
        reason = info.reason();
      } else if (any.UnpackTo(&bad)) {
        for (const auto& v : bad.field_violations()) {
          violations.push_back(
              {{"field", v.field()}, {"description", v.description()}});
        }
      }
    }
  }
  const auto st = static_cast<status>(HttpStatusOf(s.error_code()));
  std::string type = "urn:vantage:problem:" + reason;
  if (st == status::not_found && !not_found_type.empty()) {
    type = StrCat(kOgcExceptions, not_found_type);
  }
  Json extra = {
      {"reason", reason},
      {"grpc_code", Upper(absl::StatusCodeToString(
                        static_cast<absl::StatusCode>(s.error_code())))}};
  if (!violations.empty()) extra["violations"] = violations;
  return Problem(st, type, std::string(beast_http::obsolete_reason(st)),
                 s.error_message(), extra);
}

template <typename E>
std::string EnumChoice(E value) {
  return cli::Choice(value);
}

std::optional<int> EnumFrom(const google::protobuf::EnumDescriptor& type,
                            std::string_view choice) {
  return cli::EnumFromChoice(type, choice);
}

std::string ProcessId(v1::JobType type) { return EnumChoice(type); }

Json Link(std::string href, std::string rel, std::string type = "",
          std::string title = "") {
  Json l = {{"href", std::move(href)}, {"rel", std::move(rel)}};
  if (!type.empty()) l["type"] = std::move(type);
  if (!title.empty()) l["title"] = std::move(title);
  return l;
}

// What POST /processes/{id}/execution took for this job, in the same
// shape: {"scenes": [...], "<param>": value, ...}; posting it back as
// `inputs` submits the same job again. Only the params that were set: the
// stored params are the submitted message (proto3 presence), so the re-run
// gets the same message and, like the first, the server's defaults for
// the rest. Writing every default out would instead pin this version's
// defaults and could not say "none" for an unset takeoff. Labels are not
// inputs (statusInfo.labels; an execute request takes them beside).
Json SubmittedInputs(const v1::Job& job) {
  Json inputs = Json::object();
  inputs["scenes"] = job.scene_ids();
  const auto* oneof = job.GetDescriptor()->FindOneofByName("params");
  const auto* set = job.GetReflection()->GetOneofFieldDescriptor(job, oneof);
  if (set != nullptr) {
    const Json params =
        cli::ParamsToJson(job.GetReflection()->GetMessage(job, set));
    for (const auto& [k, v] : params.items()) inputs[k] = v;
  }
  return inputs;
}

Json StatusInfo(const v1::Job& job, bool with_inputs = false) {
  Json s;
  const std::string href = "/jobs/" + PercentEncode(job.id());
  s["jobID"] = job.id();
  s["processID"] = ProcessId(job.type());
  s["type"] = "process";
  s["status"] = OgcStatus(job.state());
  std::string message = job.error();
  if (message.empty() && job.has_progress()) {
    message =
        job.progress().message().empty()
            ? job.progress().stage()
            : StrCat(job.progress().stage(), ": ", job.progress().message());
  }
  s["message"] = message;
  s["progress"] = OverallProgress(job);
  if (job.has_progress() && !job.progress().stage().empty()) {
    s["stage"] = job.progress().stage();
  }
  google::protobuf::Timestamp updated = job.created_at();
  for (const auto* ts :
       {&job.created_at(), &job.started_at(), &job.finished_at()}) {
    if (!IsSet(*ts)) continue;
    if (ts->seconds() > updated.seconds() ||
        (ts->seconds() == updated.seconds() && ts->nanos() > updated.nanos())) {
      updated = *ts;
    }
  }
  if (IsSet(job.created_at())) s["created"] = Rfc3339(job.created_at());
  if (IsSet(job.started_at())) s["started"] = Rfc3339(job.started_at());
  if (IsSet(job.finished_at())) s["finished"] = Rfc3339(job.finished_at());
  if (IsSet(updated)) s["updated"] = Rfc3339(updated);
  s["attempt"] = job.attempt();
  s["lastEventSeq"] = job.last_event_seq();
  s["scenes"] = job.scene_ids();
  Json labels = Json::object();
  for (const auto& [k, v] : job.labels()) labels[k] = v;
  s["labels"] = labels;
  if (with_inputs) s["inputs"] = SubmittedInputs(job);
  Json links = Json::array();
  links.push_back(Link(href, "self", "application/json", "this job"));
  links.push_back(Link(href + "/events", "monitor", "text/event-stream",
                       "live events (Server-Sent Events)"));
  if (job.state() == v1::JOB_STATE_SUCCEEDED) {
    links.push_back(Link(href + "/results",
                         "http://www.opengis.net/def/rel/ogc/1.0/results",
                         "application/json", "results"));
  }
  s["links"] = links;
  return s;
}

std::string Sha256Hex(EVP_MD_CTX* md) {
  unsigned char out[EVP_MAX_MD_SIZE];
  unsigned int n = 0;
  EVP_DigestFinal_ex(md, out, &n);
  static const char kHex[] = "0123456789abcdef";
  std::string hex;
  for (unsigned i = 0; i < n; ++i) {
    hex.push_back(kHex[out[i] >> 4]);
    hex.push_back(kHex[out[i] & 15]);
  }
  return hex;
}

std::string MediaTypeOf(const std::filesystem::path& p) {
  static const std::pair<const char*, const char*> kTypes[] = {
      {".html", "text/html; charset=utf-8"},
      {".js", "text/javascript; charset=utf-8"},
      {".mjs", "text/javascript; charset=utf-8"},
      {".css", "text/css; charset=utf-8"},
      {".json", "application/json"},
      {".map", "application/json"},
      {".svg", "image/svg+xml"},
      {".png", "image/png"},
      {".jpg", "image/jpeg"},
      {".jpeg", "image/jpeg"},
      {".gif", "image/gif"},
      {".ico", "image/x-icon"},
      {".webp", "image/webp"},
      {".woff", "font/woff"},
      {".woff2", "font/woff2"},
      {".ttf", "font/ttf"},
      {".wasm", "application/wasm"},
      {".txt", "text/plain; charset=utf-8"},
      {".webmanifest", "application/manifest+json"},
  };
  const std::string ext = Lower(p.extension().string());
  for (const auto& [e, t] : kTypes) {
    if (ext == e) return t;
  }
  return "application/octet-stream";
}

// True when the client prefers HTML (a browser's Accept) or asked for
// f=html, and did not ask for f=json.
bool WantsHtml(const RequestHeader& h, const Target& t) {
  if (auto f = t.Param("f")) return *f == "html";
  const auto it = h.find(field::accept);
  if (it == h.end()) return false;
  return Sv(it->value()).find("text/html") != std::string_view::npos;
}

// Inputs of an execution into the params message: "a.b": v nests like
// --set a.b=v, nested objects as they are; then the CLI's JsonToParams (one
// mapping of names to fields for the CLI and REST).
absl::Status InputsToParams(const Json& inputs,
                            google::protobuf::Message* message) {
  Json params = Json::object();
  for (const auto& [key, value] : inputs.items()) {
    if (key == "scenes" || key == "labels") continue;
    Json* node = &params;
    size_t start = 0;
    while (true) {
      const size_t dot = key.find('.', start);
      const std::string part = key.substr(
          start, dot == std::string::npos ? std::string::npos : dot - start);
      if (part.empty()) {
        return absl::InvalidArgumentError(
            StrCat("input '", key, "' has an empty part"));
      }
      if (dot == std::string::npos) {
        if (node->contains(part)) {
          return absl::InvalidArgumentError(
              StrCat("input '", key, "' is given twice"));
        }
        (*node)[part] = value;
        break;
      }
      Json& child = (*node)[part];
      if (child.is_null()) child = Json::object();
      if (!child.is_object()) {
        return absl::InvalidArgumentError(StrCat(
            "input '", key, "' conflicts with '", key.substr(0, dot), "'"));
      }
      node = &child;
      start = dot + 1;
    }
  }
  return cli::JsonToParams(params, message);
}

}  // namespace

std::string OgcStatus(v1::JobState state) {
  switch (state) {
    case v1::JOB_STATE_QUEUED:
      return "accepted";
    case v1::JOB_STATE_RUNNING:
      return "running";
    case v1::JOB_STATE_SUCCEEDED:
      return "successful";
    case v1::JOB_STATE_FAILED:
      return "failed";
    case v1::JOB_STATE_CANCELLED:
      return "dismissed";
    default:
      return "";
  }
}

int OverallProgress(const v1::Job& job) {
  // The server's Progress.overall (over the job type's stages); 100 is for
  // a job that succeeded only.
  if (job.state() == v1::JOB_STATE_SUCCEEDED) return 100;
  return std::clamp(
      static_cast<int>(std::floor(100.0 * job.progress().overall() + 1e-9)), 0,
      99);
}

unsigned HttpStatusOf(grpc::StatusCode code) {
  switch (code) {
    case grpc::StatusCode::OK:
      return 200;
    case grpc::StatusCode::CANCELLED:
      return 499;
    case grpc::StatusCode::INVALID_ARGUMENT:
    case grpc::StatusCode::OUT_OF_RANGE:
      return 400;
    case grpc::StatusCode::DEADLINE_EXCEEDED:
      return 504;
    case grpc::StatusCode::NOT_FOUND:
      return 404;
    case grpc::StatusCode::ALREADY_EXISTS:
    case grpc::StatusCode::ABORTED:
    case grpc::StatusCode::FAILED_PRECONDITION:
      return 409;
    case grpc::StatusCode::PERMISSION_DENIED:
      return 403;
    case grpc::StatusCode::UNAUTHENTICATED:
      return 401;
    case grpc::StatusCode::RESOURCE_EXHAUSTED:
      return 429;
    case grpc::StatusCode::UNIMPLEMENTED:
      return 501;
    case grpc::StatusCode::UNAVAILABLE:
      return 503;
    default:
      return 500;
  }
}

// --------------------------------------------------------- one request
struct Gateway::Ctx : std::enable_shared_from_this<Gateway::Ctx> {
  Gateway* gw;
  std::shared_ptr<Exchange> ex;
  Target t;

  const RequestHeader& h() const { return ex->header(); }
  void Reply(Response r) { ex->Reply(std::move(r)); }

  // The caller's credentials, address and certificate CN on a call to the
  // in-process gRPC server (server/auth/call_peer.h).
  void Prepare(grpc::ClientContext* c, bool deadline) {
    const auto it = h().find(field::authorization);
    if (it != h().end()) {
      const std::string_view v = Sv(it->value());
      if (std::all_of(v.begin(), v.end(),
                      [](char ch) { return ch >= 0x20 && ch < 0x7f; })) {
        c->AddMetadata("authorization", std::string(v));
      }
    }
    c->AddMetadata(std::string(auth::kHttpPeerHeader), ex->peer());
    // The verified certificate's CN: with --tls-client-role the Gate
    // makes it the principal, as for a native mutual-TLS caller.
    if (!ex->client_cert_cn().empty()) {
      c->AddMetadata(std::string(auth::kHttpClientCnHeader),
                     ex->client_cert_cn());
    }
    c->AddMetadata(std::string(auth::kGatewaySecretHeader),
                   auth::GatewaySecret());
    if (deadline) {
      c->set_deadline(std::chrono::system_clock::now() +
                      std::chrono::milliseconds(gw->options_.call_timeout_ms));
    }
  }

  // A unary call; `done(status, response)` runs on the exchange's executor.
  template <class Resp, class Req, class Start, class Done>
  void Unary(Req req, Start start, Done done) {
    struct Call {
      grpc::ClientContext ctx;
      Req req;
      Resp resp;
    };
    auto call = std::make_shared<Call>();
    call->req = std::move(req);
    Prepare(&call->ctx, true);
    gw->inflight_.fetch_add(1);
    auto self = shared_from_this();
    start(&call->ctx, &call->req, &call->resp,
          [self, call, done](grpc::Status s) {
            net::post(self->ex->executor(), [self, call, done, s]() mutable {
              done(s, call->resp);
              self->gw->inflight_.fetch_sub(1);
            });
          });
  }

  // ?limit= (1..1000) and ?page= into a List*Request; false once it has
  // replied 400.
  template <class Req>
  bool PageParams(Req* req) {
    if (auto limit = t.Param("limit")) {
      int v = 0;
      if (!absl::SimpleAtoi(*limit, &v) || v < 1 || v > 1000) {
        Reply(BadRequest("limit must be an integer in 1..1000", "BAD_QUERY"));
        return false;
      }
      req->set_page_size(v);
    }
    if (auto page = t.Param("page")) req->set_page_token(*page);
    return true;
  }

  // GetJob through the gateway: a problem (no-such-job) is the reply on
  // error, else `then(job)` runs on the exchange's executor.
  template <class Then>
  void WithJob(const std::string& id, Then then) {
    v1::GetJobRequest req;
    req.set_job_id(id);
    auto self = shared_from_this();
    Unary<v1::Job>(
        req,
        [g = gw](auto* c, auto* q, auto* r, auto cb) {
          g->jobs_->async()->GetJob(c, q, r, std::move(cb));
        },
        [self, then](const grpc::Status& s, v1::Job& job) mutable {
          if (!s.ok()) return self->Reply(ProblemFromGrpc(s, "no-such-job"));
          then(job);
        });
  }

  void Route();

  // Routes.
  void Landing();
  void Conformance();
  void OpenApi();
  void Processes();
  void ProcessDescription(const std::string& id);
  void Execute(const std::string& id);
  void ListJobs();
  void GetJob(const std::string& id);
  void DeleteJob(const std::string& id);
  void Preview(const std::string& id);
  void Results(const std::string& id);
  void Events(const std::string& id);
  void Mission(const std::string& id, const std::string& uav);
  void Artifact(const std::string& id, const std::string& name);
  void ListScenes();
  void GetScene(const std::string& id);
  void DeleteScene(const std::string& id);
  void SceneFootprints(const std::string& id);
  void Upload();
  void Static();
  void Options();
};

// ------------------------------------------------ server-stream reactors
namespace {

// A server-streaming call feeding an exchange: each message is handed to
// `on_message` on the exchange's executor with a `next` to call when it is
// passed on (flow control: the next read starts only then), or `stop` when
// the client went away. A hold keeps OnDone away while the executor may
// still start a read (gRPC's callback API rule).
template <class Msg>
class Reader final : public grpc::ClientReadReactor<Msg> {
 public:
  using OnMessage = std::function<void(Msg&)>;
  using DoneFn = std::function<void(const grpc::Status&)>;

  Reader(std::shared_ptr<Gateway::Ctx> owner, std::atomic<int64_t>* inflight)
      : owner_(std::move(owner)), inflight_(inflight) {}

  grpc::ClientContext* context() { return &ctx_; }

  // After the stub call registered this reactor.
  void Go(std::shared_ptr<Reader> self, OnMessage on_message, DoneFn on_done) {
    self_ = std::move(self);
    on_message_ = std::move(on_message);
    on_done_ = std::move(on_done);
    inflight_->fetch_add(1);
    this->StartRead(&msg_);
    this->AddHold();
    this->StartCall();
  }
  // On the executor: read the next message.
  void Next() {
    if (stopped_) return;
    reading_ = true;
    this->StartRead(&msg_);
  }
  // On the executor: the client is gone; end the call.
  void Stop() {
    if (stopped_) return;
    stopped_ = true;
    ctx_.TryCancel();
    if (!reading_) this->RemoveHold();
  }

  void OnReadDone(bool ok) override {
    if (!ok) {
      this->RemoveHold();
      return;
    }
    net::post(owner_->ex->executor(), [this] {
      reading_ = false;
      if (stopped_) {
        this->RemoveHold();
        return;
      }
      on_message_(msg_);
    });
  }
  void OnDone(const grpc::Status& s) override {
    net::post(owner_->ex->executor(), [this, s] {
      stopped_ = true;
      auto keep = std::move(self_);
      on_done_(s);
      on_message_ = nullptr;
      on_done_ = nullptr;
      inflight_->fetch_sub(1);
    });
  }

 private:
  std::shared_ptr<Gateway::Ctx> owner_;
  std::atomic<int64_t>* inflight_;
  std::shared_ptr<Reader> self_;
  grpc::ClientContext ctx_;
  Msg msg_;
  OnMessage on_message_;
  DoneFn on_done_;
  bool reading_ = true;
  bool stopped_ = false;
};

}  // namespace

// ----------------------------------------------------------- gateway
Gateway::Gateway(std::shared_ptr<grpc::Channel> channel, GatewayOptions options)
    : channel_(std::move(channel)),
      options_(std::move(options)),
      jobs_(v1::JobService::NewStub(channel_)),
      scenes_(v1::SceneService::NewStub(channel_)),
      missions_(v1::MissionService::NewStub(channel_)),
      server_(v1::ServerService::NewStub(channel_)) {}

bool Gateway::StreamsBody(const RequestHeader& header) const {
  if (header.method() != beast_http::verb::post) return false;
  const std::string_view target = Sv(header.target());
  const std::string_view path = target.substr(0, target.find('?'));
  return path == "/scenes" || path == "/scenes/";
}

void Gateway::Handle(std::shared_ptr<Exchange> exchange) {
  auto ctx = std::make_shared<Ctx>();
  ctx->gw = this;
  ctx->ex = std::move(exchange);
  ctx->t = ParseTarget(Sv(ctx->ex->header().target()));
  ctx->Route();
}

void Gateway::Ctx::Route() {
  if (!t.ok) return Reply(BadRequest("malformed request target"));
  const auto method = h().method();
  const auto& s = t.segments;
  const size_t n = s.size();
  using beast_http::verb;
  if (method == verb::options) return Options();
  auto not_allowed = [&](std::string allow) {
    Response r =
        Problem(status::method_not_allowed, "about:blank", "Method Not Allowed",
                StrCat(std::string(Sv(h().method_string())),
                       " is not "
                       "allowed on ",
                       t.path));
    r.set(field::allow, allow);
    Reply(std::move(r));
  };
  const bool get = method == verb::get || method == verb::head;
  if (n == 0) return get ? Landing() : not_allowed("GET");
  if (n == 1 && s[0] == "conformance") {
    return get ? Conformance() : not_allowed("GET");
  }
  if (n == 1 && (s[0] == "openapi.json" || s[0] == "api")) {
    return get ? OpenApi() : not_allowed("GET");
  }
  if (s[0] == "processes") {
    if (n == 1) return get ? Processes() : not_allowed("GET");
    if (n == 2) return get ? ProcessDescription(s[1]) : not_allowed("GET");
    if (n == 3 && s[2] == "execution") {
      return method == verb::post ? Execute(s[1]) : not_allowed("POST");
    }
  }
  if (s[0] == "jobs") {
    if (n == 1) return get ? ListJobs() : not_allowed("GET");
    if (n == 2) {
      if (get) return GetJob(s[1]);
      if (method == verb::delete_) return DeleteJob(s[1]);
      return not_allowed("GET, DELETE");
    }
    if (n == 3 && s[2] == "results") {
      return get ? Results(s[1]) : not_allowed("GET");
    }
    if (n == 3 && s[2] == "events") {
      return get ? Events(s[1]) : not_allowed("GET");
    }
    if (n == 4 && s[2] == "missions") {
      return get ? Mission(s[1], s[3]) : not_allowed("GET");
    }
    if (n == 3 && s[2] == "preview.png") {
      return get ? Preview(s[1]) : not_allowed("GET");
    }
    if (n >= 4 && s[2] == "artifacts") {
      std::string name = s[3];
      for (size_t i = 4; i < n; ++i) name += "/" + s[i];
      return get ? Artifact(s[1], name) : not_allowed("GET");
    }
  }
  if (s[0] == "scenes") {
    if (n == 1) {
      if (get) return ListScenes();
      if (method == verb::post) return Upload();
      return not_allowed("GET, POST");
    }
    if (n == 2) {
      if (get) return GetScene(s[1]);
      if (method == verb::delete_) return DeleteScene(s[1]);
      return not_allowed("GET, DELETE");
    }
    if (n == 3 && s[2] == "footprints") {
      return get ? SceneFootprints(s[1]) : not_allowed("GET");
    }
  }
  if (get && !gw->options_.static_dir.empty()) return Static();
  Reply(Problem(status::not_found, "about:blank", "Not Found",
                StrCat("no resource at ", t.path)));
}

void Gateway::Ctx::Options() {
  Response r{status::no_content, 11};
  r.set(field::allow, "GET, HEAD, POST, DELETE, OPTIONS");
  r.set(field::access_control_allow_methods,
        "GET, HEAD, POST, DELETE, OPTIONS");
  r.set(field::access_control_allow_headers,
        "Authorization, Content-Type, Idempotency-Key, Last-Event-ID, "
        "Prefer, X-Content-SHA256");
  r.set(field::access_control_max_age, "600");
  Reply(std::move(r));
}

// -------------------------------------------------------------- OGC core
void Gateway::Ctx::Landing() {
  if (!gw->options_.static_dir.empty() && WantsHtml(h(), t)) {
    t.path = "/index.html";
    return Static();
  }
  Json links = Json::array(
      {Link("/", "self", "application/json", "this document"),
       Link("/openapi.json", "service-desc",
            "application/vnd.oai.openapi+json;version=3.0",
            "the API definition"),
       Link("/conformance",
            "http://www.opengis.net/def/rel/ogc/1.0/conformance",
            "application/json", "conformance classes"),
       Link("/processes", "http://www.opengis.net/def/rel/ogc/1.0/processes",
            "application/json", "processes (job types)"),
       Link("/jobs", "http://www.opengis.net/def/rel/ogc/1.0/job-list",
            "application/json", "jobs"),
       Link("/scenes", "data", "application/json", "scenes")});
  Reply(JsonResponse(
      status::ok,
      {{"title", "vantage"},
       {"description",
        "UAV image-acquisition planning (OGC API - Processes over the "
        "vantage.v1 gRPC API)"},
       {"links", links}}));
}

void Gateway::Ctx::Conformance() {
  Reply(JsonResponse(status::ok, {{"conformsTo", ConformanceClasses()}}));
}

void Gateway::Ctx::OpenApi() {
  auto self = shared_from_this();
  Unary<v1::DescribeJobTypesResponse>(
      v1::DescribeJobTypesRequest(),
      [g = gw](auto* c, auto* q, auto* r, auto cb) {
        g->jobs_->async()->DescribeJobTypes(c, q, r, std::move(cb));
      },
      [self](const grpc::Status& s, v1::DescribeJobTypesResponse& r) {
        // Without a token (auth on) the document still lists every route;
        // only the processes' input schemas need DescribeJobTypes.
        self->Reply(
            JsonResponse(status::ok, OpenApiDocument(s.ok() ? &r : nullptr),
                         "application/vnd.oai.openapi+json;version=3.0"));
      });
}

void Gateway::Ctx::Processes() {
  auto self = shared_from_this();
  Unary<v1::DescribeJobTypesResponse>(
      v1::DescribeJobTypesRequest(),
      [g = gw](auto* c, auto* q, auto* r, auto cb) {
        g->jobs_->async()->DescribeJobTypes(c, q, r, std::move(cb));
      },
      [self](const grpc::Status& s, v1::DescribeJobTypesResponse& r) {
        if (!s.ok()) return self->Reply(ProblemFromGrpc(s));
        Json list = Json::array();
        for (const auto& d : r.job_types()) list.push_back(ProcessSummary(d));
        self->Reply(JsonResponse(
            status::ok, {{"processes", list},
                         {"links", Json::array({Link("/processes", "self",
                                                     "application/json")})}}));
      });
}

void Gateway::Ctx::ProcessDescription(const std::string& id) {
  auto self = shared_from_this();
  Unary<v1::DescribeJobTypesResponse>(
      v1::DescribeJobTypesRequest(),
      [g = gw](auto* c, auto* q, auto* r, auto cb) {
        g->jobs_->async()->DescribeJobTypes(c, q, r, std::move(cb));
      },
      [self, id](const grpc::Status& s, v1::DescribeJobTypesResponse& r) {
        if (!s.ok()) return self->Reply(ProblemFromGrpc(s));
        for (const auto& d : r.job_types()) {
          if (d.name() == id) {
            return self->Reply(JsonResponse(status::ok, ProcessDocument(d)));
          }
        }
        self->Reply(Problem(
            status::not_found, StrCat(kOgcExceptions, "no-such-process"),
            "No Such Process", StrCat("no process '", id, "'")));
      });
}

void Gateway::Ctx::Execute(const std::string& id) {
  const auto* type_enum = v1::JobType_descriptor();
  const auto* type_value = type_enum->FindValueByName("JOB_TYPE_" + Upper(id));
  const auto* params_field =
      v1::SubmitJobRequest::descriptor()->FindFieldByName(id);
  if (type_value == nullptr || type_value->number() == 0 ||
      params_field == nullptr || params_field->message_type() == nullptr) {
    return Reply(Problem(status::not_found,
                         StrCat(kOgcExceptions, "no-such-process"),
                         "No Such Process", StrCat("no process '", id, "'")));
  }
  const auto ct = h().find(field::content_type);
  if (ct != h().end() &&
      Sv(ct->value()).find("json") == std::string_view::npos) {
    return Reply(Problem(status::unsupported_media_type, "about:blank",
                         "Unsupported Media Type",
                         "the execute request is JSON (application/json)"));
  }
  Json body = Json::parse(ex->body(), nullptr, false);
  if (body.is_discarded() || !body.is_object()) {
    return Reply(BadRequest("the body is not a JSON object", "BAD_JSON"));
  }
  const Json inputs = body.value("inputs", Json::object());
  if (!inputs.is_object()) {
    return Reply(BadRequest("'inputs' must be an object", "BAD_JSON"));
  }
  v1::SubmitJobRequest req;
  req.set_type(static_cast<v1::JobType>(type_value->number()));
  if (!inputs.contains("scenes")) {
    return Reply(BadRequest(
        "inputs.scenes (the scene ids, one per scene role) is missing",
        "MISSING_SCENES"));
  }
  const Json& scenes = inputs["scenes"];
  if (!scenes.is_array() || scenes.empty()) {
    return Reply(
        BadRequest("inputs.scenes must be a non-empty array of "
                   "scene ids",
                   "MISSING_SCENES"));
  }
  for (const auto& sc : scenes) {
    if (!sc.is_string()) {
      return Reply(BadRequest("inputs.scenes must hold strings (scene ids)",
                              "WRONG_TYPE"));
    }
    req.add_scene_ids(sc.get<std::string>());
  }
  const Json* body_labels = body.contains("labels") ? &body["labels"] : nullptr;
  const Json* input_labels =
      inputs.contains("labels") ? &inputs["labels"] : nullptr;
  for (const Json* labels : {body_labels, input_labels}) {
    if (labels == nullptr) continue;
    if (!labels->is_object()) {
      return Reply(
          BadRequest("labels must be an object of strings", "WRONG_TYPE"));
    }
    for (const auto& [k, v] : labels->items()) {
      if (!v.is_string()) {
        return Reply(BadRequest(StrCat("label '", k, "' must be a string"),
                                "WRONG_TYPE"));
      }
      (*req.mutable_labels())[k] = v.get<std::string>();
    }
  }
  auto* params = req.GetReflection()->MutableMessage(&req, params_field);
  if (absl::Status st = InputsToParams(inputs, params); !st.ok()) {
    return Reply(BadRequest(std::string(st.message()), "BAD_PARAM"));
  }
  if (auto key = h().find("Idempotency-Key"); key != h().end()) {
    req.set_idempotency_key(std::string(Sv(key->value())));
  }
  const auto prefer = h().find("Prefer");
  const bool async_asked =
      prefer != h().end() &&
      Sv(prefer->value()).find("respond-async") != std::string_view::npos;
  auto self = shared_from_this();
  Unary<v1::SubmitJobResponse>(
      std::move(req),
      [g = gw](auto* c, auto* q, auto* r, auto cb) {
        g->jobs_->async()->SubmitJob(c, q, r, std::move(cb));
      },
      [self, async_asked](const grpc::Status& s, v1::SubmitJobResponse& r) {
        if (!s.ok()) return self->Reply(ProblemFromGrpc(s, "no-such-process"));
        Response res = JsonResponse(r.created() ? status::created : status::ok,
                                    StatusInfo(r.job()));
        res.set(field::location, "/jobs/" + PercentEncode(r.job().id()));
        if (async_asked) res.set("Preference-Applied", "respond-async");
        self->Reply(std::move(res));
      });
}

// ------------------------------------------------------------------ jobs
void Gateway::Ctx::ListJobs() {
  v1::ListJobsRequest req;
  // OGC arrays: status=accepted,running and/or repeated status=; the
  // same for processID. Several go to ListJobsRequest.states / .types
  // (OR).
  static const std::pair<const char*, v1::JobState> kStates[] = {
      {"accepted", v1::JOB_STATE_QUEUED},
      {"running", v1::JOB_STATE_RUNNING},
      {"successful", v1::JOB_STATE_SUCCEEDED},
      {"failed", v1::JOB_STATE_FAILED},
      {"dismissed", v1::JOB_STATE_CANCELLED}};
  for (const std::string& status : t.List("status")) {
    const auto it =
        std::find_if(std::begin(kStates), std::end(kStates),
                     [&](const auto& s) { return status == s.first; });
    if (it == std::end(kStates)) {
      return Reply(BadRequest(
          StrCat("unknown status '", status,
                 "' (accepted, running, successful, failed, dismissed)"),
          "BAD_QUERY"));
    }
    req.add_states(it->second);
  }
  for (const std::string& id : t.List("processID")) {
    const auto v = EnumFrom(*v1::JobType_descriptor(), id);
    if (!v) {
      return Reply(
          BadRequest(StrCat("unknown processID '", id, "'"), "BAD_QUERY"));
    }
    req.add_types(static_cast<v1::JobType>(*v));
  }
  for (const auto& l : t.All("label")) {
    const size_t eq = l.find('=');
    if (eq == std::string::npos || eq == 0) {
      return Reply(BadRequest(StrCat("label takes key=value, got '", l, "'"),
                              "BAD_QUERY"));
    }
    (*req.mutable_labels())[l.substr(0, eq)] = l.substr(eq + 1);
  }
  if (!PageParams(&req)) return;
  auto self = shared_from_this();
  Unary<v1::ListJobsResponse>(
      req,
      [g = gw](auto* c, auto* q, auto* r, auto cb) {
        g->jobs_->async()->ListJobs(c, q, r, std::move(cb));
      },
      [self](const grpc::Status& s, v1::ListJobsResponse& r) {
        if (!s.ok()) return self->Reply(ProblemFromGrpc(s));
        Json jobs = Json::array();
        for (const auto& j : r.jobs()) jobs.push_back(StatusInfo(j));
        Json links = Json::array({Link(std::string(Sv(self->h().target())),
                                       "self", "application/json")});
        if (!r.next_page_token().empty()) {
          std::string next = "/jobs?";
          for (const auto& [k, v] : self->t.query) {
            if (k == "page") continue;
            next += PercentEncode(k) + "=" + PercentEncode(v) + "&";
          }
          next += "page=" + PercentEncode(r.next_page_token());
          links.push_back(Link(next, "next", "application/json"));
        }
        self->Reply(
            JsonResponse(status::ok, {{"jobs", jobs}, {"links", links}}));
      });
}

void Gateway::Ctx::GetJob(const std::string& id) {
  auto self = shared_from_this();
  WithJob(id, [self](v1::Job& job) {
    self->Reply(
        JsonResponse(status::ok, StatusInfo(job, /*with_inputs=*/true)));
  });
}

// OGC dismiss: a queued or running job is cancelled (its statusInfo comes
// back, "dismissed"); a finished one is deleted with its results.
void Gateway::Ctx::DeleteJob(const std::string& id) {
  auto self = shared_from_this();
  WithJob(id, [self, id](v1::Job& job) {
    if (job.state() == v1::JOB_STATE_QUEUED ||
        job.state() == v1::JOB_STATE_RUNNING) {
      v1::CancelJobRequest c;
      c.set_job_id(id);
      return self->Unary<v1::Job>(
          c,
          [g = self->gw](auto* cc, auto* q, auto* r, auto cb) {
            g->jobs_->async()->CancelJob(cc, q, r, std::move(cb));
          },
          [self](const grpc::Status& s2, v1::Job& cancelled) {
            if (!s2.ok()) {
              return self->Reply(ProblemFromGrpc(s2, "no-such-job"));
            }
            self->Reply(JsonResponse(status::ok, StatusInfo(cancelled)));
          });
    }
    v1::DeleteJobRequest d;
    d.set_job_id(id);
    Json info = StatusInfo(job);
    info["status"] = "dismissed";
    info["message"] = "deleted";
    self->Unary<v1::DeleteJobResponse>(
        d,
        [g = self->gw](auto* cc, auto* q, auto* r, auto cb) {
          g->jobs_->async()->DeleteJob(cc, q, r, std::move(cb));
        },
        [self, info](const grpc::Status& s2, v1::DeleteJobResponse&) {
          if (!s2.ok()) {
            return self->Reply(ProblemFromGrpc(s2, "no-such-job"));
          }
          self->Reply(JsonResponse(status::ok, info));
        });
  });
}

void Gateway::Ctx::Results(const std::string& id) {
  auto self = shared_from_this();
  WithJob(id, [self](v1::Job& job) {
    if (job.state() == v1::JOB_STATE_FAILED ||
        job.state() == v1::JOB_STATE_CANCELLED) {
      return self->Reply(Problem(
          status::conflict,
          StrCat("urn:vantage:problem:JOB_", Upper(OgcStatus(job.state()))),
          "Job " + OgcStatus(job.state()), job.error(),
          {{"reason", "JOB_" + Upper(OgcStatus(job.state()))}}));
    }
    if (job.state() != v1::JOB_STATE_SUCCEEDED) {
      return self->Reply(
          Problem(status::not_found, StrCat(kOgcExceptions, "result-not-ready"),
                  "Result Not Ready",
                  StrCat("job ", job.id(), " is ", OgcStatus(job.state())),
                  {{"reason", "RESULT_NOT_READY"}}));
    }
    const std::string base = "/jobs/" + PercentEncode(job.id());
    Json out = Json::object();
    out["summary"] = {{"value", ProtoToJson(job.result())}};
    for (int i = 0; i < job.result().mission_count(); ++i) {
      out[StrCat("mission/", i)] = {{"href", StrCat(base, "/missions/", i)},
                                    {"type", "application/json"},
                                    {"formats", MissionFormatNames()}};
    }
    for (const auto& a : job.artifacts()) {
      out[a.name()] = {{"href", base + "/artifacts/" + a.name()},
                       {"type", a.media_type()},
                       {"size", a.size_bytes()}};
    }
    self->Reply(JsonResponse(status::ok, out));
  });
}

// Server-Sent Events: GetJob first (so an unknown job or a refused caller
// gets a problem document, not an empty stream), then WatchJob from the
// Last-Event-ID / ?after= seq; `id:` is the event seq, a comment every
// keep-alive interval, the stream ends after the terminal event.
void Gateway::Ctx::Events(const std::string& id) {
  int64_t after = 0;
  std::optional<std::string> from;
  if (auto it = h().find("Last-Event-ID"); it != h().end()) {
    from = std::string(Sv(it->value()));
  } else if (auto a = t.Param("after")) {
    from = *a;
  }
  if (from && !from->empty() &&
      (!absl::SimpleAtoi(*from, &after) || after < 0)) {
    return Reply(
        BadRequest("Last-Event-ID / after must be an event seq "
                   "(a non-negative integer)",
                   "BAD_QUERY"));
  }
  auto self = shared_from_this();
  WithJob(id, [self, id, after](v1::Job&) {
    auto reader =
        std::make_shared<Reader<v1::JobEvent>>(self, &self->gw->inflight());
    self->Prepare(reader->context(), false);
    auto wreq = std::make_shared<v1::WatchJobRequest>();
    wreq->set_job_id(id);
    wreq->set_after_seq(after);
    beast_http::response_header<> hd;
    hd.result(status::ok);
    hd.set(field::content_type, "text/event-stream; charset=utf-8");
    hd.set(field::cache_control, "no-store");
    hd.set("X-Accel-Buffering", "no");
    self->ex->BeginStream(std::move(hd));
    // A retry hint, and a keep-alive comment on a timer so proxies and
    // the client see the stream alive and a dead client is found.
    self->ex->Write("retry: 2000\n\n");
    auto timer = std::make_shared<net::steady_timer>(self->ex->executor());
    auto ended = std::make_shared<bool>(false);
    auto tick = std::make_shared<std::function<void()>>();
    std::weak_ptr<std::function<void()>> weak_tick = tick;
    *tick = [self, timer, ended, weak_tick, reader] {
      timer->expires_after(
          std::chrono::milliseconds(self->gw->options_.sse_keepalive_ms));
      timer->async_wait(
          [self, ended, weak_tick, reader](boost::system::error_code ec) {
            if (ec || *ended) return;
            self->ex->Write(": keep-alive\n\n", [reader](bool ok) {
              if (!ok) reader->Stop();
            });
            if (auto t2 = weak_tick.lock()) (*t2)();
          });
    };
    (*tick)();
    self->gw->jobs_->async()->WatchJob(reader->context(), wreq.get(),
                                       reader.get());
    std::weak_ptr<Reader<v1::JobEvent>> weak = reader;
    reader->Go(
        reader,
        [self, weak](v1::JobEvent& e) {
          const char* kind = e.has_state()          ? "state"
                             : e.has_progress()     ? "progress"
                             : e.has_intermediate() ? "intermediate"
                             : e.has_result()       ? "result"
                                                    : "event";
          std::string frame =
              StrCat("id: ", e.seq(), "\nevent: ", kind, "\ndata: ",
                     ProtoToJson(e).dump(-1, ' ', false,
                                         Json::error_handler_t::replace),
                     "\n\n");
          self->ex->Write(std::move(frame), [weak](bool ok) {
            auto r = weak.lock();
            if (!r) return;
            ok ? r->Next() : r->Stop();
          });
        },
        [self, timer, ended, tick, wreq](const grpc::Status& st) mutable {
          *ended = true;
          timer->cancel();
          tick.reset();
          if (!st.ok() && st.error_code() != grpc::StatusCode::CANCELLED) {
            Json p = {{"status", HttpStatusOf(st.error_code())},
                      {"detail", st.error_message()}};
            self->ex->Write(StrCat("event: error\ndata: ", p.dump(), "\n\n"));
          }
          self->ex->EndStream();
        });
  });
}

// A server-streamed file (mission export, artifact) as a chunked response:
// the header once the first message names the media type, a problem
// document if the call fails before that.
template <class Msg, class Start>
void StreamDownload(std::shared_ptr<Gateway::Ctx> self,
                    std::shared_ptr<const google::protobuf::Message> req,
                    Start start, std::string fallback_name,
                    std::string_view not_found_type) {
  auto reader = std::make_shared<Reader<Msg>>(self, &self->gw->inflight());
  self->Prepare(reader->context(), false);
  auto started = std::make_shared<bool>(false);
  start(reader->context(), req.get(), reader.get());
  std::weak_ptr<Reader<Msg>> weak = reader;
  std::string nf(not_found_type);
  reader->Go(
      reader,
      [self, weak, started, fallback_name](Msg& m) {
        if (!*started) {
          *started = true;
          beast_http::response_header<> hd;
          hd.result(status::ok);
          hd.set(field::content_type, m.media_type().empty()
                                          ? "application/octet-stream"
                                          : m.media_type());
          std::string name = fallback_name;
          if constexpr (std::is_same_v<Msg, v1::ExportMissionChunk>) {
            if (!m.filename().empty()) name = m.filename();
            hd.set("X-Part-Count", std::to_string(m.part_count()));
          }
          std::string safe;
          for (char c : name) {
            if (std::isalnum(static_cast<unsigned char>(c)) || c == '.' ||
                c == '-' || c == '_') {
              safe.push_back(c);
            } else {
              safe.push_back('_');
            }
          }
          hd.set(field::content_disposition,
                 StrCat("attachment; filename=\"", safe, "\""));
          self->ex->BeginStream(std::move(hd));
        }
        self->ex->Write(std::string(m.data()), [weak](bool ok) {
          auto r = weak.lock();
          if (!r) return;
          ok ? r->Next() : r->Stop();
        });
      },
      [self, started, req, nf](const grpc::Status& st) {
        if (!*started) {
          if (st.ok()) {
            // An empty file: a header and no body.
            beast_http::response_header<> hd;
            hd.result(status::ok);
            hd.set(field::content_type, "application/octet-stream");
            self->ex->BeginStream(std::move(hd));
          } else {
            return self->Reply(ProblemFromGrpc(st, nf));
          }
        }
        self->ex->EndStream();
      });
}

void Gateway::Ctx::Mission(const std::string& id, const std::string& uav) {
  auto req = std::make_shared<v1::ExportMissionRequest>();
  req->set_job_id(id);
  int index = 0;
  if (!absl::SimpleAtoi(uav, &index) || index < 0) {
    return Reply(
        BadRequest("the uav is a drone index (0, 1, ...)", "BAD_QUERY"));
  }
  req->set_uav_index(index);
  struct EnumParam {
    const char* name;
    const google::protobuf::EnumDescriptor* type;
  };
  const std::string f = t.Param("f").value_or("json");
  const auto fmt = EnumFrom(*v1::MissionFormat_descriptor(), f);
  if (!fmt) {
    return Reply(BadRequest(
        StrCat("unknown mission format f=", f, " (",
               cli::EnumChoices(*v1::MissionFormat_descriptor()), ")"),
        "BAD_QUERY"));
  }
  req->set_format(static_cast<v1::MissionFormat>(*fmt));
  if (auto p = t.Param("part")) {
    int part = 0;
    if (!absl::SimpleAtoi(*p, &part) || part < 0) {
      return Reply(
          BadRequest("part must be a non-negative integer", "BAD_QUERY"));
    }
    req->set_part(part);
  }
  for (const EnumParam& ep :
       {EnumParam{"firmware", v1::MissionFirmware_descriptor()},
        EnumParam{"gimbal_command", v1::GimbalCommand_descriptor()},
        EnumParam{"dji_height_mode", v1::DjiHeightMode_descriptor()}}) {
    const auto v = t.Param(ep.name);
    if (!v) continue;
    const auto value = EnumFrom(*ep.type, *v);
    if (!value) {
      return Reply(BadRequest(StrCat("unknown ", ep.name, "=", *v, " (",
                                     cli::EnumChoices(*ep.type), ")"),
                              "BAD_QUERY"));
    }
    const auto* fd = req->GetDescriptor()->FindFieldByName(ep.name);
    req->GetReflection()->SetEnumValue(req.get(), fd, *value);
  }
  StreamDownload<v1::ExportMissionChunk>(
      shared_from_this(), req,
      [g = gw, req](grpc::ClientContext* c, const google::protobuf::Message*,
                    grpc::ClientReadReactor<v1::ExportMissionChunk>* r) {
        g->missions_->async()->ExportMission(c, req.get(), r);
      },
      StrCat(id, "-uav", index), "no-such-job");
}

// The mission preview PNG (docs/preview.md): GetMissionPreview, so the
// REST picture is the CLI's byte for byte. ?width=&height= in pixels.
void Gateway::Ctx::Preview(const std::string& id) {
  v1::GetMissionPreviewRequest req;
  req.set_job_id(id);
  for (const char* name : {"width", "height"}) {
    const auto v = t.Param(name);
    if (!v) continue;
    int px = 0;
    if (!absl::SimpleAtoi(*v, &px)) {
      return Reply(BadRequest(StrCat(name, " must be an integer (pixels)"),
                              "BAD_QUERY"));
    }
    std::string_view(name) == "width" ? req.set_width_px(px)
                                      : req.set_height_px(px);
  }
  auto self = shared_from_this();
  Unary<v1::MissionPreview>(
      req,
      [g = gw](auto* c, auto* q, auto* r, auto cb) {
        g->missions_->async()->GetMissionPreview(c, q, r, std::move(cb));
      },
      [self](const grpc::Status& s, v1::MissionPreview& png) {
        if (!s.ok()) return self->Reply(ProblemFromGrpc(s, "no-such-job"));
        Response r{status::ok, 11};
        r.set(field::content_type, png.media_type());
        r.set(field::content_disposition,
              StrCat("inline; filename=\"", png.filename(), "\""));
        r.body() = std::move(*png.mutable_png());
        r.prepare_payload();
        self->Reply(std::move(r));
      });
}

void Gateway::Ctx::Artifact(const std::string& id, const std::string& name) {
  auto req = std::make_shared<v1::GetJobArtifactRequest>();
  req->set_job_id(id);
  req->set_name(name);
  std::string file = name;
  if (const size_t slash = file.rfind('/'); slash != std::string::npos) {
    file = StrCat(id, "-", file.substr(0, slash), "-", file.substr(slash + 1));
  }
  StreamDownload<v1::ArtifactChunk>(
      shared_from_this(), req,
      [g = gw, req](grpc::ClientContext* c, const google::protobuf::Message*,
                    grpc::ClientReadReactor<v1::ArtifactChunk>* r) {
        g->jobs_->async()->GetJobArtifact(c, req.get(), r);
      },
      file, "no-such-job");
}

// ---------------------------------------------------------------- scenes
void Gateway::Ctx::ListScenes() {
  v1::ListScenesRequest req;
  if (!PageParams(&req)) return;
  auto self = shared_from_this();
  Unary<v1::ListScenesResponse>(
      req,
      [g = gw](auto* c, auto* q, auto* r, auto cb) {
        g->scenes_->async()->ListScenes(c, q, r, std::move(cb));
      },
      [self](const grpc::Status& s, v1::ListScenesResponse& r) {
        if (!s.ok()) return self->Reply(ProblemFromGrpc(s));
        Json out = ProtoToJson(r);
        if (!out.contains("scenes")) out["scenes"] = Json::array();
        Json links = Json::array({Link("/scenes", "self", "application/json")});
        if (!r.next_page_token().empty()) {
          std::string next = "/scenes?";
          if (auto l = self->t.Param("limit")) next += "limit=" + *l + "&";
          links.push_back(
              Link(next + "page=" + PercentEncode(r.next_page_token()), "next",
                   "application/json"));
        }
        out["links"] = links;
        self->Reply(JsonResponse(status::ok, out));
      });
}

void Gateway::Ctx::GetScene(const std::string& id) {
  v1::GetSceneRequest req;
  req.set_scene_id(id);
  auto self = shared_from_this();
  Unary<v1::Scene>(
      req,
      [g = gw](auto* c, auto* q, auto* r, auto cb) {
        g->scenes_->async()->GetScene(c, q, r, std::move(cb));
      },
      [self](const grpc::Status& s, v1::Scene& scene) {
        if (!s.ok()) return self->Reply(ProblemFromGrpc(s));
        Json out = ProtoToJson(scene);
        const std::string href = "/scenes/" + PercentEncode(scene.id());
        out["links"] = Json::array(
            {Link(href, "self", "application/json"),
             Link(href + "/footprints", "footprints", "application/geo+json",
                  "the scene's footprints (GeoJSON, scene CRS)")});
        self->Reply(JsonResponse(status::ok, out));
      });
}

// GetSceneFootprints as GeoJSON (footprints_geojson.h): ?limit= features
// (1..20000), ?simplify= tolerance in metres.
void Gateway::Ctx::SceneFootprints(const std::string& id) {
  v1::GetSceneFootprintsRequest req;
  req.set_scene_id(id);
  if (auto limit = t.Param("limit")) {
    int v = 0;
    if (!absl::SimpleAtoi(*limit, &v) || v < 1) {
      return Reply(BadRequest("limit must be an integer >= 1", "BAD_QUERY"));
    }
    req.set_max_features(v);  // the server's cap answers above it
  }
  if (auto tol = t.Param("simplify")) {
    double v = 0;
    if (!absl::SimpleAtod(*tol, &v)) {
      return Reply(
          BadRequest("simplify must be a number (metres)", "BAD_QUERY"));
    }
    req.set_simplify_m(v);
  }
  auto self = shared_from_this();
  Unary<v1::GetSceneFootprintsResponse>(
      req,
      [g = gw](auto* c, auto* q, auto* r, auto cb) {
        g->scenes_->async()->GetSceneFootprints(c, q, r, std::move(cb));
      },
      [self](const grpc::Status& s, v1::GetSceneFootprintsResponse& r) {
        if (!s.ok()) return self->Reply(ProblemFromGrpc(s));
        self->Reply(JsonResponse(status::ok, FootprintsGeoJson(r),
                                 "application/geo+json"));
      });
}

void Gateway::Ctx::DeleteScene(const std::string& id) {
  v1::DeleteSceneRequest req;
  req.set_scene_id(id);
  auto self = shared_from_this();
  Unary<v1::DeleteSceneResponse>(
      req,
      [g = gw](auto* c, auto* q, auto* r, auto cb) {
        g->scenes_->async()->DeleteScene(c, q, r, std::move(cb));
      },
      [self](const grpc::Status& s, v1::DeleteSceneResponse&) {
        if (!s.ok()) return self->Reply(ProblemFromGrpc(s));
        self->Reply(Response{status::no_content, 11});
      });
}

namespace {

// POST /scenes: the HTTP body into UploadScene, one piece per message,
// reading the next piece only once the previous message is written.
class Uploader final : public grpc::ClientWriteReactor<v1::UploadSceneRequest> {
 public:
  Uploader(std::shared_ptr<Gateway::Ctx> owner, std::atomic<int64_t>* inflight,
           size_t chunk_bytes, std::string claimed_sha)
      : owner_(std::move(owner)),
        inflight_(inflight),
        chunk_bytes_(chunk_bytes),
        claimed_sha_(std::move(claimed_sha)),
        md_(EVP_MD_CTX_new()) {
    EVP_DigestInit_ex(md_, EVP_sha256(), nullptr);
  }
  ~Uploader() override { EVP_MD_CTX_free(md_); }

  grpc::ClientContext* context() { return &ctx_; }
  v1::Scene* response() { return &scene_; }

  void Go(std::shared_ptr<Uploader> self, v1::SceneMetadata metadata) {
    self_ = std::move(self);
    inflight_->fetch_add(1);
    *req_.mutable_metadata() = std::move(metadata);
    StartWrite(&req_);
    AddHold();
    StartCall();
  }

  void OnWriteDone(bool ok) override {
    net::post(owner_->ex->executor(), [this, ok] {
      if (!ok || finished_) {
        // The server ended the call (its status follows in OnDone) or the
        // finish message is out: nothing more to write.
        if (!released_) {
          released_ = true;
          RemoveHold();
        }
        return;
      }
      owner_->ex->ReadBodyChunk(chunk_bytes_, [this](Exchange::BodyPiece p) {
        OnPiece(std::move(p));
      });
    });
  }

  void OnDone(const grpc::Status& s) override {
    net::post(owner_->ex->executor(), [this, s] {
      auto keep = std::move(self_);
      if (!http_error_.empty()) {
        Response r = too_large_
                         ? Problem(status::payload_too_large,
                                   "urn:vantage:problem:UPLOAD_TOO_LARGE",
                                   "Payload Too Large", http_error_,
                                   {{"reason", "UPLOAD_TOO_LARGE"}})
                         : BadRequest(http_error_, "BODY_INCOMPLETE");
        owner_->Reply(std::move(r));
      } else if (!s.ok()) {
        owner_->Reply(ProblemFromGrpc(s));
      } else {
        Response r = JsonResponse(status::created, ProtoToJson(scene_));
        r.set(field::location, "/scenes/" + PercentEncode(scene_.id()));
        owner_->Reply(std::move(r));
      }
      inflight_->fetch_sub(1);
    });
  }

 private:
  void OnPiece(Exchange::BodyPiece p) {
    if (!p.ok) {
      http_error_ = p.error;
      too_large_ = p.too_large;
      ctx_.TryCancel();
      released_ = true;
      RemoveHold();
      return;
    }
    if (!p.data.empty()) {
      EVP_DigestUpdate(md_, p.data.data(), p.data.size());
      req_.Clear();
      req_.mutable_chunk()->set_offset(sent_);
      sent_ += static_cast<int64_t>(p.data.size());
      req_.mutable_chunk()->set_data(std::move(p.data));
      StartWrite(&req_);
      return;
    }
    if (p.last) return Finish();
    // An empty non-final piece: read on.
    owner_->ex->ReadBodyChunk(
        chunk_bytes_, [this](Exchange::BodyPiece q) { OnPiece(std::move(q)); });
  }

  void Finish() {
    req_.Clear();
    req_.mutable_finish()->set_total_bytes(sent_);
    // With X-Content-SHA256 the client's own checksum goes to the server,
    // so the check covers the bytes end to end (else ours of what came).
    const std::string ours = Sha256Hex(md_);
    req_.mutable_finish()->set_sha256(claimed_sha_.empty() ? ours
                                                           : claimed_sha_);
    finished_ = true;
    StartWriteLast(&req_, grpc::WriteOptions());
  }

  std::shared_ptr<Gateway::Ctx> owner_;
  std::atomic<int64_t>* inflight_;
  const size_t chunk_bytes_;
  const std::string claimed_sha_;
  EVP_MD_CTX* md_;
  std::shared_ptr<Uploader> self_;
  grpc::ClientContext ctx_;
  v1::UploadSceneRequest req_;
  v1::Scene scene_;
  int64_t sent_ = 0;
  bool finished_ = false;
  bool released_ = false;
  bool too_large_ = false;
  std::string http_error_;
};

}  // namespace

void Gateway::Ctx::Upload() {
  v1::SceneMetadata md;
  const auto kind_text = t.Param("kind");
  if (!kind_text) {
    return Reply(
        BadRequest(StrCat("?kind= is missing (",
                          cli::EnumChoices(*v1::SceneKind_descriptor()), ")"),
                   "BAD_QUERY"));
  }
  const auto kind = EnumFrom(*v1::SceneKind_descriptor(), *kind_text);
  if (!kind) {
    return Reply(
        BadRequest(StrCat("unknown kind '", *kind_text, "' (",
                          cli::EnumChoices(*v1::SceneKind_descriptor()), ")"),
                   "BAD_QUERY"));
  }
  md.set_kind(static_cast<v1::SceneKind>(*kind));
  md.set_crs(t.Param("crs").value_or(""));
  md.set_format(t.Param("format").value_or(""));
  md.set_name(t.Param("name").value_or(""));
  md.set_file_name(t.Param("file_name").value_or(md.name()));
  if (auto key = h().find("Idempotency-Key"); key != h().end()) {
    md.set_idempotency_key(std::string(Sv(key->value())));
  }
  std::string claimed;
  if (auto sha = h().find("X-Content-SHA256"); sha != h().end()) {
    claimed = Lower(Sv(sha->value()));
  }
  auto up =
      std::make_shared<Uploader>(shared_from_this(), &gw->inflight_,
                                 gw->options_.upload_chunk_bytes, claimed);
  Prepare(up->context(), false);
  gw->scenes_->async()->UploadScene(up->context(), up->response(), up.get());
  up->Go(up, std::move(md));
}

// ---------------------------------------------------------------- static
void Gateway::Ctx::Static() {
  namespace fs = std::filesystem;
  const fs::path root = fs::path(gw->options_.static_dir);
  std::string rel = t.path;
  // No traversal: every segment is a plain name (no "..", no hidden files,
  // no backslashes), checked on the decoded path.
  for (const auto& seg : t.segments) {
    if (seg == ".." || seg == "." || seg.front() == '.' ||
        seg.find('\\') != std::string::npos ||
        seg.find('/') != std::string::npos) {
      return Reply(Problem(status::not_found, "about:blank", "Not Found",
                           "no such file"));
    }
  }
  fs::path p = root / fs::path(rel.substr(1));
  std::error_code ec;
  if (rel == "/" || fs::is_directory(p, ec)) p /= "index.html";
  if (!fs::is_regular_file(p, ec)) {
    // A client-side route of the app (no extension): its index.html.
    if (fs::path(rel).extension().empty() && WantsHtml(h(), t)) {
      p = root / "index.html";
    }
    if (!fs::is_regular_file(p, ec)) {
      return Reply(Problem(status::not_found, "about:blank", "Not Found",
                           StrCat("no resource at ", t.path)));
    }
  }
  // Symlinks must not lead out of the directory either.
  const fs::path canon_root = fs::weakly_canonical(root, ec);
  const fs::path canon = fs::weakly_canonical(p, ec);
  const auto mismatch = std::mismatch(canon_root.begin(), canon_root.end(),
                                      canon.begin(), canon.end());
  if (ec || mismatch.first != canon_root.end()) {
    return Reply(
        Problem(status::not_found, "about:blank", "Not Found", "no such file"));
  }
  const auto size = fs::file_size(canon, ec);
  constexpr uintmax_t kMaxStatic = 64 << 20;
  if (ec || size > kMaxStatic) {
    return Reply(
        Problem(status::not_found, "about:blank", "Not Found", "no such file"));
  }
  std::ifstream in(canon, std::ios::binary);
  std::string data(static_cast<size_t>(size), '\0');
  in.read(data.data(), static_cast<std::streamsize>(size));
  Response r{status::ok, 11};
  r.set(field::content_type, MediaTypeOf(canon));
  // Hashed asset names never change; index.html always revalidates.
  r.set(field::cache_control,
        canon.filename() == "index.html" ? "no-cache" : "public, max-age=3600");
  r.set("X-Content-Type-Options", "nosniff");
  if (h().method() != beast_http::verb::head) r.body() = std::move(data);
  Reply(std::move(r));
}

}  // namespace vantage::server::http
