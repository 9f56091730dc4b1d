#include "storage/open_store.h"

#include <filesystem>

#include "core/common/status_macros.h"
#include "core/common/strings.h"

namespace vantage::storage {

namespace {

bool StartsWith(const std::string& s, std::string_view prefix) {
  return s.compare(0, prefix.size(), prefix) == 0;
}

}  // namespace

absl::StatusOr<StoreLocation> ParseStoreUrl(const std::string& url,
                                            const std::string& data_dir) {
  const std::string default_db =
      (std::filesystem::path(data_dir) / "vantage.db").string();
  if (StartsWith(url, "postgresql://") || StartsWith(url, "postgres://")) {
    return StoreLocation{StoreBackend::kPostgres, url};
  }
  if (StartsWith(url, "sqlite:")) {
    std::string path = url.substr(7);
    if (StartsWith(path, "//")) path = path.substr(2);  // sqlite://PATH
    return StoreLocation{StoreBackend::kSqlite,
                         path.empty() ? default_db : path};
  }
  if (const size_t scheme = url.find("://"); scheme != std::string::npos) {
    return absl::InvalidArgumentError(StrCat(
        "--store: unknown scheme '", url.substr(0, scheme),
        "'; use sqlite:PATH, a path, or postgresql://user:password@host/db"));
  }
  return StoreLocation{StoreBackend::kSqlite, url.empty() ? default_db : url};
}

std::string DescribeStore(const StoreLocation& location) {
  return location.backend == StoreBackend::kSqlite
             ? StrCat("sqlite ", location.target)
             : StrCat("postgresql ", MaskPassword(location.target));
}

int StoreSchemaVersion(StoreBackend backend) {
  return backend == StoreBackend::kSqlite ? SqliteSchemaVersion()
                                          : PostgresSchemaVersion();
}

absl::StatusOr<std::unique_ptr<Store>> OpenStore(
    const std::string& url, const std::string& data_dir,
    const OpenStoreOptions& options) {
  ASSIGN_OR_RETURN(const StoreLocation loc, ParseStoreUrl(url, data_dir));
  if (loc.backend == StoreBackend::kPostgres) {
    return OpenPostgresStore(loc.target, options.postgres);
  }
  return OpenSqliteStore(loc.target, options.data_dir.sqlite);
}

absl::StatusOr<DataDir> OpenStoreDataDir(const std::string& url,
                                         const std::string& data_dir,
                                         const OpenStoreOptions& options) {
  ASSIGN_OR_RETURN(const StoreLocation loc, ParseStoreUrl(url, data_dir));
  if (loc.backend == StoreBackend::kSqlite) {
    DataDirOptions o = options.data_dir;
    o.database_path = loc.target;
    return OpenDataDir(data_dir, o);
  }
  ASSIGN_OR_RETURN(PostgresOpened opened,
                   OpenPostgresDatabase(loc.target, options.postgres));
  ASSIGN_OR_RETURN(
      DataDir d, OpenDataDirWithStore(data_dir, std::move(opened.store),
                                      opened.created_schema, options.data_dir));
  d.database_path = DescribeStore(loc);
  return d;
}

}  // namespace vantage::storage
