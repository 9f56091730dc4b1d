#include "server/server_service.h"

#include "server/pipelines/registry.h"
#include "server/reactors.h"
#include "server/version.h"

namespace vantage::server {

grpc::ServerUnaryReactor* ServerService::GetServerInfo(
    grpc::CallbackServerContext* ctx, const v1::GetServerInfoRequest*,
    v1::ServerInfo* resp) {
  if (auto who = deps_.gate->Authorize(ctx); !who.ok()) {
    return FinishUnary(ctx, who.status());
  }
  resp->set_version(VersionString());
  resp->set_build(BuildString());
  resp->set_api_version("vantage.v1");
  for (const JobKind& k : JobKinds()) resp->add_job_types(k.type);
  auto* l = resp->mutable_limits();
  l->set_max_upload_bytes(deps_.max_upload_bytes);
  l->set_max_chunk_bytes(kMaxChunkBytes);
  l->set_max_concurrent_uploads(deps_.max_concurrent_uploads);
  l->set_upload_idle_timeout_s(
      static_cast<double>(deps_.upload_idle_timeout_ms) / 1000.0);
  l->set_max_watch_streams(deps_.max_watch_streams);
  l->set_max_watch_streams_per_peer(deps_.max_watch_streams_per_peer);
  l->set_max_attempts(deps_.max_attempts);
  l->set_max_response_bytes(kMaxResponseBytes);
  resp->set_workers(deps_.workers_count);
  return FinishUnary(ctx, absl::OkStatus());
}

}  // namespace vantage::server
