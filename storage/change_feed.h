#pragma once

// Push notification of store changes made by any replica sharing the store,
// so that idle workers and WatchJob streams wake at once instead of on the
// next poll. PostgreSQL implements it with LISTEN/NOTIFY (the NOTIFY is sent
// in the same transaction as the write, so a woken reader always finds the
// change committed); a store without push (SQLite) returns nullptr from
// Store::change_feed() and callers keep polling.
//
// Notifications carry no data and may be coalesced or (after a lost
// connection) missed; a subscriber re-reads the store and keeps a slow poll
// as a safety net. After a reconnect the feed calls every subscriber once
// with kResync so that none waits for a change it missed.
//
// Thread safety: all methods may be called from any thread. Callbacks run on
// the feed's own listener thread, must be quick and must not call back into
// Subscribe/Unsubscribe of the same feed.

#include <cstdint>
#include <functional>
#include <string>

namespace vantage::storage {

struct StoreChange {
  enum class Kind {
    kJobQueued,  // a job became QUEUED (submitted, re-queued, released)
    kJobEvent,   // an event of job_id was appended
    kResync,     // the feed reconnected: changes may have been missed
  };
  Kind kind = Kind::kJobEvent;
  std::string job_id;  // empty for kResync
};

class ChangeFeed {
 public:
  using Callback = std::function<void(const StoreChange&)>;
  virtual ~ChangeFeed() = default;
  // Returns a token for Unsubscribe. The callback may run until Unsubscribe
  // returns, never after.
  virtual uint64_t Subscribe(Callback callback) = 0;
  virtual void Unsubscribe(uint64_t token) = 0;
};

}  // namespace vantage::storage
