#include "storage/sqlite/connection_pool.h"

#include "core/common/strings.h"
#include "storage/sqlite/statement.h"

namespace vantage::storage::sqlite {

absl::StatusOr<DbHandle> OpenConnection(const std::string& path, bool create,
                                        int busy_timeout_ms) {
  sqlite3* raw = nullptr;
  const int flags = SQLITE_OPEN_READWRITE | SQLITE_OPEN_NOMUTEX |
                    (create ? SQLITE_OPEN_CREATE : 0);
  const int rc = sqlite3_open_v2(path.c_str(), &raw, flags, nullptr);
  DbHandle db(raw);  // sqlite3_open_v2 may allocate a handle even on failure
  if (rc != SQLITE_OK) {
    return SqlError(db.get(), rc, StrCat("cannot open database ", path));
  }
  sqlite3_busy_timeout(db.get(), busy_timeout_ms);
  sqlite3_extended_result_codes(db.get(), 1);
  return db;
}

ConnectionPool::ConnectionPool(std::vector<DbHandle> connections)
    : all_(std::move(connections)) {
  for (const DbHandle& db : all_) idle_.push_back(db.get());
}

ConnectionPool::Lease ConnectionPool::Acquire() {
  std::unique_lock<std::mutex> lock(mu_);
  cv_.wait(lock, [this] { return !idle_.empty(); });
  sqlite3* db = idle_.back();
  idle_.pop_back();
  return Lease(this, db);
}

ConnectionPool::Lease::~Lease() {
  {
    std::lock_guard<std::mutex> lock(pool_->mu_);
    pool_->idle_.push_back(db_);
  }
  pool_->cv_.notify_one();
}

}  // namespace vantage::storage::sqlite
