#include "server/event_hub.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <map>
#include <mutex>
#include <thread>

#include "tests/server/fake_change_feed.h"

namespace vantage::server {
namespace {

using Change = storage::StoreChange;

// Polls `pred` for up to `timeout`.
template <typename Pred>
bool Eventually(Pred pred, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!pred()) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return true;
}

TEST(EventHub, NotifiesOnlySubscribersOfTheJob) {
  EventHub hub(std::chrono::hours(1));
  std::atomic<int> a{0}, b{0};
  const uint64_t ta = hub.Subscribe("a", [&] { ++a; });
  hub.Subscribe("b", [&] { ++b; });
  hub.Notify("a");
  hub.Notify("a");
  EXPECT_EQ(a.load(), 2);
  EXPECT_EQ(b.load(), 0);
  hub.Unsubscribe(ta);
  hub.Notify("a");
  EXPECT_EQ(a.load(), 2);
}

TEST(EventHub, TickerWithoutProbeWakesEverySubscriber) {
  EventHub hub(std::chrono::milliseconds(10));
  std::atomic<int> n{0};
  hub.Subscribe("x", [&] { ++n; });
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (n.load() < 3 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  EXPECT_GE(n.load(), 3);
}

TEST(EventHub, NoCallbackRunsAfterUnsubscribeReturns) {
  EventHub hub(std::chrono::milliseconds(1));
  std::atomic<bool> unsubscribed{false};
  std::atomic<int> late{0};
  const uint64_t t = hub.Subscribe("x", [&] {
    if (unsubscribed.load()) ++late;
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  });
  std::thread notifier([&] {
    for (int i = 0; i < 2000; ++i) hub.Notify("x");
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  hub.Unsubscribe(t);
  unsubscribed = true;
  notifier.join();
  EXPECT_EQ(late.load(), 0);
}

TEST(EventHub, CallbackMayUnsubscribeItself) {
  EventHub hub(std::chrono::hours(1));
  uint64_t token = 0;
  int calls = 0;
  token = hub.Subscribe("x", [&] {
    ++calls;
    hub.Unsubscribe(token);
  });
  hub.Notify("x");
  hub.Notify("x");
  EXPECT_EQ(calls, 1);
}

// Other replicas' events: the ticker asks once per watched job and wakes
// its watchers only when the newest seq moved, so idle watchers cost no
// store reads.
TEST(EventHub, TickerWakesOnlyJobsWhoseSeqMoved) {
  std::atomic<int64_t> seq_a{5};
  std::atomic<int> probes{0}, probes_a{0}, probes_b{0};
  EventHub hub(std::chrono::milliseconds(5),
               [&](const std::string& id) -> int64_t {
                 ++probes;
                 ++(id == "a" ? probes_a : probes_b);
                 return id == "a" ? seq_a.load() : 7;
               });
  std::atomic<int> a{0}, b{0};
  for (int i = 0; i < 50; ++i)
    hub.Subscribe("b", [&] { ++b; });  // 50 idle watchers of one job
  hub.Subscribe("a", [&] { ++a; });
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  // The first probe of each job wakes it once (nothing known yet), then
  // nothing moves.
  EXPECT_EQ(a.load(), 1);
  EXPECT_EQ(b.load(), 50);
  const int probes_idle = probes.load();
  EXPECT_GT(probes_idle, 4);
  seq_a = 6;
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (a.load() < 2 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  EXPECT_EQ(a.load(), 2);
  EXPECT_EQ(b.load(), 50);
  // Probes are per job, not per watcher: job b with its 50 watchers is
  // asked as often as job a with one (within the tick in progress).
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_GT(probes_a.load(), 4);
  EXPECT_LE(std::abs(probes_b.load() - probes_a.load()), 1);
  EXPECT_EQ(hub.size(), 51u);
}

TEST(EventHub, ASlowWatcherDoesNotHoldUpOtherJobs) {
  EventHub hub(std::chrono::hours(1));
  std::atomic<bool> release{false};
  std::atomic<int> fast{0};
  hub.Subscribe("slow", [&] {
    while (!release.load())
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
  });
  hub.Subscribe("fast", [&] { ++fast; });
  std::thread slow([&] { hub.Notify("slow"); });
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  hub.Notify("fast");  // must not wait for the slow callback
  EXPECT_EQ(fast.load(), 1);
  release = true;
  slow.join();
}

// Events written by another replica: the feed's kJobEvent wakes the job's
// watchers at once although the poll is an hour away (the old hub waited
// for the poll), and only that job's.
TEST(EventHub, FeedEventWakesTheJobsWatchersWithoutWaitingForThePoll) {
  FakeChangeFeed feed;
  {
    std::atomic<int> probes{0};
    EventHub hub(
        std::chrono::hours(1),
        [&](const std::string&) -> int64_t {
          ++probes;
          return 1;
        },
        &feed);
    EXPECT_EQ(feed.subscribers(), 1u);
    std::atomic<int> a{0}, b{0};
    hub.Subscribe("a", [&] { ++a; });
    hub.Subscribe("b", [&] { ++b; });
    const auto t0 = std::chrono::steady_clock::now();
    feed.Emit({Change::Kind::kJobEvent, "a"});
    EXPECT_TRUE(Eventually([&] { return a.load() == 1; },
                           std::chrono::milliseconds(2000)));
    EXPECT_LT(std::chrono::steady_clock::now() - t0,
              std::chrono::milliseconds(200));
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    EXPECT_EQ(b.load(), 0);
    EXPECT_EQ(probes.load(), 0);  // pushed, not polled
    // kJobQueued is the workers' business; an unwatched job costs nothing.
    feed.Emit({Change::Kind::kJobQueued, "a"});
    feed.Emit({Change::Kind::kJobEvent, "nobody-watches-this"});
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    EXPECT_EQ(a.load(), 1);
    EXPECT_EQ(b.load(), 0);
  }
  EXPECT_EQ(feed.subscribers(), 0u);  // the hub unsubscribed on destruction
}

// After a reconnect the feed may have missed anything: every watched job
// wakes.
TEST(EventHub, FeedResyncWakesEveryWatchedJob) {
  FakeChangeFeed feed;
  EventHub hub(std::chrono::hours(1), nullptr, &feed);
  std::atomic<int> a{0}, b{0};
  hub.Subscribe("a", [&] { ++a; });
  hub.Subscribe("b", [&] { ++b; });
  hub.Subscribe("b", [&] { ++b; });
  feed.Emit({Change::Kind::kResync, ""});
  EXPECT_TRUE(Eventually([&] { return a.load() == 1 && b.load() == 2; },
                         std::chrono::milliseconds(2000)));
}

// The feed's listener thread only queues: a watcher whose wake-up reads
// the store slowly does not hold up the feed (nor other notifications).
TEST(EventHub, FeedCallbackDoesNotRunWatchers) {
  FakeChangeFeed feed;
  EventHub hub(std::chrono::hours(1), nullptr, &feed);
  std::atomic<bool> release{false};
  std::atomic<int> slow{0};
  hub.Subscribe("slow", [&] {
    while (!release.load())
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    ++slow;
  });
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < 100; ++i) feed.Emit({Change::Kind::kJobEvent, "slow"});
  EXPECT_LT(std::chrono::steady_clock::now() - t0,
            std::chrono::milliseconds(100));
  release = true;
  EXPECT_TRUE(Eventually([&] { return slow.load() >= 1; },
                         std::chrono::milliseconds(2000)));
}

}  // namespace
}  // namespace vantage::server
