#pragma once

#include "server/service_deps.h"
#include "vantage/v1/scene.grpc.pb.h"

namespace vantage::server {

class SceneService final : public v1::SceneService::CallbackService {
 public:
  explicit SceneService(ServiceDeps deps) : deps_(std::move(deps)) {}

  grpc::ServerReadReactor<v1::UploadSceneRequest>* UploadScene(
      grpc::CallbackServerContext* context, v1::Scene* response) override;
  grpc::ServerUnaryReactor* GetScene(grpc::CallbackServerContext* context,
                                     const v1::GetSceneRequest* request,
                                     v1::Scene* response) override;
  grpc::ServerUnaryReactor* ListScenes(grpc::CallbackServerContext* context,
                                       const v1::ListScenesRequest* request,
                                       v1::ListScenesResponse* response) override;
  grpc::ServerUnaryReactor* DeleteScene(grpc::CallbackServerContext* context,
                                        const v1::DeleteSceneRequest* request,
                                        v1::DeleteSceneResponse* response) override;

 private:
  ServiceDeps deps_;
};

}  // namespace vantage::server
