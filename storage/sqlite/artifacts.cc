// ArtifactStore over SQLite. Artifacts are written by CompleteJob
// (queue.cc) in the job's completion transaction.

#include "storage/sqlite/sqlite_store_impl.h"

namespace vantage::storage::sqlite {

absl::StatusOr<Artifact> SqliteStore::GetArtifact(const std::string& job_id,
                                                  const std::string& name) {
  auto c = pool_->Acquire();
  Stmt s(
      c.db(),
      "SELECT media_type, data FROM artifacts WHERE job_id = ? AND name = ?");
  s.Bind(1, job_id).Bind(2, name);
  ASSIGN_OR_RETURN(const bool row, s.Step());
  if (!row) {
    return absl::NotFoundError(
        StrCat("job '", job_id, "' has no artifact '", name, "'"));
  }
  return Artifact{name, s.Text(0), s.Blob(1)};
}

absl::StatusOr<std::vector<ArtifactInfo>> SqliteStore::ListArtifacts(
    const std::string& job_id) {
  auto c = pool_->Acquire();
  // One snapshot for both statements: a job deleted in between must not
  // look like a job without artifacts.
  RETURN_IF_ERROR(Exec(c.db(), "BEGIN"));
  struct EndRead {
    sqlite3* db;
    ~EndRead() { Exec(db, "COMMIT").IgnoreError(); }
  } end{c.db()};
  Stmt job(c.db(), "SELECT 1 FROM jobs WHERE id = ?");
  job.Bind(1, job_id);
  ASSIGN_OR_RETURN(const bool known, job.Step());
  if (!known) return absl::NotFoundError(StrCat("no job '", job_id, "'"));
  // length() of a BLOB is its size in bytes without reading it.
  Stmt s(c.db(),
         "SELECT name, media_type, length(data) FROM artifacts "
         "WHERE job_id = ? ORDER BY name");
  s.Bind(1, job_id);
  std::vector<ArtifactInfo> out;
  while (true) {
    ASSIGN_OR_RETURN(const bool row, s.Step());
    if (!row) break;
    out.push_back({s.Text(0), s.Text(1), s.Int(2)});
  }
  return out;
}

}  // namespace vantage::storage::sqlite
