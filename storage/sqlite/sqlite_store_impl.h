#pragma once

// The SQLite Store: the class and the row helpers its per-concern files
// share (scenes.cc, jobs.cc, queue.cc, events.cc, artifacts.cc; opening and
// closing in sqlite_store.cc). Internal to storage/sqlite.

#include <sqlite3.h>

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/common/status_macros.h"
#include "core/common/strings.h"
#include "storage/paging.h"
#include "storage/sqlite/connection_pool.h"
#include "storage/sqlite/statement.h"
#include "storage/store.h"

namespace vantage::storage::sqlite {

class SqliteStore final : public Store {
 public:
  // `openers_lock_fd`: this process's shared flock on <db>-openers (owned;
  // -1 when the database has no such file, e.g. in memory).
  explicit SqliteStore(std::unique_ptr<ConnectionPool> pool,
                       int openers_lock_fd = -1)
      : pool_(std::move(pool)), openers_lock_fd_(openers_lock_fd) {}
  // Marks the database as cleanly stopped (schema.h) if no other process
  // has it open.
  ~SqliteStore() override;

  // --- SceneStore (scenes.cc) ---
  absl::Status PutScene(const SceneRecord& scene) override;
  absl::StatusOr<SceneRecord> GetScene(const std::string& id) override;
  absl::StatusOr<std::optional<SceneRecord>> FindSceneByIdempotencyKey(
      const std::string& key) override;
  absl::StatusOr<ScenePage> ListScenes(int page_size,
                                       const std::string& token) override;
  absl::StatusOr<SceneRecord> DeleteScene(const std::string& id) override;
  absl::StatusOr<std::vector<std::string>> ListSceneBlobIds() override;

  // --- JobQueue: jobs (jobs.cc) ---
  absl::StatusOr<SubmitOutcome> SubmitJob(const NewJob& job,
                                          int64_t now_ms) override;
  absl::StatusOr<JobRecord> GetJob(const std::string& id) override;
  absl::StatusOr<JobPage> ListJobs(const JobFilter& filter, int page_size,
                                   const std::string& token) override;
  absl::StatusOr<JobRecord> RequestCancel(const std::string& id,
                                          int64_t now_ms) override;
  absl::Status DeleteJob(const std::string& id) override;

  // --- JobQueue: lease protocol (queue.cc) ---
  absl::StatusOr<std::optional<JobRecord>> LeaseNextJob(
      const std::string& owner, int64_t now_ms, int64_t lease_ms,
      const std::vector<std::string>& types) override;
  absl::StatusOr<bool> Heartbeat(const std::string& job_id, const Lease& lease,
                                 int64_t now_ms, int64_t lease_ms) override;
  absl::Status CompleteJob(const std::string& job_id, const Lease& lease,
                           const JobCompletion& completion,
                           int64_t now_ms) override;
  absl::Status PutArtifacts(const std::string& job_id, const Lease& lease,
                            const std::vector<Artifact>& artifacts) override;
  absl::Status ReleaseJob(const std::string& job_id, const Lease& lease,
                          const std::string& reason, int64_t now_ms) override;
  absl::StatusOr<int> ReapExpiredLeases(int64_t now_ms) override;

  // --- EventLog (events.cc) ---
  absl::StatusOr<int64_t> AppendEvent(const std::string& job_id,
                                      const Lease& lease,
                                      const std::string& kind,
                                      const std::string& payload_json,
                                      int64_t now_ms) override;
  absl::StatusOr<std::vector<EventRecord>> ListEvents(const std::string& job_id,
                                                      int64_t after_seq,
                                                      int limit) override;

  // --- ArtifactStore (artifacts.cc) ---
  absl::StatusOr<Artifact> GetArtifact(const std::string& job_id,
                                       const std::string& name) override;
  absl::StatusOr<std::vector<ArtifactInfo>> ListArtifacts(
      const std::string& job_id) override;

 private:
  std::unique_ptr<ConnectionPool> pool_;
  int openers_lock_fd_;
};

// --- shared inside one transaction (the caller holds the connection) ---

// The job row with its scene ids and labels; NotFound if unknown.
absl::StatusOr<JobRecord> LoadJob(sqlite3* db, const std::string& id);
// Appends an event (seq = last + 1) and updates the job's snapshot.
absl::StatusOr<int64_t> AppendEventTx(sqlite3* db, const std::string& job_id,
                                      const std::string& kind,
                                      const std::string& payload,
                                      int64_t now_ms);
// OK while `lease` (owner and fencing token) holds a RUNNING job.
absl::Status CheckLease(sqlite3* db, const std::string& job_id,
                        const Lease& lease);
// Ends a job CANCELLED (cancel was requested) with a state event.
absl::Status FinishCancelledTx(sqlite3* db, const std::string& job_id,
                               int attempt, const std::string& why,
                               int64_t now_ms);

// --- paging: newest first by rowid, the token is the last rowid seen ---

// CheckPageSize and PageCursor: storage/paging.h.

// Reads up to page_size rows of `s` (which selects page_size + 1, newest
// first, with rowid in column `rowid_col`) into `items`; sets `token` to
// resume after the last one when there are more.
template <typename Record, typename FromRow>
absl::Status ReadPage(Stmt& s, int page_size, int rowid_col, FromRow from_row,
                      std::vector<Record>* items, std::string* token) {
  int64_t last = 0;
  while (true) {
    ASSIGN_OR_RETURN(const bool row, s.Step());
    if (!row) return absl::OkStatus();
    if (static_cast<int>(items->size()) == page_size) {
      *token = StrCat(last);
      return absl::OkStatus();
    }
    items->push_back(from_row(s));
    last = s.Int(rowid_col);
  }
}

}  // namespace vantage::storage::sqlite
