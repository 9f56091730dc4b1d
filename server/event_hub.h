#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <unordered_map>
#include <unordered_set>

#include "storage/change_feed.h"

namespace vantage::server {

// Wakes the watchers of a job when a new event of it is in the store.
// Events are always persisted before Notify(), so a woken watcher reads
// them from the store; the hub carries no data. The WatchJob streams of a
// job subscribe once, as one WatchFanout channel (server/watch_fanout.h),
// which reads the new events once and hands them to every stream.
//
// Fan-out is per job: Notify(job) touches only that job's watchers, and
// each watcher's callback is serialised with its own Unsubscribe only, so
// one slow watcher does not hold up the others. For events written by other
// replicas sharing the store, a ticker asks `last_seq_of` once per watched
// job (not per watcher) every poll interval and wakes the job's watchers
// only when the newest seq moved; idle watchers cost no store reads.
//
// With a change feed (storage/change_feed.h; PostgreSQL's LISTEN/NOTIFY)
// another replica's events wake their watchers at once: the feed's
// kJobEvent puts the job on a list that the ticker thread drains without
// waiting for the poll (the feed's listener thread only queues, so a
// watcher's store reads never stall the feed), and kResync wakes every
// watched job, since notifications may have been missed. The poll stays as
// the safety net; the caller may make it slow.
//
// Thread safety: all methods may be called from any thread. A callback runs
// on the notifying thread (or the ticker) and must not block for long.
class EventHub {
 public:
  using Callback = std::function<void()>;
  // The newest event seq of a job (or -1 if it cannot be read).
  using LastSeqFn = std::function<int64_t(const std::string& job_id)>;

  // Without last_seq_of the ticker wakes every watched job each interval.
  // `feed` (may be null; not owned) must outlive the hub, which subscribes
  // to it here and unsubscribes in the destructor.
  EventHub(std::chrono::milliseconds poll_interval,
           LastSeqFn last_seq_of = nullptr,
           storage::ChangeFeed* feed = nullptr);
  ~EventHub();  // unsubscribes from the feed, stops the ticker

  // Returns a token for Unsubscribe. The callback may run until Unsubscribe
  // returns, never after; it may call Unsubscribe itself.
  uint64_t Subscribe(const std::string& job_id, Callback callback);
  void Unsubscribe(uint64_t token);
  // Wakes the job's watchers now, on the calling thread.
  void Notify(const std::string& job_id);
  // Wakes them soon on the ticker thread (returns at once): for callers
  // that must not run watchers' store reads themselves.
  void Post(const std::string& job_id);
  // The same for every watched job.
  void PostAll();

  // Watchers subscribed now (for limits and tests).
  size_t size() const;

 private:
  struct Sub {
    std::recursive_mutex mu;  // held while the callback runs
    bool active = true;
    Callback callback;
  };
  struct Job {
    std::map<uint64_t, std::shared_ptr<Sub>> subs;
    int64_t known_seq = -1;
  };
  void Tick();
  void Wake(const std::string& job_id);
  void OnChange(const storage::StoreChange& change);

  mutable std::mutex mu_;
  std::unordered_map<std::string, Job> jobs_;
  std::unordered_map<uint64_t, std::string> job_of_;
  uint64_t next_ = 1;
  std::condition_variable stop_cv_;
  bool stop_ = false;
  // Posted wake-ups the ticker has not run yet.
  std::unordered_set<std::string> posted_;
  bool posted_all_ = false;
  std::chrono::milliseconds poll_interval_;
  LastSeqFn last_seq_of_;
  storage::ChangeFeed* feed_;
  uint64_t feed_token_ = 0;
  std::thread ticker_;
};

}  // namespace vantage::server
