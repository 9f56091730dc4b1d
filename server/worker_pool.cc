#include "server/worker_pool.h"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <random>

#include "core/common/strings.h"
#include "server/convert.h"
#include "server/pipelines/registry.h"

namespace vantage::server {

namespace {

std::string DefaultOwnerPrefix() {
  char host[256] = {0};
  ::gethostname(host, sizeof(host) - 1);
  std::random_device rd;
  return fmt::format("{}:{}:{:08x}", host, ::getpid(), rd());
}

// Persists a job's progress as events, throttled, and notifies watchers.
// Each report carries Progress.overall over the kind's stages, which never
// decreases during the attempt: a stage that goes back (the routes solved
// again around obstacles) or one the kind does not list holds it.
class StoreProgressSink final : public ProgressSink {
 public:
  StoreProgressSink(storage::Store* store, EventHub* hub, const JobKind& kind,
                    const std::string& job_id, const storage::Lease& lease,
                    const WorkerPoolOptions& options, Clock clock,
                    CancelToken* cancel, std::atomic<bool>* lease_lost)
      : store_(store),
        hub_(hub),
        job_id_(job_id),
        lease_(lease),
        interval_ms_(options.progress_interval_ms),
        max_intermediate_bytes_(options.max_intermediate_bytes),
        clock_(std::move(clock)),
        cancel_(cancel),
        lease_lost_(lease_lost),
        overall_(kind) {}

  void Report(std::string_view stage, double fraction,
              std::string_view message) override {
    // Every report moves the overall, persisted or not.
    const double overall = overall_.Report(stage, fraction);
    const int64_t now = clock_();
    const bool boundary =
        stage != last_stage_ || fraction <= 0.0 || fraction >= 1.0;
    if (!boundary && now - last_ms_ < interval_ms_) return;
    last_ms_ = now;
    last_stage_ = std::string(stage);
    v1::Progress p;
    p.set_stage(std::string(stage));
    p.set_fraction(std::clamp(fraction, 0.0, 1.0));
    p.set_message(std::string(message));
    p.set_overall(overall);
    Append(storage::kEventProgress, ToJson(p));
  }

  void Intermediate(std::string_view name, std::string_view json) override {
    v1::Intermediate i;
    i.set_name(std::string(name));
    if (json.size() > max_intermediate_bytes_) {
      i.set_json(StrCat("{\"truncated\":true,\"bytes\":", json.size(),
                        ",\"note\":\"too large for an event; see the job's "
                        "artifacts when it ends\"}"));
    } else {
      i.set_json(std::string(json));
    }
    Append(storage::kEventIntermediate, ToJson(i));
  }

 private:
  void Append(const char* kind, const std::string& payload) {
    auto seq = store_->AppendEvent(job_id_, lease_, kind, payload, clock_());
    if (!seq.ok()) {
      if (absl::IsFailedPrecondition(seq.status())) {
        lease_lost_->store(true);
        cancel_->Cancel();
      }
      spdlog::warn("[job {}] cannot persist {} event: {}", job_id_, kind,
                   seq.status());
      return;
    }
    hub_->Notify(job_id_);
  }

  storage::Store* store_;
  EventHub* hub_;
  std::string job_id_;
  storage::Lease lease_;
  int64_t interval_ms_;
  size_t max_intermediate_bytes_;
  Clock clock_;
  CancelToken* cancel_;
  std::atomic<bool>* lease_lost_;
  int64_t last_ms_ = 0;
  std::string last_stage_;
  OverallProgress overall_;
};

}  // namespace

// SubJobs for one running job: its store calls, and work stealing by the
// job's own worker thread (docs/district.md).
class WorkerPool::PoolSubJobs final : public SubJobs {
 public:
  PoolSubJobs(WorkerPool* pool, storage::Lease lease, std::string job_id)
      : pool_(pool),
        lease_(std::move(lease)),
        owner_(lease_.owner),
        job_id_(std::move(job_id)) {}

