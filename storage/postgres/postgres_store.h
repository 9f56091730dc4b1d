#pragma once

// Opening the PostgreSQL implementation of Store (storage/store.h): several
// vantaged replicas share one database (docs/storage.md, "PostgreSQL").
// Scene payloads stay in the shared --data-dir (BlobStore); everything else
// (scenes, jobs, events, artifacts as bytea) lives in the database.
//
// Clock: by default (LeaseClock::kDatabase) lease expiry is computed and
// compared on the DATABASE clock (clock_timestamp(), ms since the epoch), so
// replicas with skewed clocks agree on which lease expired. The caller's
// now_ms is then used only for the timestamps it reports (created_at_ms,
// started_at_ms, finished_at_ms, event time_ms), never for leases:
// LeaseNextJob/Heartbeat ignore it for lease_expires_at_ms (database time +
// lease_ms) and ReapExpiredLeases(now_ms) reaps by database time.
// LeaseClock::kCaller uses now_ms for leases too, as SQLite does; it exists
// for tests that drive time (the conformance suite).
//
// Strings are stored as bytea, byte for byte: NUL bytes and invalid UTF-8
// round-trip as they do in SQLite, and names sort bytewise (SQLite's BINARY
// collation) whatever the database's collation.
//
// Thread safety: the store may be used from any thread; it holds a pool of
// `connections` connections and one more for the change feed.

#include <cstdint>
#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "storage/store.h"

namespace vantage::storage {

enum class LeaseClock { kDatabase, kCaller };

struct PostgresOptions {
  // Connections in the pool; a call waits while all are lent out.
  int connections = 4;
  // How long opening keeps retrying a database that does not answer (in
  // compose or Kubernetes PostgreSQL may start after vantaged).
  int64_t connect_timeout_ms = 30000;
  // How long a call waits for a broken pool connection to reconnect
  // (backoff 50 ms doubling to 1 s) before it fails UNAVAILABLE.
  int64_t reconnect_timeout_ms = 5000;
  // A pool connection left idle inside a transaction this long (a replica
  // frozen mid-write: SIGSTOP, a VM pause) is ended by PostgreSQL, so the
  // row locks it holds cannot keep the other replicas' reaper from a job
  // for ever (idle_in_transaction_session_timeout; 0: no limit). Far above
  // the gaps inside our transactions (statements back to back).
  int64_t idle_in_transaction_timeout_ms = 5000;
  LeaseClock lease_clock = LeaseClock::kDatabase;
  // Whether change_feed() is available (one LISTEN connection and thread).
  bool change_feed = true;
};

struct PostgresOpened {
  std::unique_ptr<Store> store;
  // This open created the schema (the database had none).
  bool created_schema = false;
};

// Opens the database at `url` (postgresql://user:password@host:port/db or
// postgres://...; libpq also takes key=value strings) and applies pending
// migrations under an advisory lock, so replicas starting at once migrate
// once. Unavailable after connect_timeout_ms without an answer;
// FailedPrecondition for a schema newer than this build or a database that
// holds another application's tables. Messages never contain the password.
absl::StatusOr<PostgresOpened> OpenPostgresDatabase(
    const std::string& url, const PostgresOptions& options = {});

absl::StatusOr<std::unique_ptr<Store>> OpenPostgresStore(
    const std::string& url, const PostgresOptions& options = {});

// The schema version this build migrates to.
int PostgresSchemaVersion();

// `url` with the password replaced by "***" (for logs and errors), for URLs
// (scheme://user:password@...) and key=value strings (password=...).
std::string MaskPassword(const std::string& url);

}  // namespace vantage::storage
