#pragma once

#include "server/service_deps.h"
#include "vantage/v1/server.grpc.pb.h"

namespace vantage::server {

// GetServerInfo: version, build, job types and limits of this replica.
class ServerService final : public v1::ServerService::CallbackService {
 public:
  explicit ServerService(ServiceDeps deps) : deps_(std::move(deps)) {}

  grpc::ServerUnaryReactor* GetServerInfo(
      grpc::CallbackServerContext* context,
      const v1::GetServerInfoRequest* request,
      v1::ServerInfo* response) override;

 private:
  ServiceDeps deps_;
};

}  // namespace vantage::server
