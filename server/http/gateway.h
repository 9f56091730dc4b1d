#pragma once

// The REST / OGC API - Processes face of vantaged (docs/rest.md): every
// route calls the vantage.v1 gRPC services through the server's in-process
// channel, so REST and gRPC share one implementation of auth (the caller's
// `Authorization: Bearer` header goes on as metadata), roles, quotas,
// limits, validation and audit, and cannot disagree. JSON comes from the
// protobuf messages through protobuf's JSON mapping.
//
// Nothing blocks an io thread: unary calls use the callback API, WatchJob is
// a ClientReadReactor feeding Server-Sent Events, UploadScene a
// ClientWriteReactor fed piece by piece from the HTTP body (read the next
// piece only when the previous one is written: the body never sits in
// memory whole), mission and artifact downloads a ClientReadReactor each.
//
// Thread safe; must outlive the HttpServer it serves and every call it
// started (Drained()).

#include <grpcpp/grpcpp.h>

#include <atomic>
#include <memory>
#include <string>

#include "server/http/http_server.h"
#include "vantage/v1/job.grpc.pb.h"
#include "vantage/v1/mission.grpc.pb.h"
#include "vantage/v1/scene.grpc.pb.h"
#include "vantage/v1/server.grpc.pb.h"

namespace vantage::server::http {

struct GatewayOptions {
  // The dashboard's built files (index.html, assets/...); empty: none.
  std::string static_dir;
  // Largest chunk sent per UploadScene message, bytes.
  size_t upload_chunk_bytes = 256 << 10;
  // Server-Sent Events keep-alive comment interval.
  int64_t sse_keepalive_ms = 15'000;
  // Deadline of the unary gRPC calls a request makes.
  int64_t call_timeout_ms = 120'000;
};

class Gateway final : public Handler {
 public:
  Gateway(std::shared_ptr<grpc::Channel> channel, GatewayOptions options);

  bool StreamsBody(const RequestHeader& header) const override;
  void Handle(std::shared_ptr<Exchange> exchange) override;

  // No gRPC call in flight (nothing will post to a connection).
  bool Drained() const { return inflight_.load() == 0; }

  struct Ctx;
  // Calls in flight (incremented per call, decremented after its last
  // callback ran).
  std::atomic<int64_t>& inflight() { return inflight_; }

 private:
  friend struct Ctx;
  std::shared_ptr<grpc::Channel> channel_;
  GatewayOptions options_;
  std::unique_ptr<v1::JobService::Stub> jobs_;
  std::unique_ptr<v1::SceneService::Stub> scenes_;
  std::unique_ptr<v1::MissionService::Stub> missions_;
  std::unique_ptr<v1::ServerService::Stub> server_;
  std::atomic<int64_t> inflight_{0};
};

// The OGC status of a job state: accepted, running, successful, failed,
// dismissed ("" for UNSPECIFIED).
std::string OgcStatus(v1::JobState state);

// statusInfo.progress: the job's Progress.overall (the server's, over the
// job type's stages) as 0-100, 100 only once SUCCEEDED.
int OverallProgress(const v1::Job& job);

// The HTTP status for a gRPC status code (docs/rest.md's table).
unsigned HttpStatusOf(grpc::StatusCode code);

}  // namespace vantage::server::http
