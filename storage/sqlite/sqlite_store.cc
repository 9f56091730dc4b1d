#include "storage/sqlite/sqlite_store.h"

#include <sqlite3.h>
#include <sys/stat.h>

#include <condition_variable>
#include <mutex>
#include <vector>

#include "core/common/status_macros.h"
#include "core/common/strings.h"
#include "storage/ids.h"

namespace vantage::storage {

namespace {

// 'VANT': marks a database as vantage's (PRAGMA application_id).
constexpr int kApplicationId = 0x56414E54;

// Migrations: index i brings the schema from version i to i + 1. Append
// only; never edit a shipped migration.
const char* const kMigrations[] = {
    R"sql(
CREATE TABLE scenes (
  id TEXT PRIMARY KEY,
  name TEXT NOT NULL,
  kind INTEGER NOT NULL,
  format TEXT NOT NULL,
  crs TEXT NOT NULL,
  size_bytes INTEGER NOT NULL,
  sha256 TEXT NOT NULL,
  blob_id TEXT NOT NULL,
  stats_json TEXT NOT NULL,
  created_at_ms INTEGER NOT NULL
);
CREATE TABLE jobs (
  id TEXT PRIMARY KEY,
  type TEXT NOT NULL,
  state INTEGER NOT NULL,
  params_json TEXT NOT NULL,
  idempotency_key TEXT UNIQUE,
  attempt INTEGER NOT NULL DEFAULT 0,
  max_attempts INTEGER NOT NULL,
  lease_owner TEXT,
  lease_expires_at_ms INTEGER NOT NULL DEFAULT 0,
  cancel_requested INTEGER NOT NULL DEFAULT 0,
  error TEXT NOT NULL DEFAULT '',
  result_json TEXT NOT NULL DEFAULT '',
  progress_json TEXT NOT NULL DEFAULT '',
  created_at_ms INTEGER NOT NULL,
  started_at_ms INTEGER NOT NULL DEFAULT 0,
  finished_at_ms INTEGER NOT NULL DEFAULT 0,
  last_event_seq INTEGER NOT NULL DEFAULT 0
);
CREATE INDEX jobs_by_state ON jobs(state, created_at_ms);
-- Scene references are history: a finished job keeps the ids of scenes
-- deleted since, so there is no foreign key to scenes; DeleteScene checks
-- for active jobs in its transaction instead.
CREATE TABLE job_scenes (
  job_id TEXT NOT NULL REFERENCES jobs(id) ON DELETE CASCADE,
  position INTEGER NOT NULL,
  scene_id TEXT NOT NULL,
  PRIMARY KEY (job_id, position)
) WITHOUT ROWID;
CREATE INDEX job_scenes_by_scene ON job_scenes(scene_id);
CREATE TABLE events (
  job_id TEXT NOT NULL REFERENCES jobs(id) ON DELETE CASCADE,
  seq INTEGER NOT NULL,
  time_ms INTEGER NOT NULL,
  kind TEXT NOT NULL,
  payload_json TEXT NOT NULL,
  PRIMARY KEY (job_id, seq)
) WITHOUT ROWID;
CREATE TABLE artifacts (
  job_id TEXT NOT NULL REFERENCES jobs(id) ON DELETE CASCADE,
  name TEXT NOT NULL,
  media_type TEXT NOT NULL,
  data BLOB NOT NULL,
  PRIMARY KEY (job_id, name)
) WITHOUT ROWID;
)sql",
};
constexpr int kSchemaVersion = sizeof(kMigrations) / sizeof(kMigrations[0]);

absl::Status SqlError(sqlite3* db, int rc, std::string_view what) {
  const std::string msg = StrCat(what, ": ", db ? sqlite3_errmsg(db) : sqlite3_errstr(rc));
  switch (rc & 0xff) {
    case SQLITE_BUSY:
    case SQLITE_LOCKED:
      return absl::UnavailableError(msg);
    case SQLITE_CONSTRAINT:
      return absl::AlreadyExistsError(msg);
    case SQLITE_CORRUPT:
    case SQLITE_NOTADB:
      return absl::DataLossError(msg);
    case SQLITE_FULL:
      return absl::ResourceExhaustedError(msg);
    default:
      return absl::InternalError(msg);
  }
}

absl::Status Exec(sqlite3* db, const char* sql) {
  char* err = nullptr;
  const int rc = sqlite3_exec(db, sql, nullptr, nullptr, &err);
  if (rc != SQLITE_OK) {
    std::string msg = err ? err : sqlite3_errstr(rc);
    sqlite3_free(err);
    return SqlError(nullptr, rc, msg);
  }
  return absl::OkStatus();
}

// A prepared statement; binds are 1-based, columns 0-based.
class Stmt {
 public:
  Stmt(sqlite3* db, std::string_view sql) : db_(db) {
    rc_ = sqlite3_prepare_v2(db, sql.data(), static_cast<int>(sql.size()), &stmt_, nullptr);
  }
  ~Stmt() { sqlite3_finalize(stmt_); }
  Stmt(const Stmt&) = delete;
  Stmt& operator=(const Stmt&) = delete;

