#include "storage/postgres/change_feed.h"

#include <chrono>
#include <memory>
#include <pqxx/pqxx>

#include "storage/postgres/pg_store_impl.h"

namespace vantage::storage::postgres {

namespace {

class Receiver final : public pqxx::notification_receiver {
 public:
  Receiver(pqxx::connection_base& c, const std::string& channel,
           StoreChange::Kind kind, PgChangeFeed* feed)
      : pqxx::notification_receiver(c, channel), kind_(kind), feed_(feed) {}
  void operator()(const std::string& payload, int /*backend_pid*/) override {
    feed_->Deliver(StoreChange{kind_, payload});
  }

 private:
  StoreChange::Kind kind_;
  PgChangeFeed* feed_;
};

// How often the listener looks at stop_ while it waits for notifications.
constexpr long kWaitUs = 100000;

}  // namespace

PgChangeFeed::PgChangeFeed(std::string url, int64_t ready_timeout_ms)
    : url_(std::move(url)) {
  thread_ = std::thread([this] { Loop(); });
  std::unique_lock<std::mutex> lock(state_mu_);
  state_cv_.wait_for(lock, std::chrono::milliseconds(ready_timeout_ms),
                     [this] { return listening_; });
}

PgChangeFeed::~PgChangeFeed() {
  {
    std::lock_guard<std::mutex> lock(state_mu_);
    stop_ = true;
  }
  state_cv_.notify_all();
  thread_.join();
}

uint64_t PgChangeFeed::Subscribe(Callback callback) {
  std::lock_guard<std::mutex> lock(subs_mu_);
  const uint64_t token = next_token_++;
  subs_[token] = std::move(callback);
  return token;
}

void PgChangeFeed::Unsubscribe(uint64_t token) {
  std::lock_guard<std::mutex> lock(subs_mu_);
  subs_.erase(token);
}

void PgChangeFeed::Deliver(const StoreChange& change) {
  std::lock_guard<std::mutex> lock(subs_mu_);
  for (const auto& [token, callback] : subs_) callback(change);
}

void PgChangeFeed::Loop() {
  bool listened_before = false;
  auto delay = std::chrono::milliseconds(50);
  while (!stop_) {
    try {
      pqxx::connection conn(url_);
      // Declared after conn: destroyed (UNLISTEN) before it.
      Receiver queued(conn, kQueueChannel, StoreChange::Kind::kJobQueued, this);
      Receiver events(conn, kEventsChannel, StoreChange::Kind::kJobEvent, this);
      {
        std::lock_guard<std::mutex> lock(state_mu_);
        listening_ = true;
      }
      state_cv_.notify_all();
      // Anything sent while we were away is lost: subscribers re-read.
      if (listened_before) Deliver(StoreChange{StoreChange::Kind::kResync, ""});
      listened_before = true;
      delay = std::chrono::milliseconds(50);
      while (!stop_) {
        conn.await_notification(0, kWaitUs);
        if (!conn.is_open()) {
          throw pqxx::broken_connection("the LISTEN connection closed");
        }
      }
    } catch (const std::exception&) {
      // Reconnect below; the subscribers poll slowly meanwhile.
    }
    std::unique_lock<std::mutex> lock(state_mu_);
    state_cv_.wait_for(lock, delay, [this] { return stop_.load(); });
    delay = std::min(delay * 2, std::chrono::milliseconds(2000));
  }
}

}  // namespace vantage::storage::postgres
