// JobQueue over PostgreSQL: submitting, reading, listing, cancelling and
// deleting jobs. The lease protocol is in queue.cc.

#include "storage/ids.h"
#include "storage/postgres/pg_store_impl.h"

namespace vantage::storage::postgres {

// Scene ids and labels come with the row (one statement per job, also in
// lists), hex-encoded so that any byte survives the separators: scene ids
// in position order, labels as key:value pairs.
const char kJobColumns[] =
    "id, type, state, params_json, idempotency_key, attempt, max_attempts, "
    "lease_owner, lease_expires_at_ms, cancel_requested, error, result_json, "
    "progress_json, created_at_ms, started_at_ms, finished_at_ms, "
    "last_event_seq, "
    "(SELECT string_agg(encode(scene_id, 'hex'), ',' ORDER BY position) "
    "FROM job_scenes WHERE job_id = jobs.id), "
    "(SELECT string_agg(encode(key, 'hex') || ':' || encode(value, 'hex'), "
    "',') FROM job_labels WHERE job_id = jobs.id), "
    "lease_token, rowid";

namespace {

constexpr int kJobRowidColumn = 20;

}  // namespace

JobRecord JobFromRow(const pqxx::row& r) {
  JobRecord j;
  j.id = Str(r[0]);
  j.type = Str(r[1]);
  j.state = static_cast<JobState>(Int(r[2]));
  j.params_json = Str(r[3]);
  j.idempotency_key = Str(r[4]);
  j.attempt = static_cast<int>(Int(r[5]));
  j.max_attempts = static_cast<int>(Int(r[6]));
  j.lease_owner = Str(r[7]);
  j.lease_expires_at_ms = Int(r[8]);
  j.cancel_requested = r[9].as<bool>();
  j.error = Str(r[10]);
  j.result_json = Str(r[11]);
  j.progress_json = Str(r[12]);
  j.created_at_ms = Int(r[13]);
  j.started_at_ms = Int(r[14]);
  j.finished_at_ms = Int(r[15]);
  j.last_event_seq = Int(r[16]);
  // NULL: no rows; "" is one empty id.
  if (!r[17].is_null()) {
    for (std::string_view hex : Split(r[17].c_str(), ',')) {
      j.scene_ids.push_back(FromHex(hex));
    }
  }
  if (!r[18].is_null()) {
    for (std::string_view pair : Split(r[18].c_str(), ',')) {
      const size_t colon = pair.find(':');
      j.labels[FromHex(pair.substr(0, colon))] =
          FromHex(pair.substr(colon + 1));
    }
  }
  j.lease_token = Int(r[19]);
  return j;
}

namespace {

// Whether a retried submit asks for the same job.
bool SameRequest(const JobRecord& existing, const NewJob& job) {
  return existing.type == job.type && existing.scene_ids == job.scene_ids &&
         existing.params_json == job.params_json &&
         existing.labels == job.labels;
}

// The job holding `key`, if any.
absl::StatusOr<std::optional<JobRecord>> FindByKey(pqxx::transaction_base& t,
                                                   const std::string& key) {
  const pqxx::result r = t.exec_params(
      "SELECT id FROM jobs WHERE idempotency_key = $1", Bytes(key));
  if (r.empty()) return std::optional<JobRecord>();
  ASSIGN_OR_RETURN(JobRecord job, LoadJob(t, Str(r[0][0])));
  return std::optional<JobRecord>(std::move(job));
}

absl::StatusOr<SubmitOutcome> Existing(JobRecord existing, const NewJob& job) {
  if (!SameRequest(existing, job)) {
    return absl::AlreadyExistsError(StrCat(
        "idempotency key '", job.idempotency_key, "' was already used for job ",
        existing.id, " with different type/scenes/params/labels"));
  }
  return SubmitOutcome{std::move(existing), false};
}

}  // namespace

std::string FromHex(std::string_view hex) {
  const auto nibble = [](char c) -> int {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return 0;
  };
  std::string out;
  out.reserve(hex.size() / 2);
  for (size_t i = 0; i + 1 < hex.size(); i += 2) {
    out.push_back(static_cast<char>(nibble(hex[i]) << 4 | nibble(hex[i + 1])));
  }
  return out;
}

absl::StatusOr<JobRecord> LoadJob(pqxx::transaction_base& t,
                                  const std::string& id) {
  const pqxx::result r = t.exec_params(
      StrCat("SELECT ", kJobColumns, " FROM jobs WHERE id = $1"), Bytes(id));
  if (r.empty()) return absl::NotFoundError(StrCat("no job '", id, "'"));
  return JobFromRow(r[0]);
}

absl::StatusOr<SubmitOutcome> PostgresStore::SubmitJob(const NewJob& job,
                                                       int64_t now_ms) {
  for (const auto& [key, value] : job.labels) {
    if (key.empty()) return absl::InvalidArgumentError("empty label key");
  }
  const bool keyed = !job.idempotency_key.empty();
  // With a key a re-run after a lost connection finds the job it may have
  // committed; without one it could submit a second job (connection_pool.h).
  return pool_->Call<SubmitOutcome>(
      keyed ? Retry::kOnceIfBroken : Retry::kNever,
      [&](pqxx::connection& c) -> absl::StatusOr<SubmitOutcome> {
        pqxx::work t(c);
        if (keyed) {
          ASSIGN_OR_RETURN(auto existing, FindByKey(t, job.idempotency_key));
          if (existing) return Existing(*std::move(existing), job);
        }
        // FOR SHARE: a concurrent DeleteScene (FOR UPDATE) waits for this
        // submit and then sees its job, or deletes first and we see no row.
        for (const std::string& sid : job.scene_ids) {
          const pqxx::result r = t.exec_params(
              "SELECT 1 FROM scenes WHERE id = $1 FOR SHARE", Bytes(sid));
          if (r.empty())
            return absl::NotFoundError(StrCat("no scene '", sid, "'"));
        }
        const std::string id = NewId("job");
        // A racing submit with the same key: ON CONFLICT waits for it to
        // commit, then this statement inserts nothing and the lookup below
        // (a new snapshot) finds its job.
        // RETURNING the row (the scene ids, labels and seq are filled in
        // below) instead of reading it back at the end.
        const pqxx::result ins = t.exec_params(
            StrCat("INSERT INTO jobs (id, type, state, params_json, "
                   "idempotency_key, max_attempts, created_at_ms) VALUES ($1, "
                   "$2, 1, $3, NULLIF($4, ''::bytea), $5, $6) ON CONFLICT "
                   "(idempotency_key) DO NOTHING RETURNING ",
                   kJobColumns),
            Bytes(id), Bytes(job.type), Bytes(job.params_json),
            Bytes(job.idempotency_key), job.max_attempts, now_ms);
        if (ins.empty()) {
          ASSIGN_OR_RETURN(auto existing, FindByKey(t, job.idempotency_key));
          if (!existing) {
            return absl::AbortedError(
                "idempotency key taken and released concurrently; retry");
          }
          return Existing(*std::move(existing), job);
        }
        for (size_t i = 0; i < job.scene_ids.size(); ++i) {
          t.exec_params(
              "INSERT INTO job_scenes (job_id, position, scene_id) "
              "VALUES ($1, $2, $3)",
              Bytes(id), static_cast<int64_t>(i), Bytes(job.scene_ids[i]));
        }
        for (const auto& [key, value] : job.labels) {
          t.exec_params(
              "INSERT INTO job_labels (job_id, key, value) VALUES ($1, $2, $3)",
              Bytes(id), Bytes(key), Bytes(value));
        }
        const std::string ev = job.queued_event_json.empty()
                                   ? StateEventJson(JobState::kQueued, 0, "")
                                   : job.queued_event_json;
        JobRecord rec = JobFromRow(ins[0]);
        rec.scene_ids = job.scene_ids;
        rec.labels = job.labels;
        ASSIGN_OR_RETURN(
            rec.last_event_seq,
            AppendEventTx(t, id, kEventState, ev, now_ms, Notify::kAlsoQueued));
        t.commit();
        return SubmitOutcome{std::move(rec), true};
      });
}

absl::StatusOr<JobRecord> PostgresStore::GetJob(const std::string& id) {
  return pool_->Call<JobRecord>(
      Retry::kOnceIfBroken,
      [&](pqxx::connection& c) -> absl::StatusOr<JobRecord> {
        // One statement, one snapshot: no transaction needed (a read
        // transaction costs BEGIN, SET TRANSACTION and ROLLBACK round trips
        // on top).
        pqxx::nontransaction t(c);
        return LoadJob(t, id);
      });
}

absl::StatusOr<JobPage> PostgresStore::ListJobs(const JobFilter& filter,
                                                int page_size,
                                                const std::string& token) {
  RETURN_IF_ERROR(CheckPageSize(page_size));
  ASSIGN_OR_RETURN(const int64_t cursor, PageCursor(token));
  // $1 cursor, $2 limit; then the bytea filters. The states are our own
  // enum's numbers, written into the statement ("state IN (1, 2)").
  std::string sql =
      StrCat("SELECT ", kJobColumns, " FROM jobs WHERE rowid < $1");
  if (!filter.states.empty()) {
    std::string list;
    for (const JobState st : filter.states)
      list += StrCat(list.empty() ? "" : ", ", static_cast<int>(st));
    sql += StrCat(" AND state IN (", list, ")");
  }
  std::vector<pqxx::binarystring> bytes;
  if (!filter.types.empty()) {
    std::string list;
    for (const std::string& t : filter.types) {
      bytes.push_back(Bytes(t));
      list += StrCat(list.empty() ? "$" : ", $", bytes.size() + 2);
    }
    sql += StrCat(" AND type IN (", list, ")");
  }
  for (const auto& [key, value] : filter.labels) {
    bytes.push_back(Bytes(key));
    bytes.push_back(Bytes(value));
    sql += StrCat(
        " AND EXISTS (SELECT 1 FROM job_labels l WHERE l.job_id = jobs.id "
        "AND l.key = $",
        bytes.size() + 1, " AND l.value = $", bytes.size() + 2, ")");
  }
  sql += " ORDER BY rowid DESC LIMIT $2";
  return pool_->Call<JobPage>(
      Retry::kOnceIfBroken,
      [&](pqxx::connection& c) -> absl::StatusOr<JobPage> {
        pqxx::nontransaction t(c);  // one statement: one snapshot
        const pqxx::result r =
            t.exec_params(sql, cursor, page_size + 1,
                          pqxx::prepare::make_dynamic_params(bytes));
        JobPage page;
        for (const pqxx::row& row : r) {
          if (static_cast<int>(page.jobs.size()) == page_size) {
            page.next_page_token =
                StrCat(Int(r[page_size - 1][kJobRowidColumn]));
            break;
          }
          page.jobs.push_back(JobFromRow(row));
        }
        return page;
      });
}

absl::StatusOr<JobRecord> PostgresStore::RequestCancel(const std::string& id,
                                                       int64_t now_ms) {
  return pool_->Call<JobRecord>(
      Retry::kNever, [&](pqxx::connection& c) -> absl::StatusOr<JobRecord> {
        pqxx::work t(c);
        const pqxx::result r = t.exec_params(
            "SELECT state, attempt FROM jobs WHERE id = $1 FOR UPDATE",
            Bytes(id));
        if (r.empty()) return absl::NotFoundError(StrCat("no job '", id, "'"));
        const auto state = static_cast<JobState>(Int(r[0][0]));
        if (IsTerminal(state)) {
          return absl::FailedPreconditionError(StrCat(
              "job '", id, "' already ended (", JobStateName(state), ")"));
        }
        if (state == JobState::kQueued) {
          RETURN_IF_ERROR(
              FinishCancelledTx(t, id, static_cast<int>(Int(r[0][1])),
                                "cancelled before it started", now_ms));
        } else {
          t.exec_params("UPDATE jobs SET cancel_requested = true WHERE id = $1",
                        Bytes(id));
        }
        ASSIGN_OR_RETURN(JobRecord job, LoadJob(t, id));
        t.commit();
        return job;
      });
}

absl::Status PostgresStore::DeleteJob(const std::string& id) {
  return pool_->Run(Retry::kNever, [&](pqxx::connection& c) -> absl::Status {
    pqxx::work t(c);
    const pqxx::result r = t.exec_params(
        "SELECT state FROM jobs WHERE id = $1 FOR UPDATE", Bytes(id));
    if (r.empty()) return absl::NotFoundError(StrCat("no job '", id, "'"));
    if (Int(r[0][0]) == static_cast<int64_t>(JobState::kRunning)) {
      return absl::FailedPreconditionError(StrCat(
          "job '", id, "' is RUNNING; cancel it and wait for it to end"));
    }
    // Events, artifacts, scene references and labels go with the row
    // (ON DELETE CASCADE).
    t.exec_params("DELETE FROM jobs WHERE id = $1", Bytes(id));
    t.commit();
    return absl::OkStatus();
  });
}

}  // namespace vantage::storage::postgres
