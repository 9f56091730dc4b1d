// JobQueue over PostgreSQL: the lease protocol (storage/job_queue.h). A job
// is leased with SELECT ... FOR UPDATE SKIP LOCKED, so replicas leasing at
// once each take a different job without waiting on each other; every
// lease-checked write locks the job row and checks owner and fencing token
// in its own transaction. Lease times follow options_.lease_clock
// (postgres_store.h).

#include "storage/postgres/pg_store_impl.h"

namespace vantage::storage::postgres {

std::string PostgresStore::LeaseNowSql(int64_t now_ms) const {
  // An integer literal (not a parameter): the statements that use it have
  // no parameter slot for a clock they may not read.
  if (options_.lease_clock == LeaseClock::kCaller) {
    return StrCat("(", now_ms, "::bigint)");
  }
  return kDbNowMs;
}

absl::Status LeaseLostError(const std::string& job_id, const Lease& lease) {
  return absl::FailedPreconditionError(
      StrCat("worker ", lease.owner, " (lease token ", lease.token,
             ") no longer holds the lease on job '", job_id, "'"));
}

absl::StatusOr<LeasedRow> CheckLease(pqxx::transaction_base& t,
                                     const std::string& job_id,
                                     const Lease& lease) {
  const pqxx::result r = t.exec_params(
      "SELECT state, lease_owner, lease_token, attempt, cancel_requested "
      "FROM jobs WHERE id = $1 FOR UPDATE",
      Bytes(job_id));
  if (r.empty()) return absl::NotFoundError(StrCat("no job '", job_id, "'"));
  // The token, not only the owner: the same owner string may have leased
  // the job again since (storage/job_queue.h, Lease).
  if (Int(r[0][0]) != static_cast<int64_t>(JobState::kRunning) ||
      r[0][1].is_null() || Str(r[0][1]) != lease.owner ||
      Int(r[0][2]) != lease.token) {
    return LeaseLostError(job_id, lease);
  }
  return LeasedRow{static_cast<int>(Int(r[0][3])), r[0][4].as<bool>()};
}

namespace {

// Inserts or replaces the job's artifacts by name, inside the caller's
// lease-checked transaction (CompleteJob, PutArtifacts).
void PutArtifactsTx(pqxx::transaction_base& t, const std::string& job_id,
                    const std::vector<Artifact>& artifacts) {
  for (const Artifact& a : artifacts) {
    t.exec_params(
        "INSERT INTO artifacts (job_id, name, media_type, data) "
        "VALUES ($1, $2, $3, $4) ON CONFLICT (job_id, name) DO UPDATE SET "
        "media_type = excluded.media_type, data = excluded.data",
        Bytes(job_id), Bytes(a.name), Bytes(a.media_type), Bytes(a.data));
  }
}

}  // namespace

absl::Status FinishCancelledTx(pqxx::transaction_base& t,
                               const std::string& job_id, int attempt,
                               const std::string& why, int64_t now_ms) {
  t.exec_params(
      "UPDATE jobs SET state = $1, cancel_requested = true, error = $2, "
      "finished_at_ms = $3, lease_owner = NULL, lease_expires_at_ms = 0 "
      "WHERE id = $4",
      static_cast<int64_t>(JobState::kCancelled), Bytes(why), now_ms,
      Bytes(job_id));
  return AppendEventTx(t, job_id, kEventState,
                       StateEventJson(JobState::kCancelled, attempt, why),
                       now_ms)
      .status();
}

absl::StatusOr<std::optional<JobRecord>> PostgresStore::LeaseNextJob(
    const std::string& owner, int64_t now_ms, int64_t lease_ms,
    const std::vector<std::string>& types) {
  // "AND type IN ($1, $2, ...)" when the caller runs only some job types.
  std::string only;
  std::vector<pqxx::binarystring> type_bytes;
  for (const std::string& type : types) {
    type_bytes.push_back(Bytes(type));
    only += StrCat(type_bytes.size() == 1 ? " AND type IN ($" : ", $",
                   type_bytes.size());
  }
  if (!only.empty()) only += ")";
  using Out = std::optional<JobRecord>;
  // Not retried: a lease that committed before the connection broke would
  // be followed by a second one (the first expires and is reaped).
  return pool_->Call<Out>(
      Retry::kNever, [&](pqxx::connection& c) -> absl::StatusOr<Out> {
        pqxx::work t(c);
        while (true) {
          const pqxx::result q = t.exec_params(
              StrCat("SELECT id, attempt, cancel_requested FROM jobs WHERE "
                     "state = 1",
                     only,
                     " ORDER BY created_at_ms, rowid LIMIT 1 "
                     "FOR UPDATE SKIP LOCKED"),
              pqxx::prepare::make_dynamic_params(type_bytes));
          if (q.empty()) {
            t.commit();  // keeps the cancellations below
            return Out();
          }
          const std::string id = Str(q[0][0]);
          const int attempt = static_cast<int>(Int(q[0][1]));
          if (q[0][2].as<bool>()) {
            // Queued with cancel requested (an older vantaged re-queued
            // cancelled jobs): never start it again.
            RETURN_IF_ERROR(FinishCancelledTx(
                t, id, attempt, "cancelled while queued for a retry", now_ms));
            continue;
          }
          // RETURNING the row instead of reading it back, and the lease
          // clock inline: 5 round trips per lease instead of 9.
          const pqxx::result u = t.exec_params(
              StrCat("UPDATE jobs SET state = 2, attempt = $1, lease_owner = "
                     "$2, lease_expires_at_ms = ",
                     LeaseNowSql(now_ms),
                     " + $3, started_at_ms = $4, lease_token = lease_token + "
                     "1 WHERE id = $5 RETURNING ",
                     kJobColumns),
              attempt + 1, Bytes(owner), lease_ms, now_ms, Bytes(id));
          JobRecord job = JobFromRow(u[0]);
          ASSIGN_OR_RETURN(
              job.last_event_seq,
              AppendEventTx(t, id, kEventState,
                            StateEventJson(JobState::kRunning, attempt + 1,
                                           StrCat("started by ", owner)),
                            now_ms));
          t.commit();
          return Out(std::move(job));
        }
      });
}

absl::StatusOr<bool> PostgresStore::Heartbeat(const std::string& job_id,
                                              const Lease& lease,
                                              int64_t now_ms,
                                              int64_t lease_ms) {
  // Idempotent: extending a lease twice is extending it once.
  // One statement (its own transaction): one round trip per beat.
  return pool_->Call<bool>(
      Retry::kOnceIfBroken, [&](pqxx::connection& c) -> absl::StatusOr<bool> {
        pqxx::nontransaction t(c);
        const pqxx::result r = t.exec_params(
            StrCat(
                "UPDATE jobs SET lease_expires_at_ms = ", LeaseNowSql(now_ms),
                " + $1 WHERE id = $2 AND state = 2 AND lease_owner = $3 "
                "AND lease_token = $4 RETURNING cancel_requested"),
            lease_ms, Bytes(job_id), Bytes(lease.owner), lease.token);
        if (r.empty()) {
          return absl::FailedPreconditionError(
              StrCat("lease on job '", job_id, "' lost by ", lease.owner,
                     " (lease token ", lease.token, ")"));
        }
        return r[0][0].as<bool>();
      });
}

absl::Status PostgresStore::CompleteJob(const std::string& job_id,
                                        const Lease& lease,
                                        const JobCompletion& done,
                                        int64_t now_ms) {
  if (!IsTerminal(done.state)) {
    return absl::InvalidArgumentError("completion state must be terminal");
  }
  return pool_->Run(Retry::kNever, [&](pqxx::connection& c) -> absl::Status {
    pqxx::work t(c);
    // The lease check is the final UPDATE's WHERE, done first: it locks the
    // row as CheckLease's FOR UPDATE did, and saves that round trip. The
    // events below bump last_event_seq of the row this transaction holds.
    const pqxx::result u = t.exec_params(
        "UPDATE jobs SET state = $1, error = $2, result_json = $3, "
        "finished_at_ms = $4, lease_owner = NULL, lease_expires_at_ms = 0 "
        "WHERE id = $5 AND state = 2 AND lease_owner = $6 AND lease_token = "
        "$7 RETURNING 1",
        static_cast<int64_t>(done.state), Bytes(done.error),
        Bytes(done.result_json), now_ms, Bytes(job_id), Bytes(lease.owner),
        lease.token);
    if (u.empty()) {
      if (t.exec_params("SELECT 1 FROM jobs WHERE id = $1", Bytes(job_id))
              .empty()) {
        return absl::NotFoundError(StrCat("no job '", job_id, "'"));
      }
      return LeaseLostError(job_id, lease);
    }
    PutArtifactsTx(t, job_id, done.artifacts);
    for (const auto& [kind, payload] : done.events) {
      RETURN_IF_ERROR(AppendEventTx(t, job_id, kind, payload, now_ms).status());
    }
    t.commit();
    return absl::OkStatus();
  });
}

absl::Status PostgresStore::PutArtifacts(
    const std::string& job_id, const Lease& lease,
    const std::vector<Artifact>& artifacts) {
  return pool_->Run(Retry::kNever, [&](pqxx::connection& c) -> absl::Status {
    pqxx::work t(c);
    RETURN_IF_ERROR(CheckLease(t, job_id, lease).status());
    PutArtifactsTx(t, job_id, artifacts);
    t.commit();
    return absl::OkStatus();
  });
}

absl::Status PostgresStore::ReleaseJob(const std::string& job_id,
                                       const Lease& lease,
                                       const std::string& reason,
                                       int64_t now_ms) {
  return pool_->Run(Retry::kNever, [&](pqxx::connection& c) -> absl::Status {
    pqxx::work t(c);
    ASSIGN_OR_RETURN(const LeasedRow row, CheckLease(t, job_id, lease));
    if (row.cancel_requested) {
      RETURN_IF_ERROR(FinishCancelledTx(
          t, job_id, row.attempt,
          StrCat("cancelled (released by ", lease.owner, ": ", reason, ")"),
          now_ms));
      t.commit();
      return absl::OkStatus();
    }
    const int requeued_attempt = row.attempt > 0 ? row.attempt - 1 : 0;
    t.exec_params(
        "UPDATE jobs SET state = 1, attempt = $1, lease_owner = NULL, "
        "lease_expires_at_ms = 0 WHERE id = $2",
        requeued_attempt, Bytes(job_id));
    RETURN_IF_ERROR(AppendEventTx(t, job_id, kEventState,
                                  StateEventJson(JobState::kQueued,
                                                 requeued_attempt, reason),
                                  now_ms, Notify::kAlsoQueued)
                        .status());
    t.commit();
    return absl::OkStatus();
  });
}

absl::StatusOr<int> PostgresStore::ReapExpiredLeases(int64_t now_ms) {
  // Idempotent: a second run finds nothing left to reap.
  const std::string expired =
      StrCat("FROM jobs WHERE state = 2 AND lease_expires_at_ms < ",
             LeaseNowSql(now_ms));
  return pool_->Call<int>(
      Retry::kOnceIfBroken, [&](pqxx::connection& c) -> absl::StatusOr<int> {
        // Every replica runs this every --poll-ms and almost always finds
        // nothing: one statement outside a transaction says so (one round
        // trip instead of four); only then the locking transaction.
        if (pqxx::nontransaction(c)
                .exec(StrCat("SELECT 1 ", expired, " LIMIT 1"))
                .empty()) {
          return 0;
        }
        pqxx::work t(c);
        // SKIP LOCKED: a row locked by its worker's completion or by another
        // reaper is not expired for us; the next pass sees it.
        const pqxx::result q =
            t.exec(StrCat("SELECT id, lease_owner, attempt, max_attempts, "
                          "cancel_requested ",
                          expired, " FOR UPDATE SKIP LOCKED"));
        for (const pqxx::row& row : q) {
          const std::string id = Str(row[0]);
          const std::string owner = Str(row[1]);
          const int attempt = static_cast<int>(Int(row[2]));
          const int max_attempts = static_cast<int>(Int(row[3]));
          if (row[4].as<bool>()) {
            // The worker died before it saw the cancel: running it again
            // would do work nobody wants.
            RETURN_IF_ERROR(FinishCancelledTx(
                t, id, attempt,
                StrCat("cancelled; worker ", owner,
                       " stopped renewing its lease before it stopped the job"),
                now_ms));
          } else if (attempt >= max_attempts) {
            const std::string why = StrCat(
                "worker ", owner, " stopped renewing its lease; attempt ",
                attempt, " of ", max_attempts, ", giving up");
            t.exec_params(
                "UPDATE jobs SET state = 4, error = $1, finished_at_ms = $2, "
                "lease_owner = NULL, lease_expires_at_ms = 0 WHERE id = $3",
                Bytes(why), now_ms, Bytes(id));
            RETURN_IF_ERROR(
                AppendEventTx(t, id, kEventState,
                              StateEventJson(JobState::kFailed, attempt, why),
                              now_ms)
                    .status());
          } else {
            const std::string why =
                StrCat("re-queued: worker ", owner,
                       " stopped renewing its lease (attempt ", attempt, " of ",
                       max_attempts, ")");
            t.exec_params(
                "UPDATE jobs SET state = 1, lease_owner = NULL, "
                "lease_expires_at_ms = 0 WHERE id = $1",
                Bytes(id));
            RETURN_IF_ERROR(
                AppendEventTx(t, id, kEventState,
                              StateEventJson(JobState::kQueued, attempt, why),
                              now_ms, Notify::kAlsoQueued)
                    .status());
          }
        }
        t.commit();
        return static_cast<int>(q.size());
      });
}

}  // namespace vantage::storage::postgres
