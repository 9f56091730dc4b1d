#include "server/job_service.h"

#include <fmt/ranges.h>
#include <spdlog/spdlog.h>

#include <mutex>

#include "core/common/params.h"
#include "core/common/status_macros.h"
#include "core/common/status_reason.h"
#include "core/common/strings.h"
#include "server/auth/call_peer.h"
#include "server/convert.h"
#include "server/pipelines/registry.h"
#include "server/reactors.h"
#include "server/request_checks.h"

namespace vantage::server {

namespace {

// A ListJobs page holds at most this many jobs whatever page_size asks
// (AIP-158: a page may be shorter; the token continues): 250 worst-case
// summaries (4 KiB labels, 1 KiB error) are about 1.5 MiB.
constexpr int kMaxJobsPerPage = 250;

// Bounds ListJobsRequest.states and .types (there are 5 states and a few
// types: more is a client bug or an attack on the query size).
constexpr int kMaxFilterValues = 16;

// The store filter of a ListJobs request: `state` and `states` together
// (the union), likewise `type` and `types`, each value once.
// InvalidArgument naming the field for UNSPECIFIED or an unknown number.
absl::StatusOr<storage::JobFilter> JobFilterFromRequest(
    const v1::ListJobsRequest& req) {
  storage::JobFilter filter;
  if (req.states_size() > kMaxFilterValues)
    return params::FieldError("states",
                              StrCat("at most ", kMaxFilterValues, " states"));
  if (req.types_size() > kMaxFilterValues)
    return params::FieldError("types",
                              StrCat("at most ", kMaxFilterValues, " types"));
  // `state` is one more entry after those of `states`.
  for (int i = 0; i <= req.states_size(); ++i) {
    const bool legacy = i == req.states_size();
    if (legacy && req.state() == v1::JOB_STATE_UNSPECIFIED) break;
    auto s = JobStateFromProto(legacy ? req.state() : req.states(i));
    if (!s.ok())
      return params::FieldError(legacy ? "state" : StrCat("states[", i, "]"),
                                "must be a job state (not UNSPECIFIED)");
    if (std::find(filter.states.begin(), filter.states.end(), *s) ==
        filter.states.end())
      filter.states.push_back(*s);
  }
  std::vector<v1::JobType> types;
  for (const int t : req.types()) types.push_back(static_cast<v1::JobType>(t));
  if (req.type() != v1::JOB_TYPE_UNSPECIFIED) types.push_back(req.type());
  for (const v1::JobType t : types) {
    // UNSPECIFIED in `types` is an error; FindJobKind names the known ones.
    auto kind = FindJobKind(t);
    if (!kind.ok()) return kind.status();
    if (std::find(filter.types.begin(), filter.types.end(), (*kind)->name) ==
        filter.types.end())
      filter.types.push_back((*kind)->name);
  }
  return filter;
}

// The peer's address without its port ("ipv4:127.0.0.1:5555" ->
// "ipv4:127.0.0.1"): clients open many streams from ephemeral ports.
std::string PeerHost(const std::string& peer) {
  const auto colon = peer.rfind(':');
  const auto first = peer.find(':');
  if (colon == std::string::npos || colon == first) return peer;
  return peer.substr(0, colon);
}

// Streams a job's events: takes them from the job's shared channel
// (server/watch_fanout.h: one store read per wake-up for all the job's
// streams), writes one at a time, ends after the last event of a terminal
// job. State lives in a shared Core so that a wake-up racing with the end
// of the stream never touches a deleted reactor.
class WatchReactor final : public grpc::ServerWriteReactor<v1::JobEvent> {
 public:
  WatchReactor(WatchFanout* fanout, std::string job_id, int64_t after_seq,
               WatchLimiter::Slot slot)
      : core_(std::make_shared<Core>(this)), slot_(std::move(slot)) {
    if (!slot_.ok()) {
      std::lock_guard<std::recursive_mutex> lock(core_->mu);
      core_->finished = true;
      Finish(ToGrpc(slot_.status()));
      return;
    }
    std::weak_ptr<Core> weak = core_;
    auto watch = fanout->Open(job_id, after_seq, [weak] {
      if (auto c = weak.lock()) c->Pump();
    });
    if (!watch.ok()) {
      std::lock_guard<std::recursive_mutex> lock(core_->mu);
      core_->finished = true;
      Finish(ToGrpc(absl::IsNotFound(watch.status())
                        ? WithReason(watch.status(), "JOB_NOT_FOUND")
                        : watch.status()));
      return;
    }
    {
      std::lock_guard<std::recursive_mutex> lock(core_->mu);
      core_->watch = std::move(*watch);
    }
    core_->Pump();
  }

