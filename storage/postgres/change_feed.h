#pragma once

// The PostgreSQL ChangeFeed (storage/change_feed.h): one dedicated
// connection LISTENs on vantage_queue and vantage_events on its own thread.
// Writers never wait for it (NOTIFY is queued by the server at commit). A
// lost connection is reopened with backoff (50 ms doubling to 2 s); once it
// is back every subscriber gets kResync, since notifications sent meanwhile
// are lost. Internal to storage/postgres.
//
// Thread safety: as ChangeFeed. Callbacks run on the listener thread with
// the subscriber lock held, so Unsubscribe waits for a running callback.

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <map>
#include <mutex>
#include <string>
#include <thread>

#include "storage/change_feed.h"

namespace vantage::storage::postgres {

class PgChangeFeed final : public ChangeFeed {
 public:
  // Starts the listener and waits (up to ready_timeout_ms) until it listens,
  // so that a change committed after the store opened is seen.
  PgChangeFeed(std::string url, int64_t ready_timeout_ms);
  ~PgChangeFeed() override;
  PgChangeFeed(const PgChangeFeed&) = delete;
  PgChangeFeed& operator=(const PgChangeFeed&) = delete;

  uint64_t Subscribe(Callback callback) override;
  void Unsubscribe(uint64_t token) override;

  // Calls every subscriber (listener thread).
  void Deliver(const StoreChange& change);

 private:
  void Loop();

  const std::string url_;
  std::mutex subs_mu_;
  std::map<uint64_t, Callback> subs_;
  uint64_t next_token_ = 1;

  std::mutex state_mu_;
  std::condition_variable state_cv_;
  bool listening_ = false;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace vantage::storage::postgres
