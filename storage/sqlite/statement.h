#pragma once

// Thin RAII wrappers over the SQLite C API used by every part of the SQLite
// store: a prepared statement, write/read transactions and the mapping of
// SQLite result codes to absl::Status. Internal to storage/sqlite.
//
// Thread safety: like the connection they run on, one thread at a time.

#include <sqlite3.h>

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace vantage::storage::sqlite {

// Maps an SQLite result code to a status: BUSY/LOCKED -> Unavailable,
// CONSTRAINT -> AlreadyExists, CORRUPT/NOTADB -> DataLoss, FULL ->
// ResourceExhausted, TOOBIG -> InvalidArgument, READONLY -> FailedPrecondition,
// else Internal. The message uses sqlite3_errmsg(db) when db is non-null.
absl::Status SqlError(sqlite3* db, int rc, std::string_view what);

// Runs one or more statements without results.
absl::Status Exec(sqlite3* db, const std::string& sql);

// A prepared statement; binds are 1-based, columns 0-based. Errors from
// prepare and bind are kept and reported by the next Step()/Run(), so a
// bind chain needs no checks in between.
class Stmt {
 public:
  Stmt(sqlite3* db, std::string_view sql);
  Stmt(const Stmt&) = delete;
  Stmt& operator=(const Stmt&) = delete;

  Stmt& Bind(int i, int64_t v);
  // Sizes go through the 64-bit bind functions: a value larger than the
  // SQLite limit fails with TOOBIG instead of being truncated.
  Stmt& Bind(int i, std::string_view v);
  Stmt& Bind(int i, const std::string& v) {
    return Bind(i, std::string_view(v));
  }
  Stmt& Bind(int i, const char* v) { return Bind(i, std::string_view(v)); }
  Stmt& BindBlob(int i, std::string_view v);
  Stmt& BindNull(int i);
  // Binds NULL for an empty string (optional unique keys).
  Stmt& BindOrNull(int i, const std::string& v) {
    return v.empty() ? BindNull(i) : Bind(i, v);
  }

  // True when a row is ready.
  absl::StatusOr<bool> Step();
  // Steps to completion, discarding rows.
  absl::Status Run();

  int64_t Int(int c) const { return sqlite3_column_int64(stmt_.get(), c); }
  std::string Text(int c) const;
  std::string Blob(int c) const;
  bool IsNull(int c) const {
    return sqlite3_column_type(stmt_.get(), c) == SQLITE_NULL;
  }

 private:
  struct Finalizer {
    void operator()(sqlite3_stmt* s) const { sqlite3_finalize(s); }
  };
  bool ok() const { return rc_ == SQLITE_OK; }
  sqlite3* db_;
  std::unique_ptr<sqlite3_stmt, Finalizer> stmt_;
  int rc_ = SQLITE_OK;
};

// BEGIN IMMEDIATE ... COMMIT; rolls back unless committed. IMMEDIATE takes
// the write lock up front, so two writers never deadlock upgrading a read
// lock (busy_timeout then queues them).
class WriteTxn {
 public:
  explicit WriteTxn(sqlite3* db);
  ~WriteTxn();
  WriteTxn(const WriteTxn&) = delete;
  WriteTxn& operator=(const WriteTxn&) = delete;
  const absl::Status& status() const { return status_; }
  absl::Status Commit();

 private:
  sqlite3* db_;
  absl::Status status_;
  bool done_ = false;
};

// The first row's first column of `sql` as an integer / text.
absl::StatusOr<int64_t> QueryInt(sqlite3* db, const std::string& sql);
absl::StatusOr<std::string> QueryText(sqlite3* db, const std::string& sql);

}  // namespace vantage::storage::sqlite
