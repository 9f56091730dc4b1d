// SceneStore over SQLite.

#include "storage/sqlite/sqlite_store_impl.h"

namespace vantage::storage::sqlite {

namespace {

constexpr char kSceneColumns[] =
    "id, name, kind, format, crs, size_bytes, sha256, blob_id, stats_json, "
    "created_at_ms, COALESCE(idempotency_key, '')";
constexpr int kSceneRowidColumn = 11;  // appended by ListScenes

SceneRecord SceneFromRow(const Stmt& s) {
  SceneRecord r;
  r.id = s.Text(0);
  r.name = s.Text(1);
  r.kind = static_cast<SceneKind>(s.Int(2));
  r.format = s.Text(3);
  r.crs = s.Text(4);
  r.size_bytes = s.Int(5);
  r.sha256 = s.Text(6);
  r.blob_id = s.Text(7);
  r.stats_json = s.Text(8);
  r.created_at_ms = s.Int(9);
  r.idempotency_key = s.Text(10);
  return r;
}

absl::StatusOr<std::optional<SceneRecord>> FindScene(sqlite3* db,
                                                     std::string_view where,
                                                     const std::string& arg) {
  Stmt s(db, StrCat("SELECT ", kSceneColumns, " FROM scenes WHERE ", where));
  s.Bind(1, arg);
  ASSIGN_OR_RETURN(const bool row, s.Step());
  if (!row) return std::optional<SceneRecord>();
  return std::optional<SceneRecord>(SceneFromRow(s));
}

}  // namespace

absl::Status SqliteStore::PutScene(const SceneRecord& r) {
  auto c = pool_->Acquire();
  WriteTxn txn(c.db());
  RETURN_IF_ERROR(txn.status());
  // Checked first so that the error names the holder; the unique index
  // still guards against a racing replica.
  if (!r.idempotency_key.empty()) {
    ASSIGN_OR_RETURN(const auto holder, FindScene(c.db(), "idempotency_key = ?",
                                                  r.idempotency_key));
    if (holder) {
      return absl::AlreadyExistsError(
          StrCat("idempotency key '", r.idempotency_key,
                 "' was already used for scene ", holder->id));
    }
  }
  Stmt s(c.db(), StrCat("INSERT INTO scenes (id, name, kind, format, crs, "
                        "size_bytes, sha256, blob_id, stats_json, "
                        "created_at_ms, idempotency_key) VALUES "
                        "(?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)"));
  s.Bind(1, r.id)
      .Bind(2, r.name)
      .Bind(3, static_cast<int64_t>(r.kind))
      .Bind(4, r.format)
      .Bind(5, r.crs)
      .Bind(6, r.size_bytes)
      .Bind(7, r.sha256)
      .Bind(8, r.blob_id)
      .Bind(9, r.stats_json)
      .Bind(10, r.created_at_ms)
      .BindOrNull(11, r.idempotency_key);
  if (absl::Status st = s.Run(); !st.ok()) {
    if (absl::IsAlreadyExists(st)) {
      return absl::AlreadyExistsError(
          StrCat("scene '", r.id, "' already exists (", st.message(), ")"));
    }
    return st;
  }
  return txn.Commit();
}

absl::StatusOr<SceneRecord> SqliteStore::GetScene(const std::string& id) {
  auto c = pool_->Acquire();
  ASSIGN_OR_RETURN(auto scene, FindScene(c.db(), "id = ?", id));
  if (!scene) return absl::NotFoundError(StrCat("no scene '", id, "'"));
  return *std::move(scene);
}

absl::StatusOr<std::optional<SceneRecord>>
SqliteStore::FindSceneByIdempotencyKey(const std::string& key) {
  if (key.empty()) {
    return absl::InvalidArgumentError("empty idempotency key");
  }
  auto c = pool_->Acquire();
  return FindScene(c.db(), "idempotency_key = ?", key);
}

absl::StatusOr<ScenePage> SqliteStore::ListScenes(int page_size,
                                                  const std::string& token) {
  RETURN_IF_ERROR(CheckPageSize(page_size));
  ASSIGN_OR_RETURN(const int64_t cursor, PageCursor(token));
  auto c = pool_->Acquire();
  Stmt s(c.db(), StrCat("SELECT ", kSceneColumns,
                        ", rowid FROM scenes WHERE rowid < ? "
                        "ORDER BY rowid DESC LIMIT ?"));
  s.Bind(1, cursor).Bind(2, static_cast<int64_t>(page_size) + 1);
  ScenePage page;
  RETURN_IF_ERROR(ReadPage(s, page_size, kSceneRowidColumn, SceneFromRow,
                           &page.scenes, &page.next_page_token));
  return page;
}

absl::StatusOr<SceneRecord> SqliteStore::DeleteScene(const std::string& id) {
  auto c = pool_->Acquire();
  WriteTxn txn(c.db());
  RETURN_IF_ERROR(txn.status());
  ASSIGN_OR_RETURN(auto scene, FindScene(c.db(), "id = ?", id));
  if (!scene) return absl::NotFoundError(StrCat("no scene '", id, "'"));
  Stmt active(c.db(),
              "SELECT j.id FROM job_scenes s JOIN jobs j ON j.id = s.job_id "
              "WHERE s.scene_id = ? AND j.state IN (1, 2) LIMIT 1");
  active.Bind(1, id);
  ASSIGN_OR_RETURN(const bool busy, active.Step());
  if (busy) {
    return absl::FailedPreconditionError(StrCat(
        "scene '", id, "' is used by active job '", active.Text(0), "'"));
  }
  Stmt del(c.db(), "DELETE FROM scenes WHERE id = ?");
  del.Bind(1, id);
  RETURN_IF_ERROR(del.Run());
  RETURN_IF_ERROR(txn.Commit());
  return *std::move(scene);
}

absl::StatusOr<std::vector<std::string>> SqliteStore::ListSceneBlobIds() {
  auto c = pool_->Acquire();
  Stmt s(c.db(), "SELECT blob_id FROM scenes");
  std::vector<std::string> out;
  while (true) {
    ASSIGN_OR_RETURN(const bool row, s.Step());
    if (!row) break;
    out.push_back(s.Text(0));
  }
  return out;
}

}  // namespace vantage::storage::sqlite
