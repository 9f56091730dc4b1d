#pragma once

// The SQLite schema: append-only migrations and the `meta` table that
// records whether the previous process stopped cleanly. Internal to
// storage/sqlite (tests use it to build databases at old versions).

#include <sqlite3.h>

#include <cstdint>
#include <optional>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace vantage::storage::sqlite {

// 'VANT': marks a database as vantage's (PRAGMA application_id).
inline constexpr int kApplicationId = 0x56414E54;

// The schema version this build migrates to.
int SchemaVersion();
// The SQL of the migration that takes the schema from `from_version` to
// from_version + 1 (0 <= from_version < SchemaVersion()).
const char* MigrationSql(int from_version);

// Applies the pending migrations, sets user_version and application_id.
// Call inside a write transaction, so replicas racing at start migrate once.
absl::Status Migrate(sqlite3* db, int64_t current_version);

// The clean-shutdown flag: true when the last process to close the database
// marked it clean, false when it did not (crash, kill -9, power loss), and
// nullopt when the schema predates the flag (version < 2: unknown).
absl::StatusOr<std::optional<bool>> ReadCleanShutdown(sqlite3* db);
absl::Status WriteCleanShutdown(sqlite3* db, bool clean);

}  // namespace vantage::storage::sqlite
