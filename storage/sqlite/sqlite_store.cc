// Opening and closing the SQLite store: the checks that refuse a file we
// must not touch, the quick_check policy, WAL, migrations and the
// clean-shutdown marker (docs/storage.md).

#include "storage/sqlite/sqlite_store.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <utility>

#include "storage/sqlite/schema.h"
#include "storage/sqlite/sqlite_store_impl.h"

namespace vantage::storage {

namespace sqlite {

SqliteStore::~SqliteStore() {
  // Only the last process to close marks the database clean: while another
  // replica still has it open, that one's crash must still be found by the
  // next start. (Two closing at once both see the other and leave it
  // unclean: the next start runs quick_check, the safe direction. A failed
  // upgrade may drop our shared lock, which no longer matters here.)
  const bool last =
      openers_lock_fd_ < 0 || ::flock(openers_lock_fd_, LOCK_EX | LOCK_NB) == 0;
  if (last) {
    auto c = pool_->Acquire();
    // Best effort: if this fails the next start runs quick_check, which is
    // the safe direction.
    WriteCleanShutdown(c.db(), true).IgnoreError();
  }
  pool_.reset();  // connections closed before the lock goes
  if (openers_lock_fd_ >= 0) ::close(openers_lock_fd_);
}

}  // namespace sqlite

namespace {

using sqlite::DbHandle;
using sqlite::Exec;
using sqlite::QueryInt;
using sqlite::QueryText;

// In-memory databases and URIs have no directory to check.
bool OnDisk(const std::string& path) {
  return !path.empty() && path != ":memory:" && path.rfind("file:", 0) != 0;
}

std::string WhoAmI() { return StrCat("uid ", ::geteuid()); }

// SQLite writes <db>-wal and <db>-shm next to the database, so a directory
// it cannot create files in breaks every open of a WAL database; SQLite then
// says "unable to open database file", which reads like a broken file. A
// real create is the only check that also holds for root, ACLs and
// read-only mounts.
absl::Status CheckDirWritable(const std::string& path) {
  const std::filesystem::path p(path);
  const std::string dir =
      p.has_parent_path() ? p.parent_path().string() : std::string(".");
  const std::string name = p.filename().string();
  std::string probe = dir + "/.vantage-write-probe-XXXXXX";
  const int fd = ::mkstemp(probe.data());
  if (fd < 0) {
    const int err = errno;
    return absl::FailedPreconditionError(StrCat(
        "directory ", dir, " is not writable (", std::strerror(err),
        "): SQLite must create ", name, "-wal and ", name,
        "-shm next to the database. Make the directory writable for the "
        "vantaged user (",
        WhoAmI(), ") or mount it read-write; the database itself is fine."));
  }
  ::close(fd);
  ::unlink(probe.c_str());
  return absl::OkStatus();
}

absl::Status ReadOnlyFileError(const std::string& path,
                               const std::string& why) {
  return absl::FailedPreconditionError(
      StrCat(path, " is read-only (", why,
             "); make it writable for the vantaged user (", WhoAmI(),
             "), e.g. chown/chmod it, or mount the data dir read-write."));
}

// access(2) with the effective ids answers for the permission bits and
// read-only mounts; sqlite3_db_readonly after the open catches the rest
// (SQLite silently falls back to read-only when it cannot open O_RDWR).
absl::Status CheckFileWritable(const std::string& path) {
  if (::faccessat(AT_FDCWD, path.c_str(), W_OK, AT_EACCESS) != 0) {
    const int err = errno;
    return ReadOnlyFileError(
        path, err == EROFS ? std::string("read-only filesystem")
                           : StrCat("permissions: ", std::strerror(err)));
  }
  return absl::OkStatus();
}

absl::Status ConfigureConnection(sqlite3* db) {
  // synchronous=FULL: every commit fsyncs the WAL, so an acknowledged submit
  // survives a process crash and also an OS crash or power loss
  // (docs/storage.md).
  RETURN_IF_ERROR(Exec(db, "PRAGMA synchronous = FULL"));
  RETURN_IF_ERROR(Exec(db, "PRAGMA foreign_keys = ON"));
  return absl::OkStatus();
}

absl::Status QuickCheck(sqlite3* db, const std::string& path) {
  sqlite::Stmt check(db, "PRAGMA quick_check");
  auto row = check.Step();
  if (!row.ok() || !*row || check.Text(0) != "ok") {
    return absl::DataLossError(
        StrCat(path, " failed PRAGMA quick_check (",
               row.ok() ? (*row ? check.Text(0) : std::string("no result"))
                        : std::string(row.status().message()),
               "); refusing to start. Restore it from a backup."));
  }
  return absl::OkStatus();
}

// Several processes (replicas) may open one database. Each holds a shared
// flock on <db>-openers while it has the database open, and an exclusive
// one while it opens it (the checks below run in one process at a time).
// Whoever gets it exclusive is the only opener: then the clean-shutdown
// marker tells whether the previous process stopped cleanly. Otherwise a
// live process has the database open and the marker is that process's
// "open", not a crash: no quick_check (it would read the whole file for
// nothing, with the port closed). flock (not fcntl) locks, so SQLite's own
// fcntl locks on the database are not disturbed.
class OpenersLock {
 public:
  OpenersLock() = default;
  OpenersLock(const OpenersLock&) = delete;
  OpenersLock& operator=(const OpenersLock&) = delete;
  ~OpenersLock() {
    if (fd_ >= 0) ::close(fd_);
  }