  absl::StatusOr<storage::SubmitOutcome> Submit(
      const storage::NewJob& job) override {
    auto out = pool_->store_->SubmitJob(job, pool_->clock_());
    if (out.ok() && out->created) pool_->Wake();
    return out;
  }
  absl::StatusOr<storage::JobRecord> Get(const std::string& id) override {
    return pool_->store_->GetJob(id);
  }
  absl::StatusOr<storage::Artifact> GetArtifact(
      const std::string& job_id, const std::string& name) override {
    return pool_->store_->GetArtifact(job_id, name);
  }
  absl::Status PutOwnArtifacts(
      const std::vector<storage::Artifact>& artifacts) override {
    return pool_->store_->PutArtifacts(job_id_, lease_, artifacts);
  }
  absl::Status Cancel(const std::string& id) override {
    pool_->CancelLocal(id);
    auto r = pool_->store_->RequestCancel(id, pool_->clock_());
    if (r.ok() || absl::IsFailedPrecondition(r.status())) {
      pool_->hub_->Notify(id);
      return absl::OkStatus();
    }
    return r.status();
  }
  bool RunOneQueued(const std::vector<std::string>& types) override {
    {
      std::lock_guard<std::mutex> lock(pool_->mu_);
      if (pool_->stopping_) return false;
    }
    auto leased = pool_->store_->LeaseNextJob(owner_, pool_->clock_(),
                                              pool_->options_.lease_ms, types);
    if (!leased.ok()) {
      spdlog::error("worker {}: lease failed: {}", owner_, leased.status());
      return false;
    }
    if (!leased->has_value()) return false;
    pool_->hub_->Notify((*leased)->id);
    pool_->RunJob(std::move(**leased), job_id_);
    return true;
  }
  void Wait(int64_t ms) override {
    std::unique_lock<std::mutex> lock(pool_->mu_);
    pool_->cv_.wait_for(lock, std::chrono::milliseconds(ms),
                        [this] { return pool_->stopping_; });
  }

 private:
  WorkerPool* pool_;
  storage::Lease lease_;
  std::string owner_;
  std::string job_id_;
};

std::vector<std::string> WorkerPool::LeaseTypes() {
  std::vector<std::string> types;
  for (const JobKind& k : JobKinds()) types.push_back(k.name);
  for (const JobKind& k : InternalJobKinds()) types.push_back(k.name);
  return types;
}

WorkerPool::WorkerPool(storage::Store* store, storage::BlobStore* blobs,
                       EventHub* hub, WorkerPoolOptions options, Clock clock)
    : store_(store),
      blobs_(blobs),
      hub_(hub),
      options_(std::move(options)),
      clock_(std::move(clock)),
      owner_prefix_(options_.owner_prefix.empty() ? DefaultOwnerPrefix()
                                                  : options_.owner_prefix) {}

WorkerPool::~WorkerPool() { Stop(); }

void WorkerPool::Start() {
  for (int i = 0; i < options_.workers; ++i) {
    threads_.emplace_back([this, i] { WorkerLoop(i); });
  }
  heartbeat_ = std::thread([this] { HeartbeatLoop(); });
  if (options_.change_feed != nullptr && options_.workers > 0) {
    // Wake-ups only (the callback runs on the feed's thread and must be
    // quick): the woken workers lease through the store as always. One
    // queued job wakes one idle worker (a worker that leased a job looks
    // for the next before it sleeps, so a burst is drained all the same);
    // waking all of them for every job had every idle worker of every
    // replica run an empty lease per submit. A resync may stand for any
    // number of jobs: all.
    feed_token_ =
        options_.change_feed->Subscribe([this](const storage::StoreChange& c) {
          switch (c.kind) {
            case storage::StoreChange::Kind::kJobQueued:
              Wake();
              break;
            case storage::StoreChange::Kind::kResync:
              WakeAll();
              break;
            case storage::StoreChange::Kind::kJobEvent:
              break;
          }
        });
    subscribed_ = true;
  }
}

void WorkerPool::Wake() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    // More tokens than workers buy nothing (a worker that leased a job looks
    // for the next one without waiting) and would make idle workers spin
    // through empty leases after a burst of submits.
    wake_tokens_ = std::min(wake_tokens_ + 1, std::max(1, options_.workers));
  }
  // notify_all: the heartbeat thread waits on the same condition variable.
  cv_.notify_all();
}

void WorkerPool::WakeAll() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    wake_tokens_ = std::max(1, options_.workers);
  }
  cv_.notify_all();
}

bool WorkerPool::CancelLocal(const std::string& job_id) {
  std::lock_guard<std::mutex> lock(mu_);
  const auto it = running_.find(job_id);
  if (it == running_.end()) return false;
  it->second->cancel.Cancel();
  CancelNestedLocked(job_id);
  return true;
}

void WorkerPool::CancelNestedLocked(const std::string& job_id) {
  for (auto& [id, r] : running_) {
    if (r->parent_job == job_id) r->cancel.Cancel();
  }
}

void WorkerPool::Stop() {
  if (subscribed_) {
    // Before the threads go: no feed callback may touch a stopped pool.
    options_.change_feed->Unsubscribe(feed_token_);
    subscribed_ = false;
  }
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (stopping_ && threads_.empty()) return;
    stopping_ = true;
    for (auto& [id, r] : running_) r->cancel.Cancel();
  }
  cv_.notify_all();
  for (auto& t : threads_) t.join();
  threads_.clear();
  cv_.notify_all();  // the heartbeat thread exits once no job runs
  if (heartbeat_.joinable()) heartbeat_.join();
}

