// JobQueue over SQLite: the lease protocol (storage/job_queue.h). Every
// operation is one BEGIN IMMEDIATE transaction, so replicas sharing the
// file never lease a job twice.

#include "storage/sqlite/sqlite_store_impl.h"

namespace vantage::storage::sqlite {

absl::Status CheckLease(sqlite3* db, const std::string& job_id,
                        const Lease& lease) {
  Stmt q(db,
         "SELECT state, COALESCE(lease_owner, ''), lease_token FROM jobs "
         "WHERE id = ?");
  q.Bind(1, job_id);
  ASSIGN_OR_RETURN(const bool row, q.Step());
  if (!row) return absl::NotFoundError(StrCat("no job '", job_id, "'"));
  // The token, not only the owner: the same owner string may have leased
  // the job again since (storage/job_queue.h, Lease).
  if (q.Int(0) != static_cast<int64_t>(JobState::kRunning) ||
      q.Text(1) != lease.owner || q.Int(2) != lease.token) {
    return absl::FailedPreconditionError(
        StrCat("worker ", lease.owner, " (lease token ", lease.token,
               ") no longer holds the lease on job '", job_id, "'"));
  }
  return absl::OkStatus();
}

namespace {

// Inserts or replaces the job's artifacts by name, inside the caller's
// lease-checked transaction (CompleteJob, PutArtifacts).
absl::Status PutArtifactsTx(sqlite3* db, const std::string& job_id,
                            const std::vector<Artifact>& artifacts) {
  for (const Artifact& a : artifacts) {
    Stmt s(db,
           "INSERT OR REPLACE INTO artifacts (job_id, name, media_type, data) "
           "VALUES (?, ?, ?, ?)");
    s.Bind(1, job_id).Bind(2, a.name).Bind(3, a.media_type).BindBlob(4, a.data);
    RETURN_IF_ERROR(s.Run());
  }
  return absl::OkStatus();
}

}  // namespace

absl::Status FinishCancelledTx(sqlite3* db, const std::string& job_id,
                               int attempt, const std::string& why,
                               int64_t now_ms) {
  Stmt up(db,
          "UPDATE jobs SET state = ?, cancel_requested = 1, error = ?, "
          "finished_at_ms = ?, lease_owner = NULL, lease_expires_at_ms = 0 "
          "WHERE id = ?");
  up.Bind(1, static_cast<int64_t>(JobState::kCancelled))
      .Bind(2, why)
      .Bind(3, now_ms)
      .Bind(4, job_id);
  RETURN_IF_ERROR(up.Run());
  return AppendEventTx(db, job_id, kEventState,
                       StateEventJson(JobState::kCancelled, attempt, why),
                       now_ms)
      .status();
}

absl::StatusOr<std::optional<JobRecord>> SqliteStore::LeaseNextJob(
    const std::string& owner, int64_t now_ms, int64_t lease_ms,
    const std::vector<std::string>& types) {
  // "AND type IN (?, ?, ...)" when the caller runs only some job types.
  std::string only;
  if (!types.empty()) {
    only = " AND type IN (";
    for (size_t i = 0; i < types.size(); ++i) only += i == 0 ? "?" : ", ?";
    only += ")";
  }
  const auto bind_types = [&](Stmt& st) {
    for (size_t i = 0; i < types.size(); ++i)
      st.Bind(static_cast<int>(i + 1), types[i]);
  };
  auto c = pool_->Acquire();
  sqlite3* db = c.db();
  // Cheap read first: idle workers poll, and most polls find nothing.
  {
    Stmt any(db,
             "SELECT EXISTS (SELECT 1 FROM jobs WHERE state = 1" + only + ")");
    bind_types(any);
    ASSIGN_OR_RETURN(const bool row, any.Step());
    if (!row || any.Int(0) == 0) return std::optional<JobRecord>();
  }
  WriteTxn txn(db);
  RETURN_IF_ERROR(txn.status());
  while (true) {
    Stmt q(db,
           "SELECT id, attempt, cancel_requested FROM jobs WHERE state = 1" +
               only + " ORDER BY created_at_ms, rowid LIMIT 1");
    bind_types(q);
    ASSIGN_OR_RETURN(const bool row, q.Step());
    if (!row) {
      RETURN_IF_ERROR(txn.Commit());  // keeps the cancellations below
      return std::optional<JobRecord>();
    }
    const std::string id = q.Text(0);
    const int attempt = static_cast<int>(q.Int(1));
    if (q.Int(2) != 0) {
      // Queued with cancel requested: left by an older vantaged, which
      // re-queued cancelled jobs. Never start it again.
      RETURN_IF_ERROR(FinishCancelledTx(
          db, id, attempt, "cancelled while queued for a retry", now_ms));
      continue;
    }
    Stmt up(db,
            "UPDATE jobs SET state = 2, attempt = ?, lease_owner = ?, "
            "lease_expires_at_ms = ?, started_at_ms = ?, "
            "lease_token = lease_token + 1 WHERE id = ?");
    up.Bind(1, static_cast<int64_t>(attempt + 1))
        .Bind(2, owner)
        .Bind(3, now_ms + lease_ms)
        .Bind(4, now_ms)
        .Bind(5, id);
    RETURN_IF_ERROR(up.Run());
    RETURN_IF_ERROR(
        AppendEventTx(db, id, kEventState,
                      StateEventJson(JobState::kRunning, attempt + 1,
                                     StrCat("started by ", owner)),
                      now_ms)
            .status());
    ASSIGN_OR_RETURN(JobRecord job, LoadJob(db, id));
    RETURN_IF_ERROR(txn.Commit());
    return std::optional<JobRecord>(std::move(job));
  }
}

absl::StatusOr<bool> SqliteStore::Heartbeat(const std::string& job_id,
                                            const Lease& lease, int64_t now_ms,
                                            int64_t lease_ms) {
  auto c = pool_->Acquire();
  Stmt up(c.db(),
          "UPDATE jobs SET lease_expires_at_ms = ? WHERE id = ? AND state = 2 "
          "AND lease_owner = ? AND lease_token = ? RETURNING cancel_requested");
  up.Bind(1, now_ms + lease_ms)
      .Bind(2, job_id)
      .Bind(3, lease.owner)
      .Bind(4, lease.token);
  ASSIGN_OR_RETURN(const bool row, up.Step());
  if (!row) {
    return absl::FailedPreconditionError(
        StrCat("lease on job '", job_id, "' lost by ", lease.owner,
               " (lease token ", lease.token, ")"));
  }
  const bool cancel = up.Int(0) != 0;
  RETURN_IF_ERROR(up.Run());  // finish the statement
  return cancel;
}

absl::Status SqliteStore::CompleteJob(const std::string& job_id,
                                      const Lease& lease,
                                      const JobCompletion& done,
                                      int64_t now_ms) {
  if (!IsTerminal(done.state)) {
    return absl::InvalidArgumentError("completion state must be terminal");
  }
  auto c = pool_->Acquire();
  sqlite3* db = c.db();
  WriteTxn txn(db);
  RETURN_IF_ERROR(txn.status());
  RETURN_IF_ERROR(CheckLease(db, job_id, lease));
  RETURN_IF_ERROR(PutArtifactsTx(db, job_id, done.artifacts));
  for (const auto& [kind, payload] : done.events) {
    RETURN_IF_ERROR(AppendEventTx(db, job_id, kind, payload, now_ms).status());
  }
  Stmt up(db,
          "UPDATE jobs SET state = ?, error = ?, result_json = ?, "
          "finished_at_ms = ?, lease_owner = NULL, lease_expires_at_ms = 0 "
          "WHERE id = ?");
  up.Bind(1, static_cast<int64_t>(done.state))
      .Bind(2, done.error)
      .Bind(3, done.result_json)
      .Bind(4, now_ms)
      .Bind(5, job_id);
  RETURN_IF_ERROR(up.Run());
  return txn.Commit();
}

absl::Status SqliteStore::PutArtifacts(const std::string& job_id,
                                       const Lease& lease,
                                       const std::vector<Artifact>& artifacts) {
  auto c = pool_->Acquire();
  sqlite3* db = c.db();
  WriteTxn txn(db);
  RETURN_IF_ERROR(txn.status());
  RETURN_IF_ERROR(CheckLease(db, job_id, lease));
  RETURN_IF_ERROR(PutArtifactsTx(db, job_id, artifacts));
  return txn.Commit();
}

absl::Status SqliteStore::ReleaseJob(const std::string& job_id,
                                     const Lease& lease,
                                     const std::string& reason,
                                     int64_t now_ms) {
  auto c = pool_->Acquire();
  sqlite3* db = c.db();
  WriteTxn txn(db);
  RETURN_IF_ERROR(txn.status());
  RETURN_IF_ERROR(CheckLease(db, job_id, lease));
  Stmt q(db, "SELECT attempt, cancel_requested FROM jobs WHERE id = ?");
  q.Bind(1, job_id);
  ASSIGN_OR_RETURN(const bool row, q.Step());
  if (!row) return absl::NotFoundError(StrCat("no job '", job_id, "'"));
  const int attempt = static_cast<int>(q.Int(0));
  if (q.Int(1) != 0) {
    RETURN_IF_ERROR(FinishCancelledTx(
        db, job_id, attempt,
        StrCat("cancelled (released by ", lease.owner, ": ", reason, ")"),
        now_ms));
    return txn.Commit();
  }
  const int requeued_attempt = attempt > 0 ? attempt - 1 : 0;
  Stmt up(db,
          "UPDATE jobs SET state = 1, attempt = ?, lease_owner = NULL, "
          "lease_expires_at_ms = 0 WHERE id = ?");
  up.Bind(1, static_cast<int64_t>(requeued_attempt)).Bind(2, job_id);
  RETURN_IF_ERROR(up.Run());
  RETURN_IF_ERROR(
      AppendEventTx(db, job_id, kEventState,
                    StateEventJson(JobState::kQueued, requeued_attempt, reason),
                    now_ms)
          .status());
  return txn.Commit();
}

absl::StatusOr<int> SqliteStore::ReapExpiredLeases(int64_t now_ms) {
  auto c = pool_->Acquire();
  sqlite3* db = c.db();
  {
    Stmt peek(db,
              "SELECT 1 FROM jobs WHERE state = 2 AND lease_expires_at_ms < ? "
              "LIMIT 1");
    peek.Bind(1, now_ms);
    ASSIGN_OR_RETURN(const bool any, peek.Step());
    if (!any) return 0;
  }
  WriteTxn txn(db);
  RETURN_IF_ERROR(txn.status());
  struct Expired {
    std::string id, owner;
    int attempt, max_attempts;
    bool cancel_requested;
  };
  std::vector<Expired> expired;
  {
    Stmt q(db,
           "SELECT id, COALESCE(lease_owner, ''), attempt, max_attempts, "
           "cancel_requested FROM jobs "
           "WHERE state = 2 AND lease_expires_at_ms < ?");
    q.Bind(1, now_ms);
    while (true) {
      ASSIGN_OR_RETURN(const bool row, q.Step());
      if (!row) break;
      expired.push_back({q.Text(0), q.Text(1), static_cast<int>(q.Int(2)),
                         static_cast<int>(q.Int(3)), q.Int(4) != 0});
    }
  }
  for (const Expired& e : expired) {
    if (e.cancel_requested) {
      // The worker died before it saw the cancel: running it again would
      // do work nobody wants (and end FAILED, not CANCELLED, at the last
      // attempt).
      RETURN_IF_ERROR(FinishCancelledTx(
          db, e.id, e.attempt,
          StrCat("cancelled; worker ", e.owner,
                 " stopped renewing its lease before it stopped the job"),
          now_ms));
    } else if (e.attempt >= e.max_attempts) {
      const std::string why =
          StrCat("worker ", e.owner, " stopped renewing its lease; attempt ",
                 e.attempt, " of ", e.max_attempts, ", giving up");
      Stmt up(db,
              "UPDATE jobs SET state = 4, error = ?, finished_at_ms = ?, "
              "lease_owner = NULL, lease_expires_at_ms = 0 WHERE id = ?");
      up.Bind(1, why).Bind(2, now_ms).Bind(3, e.id);
      RETURN_IF_ERROR(up.Run());
      RETURN_IF_ERROR(
          AppendEventTx(db, e.id, kEventState,
                        StateEventJson(JobState::kFailed, e.attempt, why),
                        now_ms)
              .status());
    } else {
      const std::string why = StrCat("re-queued: worker ", e.owner,
                                     " stopped renewing its lease (attempt ",
                                     e.attempt, " of ", e.max_attempts, ")");
      Stmt up(db,
              "UPDATE jobs SET state = 1, lease_owner = NULL, "
              "lease_expires_at_ms = 0 WHERE id = ?");
      up.Bind(1, e.id);
      RETURN_IF_ERROR(up.Run());
      RETURN_IF_ERROR(
          AppendEventTx(db, e.id, kEventState,
                        StateEventJson(JobState::kQueued, e.attempt, why),
                        now_ms)
              .status());
    }
  }
  RETURN_IF_ERROR(txn.Commit());
  return static_cast<int>(expired.size());
}

}  // namespace vantage::storage::sqlite
