#include "server/job_service.h"

#include <fmt/ranges.h>

#include <deque>
#include <mutex>

#include <spdlog/spdlog.h>

#include "core/common/status_macros.h"
#include "core/common/strings.h"
#include "server/convert.h"
#include "server/reactors.h"
#include "server/pipelines/repair_job.h"
#include "server/pipelines/route_job.h"

namespace vantage::server {

namespace {


constexpr size_t kMaxIdempotencyKey = 128;
constexpr int kWatchBatch = 64;

// Streams a job's events: replays from the store, then follows new ones as
// the hub signals them. State lives in a shared Core so that a hub callback
// racing with the end of the stream never touches a deleted reactor.
class WatchReactor final : public grpc::ServerWriteReactor<v1::JobEvent> {
 public:
  WatchReactor(const ServiceDeps& deps, std::string job_id, int64_t after_seq)
      : core_(std::make_shared<Core>(deps, std::move(job_id), after_seq, this)) {
    auto job = deps.store->GetJob(core_->job_id);
    if (!job.ok()) {
      std::lock_guard<std::recursive_mutex> lock(core_->mu);
      core_->finished = true;
      Finish(ToGrpc(job.status()));
      return;
    }
    std::weak_ptr<Core> weak = core_;
    token_ = deps.hub->Subscribe(core_->job_id, [weak] {
      if (auto c = weak.lock()) c->Pump();
    });
    subscribed_ = true;
    core_->Pump();
  }

  void OnWriteDone(bool ok) override {
    std::lock_guard<std::recursive_mutex> lock(core_->mu);
    core_->writing = false;
    if (!ok) {  // client went away
      if (!core_->finished) {
        core_->finished = true;
        Finish(grpc::Status(grpc::StatusCode::CANCELLED, "stream closed"));
      }
      return;
    }
    core_->last_seq = core_->pending.front().seq();
    core_->pending.pop_front();
    core_->Pump();
  }

  void OnCancel() override {
    std::lock_guard<std::recursive_mutex> lock(core_->mu);
    core_->cancelled = true;
    if (!core_->finished && !core_->writing) {
      core_->finished = true;
      Finish(grpc::Status(grpc::StatusCode::CANCELLED, "cancelled by client"));
    }
  }

  void OnDone() override {
    if (subscribed_) core_->deps.hub->Unsubscribe(token_);
    {
      std::lock_guard<std::recursive_mutex> lock(core_->mu);
      core_->reactor = nullptr;
    }
    delete this;
  }

 private:
  struct Core {
    Core(const ServiceDeps& d, std::string id, int64_t after, WatchReactor* r)
        : deps(d), job_id(std::move(id)), last_seq(after), reactor(r) {}

    // Writes the next event if none is in flight; finishes after the
    // job's last event. Called from gRPC and hub threads.
    void Pump() {
      std::lock_guard<std::recursive_mutex> lock(mu);
      if (reactor == nullptr || finished || writing) return;
      if (cancelled) {
        finished = true;
        reactor->Finish(grpc::Status(grpc::StatusCode::CANCELLED, "cancelled by client"));
        return;
      }
      if (pending.empty()) {
        // Read the job first: if it is terminal now, every event it will
        // ever have is already in the store and the read below sees it.
        auto job = deps.store->GetJob(job_id);
        auto events = deps.store->ListEvents(job_id, last_seq, kWatchBatch);
        if (!job.ok() || !events.ok()) {
          finished = true;
          reactor->Finish(ToGrpc(job.ok() ? events.status() : job.status()));
          return;
        }
        for (const auto& e : *events) {
          v1::JobEvent ev;
          if (absl::Status s = ToProto(e, &ev); !s.ok()) {
            spdlog::error("[job {}] event {}: {}", job_id, e.seq, s);
            continue;
          }
          pending.push_back(std::move(ev));
        }
        if (pending.empty()) {
          if (storage::IsTerminal(job->state) && job->last_event_seq <= last_seq) {
            finished = true;
            reactor->Finish(grpc::Status::OK);
          }
          return;  // wait for the hub
        }
      }
      writing = true;
      reactor->StartWrite(&pending.front());
    }

