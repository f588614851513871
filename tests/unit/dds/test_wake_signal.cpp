#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>
#include <vector>

#include "rwbc/dds/wake_signal.hpp"

namespace rwbc::dds {
namespace {

using namespace std::chrono_literals;

TEST(WakeSignal, TimesOutWhenNothingWasNotified) {
  WakeSignal signal;
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_FALSE(signal.WaitFor(5ms));
  // A lower bound only: the wait really waited (a host stall can only make it longer).
  EXPECT_GE(std::chrono::steady_clock::now() - t0, 5ms);
}

TEST(WakeSignal, NotificationsBeforeTheWaitCoalesceIntoOneWake) {
  WakeSignal signal;
  signal.Notify();
  signal.Notify();
  signal.Notify();
  EXPECT_TRUE(signal.WaitFor(10s)) << "a notification before the wait is not lost";
  EXPECT_FALSE(signal.WaitFor(1ms)) << "the wait cleared the mark: three notifications, one wake";
  signal.Notify();
  EXPECT_TRUE(signal.WaitFor(10s)) << "a later notification marks it again";
}

// The service's pattern: a producer thread publishes a value and notifies; the waiting thread
// sees every round's value after its wake (the mutex orders the value before the mark).
TEST(WakeSignal, WakesAWaitingThreadForEveryRoundOfAHandOver) {
  WakeSignal to_consumer;
  WakeSignal to_producer;
  constexpr int kRounds = 200;
  std::atomic<int> value{0};
  std::vector<int> seen;
  seen.reserve(kRounds);
  std::thread consumer([&] {
    for (int i = 0; i < kRounds; ++i) {
      if (!to_consumer.WaitFor(10s)) return;  // a lost wake ends the thread early
      seen.push_back(value.load(std::memory_order_relaxed));
      to_producer.Notify();
    }
  });
  int answered = 0;
  for (int i = 1; i <= kRounds; ++i) {
    value.store(i, std::memory_order_relaxed);
    to_consumer.Notify();
    if (!to_producer.WaitFor(10s)) break;
    ++answered;
  }
  consumer.join();
  ASSERT_EQ(answered, kRounds);
  ASSERT_EQ(seen.size(), static_cast<std::size_t>(kRounds));
  for (int i = 0; i < kRounds; ++i) EXPECT_EQ(seen[static_cast<std::size_t>(i)], i + 1);
}

}  // namespace
}  // namespace rwbc::dds
