#include "storage/sqlite/schema.h"

#include <iterator>

#include "core/common/status_macros.h"
#include "core/common/strings.h"
#include "storage/sqlite/statement.h"

namespace vantage::storage::sqlite {

namespace {

// Index i brings the schema from version i to i + 1. Append only; never edit
// a shipped migration.
const char* const kMigrations[] = {
    // v1: the initial schema.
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
    // v2: scene idempotency keys, job labels, the clean-shutdown flag.
    R"sql(
ALTER TABLE scenes ADD COLUMN idempotency_key TEXT;
CREATE UNIQUE INDEX scenes_by_idempotency_key ON scenes(idempotency_key)
  WHERE idempotency_key IS NOT NULL;
CREATE TABLE job_labels (
  job_id TEXT NOT NULL REFERENCES jobs(id) ON DELETE CASCADE,
  key TEXT NOT NULL,
  value TEXT NOT NULL,
  PRIMARY KEY (job_id, key)
) WITHOUT ROWID;
CREATE INDEX job_labels_by_pair ON job_labels(key, value);
CREATE INDEX jobs_by_type ON jobs(type);
CREATE TABLE meta (
  key TEXT PRIMARY KEY,
  value TEXT NOT NULL
) WITHOUT ROWID;
-- The previous process predates the flag: its stop is unknown, so the
-- first start after this migration checks the file.
INSERT INTO meta (key, value) VALUES ('clean_shutdown', '0');
)sql",
    // v3: fencing tokens (storage/job_queue.h, Lease): bumped by every lease
    // of the job; 0 for a job never leased (and for jobs leased before this
    // migration, whose workers then hold no token: after an upgrade their
    // writes are refused and the lease expires, which re-runs the attempt).
    R"sql(
ALTER TABLE jobs ADD COLUMN lease_token INTEGER NOT NULL DEFAULT 0;
)sql",
};
constexpr int kSchemaVersion = static_cast<int>(std::size(kMigrations));

}  // namespace

int SchemaVersion() { return kSchemaVersion; }

const char* MigrationSql(int from_version) {
  return from_version >= 0 && from_version < kSchemaVersion
             ? kMigrations[from_version]
             : nullptr;
}

absl::Status Migrate(sqlite3* db, int64_t current_version) {
  for (int64_t v = current_version; v < kSchemaVersion; ++v) {
    if (absl::Status s = Exec(db, kMigrations[v]); !s.ok()) {
      return absl::Status(s.code(), StrCat("migration to schema version ",
                                           v + 1, " failed: ", s.message()));
    }
  }
  if (current_version < kSchemaVersion) {
    RETURN_IF_ERROR(Exec(db, StrCat("PRAGMA user_version = ", kSchemaVersion)));
    RETURN_IF_ERROR(
        Exec(db, StrCat("PRAGMA application_id = ", kApplicationId)));
  }
  return absl::OkStatus();
}

absl::StatusOr<std::optional<bool>> ReadCleanShutdown(sqlite3* db) {
  ASSIGN_OR_RETURN(const int64_t has_meta,
                   QueryInt(db,
                            "SELECT count(*) FROM sqlite_master WHERE "
                            "type = 'table' AND name = 'meta'"));
  if (has_meta == 0) return std::optional<bool>();
  Stmt s(db, "SELECT value FROM meta WHERE key = 'clean_shutdown'");
  ASSIGN_OR_RETURN(const bool row, s.Step());
  return std::optional<bool>(row && s.Text(0) == "1");
}

absl::Status WriteCleanShutdown(sqlite3* db, bool clean) {
  Stmt s(db,
         "INSERT INTO meta (key, value) VALUES ('clean_shutdown', ?) "
         "ON CONFLICT (key) DO UPDATE SET value = excluded.value");
  s.Bind(1, clean ? "1" : "0");
  return s.Run();
}

}  // namespace vantage::storage::sqlite