  // Blocks while another process is opening the database.
  absl::Status Acquire(const std::string& db_path) {
    const std::string path = db_path + "-openers";
    fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0640);
    if (fd_ < 0) {
      const int err = errno;
      return absl::FailedPreconditionError(
          StrCat("cannot open ", path, ": ", std::strerror(err)));
    }
    while (true) {
      if (::flock(fd_, LOCK_EX | LOCK_NB) == 0) {
        alone_ = true;
        return absl::OkStatus();
      }
      if (errno != EWOULDBLOCK && errno != EINTR) break;
      // Someone has it: wait until it finished opening, then look again (it
      // may have failed its checks and gone).
      if (::flock(fd_, LOCK_SH) != 0 && errno != EINTR) break;
      if (::flock(fd_, LOCK_EX | LOCK_NB) == 0) {
        alone_ = true;
        return absl::OkStatus();
      }
      // A failed upgrade may have dropped the shared lock: take it again
      // (blocks only while another process is opening).
      if (::flock(fd_, LOCK_SH) == 0) {
        alone_ = false;
        return absl::OkStatus();
      }
      if (errno != EINTR) break;
    }
    const int err = errno;
    return absl::FailedPreconditionError(
        StrCat("cannot lock ", path, ": ", std::strerror(err)));
  }
  // After opening: other processes may open it now.
  void Share() {
    if (fd_ >= 0 && alone_) ::flock(fd_, LOCK_SH);
  }
  bool alone() const { return alone_; }
  int Release() { return std::exchange(fd_, -1); }

 private:
  int fd_ = -1;
  bool alone_ = true;
};

// The checks on an existing, non-empty file, before anything writes to it.
absl::Status InspectExisting(sqlite3* db, const std::string& path,
                             const SqliteOptions& options,
                             SqliteOpenInfo* info) {
  auto tables = QueryInt(db, "SELECT count(*) FROM sqlite_master");
  if (!tables.ok()) {
    return absl::FailedPreconditionError(StrCat(
        path, " is not a usable SQLite database (", tables.status().message(),
        "); refusing to start. Move it away or point --data-dir "
        "elsewhere."));
  }
  ASSIGN_OR_RETURN(const int64_t app, QueryInt(db, "PRAGMA application_id"));
  if (app != sqlite::kApplicationId && (app != 0 || *tables > 0)) {
    return absl::FailedPreconditionError(StrCat(
        path, " is an SQLite database of another application (application_id ",
        app, ", ", *tables,
        " schema objects); refusing to start rather than touch it."));
  }
  if (*tables == 0) {
    if (!options.allow_create) {
      return absl::NotFoundError(
          StrCat(path, " is an SQLite database without tables"));
    }
    info->created_database = true;  // an empty SQLite file: nothing to check
    return absl::OkStatus();
  }
  ASSIGN_OR_RETURN(const std::optional<bool> clean,
                   sqlite::ReadCleanShutdown(db));
  info->unclean_previous_stop =
      !info->other_process_open && !clean.value_or(false);
  if (info->unclean_previous_stop ||
      options.quick_check == QuickCheckPolicy::kAlways) {
    info->ran_quick_check = true;
    RETURN_IF_ERROR(QuickCheck(db, path));
  }
  ASSIGN_OR_RETURN(const int64_t version, QueryInt(db, "PRAGMA user_version"));
  if (version > sqlite::SchemaVersion()) {
    return absl::FailedPreconditionError(
        StrCat(path, " has schema version ", version,
               " but this vantaged knows up to ", sqlite::SchemaVersion(),
               "; upgrade vantaged."));
  }
  return absl::OkStatus();
}

// The pragma answers with the mode now in force: a database that cannot use
// WAL (in-memory, no shared memory on the filesystem) stays in its old mode
// without an error, and would then lose the concurrency and durability
// docs/storage.md relies on.
absl::Status EnableWal(sqlite3* db, const std::string& path) {
  ASSIGN_OR_RETURN(const std::string mode,
                   QueryText(db, "PRAGMA journal_mode = WAL"));
  if (ToLower(mode) != "wal") {
    return absl::FailedPreconditionError(StrCat(
        path, ": PRAGMA journal_mode = WAL did not take (SQLite kept '", mode,
        "'); WAL needs a local filesystem with shared-memory support (not "
        "NFS/SMB). Put the data dir on local storage."));
  }
  return absl::OkStatus();
}

// Migrates and clears the clean-shutdown marker in one write transaction:
// the first real write, so a file SQLite cannot write fails here.
absl::Status MigrateAndMarkOpen(sqlite3* db, const std::string& path) {
  sqlite::WriteTxn txn(db);
  absl::Status s = txn.status();
  if (s.ok()) {
    auto version = QueryInt(db, "PRAGMA user_version");
    s = version.status();
    if (s.ok()) s = sqlite::Migrate(db, *version);
    if (s.ok()) s = sqlite::WriteCleanShutdown(db, false);
    if (s.ok()) s = txn.Commit();
  }
  if (!s.ok()) {
    return absl::Status(s.code(),
                        StrCat("cannot write ", path, ": ", s.message()));
  }
  return absl::OkStatus();
}

}  // namespace

