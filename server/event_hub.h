#pragma once

#include <chrono>
#include <condition_variable>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace vantage::server {

// Wakes the streams watching a job when a new event of it is in the store.
// Events are always persisted before Notify(), so a woken watcher reads
// them from the store; the hub carries no data. A ticker wakes every watcher
// every `poll_interval` too, which picks up events written by other
// replicas sharing the store (and any wake-up lost in a race).
//
// Thread safety: all methods may be called from any thread. A callback runs
// on the notifying thread (or the ticker) and must not block for long.
class EventHub {
 public:
  using Callback = std::function<void()>;

  explicit EventHub(std::chrono::milliseconds poll_interval);
  ~EventHub();  // stops the ticker

  // Returns a token for Unsubscribe. The callback may run until Unsubscribe
  // returns, never after.
  uint64_t Subscribe(const std::string& job_id, Callback callback);
  void Unsubscribe(uint64_t token);
  void Notify(const std::string& job_id);

 private:
  struct Entry {
    std::string job_id;
    std::shared_ptr<Callback> callback;
  };
  void Tick();
  void RunCallbacks(const std::vector<std::shared_ptr<Callback>>& cbs);

  std::mutex mu_;
  std::map<uint64_t, Entry> subs_;
  uint64_t next_ = 1;
  // Serialises callbacks with Unsubscribe so that none runs after it returns;
  // recursive because a callback may end its stream and unsubscribe inline.
  std::recursive_mutex run_mu_;
  std::condition_variable stop_cv_;
  bool stop_ = false;
  std::chrono::milliseconds poll_interval_;
  std::thread ticker_;
};

}  // namespace vantage::server
