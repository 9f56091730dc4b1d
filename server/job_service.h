#pragma once

#include <map>
#include <mutex>
#include <string>
#include <utility>

#include "server/service_deps.h"
#include "server/watch_fanout.h"
#include "vantage/v1/job.grpc.pb.h"

namespace vantage::server {

// Caps WatchJob streams in total, per client host and per principal (0:
// no per-principal cap). A Slot is held by a stream for its lifetime
// (RAII); a refused slot carries the RESOURCE_EXHAUSTED status. Thread-safe.
class WatchLimiter {
 public:
  WatchLimiter(int max_total, int max_per_peer, int max_per_principal = 0)
      : max_total_(max_total),
        max_per_peer_(max_per_peer),
        max_per_principal_(max_per_principal) {}

  class Slot {
   public:
    Slot() = default;
    explicit Slot(absl::Status refused) : status_(std::move(refused)) {}
    Slot(WatchLimiter* owner, std::string peer, std::string principal)
        : owner_(owner),
          peer_(std::move(peer)),
          principal_(std::move(principal)) {}
    Slot(Slot&& o) noexcept
        : owner_(std::exchange(o.owner_, nullptr)),
          peer_(std::move(o.peer_)),
          principal_(std::move(o.principal_)),
          status_(o.status_) {}
    Slot& operator=(Slot&& o) noexcept {
      if (this != &o) {
        Reset();
        owner_ = std::exchange(o.owner_, nullptr);
        peer_ = std::move(o.peer_);
        principal_ = std::move(o.principal_);
        status_ = o.status_;
      }
      return *this;
    }
    ~Slot() { Reset(); }
    bool ok() const { return status_.ok(); }
    const absl::Status& status() const { return status_; }

   private:
    void Reset() {
      if (owner_ != nullptr) owner_->Release(peer_, principal_);
      owner_ = nullptr;
    }
    WatchLimiter* owner_ = nullptr;
    std::string peer_;
    std::string principal_;
    absl::Status status_;
  };

  Slot Acquire(const std::string& peer, const std::string& principal = "");
  int max_total() const { return max_total_; }
  int max_per_peer() const { return max_per_peer_; }

 private:
  void Release(const std::string& peer, const std::string& principal);
  std::mutex mu_;
  int total_ = 0;
  std::map<std::string, int> per_peer_;
  std::map<std::string, int> per_principal_;
  const int max_total_;
  const int max_per_peer_;
  const int max_per_principal_;
};

class JobService final : public v1::JobService::CallbackService {
 public:
  explicit JobService(ServiceDeps deps)
      : deps_(std::move(deps)),
        watch_limiter_(deps_.max_watch_streams,
                       deps_.max_watch_streams_per_peer,
                       deps_.quotas.watch_streams),
        watch_fanout_(deps_.store, deps_.hub) {}

  grpc::ServerUnaryReactor* SubmitJob(grpc::CallbackServerContext* context,
                                      const v1::SubmitJobRequest* request,
                                      v1::SubmitJobResponse* response) override;
  grpc::ServerUnaryReactor* GetJob(grpc::CallbackServerContext* context,
                                   const v1::GetJobRequest* request,
                                   v1::Job* response) override;
  grpc::ServerUnaryReactor* ListJobs(grpc::CallbackServerContext* context,
                                     const v1::ListJobsRequest* request,
                                     v1::ListJobsResponse* response) override;
  grpc::ServerUnaryReactor* CancelJob(grpc::CallbackServerContext* context,
                                      const v1::CancelJobRequest* request,
                                      v1::Job* response) override;
  grpc::ServerUnaryReactor* DeleteJob(grpc::CallbackServerContext* context,
                                      const v1::DeleteJobRequest* request,
                                      v1::DeleteJobResponse* response) override;
  grpc::ServerUnaryReactor* DescribeJobTypes(
      grpc::CallbackServerContext* context,
      const v1::DescribeJobTypesRequest* request,
      v1::DescribeJobTypesResponse* response) override;
  grpc::ServerWriteReactor<v1::JobEvent>* WatchJob(
      grpc::CallbackServerContext* context,
      const v1::WatchJobRequest* request) override;
  grpc::ServerWriteReactor<v1::ArtifactChunk>* GetJobArtifact(
      grpc::CallbackServerContext* context,
      const v1::GetJobArtifactRequest* request) override;

 private:
  absl::Status Submit(const v1::SubmitJobRequest& request,
                      const std::string& principal,
                      v1::SubmitJobResponse* response);
  // RESOURCE_EXHAUSTED when `principal` has --quota-queued-jobs jobs
  // QUEUED.
  absl::Status CheckQueuedQuota(const std::string& principal);
  ServiceDeps deps_;
  WatchLimiter watch_limiter_;
  // WatchJob streams share one store read per job and wake-up.
  WatchFanout watch_fanout_;
};

}  // namespace vantage::server
