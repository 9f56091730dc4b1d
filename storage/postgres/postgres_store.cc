// Opening the PostgreSQL store: connecting with a bounded retry, migrating
// under an advisory lock, the pool and the change feed (docs/storage.md).

#include "storage/postgres/postgres_store.h"

#include <algorithm>
#include <chrono>
#include <thread>

#include "storage/postgres/change_feed.h"
#include "storage/postgres/pg_store_impl.h"

namespace vantage::storage {

namespace postgres {

PostgresStore::PostgresStore(std::unique_ptr<ConnectionPool> pool,
                             PostgresOptions options)
    : pool_(std::move(pool)), options_(options) {
  if (options_.change_feed) {
    feed_ = std::make_unique<PgChangeFeed>(pool_->url(),
                                           options_.reconnect_timeout_ms);
  }
}

PostgresStore::~PostgresStore() = default;

ChangeFeed* PostgresStore::change_feed() { return feed_.get(); }

}  // namespace postgres

std::string MaskPassword(const std::string& url) {
  std::string out = url;
  // scheme://user:password@host...: the userinfo ends at the last '@'
  // before the path.
  const size_t scheme = out.find("://");
  if (scheme != std::string::npos) {
    const size_t start = scheme + 3;
    const size_t path = out.find_first_of("/?", start);
    const size_t at =
        out.rfind('@', path == std::string::npos ? out.size() : path);
    if (at != std::string::npos && at >= start) {
      const size_t colon = out.find(':', start);
      if (colon != std::string::npos && colon < at) {
        out.replace(colon + 1, at - colon - 1, "***");
      }
    }
  }
  // password=... as a URL parameter or in a key=value string.
  for (size_t pos = out.find("password="); pos != std::string::npos;
       pos = out.find("password=", pos + 1)) {
    const size_t value = pos + 9;
    const size_t end = out.find_first_of("& ", value);
    out.replace(value, (end == std::string::npos ? out.size() : end) - value,
                "***");
  }
  return out;
}

int PostgresSchemaVersion() { return postgres::SchemaVersion(); }

absl::StatusOr<PostgresOpened> OpenPostgresDatabase(
    const std::string& url, const PostgresOptions& options) {
  if (options.connections < 1) {
    return absl::InvalidArgumentError("connections must be >= 1");
  }
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::milliseconds(options.connect_timeout_ms);
  auto delay = std::chrono::milliseconds(100);
  absl::StatusOr<std::unique_ptr<pqxx::connection>> first;
  while (true) {
    first = postgres::Connect(url, options.idle_in_transaction_timeout_ms);
    if (first.ok()) break;
    const auto now = std::chrono::steady_clock::now();
    if (now >= deadline) {
      return absl::UnavailableError(
          StrCat(first.status().message(), " (gave up after ",
                 options.connect_timeout_ms / 1000.0, " s)"));
    }
    std::this_thread::sleep_for(
        std::min<std::chrono::steady_clock::duration>(delay, deadline - now));
    delay = std::min(delay * 2, std::chrono::milliseconds(2000));
  }
  PostgresOpened out;
  try {
    RETURN_IF_ERROR(postgres::Migrate(**first, &out.created_schema));
  } catch (const std::exception& e) {
    bool broken = false;
    const absl::Status s = postgres::StatusFromException(e, &broken);
    return absl::Status(
        s.code(), StrCat("migrating ", MaskPassword(url), ": ", s.message()));
  }
  std::vector<std::unique_ptr<pqxx::connection>> conns;
  conns.push_back(*std::move(first));
  for (int i = 1; i < options.connections; ++i) {
    ASSIGN_OR_RETURN(
        auto c, postgres::Connect(url, options.idle_in_transaction_timeout_ms));
    conns.push_back(std::move(c));
  }
  out.store = std::make_unique<postgres::PostgresStore>(
      std::make_unique<postgres::ConnectionPool>(
          url, std::move(conns), options.reconnect_timeout_ms,
          options.idle_in_transaction_timeout_ms),
      options);
  return out;
}

absl::StatusOr<std::unique_ptr<Store>> OpenPostgresStore(
    const std::string& url, const PostgresOptions& options) {
  ASSIGN_OR_RETURN(PostgresOpened opened, OpenPostgresDatabase(url, options));
  return std::move(opened.store);
}

}  // namespace vantage::storage
