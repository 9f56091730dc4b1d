#pragma once

#include "server/service_deps.h"
#include "vantage/v1/mission.grpc.pb.h"

namespace vantage::server {

class MissionService final : public v1::MissionService::CallbackService {
 public:
  explicit MissionService(ServiceDeps deps) : deps_(std::move(deps)) {}

  grpc::ServerUnaryReactor* GetMission(grpc::CallbackServerContext* context,
                                       const v1::GetMissionRequest* request,
                                       v1::Mission* response) override;
  grpc::ServerWriteReactor<v1::ExportMissionChunk>* ExportMission(
      grpc::CallbackServerContext* context,
      const v1::ExportMissionRequest* request) override;

 private:
  ServiceDeps deps_;
};

}  // namespace vantage::server
