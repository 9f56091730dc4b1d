#include "storage/data_dir.h"

#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <set>
#include <vector>

#include "core/common/status_macros.h"
#include "core/common/strings.h"

namespace vantage::storage {

namespace fs = std::filesystem;

namespace {

// Regular files in dir/blobs; 0 when there is no such directory.
absl::StatusOr<int> CountPayloads(const std::string& dir) {
  std::error_code ec;
  const fs::path blobs = fs::path(dir) / "blobs";
  if (!fs::exists(blobs, ec)) return 0;
  int n = 0;
  for (const auto& e : fs::directory_iterator(blobs, ec)) {
    if (e.is_regular_file(ec)) ++n;
  }
  if (ec) {
    return absl::FailedPreconditionError(
        StrCat("cannot list ", blobs.string(), ": ", ec.message()));
  }
  return n;
}

int64_t NowMs() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

// Moves blobs no scene row references, and older than the grace period, to
// quarantine/. Failures are warnings: an orphan costs disk space, refusing
// to start costs the service.
//
// Other replicas sharing the data dir upload meanwhile: an upload publishes
// its blob, then commits its scene row, and holds its writer's flock on the
// blob until after the commit. So a candidate (listed, not referenced, old
// enough) is skipped while in use, and the rows are read again after the
// lock checks: a writer that was done by its check committed its row
// before the second read. Files are listed before rows for the same
// reason. The grace period stays as a second line (another vantaged
// version, a filesystem without flock).
void QuarantineOrphans(const DataDirOptions& options, DataDir* d) {
  auto present = d->blobs->ListInfo();
  auto referenced = d->store->ListSceneBlobIds();
  if (!referenced.ok() || !present.ok()) {
    d->warnings.push_back(StrCat(
        "orphan check skipped: ",
        (referenced.ok() ? present.status() : referenced.status()).message()));
    return;
  }
  std::set<std::string> keep(referenced->begin(), referenced->end());
  const int64_t cutoff = NowMs() - options.orphan_grace.count();
  std::vector<std::string> candidates;
  for (const BlobInfo& b : *present) {
    if (keep.contains(b.id)) continue;
    if (b.modified_at_ms > cutoff || d->blobs->InUse(b.id)) {
      ++d->recent_orphans_kept;
      continue;
    }
    candidates.push_back(b.id);
  }
  if (candidates.empty()) return;
  auto again = d->store->ListSceneBlobIds();
  if (!again.ok()) {
    d->warnings.push_back(
        StrCat("orphan check skipped: ", again.status().message()));
    return;
  }
  keep.insert(again->begin(), again->end());
  for (const std::string& id : candidates) {
    if (keep.contains(id)) continue;
    if (absl::Status s = d->blobs->Quarantine(id); !s.ok()) {
      d->warnings.push_back(
          StrCat("cannot quarantine orphan blob ", id, ": ", s.message()));
      continue;
    }
    ++d->quarantined_orphans;
  }
}

absl::Status CreateDataDir(const std::string& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) {
    return absl::FailedPreconditionError(
        StrCat("cannot create data dir ", dir, ": ", ec.message(),
               "; create it, writable for the vantaged user, or choose another "
               "--data-dir."));
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<DataDir> OpenDataDir(const std::string& dir,
                                    const DataDirOptions& options) {
  RETURN_IF_ERROR(CreateDataDir(dir));
  DataDir d;
  d.database_path = options.database_path.empty()
                        ? (fs::path(dir) / "vantage.db").string()
                        : options.database_path;

  ASSIGN_OR_RETURN(const int payloads, CountPayloads(dir));
  // With payloads present the database must exist: creating one would
  // orphan them all.
  SqliteOptions sqlite_options = options.sqlite;
  sqlite_options.allow_create = payloads == 0;
  auto opened = OpenSqliteDatabase(d.database_path, sqlite_options);
  if (!opened.ok()) {
    if (absl::IsNotFound(opened.status()) && payloads > 0) {
      return absl::FailedPreconditionError(StrCat(
          "data dir ", dir, " holds ", payloads,
          " scene payload(s) in blobs/ but ", opened.status().message(),
          ": refusing to create a new database, which would orphan them. "
          "Restore vantage.db (with vantage.db-wal if present) from a "
          "backup; to start afresh on purpose, move blobs/ out of the data "
          "dir first."));
    }
    return opened.status();
  }
  d.store = std::move(opened->store);
  d.created_database = opened->info.created_database;
  d.unclean_previous_stop = opened->info.unclean_previous_stop;
  d.ran_quick_check = opened->info.ran_quick_check;
  d.other_process_open = opened->info.other_process_open;
  ASSIGN_OR_RETURN(d.blobs, BlobStore::Open(dir));

  // A database created in this start references nothing yet; if it was
  // created by mistake (lost file), what is in blobs/ must survive for the
  // operator to restore, so no orphan is collected now.
  if (!d.created_database) QuarantineOrphans(options, &d);
  return d;
}

absl::StatusOr<DataDir> OpenDataDirWithStore(const std::string& dir,
                                             std::unique_ptr<Store> store,
                                             bool created_database,
                                             const DataDirOptions& options) {
  RETURN_IF_ERROR(CreateDataDir(dir));
  DataDir d;
  d.store = std::move(store);
  d.created_database = created_database;
  ASSIGN_OR_RETURN(d.blobs, BlobStore::Open(dir));
  if (created_database) {
    ASSIGN_OR_RETURN(const int payloads, CountPayloads(dir));
    if (payloads > 0) {
      d.warnings.push_back(StrCat(
          "the database schema was just created but ", dir, "/blobs holds ",
          payloads,
          " payload(s): if the database was lost, restore it; the payloads "
          "are kept (no orphan is collected in this start)"));
    }
  } else {
    QuarantineOrphans(options, &d);
  }
  return d;
}

}  // namespace vantage::storage
