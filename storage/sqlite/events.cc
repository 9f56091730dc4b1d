// EventLog over SQLite. The seq of an event is the job's last_event_seq + 1
// in the same transaction, so a job's events have no gaps.

#include "storage/sqlite/sqlite_store_impl.h"

namespace vantage::storage::sqlite {

absl::StatusOr<int64_t> AppendEventTx(sqlite3* db, const std::string& job_id,
                                      const std::string& kind,
                                      const std::string& payload,
                                      int64_t now_ms) {
  Stmt q(db, "SELECT last_event_seq FROM jobs WHERE id = ?");
  q.Bind(1, job_id);
  ASSIGN_OR_RETURN(const bool row, q.Step());
  if (!row) return absl::NotFoundError(StrCat("no job '", job_id, "'"));
  const int64_t seq = q.Int(0) + 1;
  Stmt ins(db,
           "INSERT INTO events (job_id, seq, time_ms, kind, payload_json) "
           "VALUES (?, ?, ?, ?, ?)");
  ins.Bind(1, job_id).Bind(2, seq).Bind(3, now_ms).Bind(4, kind).Bind(5,
                                                                      payload);
  RETURN_IF_ERROR(ins.Run());
  const bool progress = kind == kEventProgress;
  Stmt up(db, progress ? "UPDATE jobs SET last_event_seq = ?, progress_json = "
                         "? WHERE id = ?"
                       : "UPDATE jobs SET last_event_seq = ? WHERE id = ?");
  if (progress) {
    up.Bind(1, seq).Bind(2, payload).Bind(3, job_id);
  } else {
    up.Bind(1, seq).Bind(2, job_id);
  }
  RETURN_IF_ERROR(up.Run());
  return seq;
}

absl::StatusOr<int64_t> SqliteStore::AppendEvent(const std::string& job_id,
                                                 const Lease& lease,
                                                 const std::string& kind,
                                                 const std::string& payload,
                                                 int64_t now_ms) {
  auto c = pool_->Acquire();
  WriteTxn txn(c.db());
  RETURN_IF_ERROR(txn.status());
  // Checked in the append's transaction, so a lease lost in between cannot
  // slip an event in.
  if (!lease.owner.empty()) {
    RETURN_IF_ERROR(CheckLease(c.db(), job_id, lease));
  }
  ASSIGN_OR_RETURN(const int64_t seq,
                   AppendEventTx(c.db(), job_id, kind, payload, now_ms));
  RETURN_IF_ERROR(txn.Commit());
  return seq;
}

absl::StatusOr<std::vector<EventRecord>> SqliteStore::ListEvents(
    const std::string& job_id, int64_t after_seq, int limit) {
  auto c = pool_->Acquire();
  Stmt s(c.db(),
         "SELECT seq, time_ms, kind, payload_json FROM events WHERE job_id = ? "
         "AND seq > ? ORDER BY seq LIMIT ?");
  s.Bind(1, job_id).Bind(2, after_seq).Bind(3, static_cast<int64_t>(limit));
  std::vector<EventRecord> out;
  while (true) {
    ASSIGN_OR_RETURN(const bool row, s.Step());
    if (!row) break;
    out.push_back({job_id, s.Int(0), s.Int(1), s.Text(2), s.Text(3)});
  }
  return out;
}

}  // namespace vantage::storage::sqlite
