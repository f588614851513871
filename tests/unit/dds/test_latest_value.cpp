#include <gtest/gtest.h>

#include <atomic>
#include <cstdint>
#include <thread>
#include <vector>

#include "rwbc/dds/latest_value.hpp"

namespace rwbc::dds {
namespace {

TEST(LatestValue, EmptyUntilPublished) {
  LatestValue<int> value;
  int out = -1;
  EXPECT_FALSE(value.TryTake(out));
  EXPECT_EQ(out, -1);
  EXPECT_FALSE(value.TakeIfNew().has_value());
  EXPECT_EQ(value.taken_sequence(), 0U);
}

TEST(LatestValue, TakesNewestOnceAndCountsSkipped) {
  LatestValue<int> value;
  value.Publish(1);
  value.Publish(2);
  value.Publish(3);
  EXPECT_EQ(value.published_count(), 3U);
  int out = 0;
  ASSERT_TRUE(value.TryTake(out));
  EXPECT_EQ(out, 3);
  EXPECT_EQ(value.taken_sequence(), 3U);
  EXPECT_FALSE(value.TryTake(out)) << "a value is taken at most once";
  value.Publish(4);
  auto taken = value.TakeIfNew();
  ASSERT_TRUE(taken.has_value());
  EXPECT_EQ(*taken, 4);
  EXPECT_EQ(value.taken_sequence(), 4U);
}

// A sample whose parts must stay consistent: every element equals `id`, and the size is derived
// from it. A torn read (half of one publication, half of another) breaks the invariant.
struct Sample {
  std::uint64_t id{0};
  std::vector<std::uint64_t> data;
};

TEST(LatestValue, TwoThreadsSeeWholeSamplesInOrder) {
  LatestValue<Sample> value;
  constexpr std::uint64_t kCount = 200'000;
  std::atomic<bool> done{false};

  std::thread producer([&] {
    Sample s;
    for (std::uint64_t id = 1; id <= kCount; ++id) {
      s.id = id;
      s.data.assign(8 + id % 17, id);
      value.Publish(s);
    }
    done.store(true);
  });

  Sample out;
  std::uint64_t last_id = 0;
  std::uint64_t takes = 0;
  bool consistent = true;
  while (true) {
    const bool finished = done.load();
    while (value.TryTake(out)) {
      ++takes;
      consistent = consistent && out.data.size() == 8 + out.id % 17;
      for (std::uint64_t x : out.data) {
        consistent = consistent && x == out.id;
      }
      consistent = consistent && out.id > last_id && value.taken_sequence() == out.id;
      last_id = out.id;
    }
    if (finished) {
      break;
    }
  }
  producer.join();
  EXPECT_TRUE(consistent) << "torn, repeated or out-of-order sample seen";
  EXPECT_EQ(last_id, kCount) << "the final value must be delivered";
  EXPECT_GT(takes, 0U);
  EXPECT_EQ(value.published_count(), kCount);
}

TEST(LatestValue, SeveralProducersOneConsumer) {
  LatestValue<Sample> value;
  constexpr std::uint64_t kPerProducer = 50'000;
  std::vector<std::thread> producers;
  for (std::uint64_t p = 0; p < 2; ++p) {
    producers.emplace_back([&value, p] {
      Sample s;
      for (std::uint64_t i = 0; i < kPerProducer; ++i) {
        s.id = p * kPerProducer + i + 1;
        s.data.assign(4 + s.id % 5, s.id);
        value.Publish(s);
      }
    });
  }
  Sample out;
  bool consistent = true;
  std::uint64_t takes = 0;
  while (true) {
    const bool finished = value.published_count() == 2 * kPerProducer;
    while (value.TryTake(out)) {
      ++takes;
      consistent = consistent && out.data.size() == 4 + out.id % 5;
      for (std::uint64_t x : out.data) {
        consistent = consistent && x == out.id;
      }
    }
    if (finished) {
      break;
    }
  }
  for (auto& t : producers) {
    t.join();
  }
  EXPECT_TRUE(consistent);
  EXPECT_GT(takes, 0U);
}

}  // namespace
}  // namespace rwbc::dds
