#pragma once

#include <grpcpp/grpcpp.h>

#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "absl/status/statusor.h"
#include "server/auth/gate.h"
#include "server/event_hub.h"
#include "server/worker_pool.h"
#include "storage/blob_store.h"
#include "storage/data_dir.h"
#include "storage/store.h"

namespace vantage::server {

class SceneService;
class JobService;
class MissionService;
class ServerService;
class IngestExecutor;
namespace http {
class Gateway;
class HttpServer;
}  // namespace http

// Every vantaged setting with its default: the one place those defaults are
// written (main.cc shows them with capture_default_str; ServiceDeps gets
// them from here).
struct ServerOptions {
  std::string listen = "127.0.0.1:50051";  // host:port; port 0 picks one
  std::string data_dir = "./vantage-data";
  // The store (storage/open_store.h): empty = SQLite in data_dir;
  // sqlite:PATH, a path, or postgresql://... May hold a password: never log
  // it (storage::DescribeStore masks it).
  std::string store;
  // How long a start waits for an unreachable PostgreSQL.
  int64_t store_connect_timeout_ms = 30000;
  int workers = 2;
  int64_t max_upload_mb = 1024;
  int64_t lease_ms = 30000;
  int max_attempts = 3;
  // How often the store is polled for other replicas' jobs and events and
  // for expired leases (with push wake-ups the first two only as a safety
  // net, kPushSafetyPollFactor times slower: server.cc).
  int64_t poll_ms = 500;
  // Uploads: at once, idle deadline, disk space kept free, and the threads
  // and memory budget of payload validation.
  int max_concurrent_uploads = 16;
  int64_t upload_idle_timeout_ms = 60'000;
  int64_t min_free_disk_mb = 256;
  int ingest_threads = 2;
  int64_t ingest_memory_mb = 4096;
  // WatchJob streams in total and per client host.
  int max_watch_streams = 2000;
  int max_watch_streams_per_peer = 1000;
  // Orphan payloads (no scene row) younger than this are left alone.
  int64_t orphan_grace_ms = storage::DataDirOptions().orphan_grace.count();

  // Security (docs/security.md). TLS: PEM files; with a client CA every
  // client must present a certificate it signed (mTLS).
  std::string tls_cert;
  std::string tls_key;
  std::string tls_client_ca;
  // Bearer tokens: the static tokens file and/or JWTs. Neither: auth off.
  std::string tokens_file;
  std::string jwt_issuer;
  std::string jwt_key_file;  // PEM public key (RS256/ES256) or HS256 secret
  std::string jwt_audience;
  int64_t jwt_leeway_s = 30;
  // The role of a caller known only by its mTLS certificate's subject CN;
  // empty: such a caller must send a token too.
  std::string tls_client_role;
  // Plaintext or auth off beyond loopback only with this set.
  bool insecure = false;
  // grpc.reflection.v1alpha (needs viewer when auth is on).
  bool reflection = false;
  // Per-principal quotas; 0: unlimited.
  int quota_uploads = 8;
  int64_t quota_stored_mb = 0;
  int quota_queued_jobs = 0;  // 0 by default: checking lists the queue
  int quota_watch_streams = 1000;

  // REST / OGC API - Processes (docs/rest.md): HTTP on this host:port
  // (empty: off), with the TLS files and loopback rule of the gRPC listen
  // address; CORS origins ("*" or a comma-separated list; empty: none);
  // the dashboard's built files served at / (nullopt: the installed or
  // build-tree dashboard if there is one, server/http/static_dir.h; empty:
  // none); io threads.
  std::string http_listen;
  std::string http_cors_origin;
  std::optional<std::string> http_static_dir;
  int http_threads = 2;
  // A request header must arrive whole within this (slowloris).
  int64_t http_header_timeout_ms = 10'000;
  // A client that takes longer than this for one piece of a response (a
  // whole reply, one chunk of a stream) is dropped: one that never reads.
  int64_t http_write_timeout_ms = 30'000;
};

// True for 127.0.0.0/8, [::1], localhost and unix: addresses (what may be
// served in plaintext or without auth without --insecure).
bool IsLoopbackListen(std::string_view listen);

// vantaged: opens the store in the data dir (refusing a bad database),
// serves the v1 API with health and reflection, and runs the workers.
class VantageServer {
 public:
  // FailedPrecondition / DataLoss for an unusable data dir or database;
  // Unavailable if the address cannot be bound.
  static absl::StatusOr<std::unique_ptr<VantageServer>> Start(
      const ServerOptions& options);
  ~VantageServer();

  int port() const { return port_; }
  // The HTTP listener's port; 0 when --http-listen is off.
  int http_port() const;
  // Re-reads the tokens file if it changed (SIGHUP).
  void ReloadCredentials();
  // Graceful: health NOT_SERVING, stop accepting, give in-flight calls
  // `grace_ms`, re-queue running jobs, close the store.
  void Shutdown(int64_t grace_ms);

 private:
  VantageServer() = default;

  std::unique_ptr<auth::Authenticator> authenticator_;
  std::unique_ptr<auth::Gate> gate_;
  std::unique_ptr<storage::Store> store_;
  std::unique_ptr<storage::BlobStore> blobs_;
  // Outlives server_: pending validations finish their RPCs during Wait().
  std::unique_ptr<IngestExecutor> ingest_;
  std::unique_ptr<EventHub> hub_;
  std::unique_ptr<WorkerPool> workers_;
  std::unique_ptr<SceneService> scene_service_;
  std::unique_ptr<JobService> job_service_;
  std::unique_ptr<MissionService> mission_service_;
  std::unique_ptr<ServerService> server_service_;
  std::unique_ptr<grpc::Server> server_;
  // After server_: the gateway calls it through its in-process channel.
  std::unique_ptr<http::Gateway> gateway_;
  std::unique_ptr<http::HttpServer> http_;
  int port_ = 0;
  bool shut_down_ = false;
};

}  // namespace vantage::server
