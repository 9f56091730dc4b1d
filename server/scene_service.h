#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <map>
#include <mutex>
#include <set>
#include <string>
#include <thread>

#include "server/ingest_executor.h"
#include "server/scene_footprints.h"
#include "server/service_deps.h"
#include "vantage/v1/scene.grpc.pb.h"

namespace vantage::server {

class UploadReactor;

class SceneService final : public v1::SceneService::CallbackService {
 public:
  // `ingest` runs payload validation; it must outlive the gRPC server.
  SceneService(ServiceDeps deps, IngestExecutor* ingest);
  ~SceneService() override;  // stops the idle-upload watchdog

  grpc::ServerReadReactor<v1::UploadSceneRequest>* UploadScene(
      grpc::CallbackServerContext* context, v1::Scene* response) override;
  grpc::ServerUnaryReactor* GetScene(grpc::CallbackServerContext* context,
                                     const v1::GetSceneRequest* request,
                                     v1::Scene* response) override;
  grpc::ServerUnaryReactor* ListScenes(
      grpc::CallbackServerContext* context,
      const v1::ListScenesRequest* request,
      v1::ListScenesResponse* response) override;
  grpc::ServerUnaryReactor* DeleteScene(
      grpc::CallbackServerContext* context,
      const v1::DeleteSceneRequest* request,
      v1::DeleteSceneResponse* response) override;
  grpc::ServerUnaryReactor* GetSceneFootprints(
      grpc::CallbackServerContext* context,
      const v1::GetSceneFootprintsRequest* request,
      v1::GetSceneFootprintsResponse* response) override;

  // Uploads in progress (for limits and tests).
  size_t active_uploads() const;

 private:
  friend class UploadReactor;
  // OK and registered, or RESOURCE_EXHAUSTED (nothing registered) when the
  // server's or `principal`'s concurrent-upload cap is hit.
  absl::Status Register(UploadReactor* r, const std::string& principal);
  void Unregister(UploadReactor* r);
  // Gives back an upload slot (when the upload answered; before OnDone).
  void ReleaseSlot(const std::string& principal);
  // Bytes of the scenes `principal` uploaded (recorded in their stats).
  absl::StatusOr<int64_t> StoredBytesOf(const std::string& principal) const;
  void Watchdog();

  ServiceDeps deps_;
  IngestExecutor* ingest_;
  FootprintCache footprints_;
  mutable std::mutex mu_;
  std::set<UploadReactor*> uploads_;  // for the watchdog, until OnDone
  std::atomic<int> slots_{0};         // uploads that have not answered yet
  // Uploads per principal; slots_mu_ is taken last (after mu_ or an
  // upload's mutex) and nothing is locked under it.
  std::mutex slots_mu_;
  std::map<std::string, int> slots_per_principal_;
  std::condition_variable stop_cv_;
  bool stop_ = false;
  std::thread watchdog_;
};

}  // namespace vantage::server
