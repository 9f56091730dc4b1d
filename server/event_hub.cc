#include "server/event_hub.h"

#include <vector>

namespace vantage::server {

EventHub::EventHub(std::chrono::milliseconds poll_interval,
                   LastSeqFn last_seq_of, storage::ChangeFeed* feed)
    : poll_interval_(poll_interval),
      last_seq_of_(std::move(last_seq_of)),
      feed_(feed),
      ticker_([this] { Tick(); }) {
  if (feed_ != nullptr) {
    feed_token_ = feed_->Subscribe(
        [this](const storage::StoreChange& c) { OnChange(c); });
  }
}

EventHub::~EventHub() {
  // First: no feed callback may run on a hub being torn down.
  if (feed_ != nullptr) feed_->Unsubscribe(feed_token_);
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
  }
  stop_cv_.notify_all();
  ticker_.join();
}

uint64_t EventHub::Subscribe(const std::string& job_id, Callback callback) {
  auto sub = std::make_shared<Sub>();
  sub->callback = std::move(callback);
  std::lock_guard<std::mutex> lock(mu_);
  const uint64_t token = next_++;
  jobs_[job_id].subs[token] = std::move(sub);
  job_of_[token] = job_id;
  return token;
}

void EventHub::Unsubscribe(uint64_t token) {
  std::shared_ptr<Sub> sub;
  {
    std::lock_guard<std::mutex> lock(mu_);
    const auto it = job_of_.find(token);
    if (it == job_of_.end()) return;
    auto job = jobs_.find(it->second);
    if (job != jobs_.end()) {
      const auto s = job->second.subs.find(token);
      if (s != job->second.subs.end()) {
        sub = s->second;
        job->second.subs.erase(s);
      }
      if (job->second.subs.empty()) jobs_.erase(job);
    }
    job_of_.erase(it);
  }
  if (sub) {
    // Waits for a callback running on another thread; re-entrant when the
    // callback itself unsubscribes.
    std::lock_guard<std::recursive_mutex> run(sub->mu);
    sub->active = false;
  }
}

void EventHub::Wake(const std::string& job_id) {
  std::vector<std::shared_ptr<Sub>> subs;
  {
    std::lock_guard<std::mutex> lock(mu_);
    const auto it = jobs_.find(job_id);
    if (it == jobs_.end()) return;
    for (const auto& [token, s] : it->second.subs) subs.push_back(s);
  }
  for (const auto& s : subs) {
    std::lock_guard<std::recursive_mutex> run(s->mu);
    if (s->active) s->callback();
  }
}

void EventHub::Notify(const std::string& job_id) { Wake(job_id); }

void EventHub::Post(const std::string& job_id) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    // Nobody watches it here: nothing to wake (most of a busy feed's
    // notifications are about jobs no client of this replica watches).
    if (!jobs_.contains(job_id)) return;
    posted_.insert(job_id);
  }
  stop_cv_.notify_all();
}

void EventHub::PostAll() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    posted_all_ = true;
  }
  stop_cv_.notify_all();
}

void EventHub::OnChange(const storage::StoreChange& change) {
  switch (change.kind) {
    case storage::StoreChange::Kind::kJobEvent:
      Post(change.job_id);
      break;
    case storage::StoreChange::Kind::kResync:
      PostAll();
      break;
    case storage::StoreChange::Kind::kJobQueued:
      break;  // the workers' business
  }
}

size_t EventHub::size() const {
  std::lock_guard<std::mutex> lock(mu_);
  return job_of_.size();
}

void EventHub::Tick() {
  std::unique_lock<std::mutex> lock(mu_);
  auto next_poll = std::chrono::steady_clock::now() + poll_interval_;
  while (!stop_) {
    stop_cv_.wait_until(lock, next_poll, [this] {
      return stop_ || posted_all_ || !posted_.empty();
    });
    if (stop_) break;
    if (posted_all_ || !posted_.empty()) {
      // Pushed wake-ups first, without waiting for the poll.
      std::vector<std::string> wake;
      if (posted_all_) {
        for (const auto& [id, job] : jobs_) wake.push_back(id);
      } else {
        wake.assign(posted_.begin(), posted_.end());
      }
      posted_.clear();
      posted_all_ = false;
      lock.unlock();
      for (const auto& id : wake) Wake(id);
      lock.lock();
      continue;
    }
    next_poll = std::chrono::steady_clock::now() + poll_interval_;
    std::vector<std::pair<std::string, int64_t>> watched;
    for (const auto& [id, job] : jobs_) watched.emplace_back(id, job.known_seq);
    lock.unlock();
    std::vector<std::string> moved;
    for (auto& [id, known] : watched) {
      if (!last_seq_of_) {
        moved.push_back(id);
        continue;
      }
      const int64_t seq = last_seq_of_(id);
      // -1: unreadable (deleted job, store error): wake so the stream ends
      // with the store's answer instead of hanging.
      if (seq < 0 || seq != known) {
        moved.push_back(id);
        known = seq;
      }
    }
    lock.lock();
    for (const auto& [id, seq] : watched) {
      const auto it = jobs_.find(id);
      if (it != jobs_.end()) it->second.known_seq = seq;
    }
    lock.unlock();
    for (const auto& id : moved) Wake(id);
    lock.lock();
  }
}

}  // namespace vantage::server
