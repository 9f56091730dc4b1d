#pragma once

// A Store decorator for tests: forwards every call to a real store and
// counts the reads a watcher makes (GetJob, ListEvents), so a test can
// assert how many store reads an event costs. Optional delays before
// Heartbeat and GetScene widen the window in which a heartbeat races a
// job's completion (worker_pool_test).
//
// Thread safety: as the wrapped store; the counters are atomic.

#include <atomic>
#include <chrono>
#include <memory>
#include <thread>

#include "storage/store.h"

namespace vantage::testing {

class CountingStore final : public storage::Store {
 public:
  explicit CountingStore(std::unique_ptr<storage::Store> inner)
      : inner_(std::move(inner)) {}

  int64_t get_job_calls() const { return get_job_.load(); }
  int64_t list_events_calls() const { return list_events_.load(); }
  int64_t reads() const { return get_job_calls() + list_events_calls(); }
  void set_heartbeat_delay(std::chrono::milliseconds d) {
    heartbeat_delay_ms_.store(d.count());
  }
  void set_get_scene_delay(std::chrono::milliseconds d) {
    get_scene_delay_ms_.store(d.count());
  }

  storage::ChangeFeed* change_feed() override { return inner_->change_feed(); }

  absl::Status PutScene(const storage::SceneRecord& scene) override {
    return inner_->PutScene(scene);
  }
  absl::StatusOr<storage::SceneRecord> GetScene(
      const std::string& id) override {
    if (const int64_t d = get_scene_delay_ms_.load(); d > 0)
      std::this_thread::sleep_for(std::chrono::milliseconds(d));
    return inner_->GetScene(id);
  }
  absl::StatusOr<std::optional<storage::SceneRecord>> FindSceneByIdempotencyKey(
      const std::string& key) override {
    return inner_->FindSceneByIdempotencyKey(key);
  }
  absl::StatusOr<storage::ScenePage> ListScenes(
      int page_size, const std::string& token) override {
    return inner_->ListScenes(page_size, token);
  }
  absl::StatusOr<storage::SceneRecord> DeleteScene(
      const std::string& id) override {
    return inner_->DeleteScene(id);
  }
  absl::StatusOr<std::vector<std::string>> ListSceneBlobIds() override {
    return inner_->ListSceneBlobIds();
  }
  absl::StatusOr<storage::SubmitOutcome> SubmitJob(const storage::NewJob& job,
                                                   int64_t now_ms) override {
    return inner_->SubmitJob(job, now_ms);
  }
  absl::StatusOr<storage::JobRecord> GetJob(const std::string& id) override {
    ++get_job_;
    return inner_->GetJob(id);
  }
  absl::StatusOr<storage::JobPage> ListJobs(const storage::JobFilter& filter,
                                            int page_size,
                                            const std::string& token) override {
    return inner_->ListJobs(filter, page_size, token);
  }
  absl::StatusOr<storage::JobRecord> RequestCancel(const std::string& id,
                                                   int64_t now_ms) override {
    return inner_->RequestCancel(id, now_ms);
  }
  absl::Status DeleteJob(const std::string& id) override {
    return inner_->DeleteJob(id);
  }
  absl::StatusOr<std::optional<storage::JobRecord>> LeaseNextJob(
      const std::string& owner, int64_t now_ms, int64_t lease_ms,
      const std::vector<std::string>& types) override {
    return inner_->LeaseNextJob(owner, now_ms, lease_ms, types);
  }
  absl::StatusOr<bool> Heartbeat(const std::string& job_id,
                                 const storage::Lease& lease, int64_t now_ms,
                                 int64_t lease_ms) override {
    if (const int64_t d = heartbeat_delay_ms_.load(); d > 0)
      std::this_thread::sleep_for(std::chrono::milliseconds(d));
    return inner_->Heartbeat(job_id, lease, now_ms, lease_ms);
  }
  absl::Status CompleteJob(const std::string& job_id,
                           const storage::Lease& lease,
                           const storage::JobCompletion& completion,
                           int64_t now_ms) override {
    return inner_->CompleteJob(job_id, lease, completion, now_ms);
  }
  absl::Status PutArtifacts(
      const std::string& job_id, const storage::Lease& lease,
      const std::vector<storage::Artifact>& artifacts) override {
    return inner_->PutArtifacts(job_id, lease, artifacts);
  }
  absl::Status ReleaseJob(const std::string& job_id,
                          const storage::Lease& lease,
                          const std::string& reason, int64_t now_ms) override {
    return inner_->ReleaseJob(job_id, lease, reason, now_ms);
  }
  absl::StatusOr<int> ReapExpiredLeases(int64_t now_ms) override {
    return inner_->ReapExpiredLeases(now_ms);
  }
  absl::StatusOr<int64_t> AppendEvent(const std::string& job_id,
                                      const storage::Lease& lease,
                                      const std::string& kind,
                                      const std::string& payload_json,
                                      int64_t now_ms) override {
    return inner_->AppendEvent(job_id, lease, kind, payload_json, now_ms);
  }
  absl::StatusOr<std::vector<storage::EventRecord>> ListEvents(
      const std::string& job_id, int64_t after_seq, int limit) override {
    ++list_events_;
    return inner_->ListEvents(job_id, after_seq, limit);
  }
  absl::StatusOr<storage::Artifact> GetArtifact(
      const std::string& job_id, const std::string& name) override {
    return inner_->GetArtifact(job_id, name);
  }
  absl::StatusOr<std::vector<storage::ArtifactInfo>> ListArtifacts(
      const std::string& job_id) override {
    return inner_->ListArtifacts(job_id);
  }

 private:
  std::unique_ptr<storage::Store> inner_;
  std::atomic<int64_t> get_job_{0};
  std::atomic<int64_t> list_events_{0};
  std::atomic<int64_t> heartbeat_delay_ms_{0};
  std::atomic<int64_t> get_scene_delay_ms_{0};
};

}  // namespace vantage::testing