  Stmt& Bind(int i, int64_t v) {
    if (ok()) rc_ = sqlite3_bind_int64(stmt_, i, v);
    return *this;
  }
  Stmt& Bind(int i, std::string_view v) {
    if (ok()) rc_ = sqlite3_bind_text(stmt_, i, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT);
    return *this;
  }
  Stmt& Bind(int i, const std::string& v) { return Bind(i, std::string_view(v)); }
  Stmt& Bind(int i, const char* v) { return Bind(i, std::string_view(v)); }
  Stmt& BindBlob(int i, std::string_view v) {
    if (ok()) rc_ = sqlite3_bind_blob(stmt_, i, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT);
    return *this;
  }
  Stmt& BindNull(int i) {
    if (ok()) rc_ = sqlite3_bind_null(stmt_, i);
    return *this;
  }

  // True when a row is ready.
  absl::StatusOr<bool> Step() {
    if (!ok()) return SqlError(db_, rc_, "prepare/bind");
    const int rc = sqlite3_step(stmt_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    return SqlError(db_, rc, "step");
  }
  absl::Status Run() {
    ASSIGN_OR_RETURN(const bool row, Step());
    (void)row;
    return absl::OkStatus();
  }
  int64_t Int(int c) const { return sqlite3_column_int64(stmt_, c); }
  std::string Text(int c) const {
    const auto* p = reinterpret_cast<const char*>(sqlite3_column_text(stmt_, c));
    return p ? std::string(p, static_cast<size_t>(sqlite3_column_bytes(stmt_, c))) : std::string();
  }
  std::string Blob(int c) const {
    const auto* p = static_cast<const char*>(sqlite3_column_blob(stmt_, c));
    return p ? std::string(p, static_cast<size_t>(sqlite3_column_bytes(stmt_, c))) : std::string();
  }
  bool IsNull(int c) const { return sqlite3_column_type(stmt_, c) == SQLITE_NULL; }

 private:
  bool ok() const { return rc_ == SQLITE_OK; }
  sqlite3* db_;
  sqlite3_stmt* stmt_ = nullptr;
  int rc_ = SQLITE_OK;
};

// BEGIN IMMEDIATE ... COMMIT; rolls back unless committed. IMMEDIATE takes
// the write lock up front, so two writers never deadlock upgrading a read
// lock (busy_timeout then queues them).
class WriteTxn {
 public:
  explicit WriteTxn(sqlite3* db) : db_(db) { status_ = Exec(db, "BEGIN IMMEDIATE"); }
  ~WriteTxn() {
    if (status_.ok() && !done_) Exec(db_, "ROLLBACK").IgnoreError();
  }
  const absl::Status& status() const { return status_; }
  absl::Status Commit() {
    done_ = true;
    return Exec(db_, "COMMIT");
  }

 private:
  sqlite3* db_;
  absl::Status status_;
  bool done_ = false;
};

// A read snapshot (deferred transaction) for multi-statement reads.
class ReadTxn {
 public:
  explicit ReadTxn(sqlite3* db) : db_(db) { Exec(db, "BEGIN").IgnoreError(); }
  ~ReadTxn() { Exec(db_, "COMMIT").IgnoreError(); }