void WorkerPool::WorkerLoop(int index) {
  const std::string owner = fmt::format("{}/w{}", owner_prefix_, index);
  // Only the job types this build runs (a newer replica's types stay queued).
  const std::vector<std::string> types = LeaseTypes();
  while (true) {
    {
      std::lock_guard<std::mutex> lock(mu_);
      if (stopping_) return;
    }
    auto leased =
        store_->LeaseNextJob(owner, clock_(), options_.lease_ms, types);
    if (!leased.ok()) {
      spdlog::error("worker {}: lease failed: {}", owner, leased.status());
    } else if (leased->has_value()) {
      hub_->Notify((*leased)->id);
      RunJob(std::move(**leased));
      continue;
    }
    std::unique_lock<std::mutex> lock(mu_);
    const int64_t idle_ms =
        options_.idle_poll_ms > 0 ? options_.idle_poll_ms : options_.poll_ms;
    cv_.wait_for(lock, std::chrono::milliseconds(idle_ms),
                 [this] { return stopping_ || wake_tokens_ > 0; });
    if (wake_tokens_ > 0) --wake_tokens_;
  }
}

void WorkerPool::RunJob(storage::JobRecord job, const std::string& parent_job) {
  auto running = std::make_shared<Running>();
  running->lease = storage::LeaseOf(job);
  running->parent_job = parent_job;
  const std::string& owner = running->lease.owner;
  {
    std::lock_guard<std::mutex> lock(mu_);
    running_[job.id] = running;
    if (stopping_) running->cancel.Cancel();
  }
  spdlog::info("[job {}] {} attempt {}/{} started on {}", job.id,
               EscapeForLog(job.type), job.attempt, job.max_attempts, owner);
  const auto t0 = std::chrono::steady_clock::now();

  PoolSubJobs sub_jobs(this, running->lease, job.id);
  absl::StatusOr<JobOutput> output = [&]() -> absl::StatusOr<JobOutput> {
    const JobKind* kind = FindJobKind(job.type);
    if (kind == nullptr) {
      return absl::FailedPreconditionError(
          StrCat("this vantaged has no job type '", job.type, "'"));
    }
    if (job.scene_ids.size() < RequiredRoleCount(kind->roles) ||
        job.scene_ids.size() > kind->roles.size()) {
      return absl::FailedPreconditionError(
          StrCat("a ", kind->name, " job takes ", kind->roles.size(),
                 " scene(s), the job names ", job.scene_ids.size()));
    }
    JobInput input;
    input.job = &job;
    input.sub_jobs = &sub_jobs;
    for (const std::string& sid : job.scene_ids) {
      auto scene = store_->GetScene(sid);
      if (!scene.ok()) {
        return absl::FailedPreconditionError(
            StrCat("scene '", sid, "' is gone: ", scene.status().message()));
      }
      // Verify the payload before planning on it: a flipped bit in a scene
      // is a wrong mission, not a slow one.
      auto sum = blobs_->Checksum(scene->blob_id);
      if (!sum.ok() || *sum != scene->sha256) {
        return absl::DataLossError(
            StrCat("payload of scene '", sid, "' is missing or corrupt"));
      }
      input.payload_paths.push_back(blobs_->PathOf(scene->blob_id));
      input.scenes.push_back(std::move(*scene));
    }
    StoreProgressSink sink(store_, hub_, *kind, job.id, running->lease,
                           options_, clock_, &running->cancel,
                           &running->lease_lost);
    // A pipeline must never throw (core returns Status), but a bug or a
    // library that does must fail this job, not take the worker down.
    try {
      return kind->run(input, running->cancel, sink);
    } catch (const std::exception& e) {
      return absl::InternalError(
          StrCat("the ", kind->name, " pipeline threw: ", e.what()));
    } catch (...) {
      return absl::InternalError(StrCat(
          "the ", kind->name, " pipeline threw a non-standard exception"));
    }
  }();

  {
    // Waits for a heartbeat in flight; none starts after this.
    std::lock_guard<std::mutex> beat(running->beat_mu);
    running->ended = true;
  }
  bool stopping = false;
  {
    std::lock_guard<std::mutex> lock(mu_);
    running_.erase(job.id);
    stopping = stopping_;
  }
  const double secs =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
          .count();
  const int64_t now = clock_();

  if (running->lease_lost.load()) {
    spdlog::warn(
        "[job {}] lease lost after {:.2f} s; another worker owns it now",
        job.id, secs);
    return;
  }
  absl::Status write;
  storage::JobCompletion done;
  if (output.ok()) {
    done.state = storage::JobState::kSucceeded;
    done.result_json = ToJson(output->result);
    done.artifacts = std::move(output->artifacts);
    done.events.emplace_back(storage::kEventResult, done.result_json);
    done.events.emplace_back(
        storage::kEventState,
        storage::StateEventJson(done.state, job.attempt, ""));
    write = store_->CompleteJob(job.id, running->lease, done, now);
    spdlog::info("[job {}] succeeded in {:.2f} s", job.id, secs);
  } else if (absl::IsCancelled(output.status()) && stopping) {
    write = store_->ReleaseJob(job.id, running->lease,
                               "re-queued: server shutting down", now);
    spdlog::info("[job {}] interrupted by shutdown after {:.2f} s; re-queued",
                 job.id, secs);
  } else if (absl::IsCancelled(output.status())) {
    done.state = storage::JobState::kCancelled;
    done.error = "cancelled by request";
    done.events.emplace_back(
        storage::kEventState,
        storage::StateEventJson(done.state, job.attempt, done.error));
    write = store_->CompleteJob(job.id, running->lease, done, now);
    spdlog::info("[job {}] cancelled after {:.2f} s", job.id, secs);
  } else {
    done.state = storage::JobState::kFailed;
    done.error = std::string(output.status().message());
    done.events.emplace_back(
        storage::kEventState,
        storage::StateEventJson(done.state, job.attempt, done.error));
    write = store_->CompleteJob(job.id, running->lease, done, now);
    spdlog::warn("[job {}] failed after {:.2f} s: {}", job.id, secs,
                 EscapeForLog(output.status().ToString(), 2000));
  }
  // Only refusals that repeat on every attempt (the result itself is bad);
  // a busy or unavailable store is transient: the lease expires, the job
  // re-runs.
  const bool deterministic = absl::IsInvalidArgument(write) ||
                             absl::IsResourceExhausted(write) ||
                             absl::IsOutOfRange(write);
  if (!write.ok() && deterministic &&
      done.state == storage::JobState::kSucceeded) {
    // A result the store refuses (too large, unencodable) fails the same way
    // on every attempt: record that instead of letting the lease expire and
    // re-running the whole job with a misleading "worker died" story.
    spdlog::error("[job {}] cannot record the result: {}; failing the job",
                  job.id, write);
    storage::JobCompletion failed;
    failed.state = storage::JobState::kFailed;
    failed.error = StrCat("the job ran but its result could not be stored: ",
                          write.message());
    failed.events.emplace_back(
        storage::kEventState,
        storage::StateEventJson(failed.state, job.attempt, failed.error));
    write = store_->CompleteJob(job.id, running->lease, failed, now);
  }
  if (!write.ok()) {
    // Lease lost, or the store is unavailable: the lease will expire and the
    // job re-run; nothing is lost.
    spdlog::error("[job {}] cannot record the outcome: {}", job.id, write);
  }
  hub_->Notify(job.id);
}

