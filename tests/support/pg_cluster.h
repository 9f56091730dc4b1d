#pragma once

// A private PostgreSQL cluster for tests: initdb + pg_ctl in a temp dir, on a
// free 127.0.0.1 port, fsync off, trust authentication, removed with the
// object. As root (the tests run as root here) every server command runs as
// the `postgres` user (PostgreSQL refuses root) and the dir is chowned to it.
// One cluster per test binary (PgClusterEnvironment); a fresh database per
// test (CreateDatabase, ~100 ms from template0) keeps tests independent.
//
// Binaries: $VANTAGE_PG_BIN, else the newest /usr/lib/postgresql/*/bin.
// Missing binaries are an error, never a skip (scripts/install-deps
// installs postgresql).
//
// Thread safety: none; use from the test's main thread.

#include <gtest/gtest.h>

#include <memory>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace vantage::testing {

class PgCluster {
 public:
  // initdb + start. FailedPrecondition when PostgreSQL is not installed.
  static absl::StatusOr<std::unique_ptr<PgCluster>> Create();
  ~PgCluster();  // stops the server and removes the dir
  PgCluster(const PgCluster&) = delete;
  PgCluster& operator=(const PgCluster&) = delete;

  // postgresql://postgres@127.0.0.1:PORT/<db>
  std::string Url(const std::string& db = "postgres") const;
  // A new empty database (from template0); returns its name.
  absl::StatusOr<std::string> CreateDatabase();
  // Drops a database, disconnecting its sessions.
  absl::Status DropDatabase(const std::string& name);
  // Runs one SQL statement in `db` and returns the first column of the
  // first row ("" without rows).
  absl::StatusOr<std::string> Query(const std::string& db,
                                    const std::string& sql);

  // pg_ctl stop -m fast / start (same port and data) / both.
  absl::Status Stop();
  absl::Status Start();
  absl::Status Restart();
  int port() const { return port_; }

 private:
  PgCluster() = default;
  absl::Status Run(const std::string& command) const;

  std::string bin_;
  std::string dir_;
  std::string as_postgres_;  // command prefix when running as root
  int port_ = 0;
  int next_db_ = 0;
  bool running_ = false;
};

// The binary's one cluster, started by PgClusterEnvironment (register it
// with ::testing::AddGlobalTestEnvironment). Run the binary as one ctest
// test, not one process per test case, or every case starts a cluster.
PgCluster& SharedPgCluster();

class PgClusterEnvironment : public ::testing::Environment {
 public:
  void SetUp() override;
  void TearDown() override;
};

}  // namespace vantage::testing
