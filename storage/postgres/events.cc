// EventLog over PostgreSQL. The seq of an event is the job's
// last_event_seq + 1, bumped by an UPDATE that locks the job row until
// commit, so concurrent appends to one job (from any replica) serialise and
// a job's events have no gaps.

#include "storage/postgres/pg_store_impl.h"

namespace vantage::storage::postgres {

absl::StatusOr<int64_t> AppendEventTx(pqxx::transaction_base& t,
                                      const std::string& job_id,
                                      const std::string& kind,
                                      const std::string& payload,
                                      int64_t now_ms) {
  const bool progress = kind == kEventProgress;
  const pqxx::result r =
      progress
          ? t.exec_params(
                "UPDATE jobs SET last_event_seq = last_event_seq + 1, "
                "progress_json = $2 WHERE id = $1 RETURNING last_event_seq",
                Bytes(job_id), Bytes(payload))
          : t.exec_params(
                "UPDATE jobs SET last_event_seq = last_event_seq + 1 "
                "WHERE id = $1 RETURNING last_event_seq",
                Bytes(job_id));
  if (r.empty()) return absl::NotFoundError(StrCat("no job '", job_id, "'"));
  const int64_t seq = Int(r[0][0]);
  t.exec_params(
      "INSERT INTO events (job_id, seq, time_ms, kind, payload_json) "
      "VALUES ($1, $2, $3, $4, $5)",
      Bytes(job_id), seq, now_ms, Bytes(kind), Bytes(payload));
  // Delivered at commit, so a woken watcher finds the event
  // (storage/change_feed.h). Job ids are generated ASCII (storage/ids.h).
  t.exec_params("SELECT pg_notify($1, $2)", kEventsChannel, job_id);
  return seq;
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
        pqxx::work t(c);
        // In the append's transaction (the row stays locked), so a lease
        // lost in between cannot slip an event in.
        if (!lease.owner.empty()) {
          RETURN_IF_ERROR(CheckLease(t, job_id, lease).status());
        }
        ASSIGN_OR_RETURN(const int64_t seq,
                         AppendEventTx(t, job_id, kind, payload, now_ms));
        t.commit();
        return seq;
      });
}

absl::StatusOr<std::vector<EventRecord>> PostgresStore::ListEvents(
    const std::string& job_id, int64_t after_seq, int limit) {
  using Out = std::vector<EventRecord>;
  return pool_->Call<Out>(
      Retry::kOnceIfBroken, [&](pqxx::connection& c) -> absl::StatusOr<Out> {
        pqxx::read_transaction t(c);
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
