#pragma once

#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "storage/store.h"

namespace vantage::storage {

struct SqliteOptions {
  // Connections in the pool (readers run concurrently under WAL; writers
  // serialise on SQLite's write lock with busy_timeout).
  int connections = 4;
  int busy_timeout_ms = 10000;
};

// Opens (or creates) the vantage database at `path` and applies pending
// migrations. Refuses, with FailedPrecondition / DataLoss and a message
// meant for an operator, a file that is not an SQLite database, is corrupt
// (PRAGMA quick_check), belongs to another application (application_id), or
// has a schema newer than this build. It never silently replaces such a
// file. See docs/storage.md for the durability settings.
absl::StatusOr<std::unique_ptr<Store>> OpenSqliteStore(
    const std::string& path, const SqliteOptions& options = {});

// The schema version this build migrates to.
int SqliteSchemaVersion();

}  // namespace vantage::storage
