#include "storage/sqlite/statement.h"

#include <climits>

#include "core/common/status_macros.h"
#include "core/common/strings.h"

namespace vantage::storage::sqlite {

absl::Status SqlError(sqlite3* db, int rc, std::string_view what) {
  const std::string msg =
      StrCat(what, ": ", db ? sqlite3_errmsg(db) : sqlite3_errstr(rc));
  switch (rc & 0xff) {
    case SQLITE_BUSY:
    case SQLITE_LOCKED:
      return absl::UnavailableError(msg);
    case SQLITE_CONSTRAINT:
      return absl::AlreadyExistsError(msg);
    case SQLITE_CORRUPT:
    case SQLITE_NOTADB:
      return absl::DataLossError(msg);
    case SQLITE_FULL:
      return absl::ResourceExhaustedError(msg);
    case SQLITE_TOOBIG:
      return absl::InvalidArgumentError(msg);
    case SQLITE_READONLY:
      return absl::FailedPreconditionError(msg);
    default:
      return absl::InternalError(msg);
  }
}

absl::Status Exec(sqlite3* db, const std::string& sql) {
  char* err = nullptr;
  const int rc = sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &err);
  if (rc != SQLITE_OK) {
    std::string msg = err ? err : sqlite3_errstr(rc);
    sqlite3_free(err);
    return SqlError(nullptr, rc, msg);
  }
  return absl::OkStatus();
}

Stmt::Stmt(sqlite3* db, std::string_view sql) : db_(db) {
  // sqlite3_prepare_v2 takes the length as int; our SQL is a few hundred
  // bytes, but refuse rather than truncate.
  if (sql.size() > static_cast<size_t>(INT_MAX)) {
    rc_ = SQLITE_TOOBIG;
    return;
  }
  sqlite3_stmt* raw = nullptr;
  rc_ = sqlite3_prepare_v2(db, sql.data(), static_cast<int>(sql.size()), &raw,
                           nullptr);
  stmt_.reset(raw);
}

Stmt& Stmt::Bind(int i, int64_t v) {
  if (ok()) rc_ = sqlite3_bind_int64(stmt_.get(), i, v);
  return *this;
}

Stmt& Stmt::Bind(int i, std::string_view v) {
  if (ok()) {
    rc_ = sqlite3_bind_text64(stmt_.get(), i, v.data(), v.size(),
                              SQLITE_TRANSIENT, SQLITE_UTF8);
  }
  return *this;
}

Stmt& Stmt::BindBlob(int i, std::string_view v) {
  if (ok()) {
    rc_ = sqlite3_bind_blob64(stmt_.get(), i, v.data(), v.size(),
                              SQLITE_TRANSIENT);
  }
  return *this;
}

Stmt& Stmt::BindNull(int i) {
  if (ok()) rc_ = sqlite3_bind_null(stmt_.get(), i);
  return *this;
}

absl::StatusOr<bool> Stmt::Step() {
  if (!ok()) return SqlError(db_, rc_, "prepare/bind");
  const int rc = sqlite3_step(stmt_.get());
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  return SqlError(db_, rc, "step");
}

absl::Status Stmt::Run() {
  while (true) {
    ASSIGN_OR_RETURN(const bool row, Step());
    if (!row) return absl::OkStatus();
  }
}

std::string Stmt::Text(int c) const {
  const auto* p =
      reinterpret_cast<const char*>(sqlite3_column_text(stmt_.get(), c));
  return p ? std::string(
                 p, static_cast<size_t>(sqlite3_column_bytes(stmt_.get(), c)))
           : std::string();
}

std::string Stmt::Blob(int c) const {
  const auto* p = static_cast<const char*>(sqlite3_column_blob(stmt_.get(), c));
  return p ? std::string(
                 p, static_cast<size_t>(sqlite3_column_bytes(stmt_.get(), c)))
           : std::string();
}

WriteTxn::WriteTxn(sqlite3* db) : db_(db) {
  status_ = Exec(db, "BEGIN IMMEDIATE");
}

WriteTxn::~WriteTxn() {
  if (status_.ok() && !done_) Exec(db_, "ROLLBACK").IgnoreError();
}

absl::Status WriteTxn::Commit() {
  done_ = true;
  return Exec(db_, "COMMIT");
}

absl::StatusOr<int64_t> QueryInt(sqlite3* db, const std::string& sql) {
  Stmt s(db, sql);
  ASSIGN_OR_RETURN(const bool row, s.Step());
  if (!row) return absl::InternalError(StrCat(sql, " returned nothing"));
  return s.Int(0);
}

absl::StatusOr<std::string> QueryText(sqlite3* db, const std::string& sql) {
  Stmt s(db, sql);
  ASSIGN_OR_RETURN(const bool row, s.Step());
  if (!row) return absl::InternalError(StrCat(sql, " returned nothing"));
  return s.Text(0);
}

}  // namespace vantage::storage::sqlite
