#pragma once

// A fixed pool of SQLite connections to one database file. Connections are
// owned by the pool (unique_ptr with sqlite3_close_v2) and lent out one
// scope at a time: SQLite connections opened with SQLITE_OPEN_NOMUTEX must
// not be used by two threads at once, and several connections let readers
// run concurrently under WAL. Internal to storage/sqlite.
//
// Thread safety: Acquire may be called from any thread; it blocks while all
// connections are lent out.

#include <sqlite3.h>

#include <condition_variable>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "absl/status/statusor.h"

namespace vantage::storage::sqlite {

struct DbCloser {
  void operator()(sqlite3* db) const { sqlite3_close_v2(db); }
};
using DbHandle = std::unique_ptr<sqlite3, DbCloser>;

// Opens one connection with extended result codes and busy_timeout. Without
// `create` a missing file is an error instead of a new database.
absl::StatusOr<DbHandle> OpenConnection(const std::string& path, bool create,
                                        int busy_timeout_ms);

class ConnectionPool {
 public:
  explicit ConnectionPool(std::vector<DbHandle> connections);
  ConnectionPool(const ConnectionPool&) = delete;
  ConnectionPool& operator=(const ConnectionPool&) = delete;

  // A connection checked out for the lifetime of this object.
  class Lease {
   public:
    ~Lease();
    Lease(const Lease&) = delete;
    Lease& operator=(const Lease&) = delete;
    sqlite3* db() const { return db_; }

   private:
    friend class ConnectionPool;
    Lease(ConnectionPool* pool, sqlite3* db) : pool_(pool), db_(db) {}
    ConnectionPool* pool_;
    sqlite3* db_;
  };

  Lease Acquire();

 private:
  std::mutex mu_;
  std::condition_variable cv_;
  std::vector<DbHandle> all_;   // owns
  std::vector<sqlite3*> idle_;  // borrowed from all_
};

}  // namespace vantage::storage::sqlite
