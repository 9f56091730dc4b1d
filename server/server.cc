#include "server/server.h"

#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/health_check_service_interface.h>

#include <filesystem>
#include <set>

#include <spdlog/spdlog.h>

#include "core/common/status_macros.h"
#include "grpc/health/v1/health.pb.h"
#include "core/common/strings.h"
#include "server/job_service.h"
#include "server/mission_service.h"
#include "server/pipelines/repair_job.h"
#include "server/pipelines/route_job.h"
#include "server/scene_service.h"
#include "storage/sqlite/sqlite_store.h"

namespace vantage::server {

namespace {

const char* const kServiceNames[] = {"vantage.v1.SceneService", "vantage.v1.JobService",
                                     "vantage.v1.MissionService"};

// Removes blobs that no scene row references (an upload interrupted between
// publishing its file and inserting its row).
void RemoveOrphanBlobs(storage::Store& store, storage::BlobStore& blobs) {
  auto referenced = store.ListSceneBlobIds();
  auto present = blobs.List();
  if (!referenced.ok() || !present.ok()) return;
  const std::set<std::string> keep(referenced->begin(), referenced->end());
  for (const auto& id : *present) {
    if (!keep.contains(id)) {
      spdlog::info("removing orphan blob {}", id);
      blobs.Remove(id).IgnoreError();
    }
  }
}

}  // namespace

absl::StatusOr<std::unique_ptr<VantageServer>> VantageServer::Start(const ServerOptions& o) {
  if (o.workers < 0 || o.workers > 256) return absl::InvalidArgumentError("--workers must be in 0..256");
  if (o.max_upload_mb < 1) return absl::InvalidArgumentError("--max-upload-mb must be >= 1");
  if (o.lease_ms < 300) return absl::InvalidArgumentError("lease must be at least 0.3 s");
  std::error_code ec;
  std::filesystem::create_directories(o.data_dir, ec);
  if (ec) {
    return absl::FailedPreconditionError(
        StrCat("cannot create data dir ", o.data_dir, ": ", ec.message()));
  }
  std::unique_ptr<VantageServer> s(new VantageServer());
  const std::string db_path = o.data_dir + "/vantage.db";
  ASSIGN_OR_RETURN(s->store_, storage::OpenSqliteStore(db_path));
  ASSIGN_OR_RETURN(s->blobs_, storage::BlobStore::Open(o.data_dir));
  RemoveOrphanBlobs(*s->store_, *s->blobs_);
  spdlog::info("store {} ready (schema v{})", db_path, storage::SqliteSchemaVersion());

  s->hub_ = std::make_unique<EventHub>(std::chrono::milliseconds(o.poll_ms));
  PipelineRegistry pipelines;
  pipelines["route"] = RunRouteJob;
  pipelines["repair"] = RunRepairJob;
  WorkerPoolOptions wo;
  wo.workers = o.workers;
  wo.lease_ms = o.lease_ms;
  wo.poll_ms = o.poll_ms;
  s->workers_ = std::make_unique<WorkerPool>(s->store_.get(), s->blobs_.get(), s->hub_.get(),
                                             std::move(pipelines), wo);

  ServiceDeps deps;
  deps.store = s->store_.get();
  deps.blobs = s->blobs_.get();
  deps.hub = s->hub_.get();
  deps.workers = s->workers_.get();
  deps.max_upload_bytes = o.max_upload_mb << 20;
  deps.max_attempts = o.max_attempts;
  s->scene_service_ = std::make_unique<SceneService>(deps);
  s->job_service_ = std::make_unique<JobService>(deps);
  s->mission_service_ = std::make_unique<MissionService>(deps);

  // Reference health.proto's generated code so the linker keeps it and its
  // descriptors are registered: reflection can then describe the built-in
  // health service (gRPC 1.51 ships none; docs/build.md).
  (void)grpc::health::v1::HealthCheckRequest::descriptor();
  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  grpc::ServerBuilder builder;
  builder.AddListeningPort(o.listen, grpc::InsecureServerCredentials(), &s->port_);
  // Chunks are at most 1 MiB (kMaxChunkBytes); allow framing on top so that
  // an oversized chunk gets our RESOURCE_EXHAUSTED with a clear message.
  builder.SetMaxReceiveMessageSize(static_cast<int>(kMaxChunkBytes * 4));
  builder.RegisterService(s->scene_service_.get());
  builder.RegisterService(s->job_service_.get());
  builder.RegisterService(s->mission_service_.get());
  s->server_ = builder.BuildAndStart();
  if (!s->server_ || s->port_ == 0) {
    return absl::UnavailableError(StrCat("cannot listen on ", o.listen));
  }
  s->workers_->Start();
  auto* health = s->server_->GetHealthCheckService();
  health->SetServingStatus(true);
  for (const char* name : kServiceNames) health->SetServingStatus(name, true);
  spdlog::info("vantaged listening on port {} with {} worker(s)", s->port_, o.workers);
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
    server_->Shutdown(std::chrono::system_clock::now() + std::chrono::milliseconds(grace_ms));
    server_->Wait();
  }
  hub_.reset();
  store_.reset();
  spdlog::info("stopped cleanly");
}

VantageServer::~VantageServer() { Shutdown(0); }

}  // namespace vantage::server
