#include "server/watch_fanout.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <vector>

#include "core/common/strings.h"
#include "server/convert.h"

namespace vantage::server {

WatchFanout::WatchFanout(storage::Store* store, EventHub* hub, Options options)
    : store_(store), hub_(hub), options_(options) {}

WatchFanout::~WatchFanout() {
  // Every Watch is closed by now (the server's reactors are done); a channel
  // left over would only mean a leaked stream: stop its wake-ups at least.
  std::vector<uint64_t> tokens;
  {
    std::lock_guard<std::mutex> lock(mu_);
    for (const auto& [id, ch] : channels_) {
      std::lock_guard<std::mutex> ch_lock(ch->mu);
      tokens.push_back(ch->hub_token);
    }
    channels_.clear();
  }
  for (uint64_t t : tokens) hub_->Unsubscribe(t);
}

size_t WatchFanout::channels() const {
  std::lock_guard<std::mutex> lock(mu_);
  return channels_.size();
}

absl::StatusOr<std::unique_ptr<WatchFanout::Watch>> WatchFanout::Open(
    const std::string& job_id, int64_t after_seq, std::function<void()> wake) {
  auto member = std::make_shared<Member>();
  member->wake = std::move(wake);
  member->cursor = after_seq;
  std::shared_ptr<Channel> ch;
  uint64_t id = 0;
  bool created = false;
  {
    std::lock_guard<std::mutex> lock(mu_);
    auto& slot = channels_[job_id];
    if (!slot) {
      slot = std::make_shared<Channel>();
      slot->job_id = job_id;
      created = true;
    }
    ch = slot;
    id = next_member_++;
    std::lock_guard<std::mutex> ch_lock(ch->mu);
    ch->members[id] = member;
  }
  if (created) {
    // Subscribed before the first read: an event appended after that read
    // is notified after it, so no wake-up falls between the two.
    std::weak_ptr<Channel> weak = ch;
    const uint64_t token = hub_->Subscribe(job_id, [this, weak] {
      if (auto c = weak.lock()) Refresh(c, false);
    });
    std::lock_guard<std::mutex> ch_lock(ch->mu);
    ch->hub_token = token;
  }
  // The first stream reads the job (NotFound ends the open); the others
  // join a channel already read and cost no store read.
  Refresh(ch, true);
  absl::Status error;
  {
    std::lock_guard<std::mutex> ch_lock(ch->mu);
    error = ch->error;
  }
  if (!error.ok()) {
    Close(ch, id);
    return error;
  }
  return std::unique_ptr<Watch>(
      new Watch(this, std::move(ch), std::move(member), id, after_seq));
}

void WatchFanout::Close(const std::shared_ptr<Channel>& ch, uint64_t member) {
  std::shared_ptr<Member> m;
  bool last = false;
  uint64_t token = 0;
  {
    std::lock_guard<std::mutex> lock(mu_);
    std::lock_guard<std::mutex> ch_lock(ch->mu);
    const auto it = ch->members.find(member);
    if (it != ch->members.end()) {
      m = it->second;
      ch->members.erase(it);
    }
    if (ch->members.empty()) {
      const auto c = channels_.find(ch->job_id);
      if (c != channels_.end() && c->second == ch) {
        channels_.erase(c);
        last = true;
        token = ch->hub_token;
      }
    }
  }
  if (m) {
    // Waits for a wake-up running on another thread (re-entrant when the
    // wake-up itself closes).
    std::lock_guard<std::recursive_mutex> run(m->run_mu);
    m->active = false;
  }
  // Waits for a read of this channel in progress; a new stream of the job
  // opens a new channel meanwhile.
  if (last) hub_->Unsubscribe(token);
}

void WatchFanout::Refresh(const std::shared_ptr<Channel>& ch, bool if_needed) {
  bool more = true;
  while (more) {
    {
      std::lock_guard<std::mutex> read(ch->refresh_mu);
      if (if_needed) {
        std::lock_guard<std::mutex> lock(ch->mu);
        if (ch->initialized && ch->error.ok()) return;
      }
      more = ReadOnce(*ch);
    }
    std::vector<std::shared_ptr<Member>> members;
    {
      std::lock_guard<std::mutex> lock(ch->mu);
      members.reserve(ch->members.size());
      for (const auto& [id, m] : ch->members) members.push_back(m);
    }
    for (const auto& m : members) {
      std::lock_guard<std::recursive_mutex> run(m->run_mu);
      if (m->active) m->wake();
    }
    if_needed = false;
  }
}

bool WatchFanout::ReadOnce(Channel& ch) {
  // The job before its events: if it is terminal now, every event it will
  // ever have is in the store and the reads below see them.
  auto job = store_->GetJob(ch.job_id);
  if (!job.ok()) {
    std::lock_guard<std::mutex> lock(ch.mu);
    ch.error = job.status();
    return false;
  }
  int64_t seq = 0;
  {
    std::lock_guard<std::mutex> lock(ch.mu);
    if (!ch.initialized) {
      // Streams opening with an older after_seq replay up to here from
      // the store themselves (Watch::ReadBehind).
      ch.initialized = true;
      ch.base = ch.read_seq = job->last_event_seq;
      ch.complete = storage::IsTerminal(job->state);
      ch.error = absl::OkStatus();
      return false;
    }
    seq = ch.read_seq;
  }
  std::vector<Entry> got;
  absl::Status status;
  bool truncated = false;
  for (;;) {
    auto events = store_->ListEvents(ch.job_id, seq, options_.batch);
    if (!events.ok()) {
      status = events.status();
      break;
    }
    for (const auto& e : *events) {
      // Past it whatever happens: an event that cannot be converted is
      // logged once and skipped by every stream, never re-read.
      seq = e.seq;
      Entry entry{e.seq, nullptr};
      v1::JobEvent ev;
      if (absl::Status s = ToProto(e, &ev); s.ok()) {
        entry.event = std::make_shared<const v1::JobEvent>(std::move(ev));
      } else {
        spdlog::error("[job {}] event {} skipped: {}", ch.job_id, e.seq, s);
      }
      got.push_back(std::move(entry));
    }
    if (static_cast<int>(events->size()) < options_.batch) break;
    if (got.size() >= options_.tail_events) {
      truncated = true;  // the caller reads on once the streams are woken
      break;
    }
  }
  std::lock_guard<std::mutex> lock(ch.mu);
  for (auto& e : got) ch.tail.push_back(std::move(e));
  ch.read_seq = seq;
  ch.error = status;
  ch.complete = status.ok() && !truncated && storage::IsTerminal(job->state) &&
                job->last_event_seq <= ch.read_seq;
  TrimLocked(ch);
  return truncated && status.ok();
}

void WatchFanout::TrimLocked(Channel& ch) const {
  int64_t keep_after = ch.read_seq;
  for (const auto& [id, m] : ch.members) {
    // Members behind the tail read from the store: they hold nothing back.
    if (m->cursor >= ch.base) keep_after = std::min(keep_after, m->cursor);
  }
  while (!ch.tail.empty() && (ch.tail.front().seq <= keep_after ||
                              ch.tail.size() > options_.tail_events)) {
    ch.base = ch.tail.front().seq;
    ch.tail.pop_front();
  }
}

WatchFanout::Watch::Step WatchFanout::Watch::Next() {
  Step out;
  for (;;) {
    if (!own_.empty()) {
      out.kind = Step::Kind::kEvent;
      out.event = std::move(own_.front());
      own_.pop_front();
      return out;
    }
    Channel& ch = *channel_;
    {
      std::lock_guard<std::mutex> lock(ch.mu);
      if (cursor_ >= ch.base) {
        auto it = std::upper_bound(
            ch.tail.begin(), ch.tail.end(), cursor_,
            [](int64_t seq, const Entry& e) { return seq < e.seq; });
        for (; it != ch.tail.end(); ++it) {
          cursor_ = it->seq;
          if (it->event) break;
        }
        member_->cursor = cursor_;
        if (it != ch.tail.end()) {
          out.kind = Step::Kind::kEvent;
          out.event = it->event;
          return out;
        }
        // Everything the channel has read is written (or in flight).
        if (!ch.error.ok()) {
          out.kind = Step::Kind::kEnd;
          out.status = ch.error;
        } else if (ch.complete) {
          out.kind = Step::Kind::kEnd;
        }
        return out;
      }
    }
    if (absl::Status s = ReadBehind(); !s.ok()) {
      out.kind = Step::Kind::kEnd;
      out.status = std::move(s);
      return out;
    }
  }
}

absl::Status WatchFanout::Watch::ReadBehind() {
  storage::Store* store = fanout_->store_;
  Channel& ch = *channel_;
  auto events = store->ListEvents(ch.job_id, cursor_, fanout_->options_.batch);
  if (!events.ok()) return events.status();
  if (events->empty()) {
    // The channel has read past cursor_, so these events existed: gone now
    // means the job was deleted (NotFound below). Should the job still be
    // there, nothing lies between cursor_ and the tail: go on from it.
    auto job = store->GetJob(ch.job_id);
    if (!job.ok()) return job.status();
    std::lock_guard<std::mutex> lock(ch.mu);
    cursor_ = std::max(cursor_, ch.base);
    member_->cursor = cursor_;
    return absl::OkStatus();
  }
  for (const auto& e : *events) {
    cursor_ = e.seq;
    v1::JobEvent ev;
    if (absl::Status s = ToProto(e, &ev); !s.ok()) {
      spdlog::error("[job {}] event {} skipped: {}", ch.job_id, e.seq, s);
      continue;
    }
    own_.push_back(std::make_shared<const v1::JobEvent>(std::move(ev)));
  }
  std::lock_guard<std::mutex> lock(ch.mu);
  member_->cursor = cursor_;
  return absl::OkStatus();
}

void WatchFanout::Watch::Close() {
  if (closed_) return;
  closed_ = true;
  fanout_->Close(channel_, id_);
}

}  // namespace vantage::server
