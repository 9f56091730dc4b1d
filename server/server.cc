#include "server/server.h"

#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/health_check_service_interface.h>
#include <grpcpp/impl/server_builder_option.h>
#include <grpcpp/impl/server_builder_plugin.h>
#include <spdlog/spdlog.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/common/status_macros.h"
#include "core/common/strings.h"
#include "grpc/health/v1/health.pb.h"
#include "server/http/gateway.h"
#include "server/http/http_server.h"
#include "server/http/static_dir.h"
#include "server/ingest_executor.h"
#include "server/job_service.h"
#include "server/mission_service.h"
#include "server/scene_service.h"
#include "server/server_service.h"
#include "server/version.h"
#include "storage/data_dir.h"
#include "storage/open_store.h"
#include "storage/sqlite/sqlite_store.h"

namespace vantage::server {

namespace {

const char* const kServiceNames[] = {
    "vantage.v1.SceneService", "vantage.v1.JobService",
    "vantage.v1.MissionService", "vantage.v1.ServerService"};

// With a change feed the idle workers' and watchers' polls run this many
// times slower than --poll-ms (expired leases are still reaped every
// --poll-ms).
constexpr int64_t kPushSafetyPollFactor = 10;

absl::StatusOr<std::string> ReadFile(const std::string& path,
                                     std::string_view flag) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::NotFoundError(StrCat(flag, ": cannot read ", path));
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Drops gRPC's reflection plugin (which registers itself for every server
// from a static initialiser) when --reflection is not given.
class WithoutReflection final : public grpc::ServerBuilderOption {
 public:
  void UpdateArguments(grpc::ChannelArguments*) override {}
  void UpdatePlugins(std::vector<std::unique_ptr<grpc::ServerBuilderPlugin>>*
                         plugins) override {
    std::erase_if(*plugins, [](const auto& p) {
      return p->name() == "proto_server_reflection";
    });
  }
};

// The credentials to listen with: TLS from the PEM files (client
// certificates required and verified with a client CA), or plaintext.
absl::StatusOr<std::shared_ptr<grpc::ServerCredentials>> ListenCredentials(
    const ServerOptions& o) {
  if (o.tls_cert.empty() != o.tls_key.empty()) {
    return absl::InvalidArgumentError(
        "--tls-cert and --tls-key must be given together");
  }
  if (o.tls_cert.empty()) {
    if (!o.tls_client_ca.empty()) {
      return absl::InvalidArgumentError(
          "--tls-client-ca needs --tls-cert and --tls-key");
    }
    return grpc::InsecureServerCredentials();
  }
  grpc::SslServerCredentialsOptions ssl;
  grpc::SslServerCredentialsOptions::PemKeyCertPair pair;
  ASSIGN_OR_RETURN(pair.cert_chain, ReadFile(o.tls_cert, "--tls-cert"));
  ASSIGN_OR_RETURN(pair.private_key, ReadFile(o.tls_key, "--tls-key"));
  ssl.pem_key_cert_pairs.push_back(std::move(pair));
  if (!o.tls_client_ca.empty()) {
    ASSIGN_OR_RETURN(ssl.pem_root_certs,
                     ReadFile(o.tls_client_ca, "--tls-client-ca"));
    ssl.client_certificate_request =
        GRPC_SSL_REQUEST_AND_REQUIRE_CLIENT_CERTIFICATE_AND_VERIFY;
  } else {
    ssl.client_certificate_request = GRPC_SSL_DONT_REQUEST_CLIENT_CERTIFICATE;
  }
  return grpc::SslServerCredentials(ssl);
}

absl::StatusOr<std::unique_ptr<auth::Authenticator>> MakeAuthenticator(
    const ServerOptions& o) {
  auth::AuthOptions ao;
  ao.tokens_file = o.tokens_file;
  if (!o.jwt_issuer.empty() || !o.jwt_key_file.empty()) {
    if (o.jwt_key_file.empty()) {
      return absl::InvalidArgumentError("--jwt-issuer needs --jwt-key");
    }
    auth::JwtOptions jo;
    jo.issuer = o.jwt_issuer;
    jo.audience = o.jwt_audience;
    jo.leeway_s = o.jwt_leeway_s;
    ASSIGN_OR_RETURN(jo.key, ReadFile(o.jwt_key_file, "--jwt-key"));
    // A secret file's trailing newline is not part of the secret.
    if (jo.key.find("-----BEGIN") == std::string::npos) {
      while (!jo.key.empty() &&
             (jo.key.back() == '\n' || jo.key.back() == '\r')) {
        jo.key.pop_back();
      }
    }
    ao.jwt = std::move(jo);
  }
  if (!o.tls_client_role.empty()) {
    if (o.tls_client_ca.empty()) {
      return absl::InvalidArgumentError(
          "--tls-client-role needs --tls-client-ca (verified client "
          "certificates)");
    }
    ASSIGN_OR_RETURN(ao.client_cert_role, auth::ParseRole(o.tls_client_role));
  }
  return auth::Authenticator::Create(std::move(ao));
}

}  // namespace

bool IsLoopbackListen(std::string_view listen) {
  if (listen.starts_with("unix:") || listen.starts_with("unix-abstract:")) {
    return true;
  }
  std::string_view host = listen;
  if (host.starts_with("dns:///")) host.remove_prefix(7);
  if (host.starts_with("ipv4:")) host.remove_prefix(5);
  if (host.starts_with("ipv6:")) host.remove_prefix(5);
  if (host.starts_with("[")) {
    const size_t close = host.find(']');
    if (close == std::string_view::npos) return false;
    host = host.substr(1, close - 1);
    return host == "::1";
  }
  const size_t colon = host.rfind(':');
  if (colon != std::string_view::npos) host = host.substr(0, colon);
  if (host == "localhost") return true;
  // 127.0.0.0/8: four dotted decimal octets, the first 127.
  int parts = 0;
  size_t i = 0;
  while (i <= host.size()) {
    size_t end = host.find('.', i);
    if (end == std::string_view::npos) end = host.size();
    const std::string_view octet = host.substr(i, end - i);
    if (octet.empty() || octet.size() > 3) return false;
    int v = 0;
    for (const char c : octet) {
      if (c < '0' || c > '9') return false;
      v = v * 10 + (c - '0');
    }
    if (v > 255 || (parts == 0 && v != 127)) return false;
    ++parts;
    i = end + 1;
    if (end == host.size()) break;
  }
  return parts == 4;
}

void VantageServer::ReloadCredentials() {
  if (authenticator_ == nullptr) return;
  if (absl::Status s = authenticator_->ReloadIfChanged(); !s.ok()) {
    spdlog::error("{}", s.message());
  }
}

absl::StatusOr<std::unique_ptr<VantageServer>> VantageServer::Start(
    const ServerOptions& o) {
  if (o.workers < 0 || o.workers > 256)
    return absl::InvalidArgumentError("--workers must be in 0..256");
  if (o.max_upload_mb < 1)
    return absl::InvalidArgumentError("--max-upload-mb must be >= 1");
  if (o.lease_ms < 300)
    return absl::InvalidArgumentError("lease must be at least 0.3 s");
  if (o.poll_ms < 10 || o.poll_ms > 600'000)
    return absl::InvalidArgumentError("--poll-ms must be in 10..600000");
  if (o.max_concurrent_uploads < 1)
    return absl::InvalidArgumentError("--max-concurrent-uploads must be >= 1");
  if (o.upload_idle_timeout_ms < 100)
    return absl::InvalidArgumentError("--upload-idle-seconds must be >= 0.1");
  if (o.http_write_timeout_ms < 100) {
    return absl::InvalidArgumentError(
        "--http-write-timeout-seconds must be >= 0.1");
  }
  if (o.ingest_memory_mb < 64)
    return absl::InvalidArgumentError("--ingest-memory-mb must be >= 64");
  if (o.max_watch_streams < 1 || o.max_watch_streams_per_peer < 1) {
    return absl::InvalidArgumentError("watch stream limits must be >= 1");
  }
  if (o.quota_uploads < 0 || o.quota_stored_mb < 0 || o.quota_queued_jobs < 0 ||
      o.quota_watch_streams < 0) {
    return absl::InvalidArgumentError("quotas must be >= 0 (0: unlimited)");
  }
  // Credentials before anything else: a server that would listen beyond
  // loopback in plaintext or without auth does not start at all.
  ASSIGN_OR_RETURN(auto credentials, ListenCredentials(o));
  ASSIGN_OR_RETURN(auto authenticator, MakeAuthenticator(o));
  const bool tls = !o.tls_cert.empty();
  // The HTTP listener follows the same rule as the gRPC one.
  for (const std::string* listen : {&o.listen, &o.http_listen}) {
    if (listen->empty() || o.insecure || IsLoopbackListen(*listen)) continue;
    if (!tls) {
      return absl::FailedPreconditionError(StrCat(
          "refusing to serve plaintext on ", *listen,
          ", which is not a loopback address: give --tls-cert and --tls-key "
          "(or --insecure to accept the risk)"));
    }
    if (!authenticator->enabled()) {
      return absl::FailedPreconditionError(StrCat(
          "refusing to serve ", *listen,
          " without authentication, as it is not a loopback address: give "
          "--tokens-file and/or --jwt-issuer with --jwt-key (or --insecure "
          "to accept the risk)"));
    }
  }
  std::unique_ptr<VantageServer> s(new VantageServer());
  s->authenticator_ = std::move(authenticator);
  s->gate_ =
      std::make_unique<auth::Gate>(s->authenticator_.get(), o.reflection);
  storage::OpenStoreOptions so;
  so.data_dir.orphan_grace = std::chrono::milliseconds(o.orphan_grace_ms);
  so.postgres.connect_timeout_ms = o.store_connect_timeout_ms;
  ASSIGN_OR_RETURN(const storage::StoreLocation where,
                   storage::ParseStoreUrl(o.store, o.data_dir));
  // The URL may hold a password: only DescribeStore's masked form is logged.
  spdlog::info("opening store {}", storage::DescribeStore(where));
  ASSIGN_OR_RETURN(storage::DataDir dir,
                   storage::OpenStoreDataDir(o.store, o.data_dir, so));
  s->store_ = std::move(dir.store);
  s->blobs_ = std::move(dir.blobs);
  // Opening refuses a data dir or database it cannot write (with what
  // to do), so a replica that starts can always record what it does.
  spdlog::info(
      "store {} ready (schema v{}){}{}{}", storage::DescribeStore(where),
      storage::StoreSchemaVersion(where.backend),
      dir.created_database ? ", created" : "",
      dir.unclean_previous_stop ? ", checked after an unclean stop" : "",
      dir.other_process_open ? ", shared with another running vantaged" : "");
  if (dir.quarantined_orphans > 0) {
    spdlog::warn("moved {} payload(s) without a scene to {}/quarantine",
                 dir.quarantined_orphans, o.data_dir);
  }
  for (const auto& w : dir.warnings) spdlog::warn("{}", w);

  storage::Store* store = s->store_.get();
  // With push wake-ups (PostgreSQL's LISTEN/NOTIFY) other replicas' new jobs
  // and events arrive at once, so the polls are only a safety net against a
  // missed notification and can be much slower; without (SQLite) they are
  // how this replica learns of them (docs/replicas.md).
  storage::ChangeFeed* feed = store->change_feed();
  const int64_t safety_poll_ms =
      feed != nullptr ? o.poll_ms * kPushSafetyPollFactor : o.poll_ms;
  s->hub_ = std::make_unique<EventHub>(
      std::chrono::milliseconds(safety_poll_ms),
      [store](const std::string& id) {
        auto job = store->GetJob(id);
        return job.ok() ? job->last_event_seq : int64_t{-1};
      },
      feed);
  WorkerPoolOptions wo;
  wo.workers = o.workers;
  wo.lease_ms = o.lease_ms;
  wo.poll_ms = o.poll_ms;
  wo.change_feed = feed;
  wo.idle_poll_ms = safety_poll_ms;
  s->workers_ = std::make_unique<WorkerPool>(s->store_.get(), s->blobs_.get(),
                                             s->hub_.get(), wo);
  s->ingest_ = std::make_unique<IngestExecutor>(o.ingest_threads,
                                                o.ingest_memory_mb << 20);

  ServiceDeps deps;
  deps.store = s->store_.get();
  deps.blobs = s->blobs_.get();
  deps.hub = s->hub_.get();
  deps.workers = s->workers_.get();
  deps.max_upload_bytes = o.max_upload_mb << 20;
  deps.max_attempts = o.max_attempts;
  deps.max_concurrent_uploads = o.max_concurrent_uploads;
  deps.upload_idle_timeout_ms = o.upload_idle_timeout_ms;
  deps.min_free_disk_bytes = o.min_free_disk_mb << 20;
  deps.max_watch_streams = o.max_watch_streams;
  deps.max_watch_streams_per_peer = o.max_watch_streams_per_peer;
  deps.workers_count = wo.workers;
  deps.data_dir = o.data_dir;
  deps.gate = s->gate_.get();
  deps.quotas.uploads = o.quota_uploads;
  deps.quotas.stored_bytes = o.quota_stored_mb << 20;
  deps.quotas.queued_jobs = o.quota_queued_jobs;
  deps.quotas.watch_streams = o.quota_watch_streams;
  s->scene_service_ = std::make_unique<SceneService>(deps, s->ingest_.get());
  s->job_service_ = std::make_unique<JobService>(deps);
  s->mission_service_ =
      std::make_unique<MissionService>(deps, s->ingest_.get());
  s->server_service_ = std::make_unique<ServerService>(deps);

  // Reference health.proto's generated code so the linker keeps it and its
  // descriptors are registered: reflection can then describe the built-in
  // health service (gRPC 1.51 ships none; docs/build.md).
  (void)grpc::health::v1::HealthCheckRequest::descriptor();
  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  grpc::ServerBuilder builder;
  if (!o.reflection) builder.SetOption(std::make_unique<WithoutReflection>());
  builder.AddListeningPort(o.listen, credentials, &s->port_);
  std::vector<
      std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface>>
      interceptors;
  interceptors.push_back(s->gate_->NewInterceptorFactory());
  builder.experimental().SetInterceptorCreators(std::move(interceptors));
  // Chunks are at most 1 MiB (kMaxChunkBytes); allow framing on top so that
  // an oversized chunk gets our RESOURCE_EXHAUSTED with a clear message.
  builder.SetMaxReceiveMessageSize(static_cast<int>(kMaxChunkBytes * 4));
  builder.RegisterService(s->scene_service_.get());
  builder.RegisterService(s->job_service_.get());
  builder.RegisterService(s->mission_service_.get());
  builder.RegisterService(s->server_service_.get());
  s->server_ = builder.BuildAndStart();
  if (!s->server_ || s->port_ == 0) {
    return absl::UnavailableError(StrCat("cannot listen on ", o.listen));
  }
  if (!o.http_listen.empty()) {
    // The gateway calls the services through the in-process channel with
    // the same limits a network client gets (docs/rest.md).
    grpc::ChannelArguments args;
    args.SetMaxReceiveMessageSize(static_cast<int>(kMaxChunkBytes * 4));
    http::GatewayOptions go;
    const http::StaticDirChoice statics = http::ChooseStaticDir(
        o.http_static_dir, http::DefaultStaticDirCandidates());
    go.static_dir = statics.dir;
    s->gateway_ =
        std::make_unique<http::Gateway>(s->server_->InProcessChannel(args), go);
    http::HttpOptions ho;
    ho.listen = o.http_listen;
    ho.tls_cert = o.tls_cert;
    ho.tls_key = o.tls_key;
    ho.tls_client_ca = o.tls_client_ca;
    ho.cors_origin = o.http_cors_origin;
    ho.threads = o.http_threads;
    ho.limits.max_upload_bytes = static_cast<uint64_t>(o.max_upload_mb) << 20;
    ho.limits.idle_timeout_ms = o.upload_idle_timeout_ms;
    ho.limits.header_timeout_ms = o.http_header_timeout_ms;
    ho.limits.write_timeout_ms = o.http_write_timeout_ms;
    auto http = http::HttpServer::Start(ho, s->gateway_.get());
    if (!http.ok()) return http.status();
    s->http_ = std::move(*http);
    spdlog::info("REST / OGC API - Processes on {} (port {}){}, {}",
                 o.http_listen, s->http_->port(), tls ? ", TLS" : "",
                 statics.dir.empty()
                     ? StrCat("no dashboard (", statics.source, ")")
                     : StrCat("dashboard from ", statics.dir, " (",
                              statics.source, ")"));
  }
  s->workers_->Start();
  auto* health = s->server_->GetHealthCheckService();
  health->SetServingStatus(true);
  for (const char* name : kServiceNames) health->SetServingStatus(name, true);
  spdlog::info(
      "vantaged {} listening on port {} with {} worker(s); {}, {}{}; {}",
      VersionString(), s->port_, wo.workers,
      tls ? (o.tls_client_ca.empty() ? "TLS" : "mutual TLS") : "plaintext",
      s->authenticator_->enabled() ? "bearer tokens required"
                                   : "authentication off",
      o.reflection ? ", reflection on" : "",
      feed != nullptr ? StrCat("push wake-ups from the store, safety poll ",
                               safety_poll_ms, " ms")
                      : StrCat("polling the store every ", o.poll_ms, " ms"));
  return s;
}

void VantageServer::Shutdown(int64_t grace_ms) {
  if (shut_down_) return;
  shut_down_ = true;
  spdlog::info("shutting down");
  if (server_) server_->GetHealthCheckService()->SetServingStatus(false);
  // Workers first: running jobs go back to the queue (their watchers see
  // the QUEUED event) while the API still answers.
  if (workers_) workers_->Stop();
  // No new HTTP connections; open ones end with their gRPC calls.
  if (http_) http_->StopAccepting();
  if (server_) {
    server_->Shutdown(std::chrono::system_clock::now() +
                      std::chrono::milliseconds(grace_ms));
    server_->Wait();
  }
  if (http_) {
    // The server cancelled every call: their callbacks post to the
    // connections, so the io threads run until the gateway is drained.
    http_->Join([this] { return gateway_->Drained(); }, 5000);
    http_.reset();
  }
  // After Wait: every upload RPC has finished, so no validation is pending.
  ingest_.reset();
  hub_.reset();
  store_.reset();
  spdlog::info("stopped cleanly");
}

int VantageServer::http_port() const { return http_ ? http_->port() : 0; }

VantageServer::~VantageServer() { Shutdown(0); }

}  // namespace vantage::server
