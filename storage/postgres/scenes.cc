// SceneStore over PostgreSQL.

#include "storage/postgres/pg_store_impl.h"

namespace vantage::storage::postgres {

namespace {

constexpr char kSceneColumns[] =
    "id, name, kind, format, crs, size_bytes, sha256, blob_id, stats_json, "
    "created_at_ms, idempotency_key, rowid";
constexpr int kSceneRowidColumn = 11;

SceneRecord SceneFromRow(const pqxx::row& r) {
  SceneRecord s;
  s.id = Str(r[0]);
  s.name = Str(r[1]);
  s.kind = static_cast<SceneKind>(Int(r[2]));
  s.format = Str(r[3]);
  s.crs = Str(r[4]);
  s.size_bytes = Int(r[5]);
  s.sha256 = Str(r[6]);
  s.blob_id = Str(r[7]);
  s.stats_json = Str(r[8]);
  s.created_at_ms = Int(r[9]);
  s.idempotency_key = Str(r[10]);
  return s;
}

absl::StatusOr<std::optional<SceneRecord>> FindScene(
    pqxx::transaction_base& t, std::string_view where, const std::string& arg,
    std::string_view lock = "") {
  const pqxx::result r = t.exec_params(
      StrCat("SELECT ", kSceneColumns, " FROM scenes WHERE ", where, lock),
      Bytes(arg));
  if (r.empty()) return std::optional<SceneRecord>();
  return std::optional<SceneRecord>(SceneFromRow(r[0]));
}

}  // namespace

absl::Status PostgresStore::PutScene(const SceneRecord& r) {
  return pool_->Run(Retry::kNever, [&](pqxx::connection& c) -> absl::Status {
    pqxx::work t(c);
    // Checked first so that the error names the holder; the unique index
    // still guards against a racing replica.
    if (!r.idempotency_key.empty()) {
      ASSIGN_OR_RETURN(const auto holder,
                       FindScene(t, "idempotency_key = $1", r.idempotency_key));
      if (holder) {
        return absl::AlreadyExistsError(
            StrCat("idempotency key '", r.idempotency_key,
                   "' was already used for scene ", holder->id));
      }
    }
    try {
      t.exec_params(
          "INSERT INTO scenes (id, name, kind, format, crs, size_bytes, "
          "sha256, blob_id, stats_json, created_at_ms, idempotency_key) "
          "VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10, "
          "NULLIF($11, ''::bytea))",
          Bytes(r.id), Bytes(r.name), static_cast<int64_t>(r.kind),
          Bytes(r.format), Bytes(r.crs), r.size_bytes, Bytes(r.sha256),
          Bytes(r.blob_id), Bytes(r.stats_json), r.created_at_ms,
          Bytes(r.idempotency_key));
    } catch (const pqxx::unique_violation& e) {
      return absl::AlreadyExistsError(
          StrCat("scene '", r.id, "' already exists (", e.what(), ")"));
    }
    t.commit();
    return absl::OkStatus();
  });
}

absl::StatusOr<SceneRecord> PostgresStore::GetScene(const std::string& id) {
  return pool_->Call<SceneRecord>(
      Retry::kOnceIfBroken,
      [&](pqxx::connection& c) -> absl::StatusOr<SceneRecord> {
        // One statement, one snapshot: no transaction needed.
        pqxx::nontransaction t(c);
        ASSIGN_OR_RETURN(auto scene, FindScene(t, "id = $1", id));
        if (!scene) return absl::NotFoundError(StrCat("no scene '", id, "'"));
        return *std::move(scene);
      });
}

absl::StatusOr<std::optional<SceneRecord>>
PostgresStore::FindSceneByIdempotencyKey(const std::string& key) {
  if (key.empty()) {
    return absl::InvalidArgumentError("empty idempotency key");
  }
  using Out = std::optional<SceneRecord>;
  return pool_->Call<Out>(Retry::kOnceIfBroken,
                          [&](pqxx::connection& c) -> absl::StatusOr<Out> {
                            pqxx::nontransaction t(c);  // one statement
                            return FindScene(t, "idempotency_key = $1", key);
                          });
}

absl::StatusOr<ScenePage> PostgresStore::ListScenes(int page_size,
                                                    const std::string& token) {
  RETURN_IF_ERROR(CheckPageSize(page_size));
  ASSIGN_OR_RETURN(const int64_t cursor, PageCursor(token));
  return pool_->Call<ScenePage>(
      Retry::kOnceIfBroken,
      [&](pqxx::connection& c) -> absl::StatusOr<ScenePage> {
        pqxx::nontransaction t(c);  // one statement
        const pqxx::result r = t.exec_params(
            StrCat("SELECT ", kSceneColumns,
                   " FROM scenes WHERE rowid < $1 ORDER BY rowid DESC "
                   "LIMIT $2"),
            cursor, page_size + 1);
        ScenePage page;
        for (const pqxx::row& row : r) {
          if (static_cast<int>(page.scenes.size()) == page_size) {
            page.next_page_token =
                StrCat(Int(r[page_size - 1][kSceneRowidColumn]));
            break;
          }
          page.scenes.push_back(SceneFromRow(row));
        }
        return page;
      });
}

absl::StatusOr<SceneRecord> PostgresStore::DeleteScene(const std::string& id) {
  return pool_->Call<SceneRecord>(
      Retry::kNever, [&](pqxx::connection& c) -> absl::StatusOr<SceneRecord> {
        pqxx::work t(c);
        // FOR UPDATE: a submit naming the scene (FOR SHARE, jobs.cc) commits
        // first and its job is seen below, or waits and finds no scene.
        ASSIGN_OR_RETURN(auto scene,
                         FindScene(t, "id = $1", id, " FOR UPDATE"));
        if (!scene) return absl::NotFoundError(StrCat("no scene '", id, "'"));
        const pqxx::result active = t.exec_params(
            "SELECT j.id FROM job_scenes s JOIN jobs j ON j.id = s.job_id "
            "WHERE s.scene_id = $1 AND j.state IN (1, 2) LIMIT 1",
            Bytes(id));
        if (!active.empty()) {
          return absl::FailedPreconditionError(
              StrCat("scene '", id, "' is used by active job '",
                     Str(active[0][0]), "'"));
        }
        t.exec_params("DELETE FROM scenes WHERE id = $1", Bytes(id));
        t.commit();
        return *std::move(scene);
      });
}

absl::StatusOr<std::vector<std::string>> PostgresStore::ListSceneBlobIds() {
  using Out = std::vector<std::string>;
  return pool_->Call<Out>(
      Retry::kOnceIfBroken, [&](pqxx::connection& c) -> absl::StatusOr<Out> {
        pqxx::nontransaction t(c);  // one statement
        Out out;
        for (const pqxx::row& row : t.exec("SELECT blob_id FROM scenes")) {
          out.push_back(Str(row[0]));
        }
        return out;
      });
}

}  // namespace vantage::storage::postgres