  void OnWriteDone(bool ok) override {
    std::lock_guard<std::recursive_mutex> lock(core_->mu);
    core_->writing = false;
    core_->in_flight.reset();
    if (!ok) {  // client went away
      if (!core_->finished) {
        core_->finished = true;
        Finish(grpc::Status(grpc::StatusCode::CANCELLED, "stream closed"));
      }
      return;
    }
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
    WatchFanout::Watch* watch = nullptr;
    {
      std::lock_guard<std::recursive_mutex> lock(core_->mu);
      watch = core_->watch.get();
    }
    // Without the Core's lock: Close waits for a wake-up in progress,
    // which takes it.
    if (watch != nullptr) watch->Close();
    {
      std::lock_guard<std::recursive_mutex> lock(core_->mu);
      core_->reactor = nullptr;
      core_->watch.reset();
    }
    delete this;
  }

 private:
  struct Core {
    explicit Core(WatchReactor* r) : reactor(r) {}

    // Writes the next event if none is in flight; finishes after the
    // job's last event. Called from gRPC and hub threads.
    void Pump() {
      std::lock_guard<std::recursive_mutex> lock(mu);
      if (reactor == nullptr || finished || writing || !watch) return;
      if (cancelled) {
        finished = true;
        reactor->Finish(
            grpc::Status(grpc::StatusCode::CANCELLED, "cancelled by client"));
        return;
      }
      WatchFanout::Watch::Step next = watch->Next();
      switch (next.kind) {
        case WatchFanout::Watch::Step::Kind::kWait:
          return;  // until the channel reads more
        case WatchFanout::Watch::Step::Kind::kEnd:
          finished = true;
          reactor->Finish(ToGrpc(next.status));
          return;
        case WatchFanout::Watch::Step::Kind::kEvent:
          // Shared with the job's other streams: kept alive until written.
          in_flight = std::move(next.event);
          writing = true;
          reactor->StartWrite(in_flight.get());
          return;
      }
    }

    std::recursive_mutex mu;
    std::unique_ptr<WatchFanout::Watch> watch;
    std::shared_ptr<const v1::JobEvent> in_flight;
    bool writing = false;
    bool finished = false;
    bool cancelled = false;
    WatchReactor* reactor;
  };

