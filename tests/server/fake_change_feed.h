#pragma once

// A storage::ChangeFeed driven by the test: Emit() calls every subscriber
// on the calling thread, as a feed's listener thread would.

#include <cstdint>
#include <map>
#include <mutex>

#include "storage/change_feed.h"

namespace vantage::server {

class FakeChangeFeed final : public storage::ChangeFeed {
 public:
  uint64_t Subscribe(Callback callback) override {
    std::lock_guard<std::mutex> lock(mu_);
    subs_[++next_] = std::move(callback);
    return next_;
  }
  void Unsubscribe(uint64_t token) override {
    std::lock_guard<std::mutex> lock(mu_);
    subs_.erase(token);
  }
  // Holds the lock while calling back, so a callback never runs after
  // Unsubscribe returned (the contract of storage/change_feed.h).
  void Emit(const storage::StoreChange& change) {
    std::lock_guard<std::mutex> lock(mu_);
    for (auto& [token, cb] : subs_) cb(change);
  }
  size_t subscribers() const {
    std::lock_guard<std::mutex> lock(mu_);
    return subs_.size();
  }

 private:
  mutable std::mutex mu_;
  std::map<uint64_t, Callback> subs_;
  uint64_t next_ = 0;
};

}  // namespace vantage::server
