#pragma once

#include "server/service_deps.h"
#include "vantage/v1/job.grpc.pb.h"

namespace vantage::server {

class JobService final : public v1::JobService::CallbackService {
 public:
  explicit JobService(ServiceDeps deps) : deps_(std::move(deps)) {}

  grpc::ServerUnaryReactor* SubmitJob(grpc::CallbackServerContext* context,
                                      const v1::SubmitJobRequest* request,
                                      v1::SubmitJobResponse* response) override;
  grpc::ServerUnaryReactor* GetJob(grpc::CallbackServerContext* context,
                                   const v1::GetJobRequest* request, v1::Job* response) override;
  grpc::ServerUnaryReactor* ListJobs(grpc::CallbackServerContext* context,
                                     const v1::ListJobsRequest* request,
                                     v1::ListJobsResponse* response) override;
  grpc::ServerUnaryReactor* CancelJob(grpc::CallbackServerContext* context,
                                      const v1::CancelJobRequest* request,
                                      v1::Job* response) override;
  grpc::ServerWriteReactor<v1::JobEvent>* WatchJob(grpc::CallbackServerContext* context,
                                                   const v1::WatchJobRequest* request) override;
  grpc::ServerWriteReactor<v1::ArtifactChunk>* GetJobArtifact(grpc::CallbackServerContext* context,
                                                             const v1::GetJobArtifactRequest* request) override;

 private:
  absl::Status Submit(const v1::SubmitJobRequest& request, v1::SubmitJobResponse* response);
  ServiceDeps deps_;
};

}  // namespace vantage::server