  std::shared_ptr<Core> core_;
  WatchLimiter::Slot slot_;
};

}  // namespace

grpc::ServerWriteReactor<v1::ArtifactChunk>* JobService::GetJobArtifact(
    grpc::CallbackServerContext* ctx, const v1::GetJobArtifactRequest* req) {
  absl::StatusOr<std::string> data;
  std::string media_type;
  if (auto who = deps_.gate->Authorize(ctx); !who.ok()) {
    data = who.status();
  } else if (auto job = deps_.store->GetJob(req->job_id()); !job.ok()) {
    data = WithReason(job.status(), "JOB_NOT_FOUND");
  } else if (auto art = deps_.store->GetArtifact(req->job_id(), req->name());
             !art.ok()) {
    data = WithReason(art.status(), "ARTIFACT_NOT_FOUND");
  } else {
    data = std::move(art->data);
    media_type = art->media_type;
  }
  return new BytesWriteReactor<v1::ArtifactChunk>(
      std::move(data),
      [media_type](v1::ArtifactChunk* c) { c->set_media_type(media_type); });
}

absl::Status JobService::CheckQueuedQuota(const std::string& principal) {
  const int limit = deps_.quotas.queued_jobs;
  if (limit <= 0) return absl::OkStatus();
  storage::JobFilter filter;
  filter.states = {storage::JobState::kQueued};
  filter.labels[kPrincipalLabel] = principal;
  int queued = 0;
  std::string token;
  do {
    ASSIGN_OR_RETURN(auto page, deps_.store->ListJobs(filter, 500, token));
    queued += static_cast<int>(page.jobs.size());
    token = page.next_page_token;
  } while (!token.empty() && queued < limit);
  if (queued >= limit) {
    return WithReason(
        absl::ResourceExhaustedError(StrCat(
            "principal ", EscapeForLog(principal), " has ", queued,
            " queued jobs; the per-principal limit --quota-queued-jobs is ",
            limit)),
        "QUOTA_QUEUED_JOBS");
  }
  return absl::OkStatus();
}

absl::Status JobService::Submit(const v1::SubmitJobRequest& req,
                                const std::string& principal,
                                v1::SubmitJobResponse* resp) {
  ASSIGN_OR_RETURN(const JobKind* kind, FindJobKind(req.type()));
  RETURN_IF_ERROR(ValidateSubmitJobFields(req));
  ASSIGN_OR_RETURN(const google::protobuf::Message* params,
                   SubmittedParams(req, *kind));
  RETURN_IF_ERROR(kind->validate(*params));
  RETURN_IF_ERROR(CheckQueuedQuota(principal));

  storage::NewJob job;
  job.type = kind->name;
  job.idempotency_key = req.idempotency_key();
  job.max_attempts = deps_.max_attempts;
  for (const auto& [k, v] : req.labels()) job.labels[k] = v;
  // Who submitted it, for quotas and audit: set by the server, whatever
  // the client sent under this key.
  job.labels[kPrincipalLabel] = principal;
  // Canonical JSON of the params: what the worker will read, byte for byte.
  job.params_json = ToJson(*params);

  std::vector<storage::SceneRecord> scenes;
  bool missing = false;
  for (const auto& id : req.scene_ids()) {
    auto scene = deps_.store->GetScene(id);
    if (!scene.ok()) {
      // An idempotent retry may name a scene deleted since; the store
      // answers it with the existing job (and NotFound otherwise).
      if (absl::IsNotFound(scene.status()) && !req.idempotency_key().empty()) {
        missing = true;
        continue;
      }
      return WithReason(scene.status(), "SCENE_NOT_FOUND");
    }
    scenes.push_back(std::move(*scene));
  }
  if (missing) {
    for (const auto& id : req.scene_ids()) job.scene_ids.push_back(id);
  } else {
    auto by_role = AssignSceneRoles(*kind, std::move(scenes));
    if (!by_role.ok()) {
      return absl::IsFailedPrecondition(by_role.status())
                 ? WithReason(by_role.status(), "SCENE_ROLE_MISMATCH")
                 : by_role.status();
    }
    for (const auto& s : *by_role) job.scene_ids.push_back(s.id);
  }
  auto out = deps_.store->SubmitJob(job, deps_.clock());
  if (!out.ok()) {
    return absl::IsAlreadyExists(out.status())
               ? WithReason(out.status(), "IDEMPOTENCY_KEY_REUSED")
               : out.status();
  }
  if (out->created) {
    spdlog::info("[job {}] submitted: {} over {}", out->job.id, kind->name,
                 fmt::join(job.scene_ids, ","));
    deps_.hub->Notify(out->job.id);
    deps_.workers->Wake();
  }
  ToProto(out->job, {}, true, resp->mutable_job());
  resp->set_created(out->created);
  return absl::OkStatus();
}

grpc::ServerUnaryReactor* JobService::SubmitJob(
    grpc::CallbackServerContext* ctx, const v1::SubmitJobRequest* req,
    v1::SubmitJobResponse* resp) {
  auto who = deps_.gate->Authorize(ctx);
  if (!who.ok()) return FinishUnary(ctx, who.status());
  return FinishUnary(ctx, Submit(*req, who->principal, resp));
}

grpc::ServerUnaryReactor* JobService::GetJob(grpc::CallbackServerContext* ctx,
                                             const v1::GetJobRequest* req,
                                             v1::Job* resp) {
  if (auto who = deps_.gate->Authorize(ctx); !who.ok()) {
    return FinishUnary(ctx, who.status());
  }
  auto job = deps_.store->GetJob(req->job_id());
  if (!job.ok())
    return FinishUnary(ctx, WithReason(job.status(), "JOB_NOT_FOUND"));
  auto artifacts = deps_.store->ListArtifacts(req->job_id());
  if (!artifacts.ok()) return FinishUnary(ctx, artifacts.status());
  ToProto(*job, *artifacts, true, resp);
  return FinishUnary(ctx, absl::OkStatus());
}

grpc::ServerUnaryReactor* JobService::ListJobs(grpc::CallbackServerContext* ctx,
                                               const v1::ListJobsRequest* req,
                                               v1::ListJobsResponse* resp) {
  if (auto who = deps_.gate->Authorize(ctx); !who.ok()) {
    return FinishUnary(ctx, who.status());
  }
  auto parsed = JobFilterFromRequest(*req);
  if (!parsed.ok()) return FinishUnary(ctx, parsed.status());
  storage::JobFilter filter = *std::move(parsed);
  for (const auto& [k, v] : req->labels()) filter.labels[k] = v;
  if (req->page_size() < 0 || req->page_size() > 1000) {
    return FinishUnary(
        ctx, params::FieldError("page_size", "must be in [0, 1000] (0: 100)"));
  }
  const int size =
      std::min(req->page_size() == 0 ? kDefaultPageSize : req->page_size(),
               kMaxJobsPerPage);
  auto page = deps_.store->ListJobs(filter, size, req->page_token());
  if (page.ok()) {
    // Summaries: no result, no artifact list (GetJob has both).
    for (const auto& j : page->jobs) ToProto(j, {}, false, resp->add_jobs());
    resp->set_next_page_token(page->next_page_token);
  }
  return FinishUnary(ctx, page.status());
}

grpc::ServerUnaryReactor* JobService::DeleteJob(
    grpc::CallbackServerContext* ctx, const v1::DeleteJobRequest* req,
    v1::DeleteJobResponse*) {
  if (auto who = deps_.gate->Authorize(ctx); !who.ok()) {
    return FinishUnary(ctx, who.status());
  }
  absl::Status s = deps_.store->DeleteJob(req->job_id());
  if (s.ok()) {
    spdlog::info("[job {}] deleted by {}", req->job_id(), auth::CallPeer(ctx));
    deps_.hub->Notify(req->job_id());  // open watchers end with NOT_FOUND
  } else if (absl::IsFailedPrecondition(s)) {
    s = WithReason(s, "JOB_RUNNING");
  } else if (absl::IsNotFound(s)) {
    s = WithReason(s, "JOB_NOT_FOUND");
  }
  return FinishUnary(ctx, s);
}

grpc::ServerUnaryReactor* JobService::DescribeJobTypes(
    grpc::CallbackServerContext* ctx, const v1::DescribeJobTypesRequest*,
    v1::DescribeJobTypesResponse* resp) {
  if (auto who = deps_.gate->Authorize(ctx); !who.ok()) {
    return FinishUnary(ctx, who.status());
  }
  for (const JobKind& k : JobKinds()) Describe(k, resp->add_job_types());
  return FinishUnary(ctx, absl::OkStatus());
}

grpc::ServerUnaryReactor* JobService::CancelJob(
    grpc::CallbackServerContext* ctx, const v1::CancelJobRequest* req,
    v1::Job* resp) {
  if (auto who = deps_.gate->Authorize(ctx); !who.ok()) {
    return FinishUnary(ctx, who.status());
  }
  auto job = deps_.store->RequestCancel(req->job_id(), deps_.clock());
  if (job.ok()) {
    spdlog::info("[job {}] cancel requested", job->id);
    // Fast path: the job runs here. Otherwise the owning replica's
    // heartbeat sees cancel_requested.
    deps_.workers->CancelLocal(job->id);
    deps_.hub->Notify(job->id);
    ToProto(*job, {}, true, resp);
  }
  return FinishUnary(ctx, job.status());
}

grpc::ServerWriteReactor<v1::JobEvent>* JobService::WatchJob(
    grpc::CallbackServerContext* ctx, const v1::WatchJobRequest* req) {
  auto who = deps_.gate->Authorize(ctx);
  return new WatchReactor(
      &watch_fanout_, req->job_id(), std::max<int64_t>(0, req->after_seq()),
      who.ok() ? watch_limiter_.Acquire(PeerHost(auth::CallPeer(ctx)),
                                        who->principal)
               : WatchLimiter::Slot(who.status()));
}

WatchLimiter::Slot WatchLimiter::Acquire(const std::string& peer,
                                         const std::string& principal) {
  std::lock_guard<std::mutex> lock(mu_);
  if (total_ >= max_total_) {
    return Slot(WithReason(
        absl::ResourceExhaustedError(StrCat(
            "the server has ", total_, " open WatchJob streams, its limit")),
        "TOO_MANY_STREAMS"));
  }
  int& n = per_peer_[peer];
  if (n >= max_per_peer_) {
    return Slot(WithReason(absl::ResourceExhaustedError(StrCat(
                               "client ", peer, " has ", n,
                               " open WatchJob streams, the per-client limit")),
                           "TOO_MANY_STREAMS"));
  }
  if (max_per_principal_ > 0) {
    auto it = per_principal_.find(principal);
    const int mine = it == per_principal_.end() ? 0 : it->second;
    if (mine >= max_per_principal_) {
      if (n == 0) per_peer_.erase(peer);
      return Slot(
          WithReason(absl::ResourceExhaustedError(StrCat(
                         "principal ", EscapeForLog(principal), " has ", mine,
                         " open WatchJob streams; the per-principal limit "
                         "--quota-watch-streams is ",
                         max_per_principal_)),
                     "QUOTA_WATCH_STREAMS"));
    }
  }
  ++n;
  ++total_;
  ++per_principal_[principal];
  return Slot(this, peer, principal);
}

void WatchLimiter::Release(const std::string& peer,
                           const std::string& principal) {
  std::lock_guard<std::mutex> lock(mu_);
  --total_;
  if (--per_peer_[peer] <= 0) per_peer_.erase(peer);
  if (--per_principal_[principal] <= 0) per_principal_.erase(principal);
}

}  // namespace vantage::server
