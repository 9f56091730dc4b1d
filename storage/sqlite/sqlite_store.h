#pragma once

// Opening the SQLite implementation of Store (storage/store.h). Most callers
// want OpenDataDir (storage/data_dir.h), which also guards the payloads.

#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "storage/store.h"

namespace vantage::storage {

// When to run PRAGMA quick_check at open. It reads the whole file (minutes
// for a large database, during which the port is not open), so by default
// it runs only when the previous process did not stop cleanly, which is
// when a torn write is possible.
enum class QuickCheckPolicy { kAfterUncleanStop, kAlways };

struct SqliteOptions {
  // Connections in the pool (readers run concurrently under WAL; writers
  // serialise on SQLite's write lock with busy_timeout).
  int connections = 4;
  int busy_timeout_ms = 10000;
  QuickCheckPolicy quick_check = QuickCheckPolicy::kAfterUncleanStop;
  // false: a missing or empty file, or an SQLite file without tables, is
  // NotFound instead of a new database (and nothing is written).
  bool allow_create = true;
};

// What opening found.
struct SqliteOpenInfo {
  // This open created the schema: the file was missing, empty, or an empty
  // SQLite database.
  bool created_database = false;
  // The previous process did not mark the database clean on close (crash,
  // kill -9, power loss), or the schema predates the marker.
  bool unclean_previous_stop = false;
  bool ran_quick_check = false;
  // Another live process (a replica on the same data dir) had the database
  // open: the marker is its, so no previous stop is judged.
  bool other_process_open = false;
};

struct SqliteOpened {
  std::unique_ptr<Store> store;
  SqliteOpenInfo info;
};

// Opens (or creates, see allow_create) the vantage database at `path` and
// applies pending migrations. Refuses, with a message meant for an operator and
// without touching the file:
//  - FailedPrecondition: the directory or the file is not writable (named
//    precisely: SQLite needs to write the file and create -wal/-shm next to
//    it), the file is not an SQLite database, belongs to another application
//    (application_id), has a schema newer than this build, or
//    journal_mode=WAL did not take (e.g. a filesystem without shared memory);
//  - DataLoss: PRAGMA quick_check failed (see QuickCheckPolicy).
// The store marks the database cleanly stopped when it is destroyed.
// Several processes on one file: each holds a shared flock on
// <path>-openers while open; only the last to close marks the database
// clean, and one that opens while another has it open judges no previous
// stop (other_process_open). A crash of one replica while another runs on
// is therefore not checked at the next start (the survivor kept using the
// file; corruption still surfaces as DataLoss on first read of a bad page).
// See docs/storage.md and docs/replicas.md.
absl::StatusOr<SqliteOpened> OpenSqliteDatabase(
    const std::string& path, const SqliteOptions& options = {});

// OpenSqliteDatabase without the facts.
absl::StatusOr<std::unique_ptr<Store>> OpenSqliteStore(
    const std::string& path, const SqliteOptions& options = {});

// The schema version this build migrates to.
int SqliteSchemaVersion();

}  // namespace vantage::storage