void WorkerPool::HeartbeatLoop() {
  const auto beat =
      std::chrono::milliseconds(std::max<int64_t>(50, options_.lease_ms / 3));
  int64_t last_reap = 0;
  std::unique_lock<std::mutex> lock(mu_);
  while (!stopping_ || !running_.empty()) {
    std::vector<std::pair<std::string, std::shared_ptr<Running>>> jobs(
        running_.begin(), running_.end());
    lock.unlock();
    for (const auto& [id, r] : jobs) {
      std::lock_guard<std::mutex> beat(r->beat_mu);
      if (r->ended) continue;  // completing: its lease is not ours to renew
      auto cancel =
          store_->Heartbeat(id, r->lease, clock_(), options_.lease_ms);
      if (!cancel.ok()) {
        if (absl::IsFailedPrecondition(cancel.status())) {
          r->lease_lost.store(true);
          r->cancel.Cancel();
        }
        spdlog::warn("[job {}] heartbeat: {}", id, cancel.status());
      } else if (*cancel) {
        r->cancel.Cancel();
        std::lock_guard<std::mutex> relock(mu_);
        CancelNestedLocked(id);
      }
    }
    const int64_t now = clock_();
    if (now - last_reap >= options_.poll_ms) {
      last_reap = now;
      auto reaped = store_->ReapExpiredLeases(now);
      if (!reaped.ok()) {
        spdlog::error("reaping expired leases: {}", reaped.status());
      } else if (*reaped > 0) {
        spdlog::info(
            "re-queued or failed {} job(s) whose worker stopped renewing its "
            "lease",
            *reaped);
        for (int i = 0; i < *reaped; ++i) Wake();
      }
    }
    lock.lock();
    const auto wait = std::min<std::chrono::milliseconds>(
        beat, std::chrono::milliseconds(options_.poll_ms));
    cv_.wait_for(lock, wait, [this] { return stopping_ && running_.empty(); });
    if (stopping_ && running_.empty()) break;
  }
}

}  // namespace vantage::server
