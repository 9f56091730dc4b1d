// The PostgreSQL schema and its migrations (docs/storage.md). Strings are
// bytea (postgres_store.h); rowid (bigserial) orders pages newest first and
// breaks ties of equal created_at_ms, as SQLite's rowid does.

#include <iterator>

#include "storage/postgres/pg_store_impl.h"

namespace vantage::storage::postgres {

namespace {

// Index i brings the schema from version i to i + 1. Append only; never edit
// a shipped migration.
const char* const kMigrations[] = {
    // v1: the schema of SQLite v3 (storage/sqlite/schema.cc), fencing tokens
    // included.
    R"sql(
CREATE TABLE scenes (
  rowid bigserial NOT NULL UNIQUE,
  id bytea PRIMARY KEY,
  name bytea NOT NULL,
  kind integer NOT NULL,
  format bytea NOT NULL,
  crs bytea NOT NULL,
  size_bytes bigint NOT NULL,
  sha256 bytea NOT NULL,
  blob_id bytea NOT NULL,
  stats_json bytea NOT NULL,
  created_at_ms bigint NOT NULL,
  idempotency_key bytea UNIQUE
);
CREATE TABLE jobs (
  rowid bigserial NOT NULL UNIQUE,
  id bytea PRIMARY KEY,
  type bytea NOT NULL,
  state integer NOT NULL,
  params_json bytea NOT NULL,
  idempotency_key bytea UNIQUE,
  attempt integer NOT NULL DEFAULT 0,
  max_attempts integer NOT NULL,
  lease_owner bytea,
  lease_token bigint NOT NULL DEFAULT 0,
  lease_expires_at_ms bigint NOT NULL DEFAULT 0,
  cancel_requested boolean NOT NULL DEFAULT false,
  error bytea NOT NULL DEFAULT ''::bytea,
  result_json bytea NOT NULL DEFAULT ''::bytea,
  progress_json bytea NOT NULL DEFAULT ''::bytea,
  created_at_ms bigint NOT NULL,
  started_at_ms bigint NOT NULL DEFAULT 0,
  finished_at_ms bigint NOT NULL DEFAULT 0,
  last_event_seq bigint NOT NULL DEFAULT 0
);
-- The queue (oldest first) and the reaper read only these rows.
CREATE INDEX jobs_queued ON jobs (created_at_ms, rowid) WHERE state = 1;
CREATE INDEX jobs_running ON jobs (lease_expires_at_ms) WHERE state = 2;
CREATE INDEX jobs_by_type ON jobs (type);
-- Scene references are history (no foreign key to scenes), as in SQLite.
CREATE TABLE job_scenes (
  job_id bytea NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
  position integer NOT NULL,
  scene_id bytea NOT NULL,
  PRIMARY KEY (job_id, position)
);
CREATE INDEX job_scenes_by_scene ON job_scenes (scene_id);
CREATE TABLE job_labels (
  job_id bytea NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
  key bytea NOT NULL,
  value bytea NOT NULL,
  PRIMARY KEY (job_id, key)
);
CREATE INDEX job_labels_by_pair ON job_labels (key, value);
CREATE TABLE events (
  job_id bytea NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
  seq bigint NOT NULL,
  time_ms bigint NOT NULL,
  kind bytea NOT NULL,
  payload_json bytea NOT NULL,
  PRIMARY KEY (job_id, seq)
);
CREATE TABLE artifacts (
  job_id bytea NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
  name bytea NOT NULL,
  media_type bytea NOT NULL,
  data bytea NOT NULL,
  PRIMARY KEY (job_id, name)
);
)sql",
};
constexpr int kSchemaVersion = static_cast<int>(std::size(kMigrations));

// Any constant shared by every vantaged: the advisory lock that serialises
// migrations of replicas starting at once ("vantage" in ASCII).
constexpr int64_t kMigrationLockKey = 0x76616e74616765;

}  // namespace

int SchemaVersion() { return kSchemaVersion; }

absl::Status Migrate(pqxx::connection& c, bool* created) {
  *created = false;
  pqxx::work t(c);
  // Held until commit: a second replica waits here, then finds the
  // migrations applied.
  t.exec_params("SELECT pg_advisory_xact_lock($1)", kMigrationLockKey);
  const bool has_table =
      t.exec("SELECT to_regclass('schema_migrations') IS NOT NULL")[0][0]
          .as<bool>();
  if (!has_table) {
    const bool foreign = t.exec(
                              "SELECT to_regclass('jobs') IS NOT NULL OR "
                              "to_regclass('scenes') IS NOT NULL")[0][0]
                             .as<bool>();
    if (foreign) {
      return absl::FailedPreconditionError(
          "the database has tables named jobs or scenes but no "
          "schema_migrations: it belongs to another application; refusing "
          "to touch it. Give vantaged a database of its own.");
    }
    t.exec(
        "CREATE TABLE schema_migrations (version integer PRIMARY KEY, "
        "applied_at timestamptz NOT NULL DEFAULT now())");
  }
  const int64_t current = Int(
      t.exec("SELECT COALESCE(max(version), 0) FROM schema_migrations")[0][0]);
  if (current > kSchemaVersion) {
    return absl::FailedPreconditionError(
        StrCat("the database has schema version ", current,
               " but this vantaged knows up to ", kSchemaVersion,
               "; upgrade vantaged."));
  }
  for (int64_t v = current; v < kSchemaVersion; ++v) {
    try {
      t.exec(kMigrations[v]);
    } catch (const pqxx::sql_error& e) {
      return absl::InternalError(
          StrCat("migration to schema version ", v + 1, " failed: ", e.what()));
    }
    t.exec_params("INSERT INTO schema_migrations (version) VALUES ($1)", v + 1);
  }
  *created = current == 0;
  t.commit();
  return absl::OkStatus();
}

}  // namespace vantage::storage::postgres
