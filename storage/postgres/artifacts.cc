// ArtifactStore over PostgreSQL (bytea). Artifacts are written by
// CompleteJob (queue.cc) in the job's completion transaction.

#include "storage/postgres/pg_store_impl.h"

namespace vantage::storage::postgres {

absl::StatusOr<Artifact> PostgresStore::GetArtifact(const std::string& job_id,
                                                    const std::string& name) {
  return pool_->Call<Artifact>(
      Retry::kOnceIfBroken,
      [&](pqxx::connection& c) -> absl::StatusOr<Artifact> {
        pqxx::nontransaction t(c);  // one statement
        const pqxx::result r = t.exec_params(
            "SELECT media_type, data FROM artifacts WHERE job_id = $1 AND "
            "name = $2",
            Bytes(job_id), Bytes(name));
        if (r.empty()) {
          return absl::NotFoundError(
              StrCat("job '", job_id, "' has no artifact '", name, "'"));
        }
        return Artifact{name, Str(r[0][0]), Str(r[0][1])};
      });
}

absl::StatusOr<std::vector<ArtifactInfo>> PostgresStore::ListArtifacts(
    const std::string& job_id) {
  using Out = std::vector<ArtifactInfo>;
  return pool_->Call<Out>(
      Retry::kOnceIfBroken, [&](pqxx::connection& c) -> absl::StatusOr<Out> {
        // One statement (one snapshot, one round trip): a job deleted
        // meanwhile must not look like a job without artifacts, so the job
        // row comes with them (a NULL name: a job without artifacts). bytea
        // sorts bytewise, as SQLite's BINARY collation; length() of a bytea
        // is its size in bytes.
        pqxx::nontransaction t(c);
        const pqxx::result r = t.exec_params(
            "SELECT a.name, a.media_type, length(a.data) FROM jobs j "
            "LEFT JOIN artifacts a ON a.job_id = j.id WHERE j.id = $1 "
            "ORDER BY a.name",
            Bytes(job_id));
        if (r.empty()) {
          return absl::NotFoundError(StrCat("no job '", job_id, "'"));
        }
        Out out;
        for (const pqxx::row& row : r) {
          if (row[0].is_null()) continue;
          out.push_back({Str(row[0]), Str(row[1]), Int(row[2])});
        }
        return out;
      });
}

}  // namespace vantage::storage::postgres
