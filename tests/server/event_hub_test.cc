#include "server/event_hub.h"

#include <gtest/gtest.h>

#include <atomic>
#include <thread>

namespace vantage::server {
namespace {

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

TEST(EventHub, TickerWakesEverySubscriber) {
  EventHub hub(std::chrono::milliseconds(10));
  std::atomic<int> n{0};
  hub.Subscribe("x", [&] { ++n; });
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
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

}  // namespace
}  // namespace vantage::server
