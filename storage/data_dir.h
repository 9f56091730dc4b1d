#pragma once

// A vantage data dir opened as a whole: the database (vantage.db) and the
// scene payloads (blobs/) belong together, and opening one without looking
// at the other is how payloads get lost. Layout and rules: docs/storage.md.
//
//   DATA_DIR/vantage.db (-wal, -shm)   the SQLite Store
//   DATA_DIR/vantage.db-openers        flocks of the processes using it
//   DATA_DIR/blobs/<id>                scene payloads (BlobStore)
//   DATA_DIR/tmp/                      uploads in progress
//   DATA_DIR/quarantine/<id>           orphan payloads set aside at start

#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "storage/blob_store.h"
#include "storage/sqlite/sqlite_store.h"
#include "storage/store.h"

namespace vantage::storage {

struct DataDirOptions {
  SqliteOptions sqlite;
  // The SQLite database; empty: DIR/vantage.db (vantaged --store sqlite:PATH).
  std::string database_path;
  // Orphan payloads (no scene row names them) younger than this stay in
  // blobs/: an upload publishes its blob just before it inserts its row, and
  // another replica may be between the two. Tests pass 0.
  std::chrono::milliseconds orphan_grace = std::chrono::hours(1);
};

struct DataDir {
  std::unique_ptr<Store> store;
  std::unique_ptr<BlobStore> blobs;
  std::string database_path;
  // This start created vantage.db (the dir was new or empty).
  bool created_database = false;
  // The previous process did not stop cleanly (then quick_check ran).
  bool unclean_previous_stop = false;
  bool ran_quick_check = false;
  // Another running process (a replica) had the database open.
  bool other_process_open = false;
  // Orphans moved to quarantine/, and orphans left because they are younger
  // than the grace period.
  int quarantined_orphans = 0;
  int recent_orphans_kept = 0;
  // Problems that did not stop the start (an orphan that could not be
  // moved), for the caller to log.
  std::vector<std::string> warnings;
};

// Opens (creating if needed) the data dir `dir`. FailedPrecondition, with a
// message that says what is wrong and what to do, when:
//  - blobs/ holds payloads but vantage.db is missing or empty: a new
//    database would orphan every payload (restore the database, or move
//    blobs/ away to start afresh);
//  - the dir or the database is not writable, or the database is refused by
//    OpenSqliteDatabase (foreign, corrupt, newer schema, no WAL).
// Orphans are never collected in the start that created the database, and
// never deleted: older than options.orphan_grace they move to quarantine/.
absl::StatusOr<DataDir> OpenDataDir(const std::string& dir,
                                    const DataDirOptions& options = {});

// The data dir's payloads with a store opened elsewhere (PostgreSQL,
// storage/open_store.h): opens blobs/ and sets orphans aside as above, unless
// `created_database` (the store's schema was created by this start).
absl::StatusOr<DataDir> OpenDataDirWithStore(
    const std::string& dir, std::unique_ptr<Store> store, bool created_database,
    const DataDirOptions& options = {});

}  // namespace vantage::storage
