#pragma once

// The PostgreSQL Store: the class and the row helpers its per-concern files
// share (scenes.cc, jobs.cc, queue.cc, events.cc, artifacts.cc; the schema
// in schema.cc, the change feed in change_feed.cc, opening in
// postgres_store.cc). Internal to storage/postgres.
//
// Every write is one transaction (READ COMMITTED) that locks the rows it
// decides on (SELECT ... FOR UPDATE, or an UPDATE whose WHERE is the
// check), so replicas sharing the database get the same outcomes as
// SQLite's serialised writers: a job is leased once (FOR UPDATE SKIP
// LOCKED), event seqs have no gaps (the job row is locked while its seq is
// bumped), and a lease check holds until the commit. Writes that fit in one
// statement (a worker's event, a heartbeat) and single-statement reads run
// outside BEGIN/COMMIT: a statement is its own transaction with one
// snapshot, and each round trip saved counts (docs/replicas.md).

#include <cstdint>
#include <memory>
#include <optional>
#include <pqxx/pqxx>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/common/status_macros.h"
#include "core/common/strings.h"
#include "storage/paging.h"
#include "storage/postgres/connection_pool.h"
#include "storage/postgres/postgres_store.h"
#include "storage/store.h"

namespace vantage::storage::postgres {

// NOTIFY channels (docs/storage.md); the payload is the job id.
inline constexpr char kQueueChannel[] = "vantage_queue";
inline constexpr char kEventsChannel[] = "vantage_events";

class PgChangeFeed;

class PostgresStore final : public Store {
 public:
  PostgresStore(std::unique_ptr<ConnectionPool> pool, PostgresOptions options);
  ~PostgresStore() override;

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

  ChangeFeed* change_feed() override;

  ConnectionPool& pool() { return *pool_; }

 private:
  // The time leases are computed and compared in (postgres_store.h), as a
  // SQL expression: the database clock, or now_ms as a literal.
  std::string LeaseNowSql(int64_t now_ms) const;

  std::unique_ptr<ConnectionPool> pool_;
  PostgresOptions options_;
  std::unique_ptr<PgChangeFeed> feed_;
};

// --- values: every string column is bytea (postgres_store.h) ---

inline pqxx::binarystring Bytes(const std::string& s) {
  return pqxx::binarystring(s.data(), s.size());
}
// A bytea field as bytes; NULL reads as "".
inline std::string Str(const pqxx::field& f) {
  if (f.is_null()) return std::string();
  return pqxx::binarystring(f).str();
}
inline int64_t Int(const pqxx::field& f) {
  return f.is_null() ? 0 : f.as<int64_t>();
}
// Bytes decoded from hex (encode(x, 'hex') in SQL).
std::string FromHex(std::string_view hex);

// The database clock in ms since the epoch, as SQL.
inline constexpr char kDbNowMs[] =
    "(extract(epoch from clock_timestamp()) * 1000)::bigint";

// --- shared inside one transaction ---

// The columns JobFromRow reads, for SELECT and RETURNING lists of `jobs`.
extern const char kJobColumns[];
JobRecord JobFromRow(const pqxx::row& r);
// The job row with its scene ids and labels; NotFound if unknown.
absl::StatusOr<JobRecord> LoadJob(pqxx::transaction_base& t,
                                  const std::string& id);
// Which channels an append NOTIFYs at commit: vantage_events always;
// kAlsoQueued adds vantage_queue (the append of a QUEUED state event).
enum class Notify { kEvents, kAlsoQueued };
// Appends an event (seq = last + 1, the job row locked by the bump) and
// updates the job's snapshot, in one statement (one round trip).
absl::StatusOr<int64_t> AppendEventTx(pqxx::transaction_base& t,
                                      const std::string& job_id,
                                      const std::string& kind,
                                      const std::string& payload,
                                      int64_t now_ms,
                                      Notify notify = Notify::kEvents);
// FailedPrecondition: `lease` no longer holds `job_id`.
absl::Status LeaseLostError(const std::string& job_id, const Lease& lease);
// Locks the job row; OK while `lease` (owner and token) holds it RUNNING.
// Returns attempt and cancel_requested.
struct LeasedRow {
  int attempt = 0;
  bool cancel_requested = false;
};
absl::StatusOr<LeasedRow> CheckLease(pqxx::transaction_base& t,
                                     const std::string& job_id,
                                     const Lease& lease);
// Ends a job CANCELLED (cancel was requested) with a state event.
absl::Status FinishCancelledTx(pqxx::transaction_base& t,
                               const std::string& job_id, int attempt,
                               const std::string& why, int64_t now_ms);

// --- paging: newest first by rowid, the token is the last rowid seen ---

// CheckPageSize and PageCursor: storage/paging.h.

// --- schema (schema.cc) ---
int SchemaVersion();
// Migrates under pg_advisory_xact_lock; sets *created when it created the
// schema.
absl::Status Migrate(pqxx::connection& c, bool* created);

}  // namespace vantage::storage::postgres
