#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <set>
#include <thread>

#include "server/ingest_executor.h"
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

  // Uploads in progress (for limits and tests).
  size_t active_uploads() const;

 private:
  friend class UploadReactor;
  // False (and nothing registered) when the concurrent-upload cap is hit.
  bool Register(UploadReactor* r);
  void Unregister(UploadReactor* r);
  // Gives back an upload slot (when the upload answered; before OnDone).
  void ReleaseSlot();
  void Watchdog();

  ServiceDeps deps_;
  IngestExecutor* ingest_;
  mutable std::mutex mu_;
  std::set<UploadReactor*> uploads_;  // for the watchdog, until OnDone
  std::atomic<int> slots_{0};         // uploads that have not answered yet
  std::condition_variable stop_cv_;
  bool stop_ = false;
  std::thread watchdog_;
};

}  // namespace vantage::server
