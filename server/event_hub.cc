#include "server/event_hub.h"

namespace vantage::server {

EventHub::EventHub(std::chrono::milliseconds poll_interval)
    : poll_interval_(poll_interval), ticker_([this] { Tick(); }) {}

EventHub::~EventHub() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
  }
  stop_cv_.notify_all();
  ticker_.join();
}

uint64_t EventHub::Subscribe(const std::string& job_id, Callback callback) {
  std::lock_guard<std::mutex> lock(mu_);
  const uint64_t token = next_++;
  subs_[token] = Entry{job_id, std::make_shared<Callback>(std::move(callback))};
  return token;
}

void EventHub::Unsubscribe(uint64_t token) {
  std::lock_guard<std::recursive_mutex> run(run_mu_);
  std::lock_guard<std::mutex> lock(mu_);
  subs_.erase(token);
}

void EventHub::RunCallbacks(const std::vector<std::shared_ptr<Callback>>& cbs) {
  for (const auto& cb : cbs) (*cb)();
}

void EventHub::Notify(const std::string& job_id) {
  std::lock_guard<std::recursive_mutex> run(run_mu_);
  std::vector<std::shared_ptr<Callback>> cbs;
  {
    std::lock_guard<std::mutex> lock(mu_);
    for (const auto& [token, e] : subs_) {
      if (e.job_id == job_id) cbs.push_back(e.callback);
    }
  }
  RunCallbacks(cbs);
}

void EventHub::Tick() {
  std::unique_lock<std::mutex> lock(mu_);
  while (!stop_) {
    stop_cv_.wait_for(lock, poll_interval_, [this] { return stop_; });
    if (stop_) break;
    lock.unlock();
    {
      // Lock order run_mu_ -> mu_, as in Notify and Unsubscribe.
      std::lock_guard<std::recursive_mutex> run(run_mu_);
      std::vector<std::shared_ptr<Callback>> cbs;
      {
        std::lock_guard<std::mutex> inner(mu_);
        for (const auto& [token, e] : subs_) cbs.push_back(e.callback);
      }
      RunCallbacks(cbs);
    }
    lock.lock();
  }
}

}  // namespace vantage::server
