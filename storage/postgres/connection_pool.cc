#include "storage/postgres/connection_pool.h"

#include <algorithm>
#include <thread>

#include "core/common/strings.h"
#include "storage/postgres/postgres_store.h"

namespace vantage::storage::postgres {

absl::Status StatusFromException(const std::exception& e, bool* broken) {
  *broken = false;
  if (dynamic_cast<const pqxx::in_doubt_error*>(&e) != nullptr) {
    *broken = true;
    return absl::UnavailableError(
        StrCat("the database connection broke during COMMIT; the outcome is "
               "unknown: ",
               e.what()));
  }
  if (dynamic_cast<const pqxx::broken_connection*>(&e) != nullptr) {
    *broken = true;
    return absl::UnavailableError(
        StrCat("lost the database connection: ", e.what()));
  }
  if (const auto* sql = dynamic_cast<const pqxx::sql_error*>(&e)) {
    const std::string& state = sql->sqlstate();
    // SQLSTATE classes: PostgreSQL manual, appendix A.
    if (state == "23505") return absl::AlreadyExistsError(e.what());
    if (state == "40001" || state == "40P01") {
      return absl::AbortedError(e.what());
    }
    if (state.rfind("08", 0) == 0 || state.rfind("57P", 0) == 0) {
      *broken = true;
      return absl::UnavailableError(
          StrCat("lost the database connection: ", e.what()));
    }
    if (state == "54000") return absl::ResourceExhaustedError(e.what());
    if (state.rfind("22", 0) == 0) return absl::InvalidArgumentError(e.what());
    if (state.rfind("53", 0) == 0) return absl::UnavailableError(e.what());
    return absl::InternalError(StrCat("SQLSTATE ", state, ": ", e.what()));
  }
  return absl::InternalError(e.what());
}

absl::StatusOr<std::unique_ptr<pqxx::connection>> Connect(
    const std::string& url, int64_t idle_in_transaction_timeout_ms) {
  try {
    auto c = std::make_unique<pqxx::connection>(url);
    // A replica frozen (SIGSTOP, a long GC-like stall) inside one of our
    // transactions would hold its row locks for ever, and the other
    // replicas' reaper, which skips locked rows, would never re-queue its
    // job: PostgreSQL ends such a session after this idle time (the test:
    // postgres_store_test, FrozenTransaction*). Our transactions issue
    // their statements back to back (milliseconds), so only a stalled
    // client reaches it; its later writes then fail and are refused by the
    // lease token anyway.
    if (idle_in_transaction_timeout_ms > 0) {
      pqxx::nontransaction(*c).exec0(
          StrCat("SET idle_in_transaction_session_timeout = ",
                 idle_in_transaction_timeout_ms));
    }
    return c;
  } catch (const std::exception& e) {
    return absl::UnavailableError(
        StrCat("cannot connect to ", MaskPassword(url), ": ", e.what()));
  }
}

ConnectionPool::ConnectionPool(
    std::string url, std::vector<std::unique_ptr<pqxx::connection>> connections,
    int64_t reconnect_timeout_ms, int64_t idle_ms)
    : url_(std::move(url)),
      reconnect_timeout_ms_(reconnect_timeout_ms),
      idle_ms_(idle_ms),
      conns_(std::move(connections)) {
  for (size_t i = 0; i < conns_.size(); ++i) {
    idle_.push_back(static_cast<int>(i));
  }
}

int ConnectionPool::Take() {
  std::unique_lock<std::mutex> lock(mu_);
  cv_.wait(lock, [this] { return !idle_.empty(); });
  const int slot = idle_.back();
  idle_.pop_back();
  return slot;
}

void ConnectionPool::Give(int slot) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    idle_.push_back(slot);
  }
  cv_.notify_one();
}

absl::Status ConnectionPool::Reconnect(int slot) {
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::milliseconds(reconnect_timeout_ms_);
  auto delay = std::chrono::milliseconds(50);
  while (true) {
    auto c = Connect(url_, idle_ms_);
    if (c.ok()) {
      conns_[slot] = *std::move(c);
      return absl::OkStatus();
    }
    if (std::chrono::steady_clock::now() + delay > deadline) return c.status();
    std::this_thread::sleep_for(delay);
    delay = std::min(delay * 2, std::chrono::milliseconds(1000));
  }
}

absl::Status ConnectionPool::Run(
    Retry retry, const std::function<absl::Status(pqxx::connection&)>& fn) {
  const int slot = Take();
  absl::Status status;
  for (int attempt = 0; attempt < 2; ++attempt) {
    // conns_[slot] is only touched by the thread holding the slot.
    if (conns_[slot] == nullptr || !conns_[slot]->is_open()) {
      conns_[slot].reset();
      status = Reconnect(slot);
      if (!status.ok()) break;
    }
    bool broken = false;
    try {
      status = fn(*conns_[slot]);
    } catch (const std::exception& e) {
      status = StatusFromException(e, &broken);
    }
    if (!status.ok() && !conns_[slot]->is_open()) broken = true;
    if (!broken) break;
    conns_[slot].reset();
    if (retry != Retry::kOnceIfBroken) break;
  }
  Give(slot);
  return status;
}

std::vector<int> ConnectionPool::BackendPids() {
  std::lock_guard<std::mutex> lock(mu_);
  std::vector<int> pids;
  for (const auto& c : conns_) {
    if (c != nullptr && c->is_open()) pids.push_back(c->backendpid());
  }
  return pids;
}

}  // namespace vantage::storage::postgres
