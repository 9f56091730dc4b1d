#include "server/server.h"

#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/health_check_service_interface.h>
#include <spdlog/spdlog.h>

#include <filesystem>

#include "core/common/status_macros.h"
#include "core/common/strings.h"
#include "grpc/health/v1/health.pb.h"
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

}  // namespace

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
  if (o.ingest_memory_mb < 64)
    return absl::InvalidArgumentError("--ingest-memory-mb must be >= 64");
  if (o.max_watch_streams < 1 || o.max_watch_streams_per_peer < 1) {
    return absl::InvalidArgumentError("watch stream limits must be >= 1");
  }
  std::unique_ptr<VantageServer> s(new VantageServer());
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
  s->scene_service_ = std::make_unique<SceneService>(deps, s->ingest_.get());
  s->job_service_ = std::make_unique<JobService>(deps);
  s->mission_service_ = std::make_unique<MissionService>(deps);
  s->server_service_ = std::make_unique<ServerService>(deps);

  // Reference health.proto's generated code so the linker keeps it and its
  // descriptors are registered: reflection can then describe the built-in
  // health service (gRPC 1.51 ships none; docs/build.md).
  (void)grpc::health::v1::HealthCheckRequest::descriptor();
  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  grpc::ServerBuilder builder;
  builder.AddListeningPort(o.listen, grpc::InsecureServerCredentials(),
                           &s->port_);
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
  s->workers_->Start();
  auto* health = s->server_->GetHealthCheckService();
  health->SetServingStatus(true);
  for (const char* name : kServiceNames) health->SetServingStatus(name, true);
  spdlog::info("vantaged {} listening on port {} with {} worker(s); {}",
               VersionString(), s->port_, wo.workers,
               feed != nullptr
                   ? StrCat("push wake-ups from the store, safety poll ",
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
  if (server_) {
    server_->Shutdown(std::chrono::system_clock::now() +
                      std::chrono::milliseconds(grace_ms));
    server_->Wait();
  }
  // After Wait: every upload RPC has finished, so no validation is pending.
  ingest_.reset();
  hub_.reset();
  store_.reset();
  spdlog::info("stopped cleanly");
}

VantageServer::~VantageServer() { Shutdown(0); }

}  // namespace vantage::server
