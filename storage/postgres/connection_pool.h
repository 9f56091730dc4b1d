#pragma once

// A fixed pool of libpqxx connections to one database, with reconnects.
// Internal to storage/postgres (libpqxx stays out of every other header).
//
// A connection found broken (server restart, pg_terminate_backend, network)
// is dropped and reopened with backoff (50 ms doubling to 1 s, for at most
// reconnect_timeout_ms). A call whose statement failed on a broken
// connection is run again once, on a fresh connection, only when the caller
// says it is idempotent (reads, Heartbeat, the reaper, a submit with an
// idempotency key); anything else (a submit without a key, a lease, a
// completion, an append) fails UNAVAILABLE: it may or may not have
// committed, and running it twice could create a second job or event.
//
// Thread safety: Run may be called from any thread; it blocks while all
// connections are lent out.

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <functional>
#include <memory>
#include <mutex>
#include <pqxx/pqxx>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace vantage::storage::postgres {

enum class Retry { kNever, kOnceIfBroken };

// What a libpqxx exception means for the caller (unique violation:
// AlreadyExists; lost connection or unknown commit outcome: Unavailable;
// deadlock or serialization failure: Aborted; ...). `broken` is set when the
// connection must be dropped.
absl::Status StatusFromException(const std::exception& e, bool* broken);

// Opens one connection; Unavailable (password masked) on failure. A
// session left idle inside a transaction for idle_in_transaction_timeout_ms
// (0: no limit) is ended by PostgreSQL (PostgresOptions).
absl::StatusOr<std::unique_ptr<pqxx::connection>> Connect(
    const std::string& url, int64_t idle_in_transaction_timeout_ms);

class ConnectionPool {
 public:
  // `connections` were opened with Connect(url, idle_ms); reconnects use
  // the same.
  ConnectionPool(std::string url,
                 std::vector<std::unique_ptr<pqxx::connection>> connections,
                 int64_t reconnect_timeout_ms, int64_t idle_ms);
  ConnectionPool(const ConnectionPool&) = delete;
  ConnectionPool& operator=(const ConnectionPool&) = delete;

  // Runs fn on a pooled connection; exceptions become a Status.
  absl::Status Run(Retry retry,
                   const std::function<absl::Status(pqxx::connection&)>& fn);

  template <typename T>
  absl::StatusOr<T> Call(
      Retry retry,
      const std::function<absl::StatusOr<T>(pqxx::connection&)>& fn) {
    absl::StatusOr<T> out = absl::UnknownError("not run");
    absl::Status s = Run(retry, [&](pqxx::connection& c) {
      out = fn(c);
      return out.status();
    });
    if (!s.ok()) return s;
    return out;
  }

  // Backend process ids of the pool's open connections (tests terminate
  // them to simulate a lost connection).
  std::vector<int> BackendPids();

  const std::string& url() const { return url_; }

 private:
  // Takes a slot (index) from idle_, waiting while none is free.
  int Take();
  void Give(int slot);
  // Reopens slot's connection with backoff; Unavailable after the timeout.
  absl::Status Reconnect(int slot);

  const std::string url_;
  const int64_t reconnect_timeout_ms_;
  const int64_t idle_ms_;
  std::mutex mu_;
  std::condition_variable cv_;
  std::vector<std::unique_ptr<pqxx::connection>> conns_;  // null: broken
  std::vector<int> idle_;
};

}  // namespace vantage::storage::postgres