    const ServiceDeps& deps;
    const std::string job_id;
    std::recursive_mutex mu;
    int64_t last_seq;
    std::deque<v1::JobEvent> pending;
    bool writing = false;
    bool finished = false;
    bool cancelled = false;
    WatchReactor* reactor;
  };

  std::shared_ptr<Core> core_;
  uint64_t token_ = 0;
  bool subscribed_ = false;
};


}  // namespace

grpc::ServerWriteReactor<v1::ArtifactChunk>* JobService::GetJobArtifact(grpc::CallbackServerContext*,
                                                                       const v1::GetJobArtifactRequest* req) {
  absl::StatusOr<std::string> data;
  std::string media_type;
  if (auto job = deps_.store->GetJob(req->job_id()); !job.ok()) {
    data = job.status();
  } else if (auto art = deps_.store->GetArtifact(req->job_id(), req->name()); !art.ok()) {
    data = art.status();
  } else {
    data = std::move(art->data);
    media_type = art->media_type;
  }
  return new BytesWriteReactor<v1::ArtifactChunk>(std::move(data),
                                                  [media_type](v1::ArtifactChunk* c) { c->set_media_type(media_type); });
}

absl::Status JobService::Submit(const v1::SubmitJobRequest& req, v1::SubmitJobResponse* resp) {
  ASSIGN_OR_RETURN(const std::string type, JobTypeName(req.type()));
  if (req.idempotency_key().size() > kMaxIdempotencyKey) {
    return absl::InvalidArgumentError("idempotency_key longer than 128 characters");
  }
  storage::NewJob job;
  job.type = type;
  job.idempotency_key = req.idempotency_key();
  job.max_attempts = deps_.max_attempts;
  for (const auto& id : req.scene_ids()) job.scene_ids.push_back(id);

  if (req.type() == v1::ROUTE) {
    if (req.params_case() != v1::SubmitJobRequest::kRoute &&
        req.params_case() != v1::SubmitJobRequest::PARAMS_NOT_SET) {
      return absl::InvalidArgumentError("a ROUTE job takes route params");
    }
    RETURN_IF_ERROR(ValidateRouteParams(req.route()));
    if (job.scene_ids.size() != 1) {
      return absl::InvalidArgumentError(
          StrCat("a route job takes exactly one WAYPOINTS scene, got ", job.scene_ids.size()));
    }
    // Canonical JSON of the params: what the worker will read, byte for byte.
    job.params_json = ToJson(req.route());
  } else if (req.type() == v1::REPAIR) {
    if (req.params_case() != v1::SubmitJobRequest::kRepair &&
        req.params_case() != v1::SubmitJobRequest::PARAMS_NOT_SET) {
      return absl::InvalidArgumentError("a REPAIR job takes repair params");
    }
    RETURN_IF_ERROR(ValidateRepairParams(req.repair()));
    if (job.scene_ids.size() != 2) {
      return absl::InvalidArgumentError(StrCat(
          "a repair job takes a CITY_MODEL and a POINT_CLOUD scene, got ", job.scene_ids.size(), " scene(s)"));
    }
    job.params_json = ToJson(req.repair());
  }
  std::vector<storage::SceneRecord> repair_scenes;
  for (const auto& id : job.scene_ids) {
    auto scene = deps_.store->GetScene(id);
    if (!scene.ok()) {
      // An idempotent retry may name a scene deleted since; the store
      // answers it with the existing job (and NotFound otherwise).
      if (absl::IsNotFound(scene.status()) && !req.idempotency_key().empty()) continue;
      return scene.status();
    }
    if (req.type() == v1::ROUTE && scene->kind != storage::SceneKind::kWaypoints) {
      return absl::FailedPreconditionError(StrCat("scene '", id, "' is a ",
                                                  SceneKindName(scene->kind),
                                                  " scene; a route job needs waypoints"));
    }
    repair_scenes.push_back(*scene);
  }
  if (req.type() == v1::REPAIR && repair_scenes.size() == 2) {
    const auto& a = repair_scenes[0];
    const auto& b = repair_scenes[1];
    const bool kinds = (a.kind == storage::SceneKind::kCityModel && b.kind == storage::SceneKind::kPointCloud) ||
                       (b.kind == storage::SceneKind::kCityModel && a.kind == storage::SceneKind::kPointCloud);
    if (!kinds) {
      return absl::FailedPreconditionError(StrCat("a repair job needs one city-model and one point-cloud scene, got ",
                                                  SceneKindName(a.kind), " and ", SceneKindName(b.kind)));
    }
    if (a.crs != b.crs) {
      return absl::FailedPreconditionError(StrCat("the city model and the point cloud must share a CRS, got ",
                                                  a.crs, " and ", b.crs));
    }
    for (const auto& s : repair_scenes) {
      if (s.kind == storage::SceneKind::kPointCloud && s.format != "las" && s.format != "ply" && s.format != "pcd") {
        return absl::FailedPreconditionError("repair reads LAS, PLY or PCD point clouds");
      }
    }
  }
  ASSIGN_OR_RETURN(const storage::SubmitOutcome out, deps_.store->SubmitJob(job, deps_.clock()));
  if (out.created) {
    spdlog::info("[job {}] submitted: {} over {}", out.job.id, type, fmt::join(job.scene_ids, ","));
    deps_.hub->Notify(out.job.id);
    deps_.workers->Wake();
  }
  ToProto(out.job, resp->mutable_job());
  resp->set_created(out.created);
  return absl::OkStatus();
}

grpc::ServerUnaryReactor* JobService::SubmitJob(grpc::CallbackServerContext* ctx,
                                                const v1::SubmitJobRequest* req,
                                                v1::SubmitJobResponse* resp) {
  return FinishUnary(ctx, Submit(*req, resp));
}

grpc::ServerUnaryReactor* JobService::GetJob(grpc::CallbackServerContext* ctx,
                                             const v1::GetJobRequest* req, v1::Job* resp) {
  auto job = deps_.store->GetJob(req->job_id());
  if (job.ok()) ToProto(*job, resp);
  return FinishUnary(ctx, job.status());
}

grpc::ServerUnaryReactor* JobService::ListJobs(grpc::CallbackServerContext* ctx,
                                               const v1::ListJobsRequest* req,
                                               v1::ListJobsResponse* resp) {
  std::optional<storage::JobState> state;
  if (req->state() != v1::JOB_STATE_UNSPECIFIED) {
    auto s = JobStateFromProto(req->state());
    if (!s.ok()) return FinishUnary(ctx, s.status());
    state = *s;
  }
  const int size = req->page_size() == 0 ? kDefaultPageSize : req->page_size();
  auto page = deps_.store->ListJobs(state, size, req->page_token());
  if (page.ok()) {
    for (const auto& j : page->jobs) ToProto(j, resp->add_jobs());
    resp->set_next_page_token(page->next_page_token);
  }
  return FinishUnary(ctx, page.status());
}

grpc::ServerUnaryReactor* JobService::CancelJob(grpc::CallbackServerContext* ctx,
                                                const v1::CancelJobRequest* req, v1::Job* resp) {
  auto job = deps_.store->RequestCancel(req->job_id(), deps_.clock());
  if (job.ok()) {
    spdlog::info("[job {}] cancel requested", job->id);
    // Fast path: the job runs here. Otherwise the owning replica's
    // heartbeat sees cancel_requested.
    deps_.workers->CancelLocal(job->id);
    deps_.hub->Notify(job->id);
    ToProto(*job, resp);
  }
  return FinishUnary(ctx, job.status());
}

grpc::ServerWriteReactor<v1::JobEvent>* JobService::WatchJob(grpc::CallbackServerContext*,
                                                             const v1::WatchJobRequest* req) {
  return new WatchReactor(deps_, req->job_id(), std::max<int64_t>(0, req->after_seq()));
}

}  // namespace vantage::server