 private:
  sqlite3* db_;
};

constexpr char kJobColumns[] =
    "id, type, state, params_json, COALESCE(idempotency_key, ''), attempt, "
    "max_attempts, COALESCE(lease_owner, ''), lease_expires_at_ms, "
    "cancel_requested, error, result_json, progress_json, created_at_ms, "
    "started_at_ms, finished_at_ms, last_event_seq, "
    "(SELECT group_concat(scene_id, ',') FROM (SELECT scene_id FROM "
    "job_scenes WHERE job_id = jobs.id ORDER BY position))";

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
  const std::string ids = s.Text(17);
  if (!ids.empty()) {
    for (const auto part : Split(ids, ',')) j.scene_ids.emplace_back(part);
  }
  return j;
}

constexpr char kSceneColumns[] =
    "id, name, kind, format, crs, size_bytes, sha256, blob_id, stats_json, "
    "created_at_ms";

SceneRecord SceneFromRow(const Stmt& s) {
  SceneRecord r;
  r.id = s.Text(0);
  r.name = s.Text(1);
  r.kind = static_cast<SceneKind>(s.Int(2));
  r.format = s.Text(3);
  r.crs = s.Text(4);
  r.size_bytes = s.Int(5);
  r.sha256 = s.Text(6);
  r.blob_id = s.Text(7);
  r.stats_json = s.Text(8);
  r.created_at_ms = s.Int(9);
  return r;
}

absl::StatusOr<int64_t> PageCursor(const std::string& token) {
  if (token.empty()) return INT64_MAX;
  const auto v = ParseInt(token);
  if (!v || *v <= 0) return absl::InvalidArgumentError("invalid page_token");
  return *v;
}

absl::Status CheckPageSize(int page_size) {
  if (page_size < 1 || page_size > 1000) {
    return absl::InvalidArgumentError("page_size must be in 1..1000");
  }
  return absl::OkStatus();
}

// Reads up to page_size rows of `s` (which selects page_size + 1, newest
// first, with rowid in column `rowid_col`) into `items`; sets `token` to
// resume after the last one when there are more.
template <typename Record, typename FromRow>
absl::Status ReadPage(Stmt& s, int page_size, int rowid_col, FromRow from_row, std::vector<Record>* items,
                      std::string* token) {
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

absl::StatusOr<JobRecord> LoadJob(sqlite3* db, const std::string& id) {
  Stmt s(db, StrCat("SELECT ", kJobColumns, " FROM jobs WHERE id = ?"));
  s.Bind(1, id);
  ASSIGN_OR_RETURN(const bool row, s.Step());
  if (!row) return absl::NotFoundError(StrCat("no job '", id, "'"));
  return JobFromRow(s);
}

// Appends inside an open write transaction.
absl::StatusOr<int64_t> AppendEventTx(sqlite3* db, const std::string& job_id,
                                      const std::string& kind,
                                      const std::string& payload, int64_t now_ms) {
  Stmt q(db, "SELECT last_event_seq FROM jobs WHERE id = ?");
  q.Bind(1, job_id);
  ASSIGN_OR_RETURN(const bool row, q.Step());
  if (!row) return absl::NotFoundError(StrCat("no job '", job_id, "'"));
  const int64_t seq = q.Int(0) + 1;
  Stmt ins(db, "INSERT INTO events (job_id, seq, time_ms, kind, payload_json) VALUES (?, ?, ?, ?, ?)");
  ins.Bind(1, job_id).Bind(2, seq).Bind(3, now_ms).Bind(4, kind).Bind(5, payload);
  RETURN_IF_ERROR(ins.Run());
  const bool progress = kind == kEventProgress;
  Stmt up(db, progress ? "UPDATE jobs SET last_event_seq = ?, progress_json = ? WHERE id = ?"
                       : "UPDATE jobs SET last_event_seq = ? WHERE id = ?");
  if (progress) {
    up.Bind(1, seq).Bind(2, payload).Bind(3, job_id);
  } else {
    up.Bind(1, seq).Bind(2, job_id);
  }
  RETURN_IF_ERROR(up.Run());
  return seq;
}

class SqliteStore final : public Store {
 public:
  SqliteStore(std::vector<sqlite3*> conns, int busy_timeout_ms)
      : idle_(std::move(conns)), all_(idle_), busy_timeout_ms_(busy_timeout_ms) {}
  ~SqliteStore() override {
    for (sqlite3* db : all_) sqlite3_close_v2(db);
  }

  // --- scenes ---
  absl::Status PutScene(const SceneRecord& r) override {
    Conn c(this);
    Stmt s(c.db, StrCat("INSERT INTO scenes (", kSceneColumns,
                        ") VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?)"));
    s.Bind(1, r.id).Bind(2, r.name).Bind(3, static_cast<int64_t>(r.kind))
        .Bind(4, r.format).Bind(5, r.crs).Bind(6, r.size_bytes).Bind(7, r.sha256)
        .Bind(8, r.blob_id).Bind(9, r.stats_json).Bind(10, r.created_at_ms);
    return s.Run();
  }

  absl::StatusOr<SceneRecord> GetScene(const std::string& id) override {
    Conn c(this);
    Stmt s(c.db, StrCat("SELECT ", kSceneColumns, " FROM scenes WHERE id = ?"));
    s.Bind(1, id);
    ASSIGN_OR_RETURN(const bool row, s.Step());
    if (!row) return absl::NotFoundError(StrCat("no scene '", id, "'"));
    return SceneFromRow(s);
  }

  absl::StatusOr<ScenePage> ListScenes(int page_size, const std::string& token) override {
    RETURN_IF_ERROR(CheckPageSize(page_size));
    ASSIGN_OR_RETURN(const int64_t cursor, PageCursor(token));
    Conn c(this);
    Stmt s(c.db, StrCat("SELECT ", kSceneColumns,
                        ", rowid FROM scenes WHERE rowid < ? ORDER BY rowid DESC LIMIT ?"));
    s.Bind(1, cursor).Bind(2, static_cast<int64_t>(page_size) + 1);
    ScenePage page;
    RETURN_IF_ERROR(ReadPage(s, page_size, 10, SceneFromRow, &page.scenes, &page.next_page_token));
    return page;
  }

  absl::StatusOr<SceneRecord> DeleteScene(const std::string& id) override {
    Conn c(this);
    WriteTxn txn(c.db);
    RETURN_IF_ERROR(txn.status());
    Stmt get(c.db, StrCat("SELECT ", kSceneColumns, " FROM scenes WHERE id = ?"));
    get.Bind(1, id);
    ASSIGN_OR_RETURN(const bool row, get.Step());
    if (!row) return absl::NotFoundError(StrCat("no scene '", id, "'"));
    SceneRecord r = SceneFromRow(get);
    Stmt active(c.db,
                "SELECT j.id FROM job_scenes s JOIN jobs j ON j.id = s.job_id "
                "WHERE s.scene_id = ? AND j.state IN (1, 2) LIMIT 1");
    active.Bind(1, id);
    ASSIGN_OR_RETURN(const bool busy, active.Step());
    if (busy) {
      return absl::FailedPreconditionError(
          StrCat("scene '", id, "' is used by active job '", active.Text(0), "'"));
    }
    Stmt del(c.db, "DELETE FROM scenes WHERE id = ?");
    del.Bind(1, id);
    RETURN_IF_ERROR(del.Run());
    RETURN_IF_ERROR(txn.Commit());
    return r;
  }

  absl::StatusOr<std::vector<std::string>> ListSceneBlobIds() override {
    Conn c(this);
    Stmt s(c.db, "SELECT blob_id FROM scenes");
    std::vector<std::string> out;
    while (true) {
      ASSIGN_OR_RETURN(const bool row, s.Step());
      if (!row) break;
      out.push_back(s.Text(0));
    }
    return out;
  }

  // --- jobs ---
  absl::StatusOr<SubmitOutcome> SubmitJob(const NewJob& job, int64_t now_ms) override {
    Conn c(this);
    WriteTxn txn(c.db);
    RETURN_IF_ERROR(txn.status());
    if (!job.idempotency_key.empty()) {
      Stmt q(c.db, "SELECT id FROM jobs WHERE idempotency_key = ?");
      q.Bind(1, job.idempotency_key);
      ASSIGN_OR_RETURN(const bool row, q.Step());
      if (row) {
        ASSIGN_OR_RETURN(JobRecord existing, LoadJob(c.db, q.Text(0)));
        return SubmitOutcome{std::move(existing), false};
      }
    }
    for (const std::string& sid : job.scene_ids) {
      Stmt q(c.db, "SELECT 1 FROM scenes WHERE id = ?");
      q.Bind(1, sid);
      ASSIGN_OR_RETURN(const bool row, q.Step());
      if (!row) return absl::NotFoundError(StrCat("no scene '", sid, "'"));
    }
    const std::string id = NewId("job");
    Stmt ins(c.db,
             "INSERT INTO jobs (id, type, state, params_json, idempotency_key, "
             "max_attempts, created_at_ms) VALUES (?, ?, ?, ?, ?, ?, ?)");
    ins.Bind(1, id).Bind(2, job.type).Bind(3, static_cast<int64_t>(JobState::kQueued))
        .Bind(4, job.params_json);
    if (job.idempotency_key.empty()) {
      ins.BindNull(5);
    } else {
      ins.Bind(5, job.idempotency_key);
    }
    ins.Bind(6, static_cast<int64_t>(job.max_attempts)).Bind(7, now_ms);
    RETURN_IF_ERROR(ins.Run());
    for (size_t i = 0; i < job.scene_ids.size(); ++i) {
      Stmt js(c.db, "INSERT INTO job_scenes (job_id, position, scene_id) VALUES (?, ?, ?)");
      js.Bind(1, id).Bind(2, static_cast<int64_t>(i)).Bind(3, job.scene_ids[i]);
      RETURN_IF_ERROR(js.Run());
    }
    const std::string ev = job.queued_event_json.empty()
                               ? StateEventJson(JobState::kQueued, 0, "")
                               : job.queued_event_json;
    RETURN_IF_ERROR(AppendEventTx(c.db, id, kEventState, ev, now_ms).status());
    ASSIGN_OR_RETURN(JobRecord rec, LoadJob(c.db, id));
    RETURN_IF_ERROR(txn.Commit());
    return SubmitOutcome{std::move(rec), true};
  }

  absl::StatusOr<JobRecord> GetJob(const std::string& id) override {
    Conn c(this);
    return LoadJob(c.db, id);
  }

  absl::StatusOr<JobPage> ListJobs(std::optional<JobState> state, int page_size,
                                   const std::string& token) override {
    RETURN_IF_ERROR(CheckPageSize(page_size));
    ASSIGN_OR_RETURN(const int64_t cursor, PageCursor(token));
    Conn c(this);
    Stmt s(c.db, StrCat("SELECT ", kJobColumns, ", rowid FROM jobs WHERE rowid < ?",
                        state ? " AND state = ?" : "", " ORDER BY rowid DESC LIMIT ?"));
    int i = 1;
    s.Bind(i++, cursor);
    if (state) s.Bind(i++, static_cast<int64_t>(*state));
    s.Bind(i++, static_cast<int64_t>(page_size) + 1);
    JobPage page;
    RETURN_IF_ERROR(ReadPage(s, page_size, 18, JobFromRow, &page.jobs, &page.next_page_token));
    return page;
  }

  absl::StatusOr<JobRecord> RequestCancel(const std::string& id, int64_t now_ms) override {
    Conn c(this);
    WriteTxn txn(c.db);
    RETURN_IF_ERROR(txn.status());
    ASSIGN_OR_RETURN(JobRecord job, LoadJob(c.db, id));
    if (IsTerminal(job.state)) {
      return absl::FailedPreconditionError(
          StrCat("job '", id, "' already ended (", JobStateName(job.state), ")"));
    }
    if (job.state == JobState::kQueued) {
      Stmt up(c.db,
              "UPDATE jobs SET state = ?, cancel_requested = 1, error = ?, "
              "finished_at_ms = ? WHERE id = ?");
      up.Bind(1, static_cast<int64_t>(JobState::kCancelled))
          .Bind(2, "cancelled before it started").Bind(3, now_ms).Bind(4, id);
      RETURN_IF_ERROR(up.Run());
      RETURN_IF_ERROR(AppendEventTx(c.db, id, kEventState,
                                    StateEventJson(JobState::kCancelled, job.attempt,
                                                   "cancelled before it started"),
                                    now_ms)
                          .status());
    } else {
      Stmt up(c.db, "UPDATE jobs SET cancel_requested = 1 WHERE id = ?");
      up.Bind(1, id);
      RETURN_IF_ERROR(up.Run());
    }
    ASSIGN_OR_RETURN(job, LoadJob(c.db, id));
    RETURN_IF_ERROR(txn.Commit());
    return job;
  }

  // --- queue ---
  absl::StatusOr<std::optional<JobRecord>> LeaseNextJob(const std::string& owner,
                                                        int64_t now_ms,
                                                        int64_t lease_ms) override {
    Conn c(this);
    // Cheap read first: idle workers poll, and most polls find nothing.
    {
      Stmt peek(c.db, "SELECT 1 FROM jobs WHERE state = 1 LIMIT 1");
      ASSIGN_OR_RETURN(const bool any, peek.Step());
      if (!any) return std::optional<JobRecord>();
    }
    WriteTxn txn(c.db);
    RETURN_IF_ERROR(txn.status());
    Stmt q(c.db, "SELECT id, attempt FROM jobs WHERE state = 1 ORDER BY created_at_ms, rowid LIMIT 1");
    ASSIGN_OR_RETURN(const bool row, q.Step());
    if (!row) return std::optional<JobRecord>();
    const std::string id = q.Text(0);
    const int attempt = static_cast<int>(q.Int(1)) + 1;
    Stmt up(c.db,
            "UPDATE jobs SET state = 2, attempt = ?, lease_owner = ?, "
            "lease_expires_at_ms = ?, started_at_ms = ? WHERE id = ?");
    up.Bind(1, static_cast<int64_t>(attempt)).Bind(2, owner).Bind(3, now_ms + lease_ms)
        .Bind(4, now_ms).Bind(5, id);
    RETURN_IF_ERROR(up.Run());
    RETURN_IF_ERROR(AppendEventTx(c.db, id, kEventState,
                                  StateEventJson(JobState::kRunning, attempt,
                                                 StrCat("started by ", owner)),
                                  now_ms)
                        .status());
    ASSIGN_OR_RETURN(JobRecord job, LoadJob(c.db, id));
    RETURN_IF_ERROR(txn.Commit());
    return std::optional<JobRecord>(std::move(job));
  }

  absl::StatusOr<bool> Heartbeat(const std::string& job_id, const std::string& owner,
                                 int64_t now_ms, int64_t lease_ms) override {
    Conn c(this);
    Stmt up(c.db,
            "UPDATE jobs SET lease_expires_at_ms = ? WHERE id = ? AND state = 2 "
            "AND lease_owner = ? RETURNING cancel_requested");
    up.Bind(1, now_ms + lease_ms).Bind(2, job_id).Bind(3, owner);
    ASSIGN_OR_RETURN(const bool row, up.Step());
    if (!row) {
      return absl::FailedPreconditionError(
          StrCat("lease on job '", job_id, "' lost by ", owner));
    }
    const bool cancel = up.Int(0) != 0;
    RETURN_IF_ERROR(up.Run());  // finish the statement
    return cancel;
  }

  absl::Status CompleteJob(const std::string& job_id, const std::string& owner,
                           const JobCompletion& done, int64_t now_ms) override {
    if (!IsTerminal(done.state)) return absl::InvalidArgumentError("completion state must be terminal");
    Conn c(this);
    WriteTxn txn(c.db);
    RETURN_IF_ERROR(txn.status());
    RETURN_IF_ERROR(CheckLease(c.db, job_id, owner));
    for (const Artifact& a : done.artifacts) {
      Stmt s(c.db, "INSERT OR REPLACE INTO artifacts (job_id, name, media_type, data) VALUES (?, ?, ?, ?)");
      s.Bind(1, job_id).Bind(2, a.name).Bind(3, a.media_type).BindBlob(4, a.data);
      RETURN_IF_ERROR(s.Run());
    }
    for (const auto& [kind, payload] : done.events) {
      RETURN_IF_ERROR(AppendEventTx(c.db, job_id, kind, payload, now_ms).status());
    }
    Stmt up(c.db,
            "UPDATE jobs SET state = ?, error = ?, result_json = ?, finished_at_ms = ?, "
            "lease_owner = NULL, lease_expires_at_ms = 0 WHERE id = ?");
    up.Bind(1, static_cast<int64_t>(done.state)).Bind(2, done.error).Bind(3, done.result_json)
        .Bind(4, now_ms).Bind(5, job_id);
    RETURN_IF_ERROR(up.Run());
    return txn.Commit();
  }

  absl::Status ReleaseJob(const std::string& job_id, const std::string& owner,
                          const std::string& reason, int64_t now_ms) override {
    Conn c(this);
    WriteTxn txn(c.db);
    RETURN_IF_ERROR(txn.status());
    RETURN_IF_ERROR(CheckLease(c.db, job_id, owner));
    Stmt up(c.db,
            "UPDATE jobs SET state = 1, attempt = MAX(attempt - 1, 0), lease_owner = NULL, "
            "lease_expires_at_ms = 0 WHERE id = ? RETURNING attempt");
    up.Bind(1, job_id);
    ASSIGN_OR_RETURN(const bool row, up.Step());
    const int attempt = row ? static_cast<int>(up.Int(0)) : 0;
    RETURN_IF_ERROR(up.Run());
    RETURN_IF_ERROR(AppendEventTx(c.db, job_id, kEventState,
                                  StateEventJson(JobState::kQueued, attempt, reason), now_ms)
                        .status());
    return txn.Commit();
  }

  absl::StatusOr<int> ReapExpiredLeases(int64_t now_ms) override {
    Conn c(this);
    {
      Stmt peek(c.db, "SELECT 1 FROM jobs WHERE state = 2 AND lease_expires_at_ms < ? LIMIT 1");
      peek.Bind(1, now_ms);
      ASSIGN_OR_RETURN(const bool any, peek.Step());
      if (!any) return 0;
    }
    WriteTxn txn(c.db);
    RETURN_IF_ERROR(txn.status());
    struct Expired {
      std::string id, owner;
      int attempt, max_attempts;
    };
    std::vector<Expired> expired;
    {
      Stmt q(c.db,
             "SELECT id, COALESCE(lease_owner, ''), attempt, max_attempts FROM jobs "
             "WHERE state = 2 AND lease_expires_at_ms < ?");
      q.Bind(1, now_ms);
      while (true) {
        ASSIGN_OR_RETURN(const bool row, q.Step());
        if (!row) break;
        expired.push_back({q.Text(0), q.Text(1), static_cast<int>(q.Int(2)),
                           static_cast<int>(q.Int(3))});
      }
    }
    for (const Expired& e : expired) {
      if (e.attempt >= e.max_attempts) {
        const std::string why =
            StrCat("worker ", e.owner, " stopped renewing its lease; attempt ", e.attempt,
                   " of ", e.max_attempts, ", giving up");
        Stmt up(c.db,
                "UPDATE jobs SET state = 4, error = ?, finished_at_ms = ?, lease_owner = NULL, "
                "lease_expires_at_ms = 0 WHERE id = ?");
        up.Bind(1, why).Bind(2, now_ms).Bind(3, e.id);
        RETURN_IF_ERROR(up.Run());
        RETURN_IF_ERROR(AppendEventTx(c.db, e.id, kEventState,
                                      StateEventJson(JobState::kFailed, e.attempt, why), now_ms)
                            .status());
      } else {
        const std::string why =
            StrCat("re-queued: worker ", e.owner, " stopped renewing its lease (attempt ",
                   e.attempt, " of ", e.max_attempts, ")");
        Stmt up(c.db,
                "UPDATE jobs SET state = 1, lease_owner = NULL, lease_expires_at_ms = 0 "
                "WHERE id = ?");
        up.Bind(1, e.id);
        RETURN_IF_ERROR(up.Run());
        RETURN_IF_ERROR(AppendEventTx(c.db, e.id, kEventState,
                                      StateEventJson(JobState::kQueued, e.attempt, why), now_ms)
                            .status());
      }
    }
    RETURN_IF_ERROR(txn.Commit());
    return static_cast<int>(expired.size());
  }

  // --- events ---
  absl::StatusOr<int64_t> AppendEvent(const std::string& job_id, const std::string& owner,
                                      const std::string& kind, const std::string& payload,
                                      int64_t now_ms) override {
    Conn c(this);
    WriteTxn txn(c.db);
    RETURN_IF_ERROR(txn.status());
    if (!owner.empty()) RETURN_IF_ERROR(CheckLease(c.db, job_id, owner));
    ASSIGN_OR_RETURN(const int64_t seq, AppendEventTx(c.db, job_id, kind, payload, now_ms));
    RETURN_IF_ERROR(txn.Commit());
    return seq;
  }

  absl::StatusOr<std::vector<EventRecord>> ListEvents(const std::string& job_id,
                                                      int64_t after_seq, int limit) override {
    Conn c(this);
    Stmt s(c.db,
           "SELECT seq, time_ms, kind, payload_json FROM events WHERE job_id = ? AND seq > ? "
           "ORDER BY seq LIMIT ?");
    s.Bind(1, job_id).Bind(2, after_seq).Bind(3, static_cast<int64_t>(limit));
    std::vector<EventRecord> out;
    while (true) {
      ASSIGN_OR_RETURN(const bool row, s.Step());
      if (!row) break;
      out.push_back({job_id, s.Int(0), s.Int(1), s.Text(2), s.Text(3)});
    }
    return out;
  }

  // --- artifacts ---
  absl::StatusOr<Artifact> GetArtifact(const std::string& job_id, const std::string& name) override {
    Conn c(this);
    Stmt s(c.db, "SELECT media_type, data FROM artifacts WHERE job_id = ? AND name = ?");
    s.Bind(1, job_id).Bind(2, name);
    ASSIGN_OR_RETURN(const bool row, s.Step());
    if (!row) return absl::NotFoundError(StrCat("job '", job_id, "' has no artifact '", name, "'"));
    return Artifact{name, s.Text(0), s.Blob(1)};
  }

  absl::StatusOr<std::vector<std::string>> ListArtifactNames(const std::string& job_id) override {
    Conn c(this);
    Stmt s(c.db, "SELECT name FROM artifacts WHERE job_id = ? ORDER BY name");
    s.Bind(1, job_id);
    std::vector<std::string> out;
    while (true) {
      ASSIGN_OR_RETURN(const bool row, s.Step());
      if (!row) break;
      out.push_back(s.Text(0));
    }
    return out;
  }

 private:
  // Checks out a pooled connection for the scope.
  struct Conn {
    explicit Conn(SqliteStore* s) : store(s) {
      std::unique_lock<std::mutex> lock(s->mu_);
      s->cv_.wait(lock, [s] { return !s->idle_.empty(); });
      db = s->idle_.back();
      s->idle_.pop_back();
    }
    ~Conn() {
      {
        std::lock_guard<std::mutex> lock(store->mu_);
        store->idle_.push_back(db);
      }
      store->cv_.notify_one();
    }
    SqliteStore* store;
    sqlite3* db;
  };

  static absl::Status CheckLease(sqlite3* db, const std::string& job_id, const std::string& owner) {
    Stmt q(db, "SELECT state, COALESCE(lease_owner, '') FROM jobs WHERE id = ?");
    q.Bind(1, job_id);
    ASSIGN_OR_RETURN(const bool row, q.Step());
    if (!row) return absl::NotFoundError(StrCat("no job '", job_id, "'"));
    if (q.Int(0) != static_cast<int64_t>(JobState::kRunning) || q.Text(1) != owner) {
      return absl::FailedPreconditionError(
          StrCat("worker ", owner, " no longer holds the lease on job '", job_id, "'"));
    }
    return absl::OkStatus();
  }

  std::mutex mu_;
  std::condition_variable cv_;
  std::vector<sqlite3*> idle_;
  std::vector<sqlite3*> all_;
  int busy_timeout_ms_;
};

absl::StatusOr<int64_t> PragmaInt(sqlite3* db, const char* sql) {
  Stmt s(db, sql);
  ASSIGN_OR_RETURN(const bool row, s.Step());
  if (!row) return absl::InternalError(StrCat(sql, " returned nothing"));
  return s.Int(0);
}

absl::StatusOr<sqlite3*> OpenConnection(const std::string& path, bool create, int busy_ms) {
  sqlite3* db = nullptr;
  const int flags = SQLITE_OPEN_READWRITE | SQLITE_OPEN_NOMUTEX | (create ? SQLITE_OPEN_CREATE : 0);
  const int rc = sqlite3_open_v2(path.c_str(), &db, flags, nullptr);
  if (rc != SQLITE_OK) {
    absl::Status s = SqlError(db, rc, StrCat("cannot open database ", path));
    sqlite3_close_v2(db);
    return s;
  }
  sqlite3_busy_timeout(db, busy_ms);
  sqlite3_extended_result_codes(db, 1);
  return db;
}

absl::Status ConfigureConnection(sqlite3* db) {
  // synchronous=FULL: every commit fsyncs the WAL, so an acknowledged submit
  // survives a process crash and also an OS crash or power loss
  // (docs/storage.md).
  RETURN_IF_ERROR(Exec(db, "PRAGMA synchronous = FULL"));
  RETURN_IF_ERROR(Exec(db, "PRAGMA foreign_keys = ON"));
  return absl::OkStatus();
}

}  // namespace

int SqliteSchemaVersion() { return kSchemaVersion; }

absl::StatusOr<std::unique_ptr<Store>> OpenSqliteStore(const std::string& path,
                                                       const SqliteOptions& options) {
  if (options.connections < 1) return absl::InvalidArgumentError("connections must be >= 1");
  struct stat st {};
  const bool exists = ::stat(path.c_str(), &st) == 0;
  const bool fresh = !exists || st.st_size == 0;

  ASSIGN_OR_RETURN(sqlite3 * first, OpenConnection(path, fresh, options.busy_timeout_ms));
  std::vector<sqlite3*> conns{first};
  auto fail = [&](absl::Status s) {
    for (sqlite3* db : conns) sqlite3_close_v2(db);
    return s;
  };

  if (!fresh) {
    // Identify the file before writing anything to it.
    auto tables = PragmaInt(first, "SELECT count(*) FROM sqlite_master");
    if (!tables.ok()) {
      return fail(absl::FailedPreconditionError(StrCat(
          path, " is not a usable SQLite database (", tables.status().message(),
          "); refusing to start. Move it away or point --data-dir elsewhere.")));
    }
    auto app = PragmaInt(first, "PRAGMA application_id");
    if (!app.ok()) return fail(app.status());
    if (*app != kApplicationId) {
      if (*app != 0 || *tables > 0) {
        return fail(absl::FailedPreconditionError(StrCat(
            path, " is an SQLite database of another application (application_id ", *app,
            ", ", *tables, " schema objects); refusing to start rather than touch it.")));
      }
    }
    Stmt check(first, "PRAGMA quick_check");
    auto row = check.Step();
    if (!row.ok() || !*row || check.Text(0) != "ok") {
      return fail(absl::DataLossError(StrCat(
          path, " failed PRAGMA quick_check (",
          row.ok() ? (*row ? check.Text(0) : std::string("no result")) : std::string(row.status().message()),
          "); refusing to start. Restore it from a backup.")));
    }
    auto version = PragmaInt(first, "PRAGMA user_version");
    if (!version.ok()) return fail(version.status());
    if (*version > kSchemaVersion) {
      return fail(absl::FailedPreconditionError(StrCat(
          path, " has schema version ", *version, " but this vantaged knows up to ",
          kSchemaVersion, "; upgrade vantaged.")));
    }
  }

  if (absl::Status s = Exec(first, "PRAGMA journal_mode = WAL"); !s.ok()) return fail(s);
  if (absl::Status s = ConfigureConnection(first); !s.ok()) return fail(s);

  // Migrate under the write lock, so concurrent replicas migrate once.
  {
    WriteTxn txn(first);
    if (!txn.status().ok()) return fail(txn.status());
    auto version = PragmaInt(first, "PRAGMA user_version");
    if (!version.ok()) return fail(version.status());
    for (int64_t v = *version; v < kSchemaVersion; ++v) {
      if (absl::Status s = Exec(first, kMigrations[v]); !s.ok()) {
        return fail(absl::InternalError(StrCat("migration ", v + 1, " failed: ", s.message())));
      }
    }
    if (*version < kSchemaVersion) {
      if (absl::Status s = Exec(first, StrCat("PRAGMA user_version = ", kSchemaVersion).c_str()); !s.ok()) {
        return fail(s);
      }
      if (absl::Status s = Exec(first, StrCat("PRAGMA application_id = ", kApplicationId).c_str()); !s.ok()) {
        return fail(s);
      }
    }
    if (absl::Status s = txn.Commit(); !s.ok()) return fail(s);
  }

  for (int i = 1; i < options.connections; ++i) {
    auto db = OpenConnection(path, false, options.busy_timeout_ms);
    if (!db.ok()) return fail(db.status());
    conns.push_back(*db);
    if (absl::Status s = ConfigureConnection(*db); !s.ok()) return fail(s);
  }
  return std::unique_ptr<Store>(std::make_unique<SqliteStore>(std::move(conns), options.busy_timeout_ms));
}

}  // namespace vantage::storage
