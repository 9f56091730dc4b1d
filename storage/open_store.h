#pragma once

// Which Store vantaged opens, from one URL (vantaged --store, or the
// VANTAGE_STORE environment variable, e.g. from a Kubernetes Secret):
//
//   ""  or  "sqlite:"        SQLite in DATA_DIR/vantage.db (the default)
//   "sqlite:PATH"  or  PATH  SQLite at PATH
//   "postgresql://..."  or  "postgres://..."
//                            PostgreSQL (storage/postgres/postgres_store.h),
//                            shared by replicas
//
// Scene payloads always live in DATA_DIR/blobs (shared by the replicas of a
// PostgreSQL store). URLs may hold a password: log DescribeStore, never the
// URL.

#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "storage/data_dir.h"
#include "storage/postgres/postgres_store.h"
#include "storage/store.h"

namespace vantage::storage {

enum class StoreBackend { kSqlite, kPostgres };

struct StoreLocation {
  StoreBackend backend = StoreBackend::kSqlite;
  // The SQLite file, or the PostgreSQL URL (with its password).
  std::string target;
};

// InvalidArgument for another scheme (e.g. "mysql://").
absl::StatusOr<StoreLocation> ParseStoreUrl(const std::string& url,
                                            const std::string& data_dir);

// For logs: "sqlite PATH" or "postgresql URL" with the password masked.
std::string DescribeStore(const StoreLocation& location);

struct OpenStoreOptions {
  DataDirOptions data_dir;   // SQLite and the payloads
  PostgresOptions postgres;  // connect_timeout_ms bounds the wait for PG
};

// Opens the store `url` names (nothing else).
absl::StatusOr<std::unique_ptr<Store>> OpenStore(
    const std::string& url, const std::string& data_dir,
    const OpenStoreOptions& options = {});

// Opens the store and the data dir's payloads together (OpenDataDir for
// SQLite; OpenDataDirWithStore for PostgreSQL), as vantaged does.
absl::StatusOr<DataDir> OpenStoreDataDir(const std::string& url,
                                         const std::string& data_dir,
                                         const OpenStoreOptions& options = {});

// The schema version this build migrates `backend` to.
int StoreSchemaVersion(StoreBackend backend);

}  // namespace vantage::storage
