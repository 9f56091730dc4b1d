// EventLog over PostgreSQL. The seq of an event is the job's
// last_event_seq + 1, bumped by an UPDATE that locks the job row until
// commit, so concurrent appends to one job (from any replica) serialise and
// a job's events have no gaps.

#include "storage/postgres/pg_store_impl.h"

namespace vantage::storage::postgres {

namespace {

// One statement for the whole append: bump the job's seq (locking its row
// until commit, and checking `lease_check` on the row the UPDATE locked),
// insert the event with that seq, NOTIFY vantage_events (and vantage_queue
// with kAlsoQueued). One round trip where the bump, the insert and each
// NOTIFY used to be one each: a tiny job writes about 15 events, and on a
// loaded machine the round trips, not the statements, were the cost
// (docs/replicas.md). $1 job id (bytea), $2 the same id as text (the NOTIFY
// payload), $3 time_ms, $4 kind, $5 payload; the lease check's $6, $7.
std::string AppendSql(bool progress, bool lease_check, Notify notify) {
  return StrCat(
      "WITH bumped AS (UPDATE jobs SET last_event_seq = last_event_seq + 1",
      progress ? ", progress_json = $5" : "", " WHERE id = $1",
      lease_check ? " AND state = 2 AND lease_owner = $6 AND lease_token = $7"
                  : "",
      " RETURNING last_event_seq), "
      "added AS (INSERT INTO events (job_id, seq, time_ms, kind, "
      "payload_json) SELECT $1, last_event_seq, $3, $4, $5 FROM bumped "
      "RETURNING seq) "
      "SELECT seq, pg_notify('",
      kEventsChannel, "', $2::text)",
      notify == Notify::kAlsoQueued
          ? StrCat(", pg_notify('", kQueueChannel, "', $2::text)")
          : "",
      " FROM added");
}

}  // namespace

absl::StatusOr<int64_t> AppendEventTx(pqxx::transaction_base& t,
                                      const std::string& job_id,
                                      const std::string& kind,
                                      const std::string& payload,
                                      int64_t now_ms, Notify notify) {
  // The NOTIFYs are delivered at commit, so a woken watcher finds the event
  // (storage/change_feed.h). Job ids are generated ASCII (storage/ids.h).
  const pqxx::result r =
      t.exec_params(AppendSql(kind == kEventProgress, false, notify),
                    Bytes(job_id), job_id, now_ms, Bytes(kind), Bytes(payload));
  if (r.empty()) return absl::NotFoundError(StrCat("no job '", job_id, "'"));
  return Int(r[0][0]);
}

absl::StatusOr<int64_t> PostgresStore::AppendEvent(const std::string& job_id,
                                                   const Lease& lease,
                                                   const std::string& kind,
                                                   const std::string& payload,
                                                   int64_t now_ms) {
  // Not retried: an append that committed before the connection broke
  // would be appended twice.
  return pool_->Call<int64_t>(
      Retry::kNever, [&](pqxx::connection& c) -> absl::StatusOr<int64_t> {
        // One statement, so its own transaction: the lease is checked on
        // the row the bump locks (READ COMMITTED re-reads a row changed
        // concurrently before it updates it), so a lease lost in between
        // cannot slip an event in.
        pqxx::nontransaction t(c);
        const bool checked = !lease.owner.empty();
        const pqxx::result r =
            checked
                ? t.exec_params(
                      AppendSql(kind == kEventProgress, true, Notify::kEvents),
                      Bytes(job_id), job_id, now_ms, Bytes(kind),
                      Bytes(payload), Bytes(lease.owner), lease.token)
                : t.exec_params(
                      AppendSql(kind == kEventProgress, false, Notify::kEvents),
                      Bytes(job_id), job_id, now_ms, Bytes(kind),
                      Bytes(payload));
        if (!r.empty()) return Int(r[0][0]);
        // Nothing appended: say why (the job may be gone, or the lease).
        if (!checked ||
            t.exec_params("SELECT 1 FROM jobs WHERE id = $1", Bytes(job_id))
                .empty()) {
          return absl::NotFoundError(StrCat("no job '", job_id, "'"));
        }
        return LeaseLostError(job_id, lease);
      });
}

absl::StatusOr<std::vector<EventRecord>> PostgresStore::ListEvents(
    const std::string& job_id, int64_t after_seq, int limit) {
  using Out = std::vector<EventRecord>;
  return pool_->Call<Out>(
      Retry::kOnceIfBroken, [&](pqxx::connection& c) -> absl::StatusOr<Out> {
        pqxx::nontransaction t(c);  // one statement: one snapshot
        // A negative limit is no limit, as in SQLite.
        const pqxx::result r =
            limit < 0
                ? t.exec_params(
                      "SELECT seq, time_ms, kind, payload_json FROM events "
                      "WHERE job_id = $1 AND seq > $2 ORDER BY seq",
                      Bytes(job_id), after_seq)
                : t.exec_params(
                      "SELECT seq, time_ms, kind, payload_json FROM events "
                      "WHERE job_id = $1 AND seq > $2 ORDER BY seq LIMIT $3",
                      Bytes(job_id), after_seq, limit);
        Out out;
        out.reserve(r.size());
        for (const pqxx::row& row : r) {
          out.push_back(
              {job_id, Int(row[0]), Int(row[1]), Str(row[2]), Str(row[3])});
        }
        return out;
      });
}

}  // namespace vantage::storage::postgres