int SqliteSchemaVersion() { return sqlite::SchemaVersion(); }

absl::StatusOr<SqliteOpened> OpenSqliteDatabase(const std::string& path,
                                                const SqliteOptions& options) {
  if (options.connections < 1) {
    return absl::InvalidArgumentError("connections must be >= 1");
  }
  struct stat st {};
  const bool exists = ::stat(path.c_str(), &st) == 0;
  const bool fresh = !exists || st.st_size == 0;
  if (OnDisk(path)) {
    RETURN_IF_ERROR(CheckDirWritable(path));
    if (exists) RETURN_IF_ERROR(CheckFileWritable(path));
  }

  if (fresh && !options.allow_create) {
    return absl::NotFoundError(
        StrCat(path, exists ? " is empty" : " is missing"));
  }
  OpenersLock openers;
  SqliteOpenInfo info;
  if (OnDisk(path)) {
    RETURN_IF_ERROR(openers.Acquire(path));
    info.other_process_open = !openers.alone();
  }
  ASSIGN_OR_RETURN(DbHandle first, sqlite::OpenConnection(
                                       path, fresh, options.busy_timeout_ms));
  if (sqlite3_db_readonly(first.get(), "main") == 1) {
    return ReadOnlyFileError(path, "SQLite could open it for reading only");
  }
  info.created_database = fresh;
  if (!fresh)
    RETURN_IF_ERROR(InspectExisting(first.get(), path, options, &info));
  RETURN_IF_ERROR(EnableWal(first.get(), path));
  RETURN_IF_ERROR(ConfigureConnection(first.get()));
  RETURN_IF_ERROR(MigrateAndMarkOpen(first.get(), path));

  std::vector<DbHandle> conns;
  conns.push_back(std::move(first));
  for (int i = 1; i < options.connections; ++i) {
    ASSIGN_OR_RETURN(DbHandle db, sqlite::OpenConnection(
                                      path, false, options.busy_timeout_ms));
    RETURN_IF_ERROR(ConfigureConnection(db.get()));
    conns.push_back(std::move(db));
  }
  openers.Share();
  SqliteOpened out;
  out.store = std::make_unique<sqlite::SqliteStore>(
      std::make_unique<sqlite::ConnectionPool>(std::move(conns)),
      openers.Release());
  out.info = info;
  return out;
}

absl::StatusOr<std::unique_ptr<Store>> OpenSqliteStore(
    const std::string& path, const SqliteOptions& options) {
  ASSIGN_OR_RETURN(SqliteOpened opened, OpenSqliteDatabase(path, options));
  return std::move(opened.store);
}

}  // namespace vantage::storage
