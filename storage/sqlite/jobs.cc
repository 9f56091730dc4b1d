// JobQueue over SQLite: submitting, reading, listing, cancelling and
// deleting jobs. The lease protocol is in queue.cc.

#include <nlohmann/json.hpp>

#include "storage/ids.h"
#include "storage/sqlite/sqlite_store_impl.h"

namespace vantage::storage::sqlite {

namespace {

// Scene ids and labels come with the row (one statement per job, also in
// lists): scene ids in position order, labels as a JSON object.
constexpr char kJobColumns[] =
    "id, type, state, params_json, COALESCE(idempotency_key, ''), attempt, "
    "max_attempts, COALESCE(lease_owner, ''), lease_expires_at_ms, "
    "cancel_requested, error, result_json, progress_json, created_at_ms, "
    "started_at_ms, finished_at_ms, last_event_seq, "
    "(SELECT json_group_array(scene_id) FROM (SELECT scene_id FROM "
    "job_scenes WHERE job_id = jobs.id ORDER BY position)), "
    "(SELECT json_group_object(key, value) FROM job_labels "
    "WHERE job_id = jobs.id), lease_token";
constexpr int kJobRowidColumn = 20;  // appended by ListJobs

JobRecord JobFromRow(const Stmt& s) {
  JobRecord j;
  j.id = s.Text(0);
  j.type = s.Text(1);
  j.state = static_cast<JobState>(s.Int(2));
  j.params_json = s.Text(3);
  j.idempotency_key = s.Text(4);
  j.attempt = static_cast<int>(s.Int(5));
  j.max_attempts = static_cast<int>(s.Int(6));
  j.lease_owner = s.Text(7);
  j.lease_expires_at_ms = s.Int(8);
  j.cancel_requested = s.Int(9) != 0;
  j.error = s.Text(10);
  j.result_json = s.Text(11);
  j.progress_json = s.Text(12);
  j.created_at_ms = s.Int(13);
  j.started_at_ms = s.Int(14);
  j.finished_at_ms = s.Int(15);
  j.last_event_seq = s.Int(16);
  j.lease_token = s.Int(19);
  // SQLite's json functions always produce valid JSON; no exceptions.
  const auto ids = nlohmann::json::parse(s.Text(17), nullptr, false);
  if (ids.is_array()) {
    for (const auto& id : ids) j.scene_ids.push_back(id.get<std::string>());
  }
  const auto labels = nlohmann::json::parse(s.Text(18), nullptr, false);
  if (labels.is_object()) {
    for (const auto& [k, v] : labels.items()) {
      j.labels[k] = v.get<std::string>();
    }
  }
  return j;
}

// Whether a retried submit asks for the same job.
bool SameRequest(const JobRecord& existing, const NewJob& job) {
  return existing.type == job.type && existing.scene_ids == job.scene_ids &&
         existing.params_json == job.params_json &&
         existing.labels == job.labels;
}

}  // namespace

absl::StatusOr<JobRecord> LoadJob(sqlite3* db, const std::string& id) {
  Stmt s(db, StrCat("SELECT ", kJobColumns, " FROM jobs WHERE id = ?"));
  s.Bind(1, id);
  ASSIGN_OR_RETURN(const bool row, s.Step());
  if (!row) return absl::NotFoundError(StrCat("no job '", id, "'"));
  return JobFromRow(s);
}

absl::StatusOr<SubmitOutcome> SqliteStore::SubmitJob(const NewJob& job,
                                                     int64_t now_ms) {
  for (const auto& [key, value] : job.labels) {
    if (key.empty()) return absl::InvalidArgumentError("empty label key");
  }
  auto c = pool_->Acquire();
  sqlite3* db = c.db();
  WriteTxn txn(db);
  RETURN_IF_ERROR(txn.status());
  if (!job.idempotency_key.empty()) {
    Stmt q(db, "SELECT id FROM jobs WHERE idempotency_key = ?");
    q.Bind(1, job.idempotency_key);
    ASSIGN_OR_RETURN(const bool row, q.Step());
    if (row) {
      ASSIGN_OR_RETURN(JobRecord existing, LoadJob(db, q.Text(0)));
      if (!SameRequest(existing, job)) {
        return absl::AlreadyExistsError(
            StrCat("idempotency key '", job.idempotency_key,
                   "' was already used for job ", existing.id,
                   " with different type/scenes/params/labels"));
      }
      return SubmitOutcome{std::move(existing), false};
    }
  }
  for (const std::string& sid : job.scene_ids) {
    Stmt q(db, "SELECT 1 FROM scenes WHERE id = ?");
    q.Bind(1, sid);
    ASSIGN_OR_RETURN(const bool row, q.Step());
    if (!row) return absl::NotFoundError(StrCat("no scene '", sid, "'"));
  }
  const std::string id = NewId("job");
  Stmt ins(db,
           "INSERT INTO jobs (id, type, state, params_json, idempotency_key, "
           "max_attempts, created_at_ms) VALUES (?, ?, ?, ?, ?, ?, ?)");
  ins.Bind(1, id)
      .Bind(2, job.type)
      .Bind(3, static_cast<int64_t>(JobState::kQueued))
      .Bind(4, job.params_json)
      .BindOrNull(5, job.idempotency_key)
      .Bind(6, static_cast<int64_t>(job.max_attempts))
      .Bind(7, now_ms);
  RETURN_IF_ERROR(ins.Run());
  for (size_t i = 0; i < job.scene_ids.size(); ++i) {
    Stmt js(db,
            "INSERT INTO job_scenes (job_id, position, scene_id) "
            "VALUES (?, ?, ?)");
    js.Bind(1, id).Bind(2, static_cast<int64_t>(i)).Bind(3, job.scene_ids[i]);
    RETURN_IF_ERROR(js.Run());
  }
  for (const auto& [key, value] : job.labels) {
    Stmt jl(db, "INSERT INTO job_labels (job_id, key, value) VALUES (?, ?, ?)");
    jl.Bind(1, id).Bind(2, key).Bind(3, value);
    RETURN_IF_ERROR(jl.Run());
  }
  const std::string ev = job.queued_event_json.empty()
                             ? StateEventJson(JobState::kQueued, 0, "")
                             : job.queued_event_json;
  RETURN_IF_ERROR(AppendEventTx(db, id, kEventState, ev, now_ms).status());
  ASSIGN_OR_RETURN(JobRecord rec, LoadJob(db, id));
  RETURN_IF_ERROR(txn.Commit());
  return SubmitOutcome{std::move(rec), true};
}

absl::StatusOr<JobRecord> SqliteStore::GetJob(const std::string& id) {
  auto c = pool_->Acquire();
  return LoadJob(c.db(), id);
}

absl::StatusOr<JobPage> SqliteStore::ListJobs(const JobFilter& filter,
                                              int page_size,
                                              const std::string& token) {
  RETURN_IF_ERROR(CheckPageSize(page_size));
  ASSIGN_OR_RETURN(const int64_t cursor, PageCursor(token));
  std::string sql =
      StrCat("SELECT ", kJobColumns, ", rowid FROM jobs WHERE rowid < ?");
  // One placeholder per state and type: "state IN (?, ?)".
  const auto in_list = [](size_t n) {
    std::string list = "(";
    for (size_t k = 0; k < n; ++k) list += k == 0 ? "?" : ", ?";
    return list + ")";
  };
  if (!filter.states.empty())
    sql += StrCat(" AND state IN ", in_list(filter.states.size()));
  if (!filter.types.empty())
    sql += StrCat(" AND type IN ", in_list(filter.types.size()));
  for (size_t i = 0; i < filter.labels.size(); ++i) {
    sql +=
        " AND EXISTS (SELECT 1 FROM job_labels l WHERE l.job_id = jobs.id "
        "AND l.key = ? AND l.value = ?)";
  }
  sql += " ORDER BY rowid DESC LIMIT ?";
  auto c = pool_->Acquire();
  Stmt s(c.db(), sql);
  int i = 1;
  s.Bind(i++, cursor);
  for (const JobState st : filter.states) s.Bind(i++, static_cast<int64_t>(st));
  for (const std::string& t : filter.types) s.Bind(i++, t);
  for (const auto& [key, value] : filter.labels) {
    s.Bind(i, key).Bind(i + 1, value);
    i += 2;
  }
  s.Bind(i++, static_cast<int64_t>(page_size) + 1);
  JobPage page;
  RETURN_IF_ERROR(ReadPage(s, page_size, kJobRowidColumn, JobFromRow,
                           &page.jobs, &page.next_page_token));
  return page;
}

absl::StatusOr<JobRecord> SqliteStore::RequestCancel(const std::string& id,
                                                     int64_t now_ms) {
  auto c = pool_->Acquire();
  WriteTxn txn(c.db());
  RETURN_IF_ERROR(txn.status());
  ASSIGN_OR_RETURN(JobRecord job, LoadJob(c.db(), id));
  if (IsTerminal(job.state)) {
    return absl::FailedPreconditionError(
        StrCat("job '", id, "' already ended (", JobStateName(job.state), ")"));
  }
  if (job.state == JobState::kQueued) {
    RETURN_IF_ERROR(FinishCancelledTx(c.db(), id, job.attempt,
                                      "cancelled before it started", now_ms));
  } else {
    Stmt up(c.db(), "UPDATE jobs SET cancel_requested = 1 WHERE id = ?");
    up.Bind(1, id);
    RETURN_IF_ERROR(up.Run());
  }
  ASSIGN_OR_RETURN(job, LoadJob(c.db(), id));
  RETURN_IF_ERROR(txn.Commit());
  return job;
}

absl::Status SqliteStore::DeleteJob(const std::string& id) {
  auto c = pool_->Acquire();
  WriteTxn txn(c.db());
  RETURN_IF_ERROR(txn.status());
  Stmt q(c.db(), "SELECT state FROM jobs WHERE id = ?");
  q.Bind(1, id);
  ASSIGN_OR_RETURN(const bool row, q.Step());
  if (!row) return absl::NotFoundError(StrCat("no job '", id, "'"));
  if (q.Int(0) == static_cast<int64_t>(JobState::kRunning)) {
    return absl::FailedPreconditionError(
        StrCat("job '", id, "' is RUNNING; cancel it and wait for it to end"));
  }
  // Events, artifacts, scene references and labels go with the row
  // (ON DELETE CASCADE; foreign_keys is on for every connection).
  Stmt del(c.db(), "DELETE FROM jobs WHERE id = ?");
  del.Bind(1, id);
  RETURN_IF_ERROR(del.Run());
  return txn.Commit();
}

}  // namespace vantage::storage::sqlite
