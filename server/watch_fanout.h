#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <unordered_map>

#include "absl/status/statusor.h"
#include "server/event_hub.h"
#include "storage/store.h"
#include "vantage/v1/job.pb.h"

namespace vantage::server {

// Shares one store read per job among all the WatchJob streams of that job.
//
// Before, every stream re-read GetJob + ListEvents on each wake-up, so one
// event cost one store read per stream (1,000 streams: 1,000 reads, all
// serialised by the store's lock against the submits; docs/deploy.md,
// "Load"). Now a per-job channel subscribes to the EventHub once; a
// wake-up reads the job and the events after the newest seq it has read
// (one GetJob + one ListEvents per 64 events, whatever the number of
// streams), converts them to protos once and keeps them in a bounded tail.
// Each stream then takes events from the tail at its own pace.
//
// The tail holds exactly the events with seq in (base, read_seq] of the job
// (seqs are 1, 2, ... per job, storage/event_log.h). After each read it is
// trimmed past the slowest stream that is reading from it, and to at most
// `tail_events`. A stream whose cursor is before the tail (it resumed with
// an old after_seq, or it fell behind: its client does not read and the
// others went on) reads its next events from the store itself, 64 at a
// time, exactly as every stream did before, until it reaches the tail: a
// slow client never blocks the others, never makes the tail grow, and
// never misses an event. The channel starts at the job's newest seq when
// its first stream opens, so a replay of history is per stream too.
//
// Semantics kept from the per-stream reads: events strictly after
// `after_seq`, ascending, none skipped or repeated (an event that cannot be
// converted to a proto is logged and passed over, never re-read); the
// stream ends OK after the last event of a terminal job (the job is read
// before its events, so a terminal state means they are all in the store);
// a failed read (NotFound after DeleteJob, UNAVAILABLE) ends the streams
// with that status once they have written what they already have.
//
// Thread safety: Open may be called from any thread. A Watch is used by one
// stream: its Next() calls must not run concurrently with each other (the
// reactor's mutex serialises them), but may run concurrently with the
// channel's reads and with Close().
class WatchFanout {
 public:
  struct Options {
    // Converted events kept per watched job (~150 bytes each) for streams
    // that lag behind; one further behind reads from the store itself.
    size_t tail_events = 1024;
    // Events per store read (ListEvents limit).
    int batch = 64;
  };

  // `store` and `hub` are not owned and must outlive the fan-out; every
  // Watch must be closed before it is destroyed.
  WatchFanout(storage::Store* store, EventHub* hub, Options options);
  WatchFanout(storage::Store* store, EventHub* hub)
      : WatchFanout(store, hub, Options()) {}
  ~WatchFanout();

  class Watch;

  // Watches the events of `job_id` with seq > after_seq. `wake` runs on the
  // hub's notifying thread (or the caller's, during Open) whenever
  // Next() may have something new; it must not block and may run until
  // Close() returns, never after. NotFound (or the store's error) if the
  // job cannot be read.
  absl::StatusOr<std::unique_ptr<Watch>> Open(const std::string& job_id,
                                              int64_t after_seq,
                                              std::function<void()> wake);

  // Jobs watched now, one channel each (for tests).
  size_t channels() const;

 private:
  struct Entry {
    int64_t seq = 0;
    std::shared_ptr<const v1::JobEvent> event;  // null: not convertible
  };
  struct Member {
    std::recursive_mutex run_mu;  // held while `wake` runs
    bool active = true;
    std::function<void()> wake;
    int64_t cursor = 0;  // the stream's position; guarded by Channel::mu
  };
  struct Channel {
    std::string job_id;
    std::mutex refresh_mu;  // one store read of the channel at a time
    std::mutex mu;          // guards everything below
    bool initialized = false;
    int64_t base = 0;      // the tail holds the events in (base, read_seq]
    int64_t read_seq = 0;  // the newest seq read from the store
    std::deque<Entry> tail;
    bool complete = false;  // terminal job whose every event is read
    absl::Status error;     // the last read failed
    std::map<uint64_t, std::shared_ptr<Member>> members;
    uint64_t hub_token = 0;
  };
  friend class Watch;

  // Reads the job and its new events once and wakes every member. With
  // `if_needed` only when the channel is not initialised or its last read
  // failed (a stream opening).
  void Refresh(const std::shared_ptr<Channel>& ch, bool if_needed);
  // One read; true if it stopped at tail_events with more to read.
  bool ReadOnce(Channel& ch);
  // Drops what every member reading from the tail is past, then the
  // oldest beyond tail_events. Needs ch.mu.
  void TrimLocked(Channel& ch) const;
  void Close(const std::shared_ptr<Channel>& ch, uint64_t member);

  storage::Store* const store_;
  EventHub* const hub_;
  const Options options_;
  mutable std::mutex mu_;  // guards channels_, next_member_, membership
  std::unordered_map<std::string, std::shared_ptr<Channel>> channels_;
  uint64_t next_member_ = 1;
};

// One stream's view of a watched job. Not thread safe (see above).
class WatchFanout::Watch {
 public:
  struct Step {
    enum class Kind { kEvent, kWait, kEnd };
    Kind kind = Kind::kWait;
    std::shared_ptr<const v1::JobEvent> event;  // kEvent; shared, read-only
    absl::Status status;                        // kEnd: OK or the error
  };

  ~Watch() { Close(); }
  // The next event to write (and past it from now on), kWait until a wake,
  // or kEnd with the status to end the stream with. May read the store
  // (only while the stream is behind the channel's tail).
  Step Next();
  // Leaves the channel; after it returns `wake` never runs. Idempotent;
  // may run concurrently with Next(), not with another Close().
  void Close();

 private:
  friend class WatchFanout;
  Watch(WatchFanout* fanout, std::shared_ptr<Channel> channel,
        std::shared_ptr<Member> member, uint64_t id, int64_t after_seq)
      : fanout_(fanout),
        channel_(std::move(channel)),
        member_(std::move(member)),
        id_(id),
        cursor_(after_seq) {}
  // Reads the next batch after cursor_ from the store into own_.
  absl::Status ReadBehind();

  WatchFanout* fanout_;
  std::shared_ptr<Channel> channel_;
  std::shared_ptr<Member> member_;
  uint64_t id_;
  int64_t cursor_;  // every event <= cursor_ is written or in own_
  std::deque<std::shared_ptr<const v1::JobEvent>> own_;  // read behind
  bool closed_ = false;
};

}  // namespace vantage::server
