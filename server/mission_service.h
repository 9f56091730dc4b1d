#pragma once

#include "server/service_deps.h"
#include "vantage/v1/mission.grpc.pb.h"

namespace vantage::server {

class IngestExecutor;

class MissionService final : public v1::MissionService::CallbackService {
 public:
  // `executor` runs GetMissionPreview (it reads whole scene payloads) off
  // the callback threads under its memory budget; null: inline (tests).
  // Not owned; must outlive the service.
  explicit MissionService(ServiceDeps deps, IngestExecutor* executor = nullptr)
      : deps_(std::move(deps)), executor_(executor) {}

  grpc::ServerUnaryReactor* GetMission(grpc::CallbackServerContext* context,
                                       const v1::GetMissionRequest* request,
                                       v1::Mission* response) override;
  grpc::ServerWriteReactor<v1::ExportMissionChunk>* ExportMission(
      grpc::CallbackServerContext* context,
      const v1::ExportMissionRequest* request) override;
  grpc::ServerUnaryReactor* GetMissionPreview(
      grpc::CallbackServerContext* context,
      const v1::GetMissionPreviewRequest* request,
      v1::MissionPreview* response) override;

 private:
  ServiceDeps deps_;
  IngestExecutor* executor_;
};

}  // namespace vantage::server
