// rwbc-plant's disturbance schedule and the start-time field of rwbc/plant/disturbance.
#include <gtest/gtest.h>

#include <limits>
#include <string>
#include <vector>

#include "bridge.hpp"
#include "disturbance_schedule.hpp"

namespace rwbc::plant {
namespace {

plant_sim::Disturbance Push(const std::string& link, double fx) {
  plant_sim::Disturbance d;
  d.link = link;
  d.force_W.x() = fx;
  d.duration_s = 0.5;
  return d;
}

TEST(DisturbanceSchedule, HoldsEachPushUntilItsStartTime) {
  DisturbanceSchedule schedule(4);
  // Written out of order, as two clients may: the later start first.
  ASSERT_TRUE(schedule.Add(Push("right_tcp", 40.0), 5.0));
  ASSERT_TRUE(schedule.Add(Push("right_tcp", 20.0), 1.0));
  ASSERT_TRUE(schedule.Add(Push("left_tcp", 10.0), 0.0));  // 0: at once
  std::vector<DisturbanceSchedule::Entry> due;
  due.reserve(schedule.capacity());

  schedule.TakeDue(0.0, 0.0005, due);
  ASSERT_EQ(due.size(), 1U);
  EXPECT_EQ(due[0].disturbance.link, "left_tcp");

  schedule.TakeDue(0.998, 0.0005, due);
  EXPECT_TRUE(due.empty()) << "1.0 s is more than half a step after 0.998 s";
  schedule.TakeDue(0.9996, 0.0005, due);
  ASSERT_EQ(due.size(), 1U) << "half a step early counts (the step whose time rounds to 1.0 s)";
  EXPECT_DOUBLE_EQ(due[0].disturbance.force_W.x(), 20.0);
  EXPECT_DOUBLE_EQ(due[0].start_time_s, 1.0);
  EXPECT_EQ(schedule.waiting(), 1U);

  schedule.TakeDue(4.0, 0.0005, due);
  EXPECT_TRUE(due.empty()) << "taken pushes are gone, the last one is not due";
  schedule.TakeDue(7.0, 0.0005, due);  // late steps still get it
  ASSERT_EQ(due.size(), 1U);
  EXPECT_DOUBLE_EQ(due[0].disturbance.force_W.x(), 40.0);
  EXPECT_EQ(schedule.waiting(), 0U);
}

TEST(DisturbanceSchedule, DueAtTheSameStepComeOldestStartFirst) {
  DisturbanceSchedule schedule(4);
  ASSERT_TRUE(schedule.Add(Push("a", 1.0), 3.0));
  ASSERT_TRUE(schedule.Add(Push("b", 2.0), 2.0));
  std::vector<DisturbanceSchedule::Entry> due;
  schedule.TakeDue(10.0, 0.0005, due);
  ASSERT_EQ(due.size(), 2U);
  EXPECT_EQ(due[0].disturbance.link, "b");
  EXPECT_EQ(due[1].disturbance.link, "a");
}

TEST(DisturbanceSchedule, RefusesBeyondItsCapacityAndCountsIt) {
  DisturbanceSchedule schedule(2);
  EXPECT_TRUE(schedule.Add(Push("a", 1.0), 9.0));
  EXPECT_TRUE(schedule.Add(Push("b", 1.0), 9.0));
  EXPECT_FALSE(schedule.Add(Push("c", 1.0), 9.0)) << "the hand-off holds 2";
  EXPECT_EQ(schedule.dropped(), 1U);
  std::vector<DisturbanceSchedule::Entry> due;
  schedule.TakeDue(8.0, 0.0005, due);
  EXPECT_TRUE(due.empty());
  EXPECT_EQ(schedule.waiting(), 2U);
  // The hand-off has room again, the waiting list not: two more arrive and are refused there.
  EXPECT_TRUE(schedule.Add(Push("d", 1.0), 9.0));
  EXPECT_TRUE(schedule.Add(Push("e", 1.0), 9.0));
  schedule.TakeDue(8.5, 0.0005, due);
  EXPECT_EQ(schedule.waiting(), 2U);
  EXPECT_EQ(schedule.dropped(), 3U);
  schedule.TakeDue(9.0, 0.0005, due);
  ASSERT_EQ(due.size(), 2U);
  EXPECT_EQ(due[0].disturbance.link, "a");
  EXPECT_EQ(due[1].disturbance.link, "b");
  EXPECT_TRUE(schedule.Add(Push("f", 1.0), 9.0)) << "room again once the due ones are taken";
  schedule.TakeDue(9.0, 0.0005, due);
  EXPECT_EQ(due.size(), 1U);
}

TEST(DisturbanceMessage, StartTimeMustBeAFiniteTimeAtOrAfterZero) {
  rwbc::Disturbance msg;
  msg.link_name("right_tcp");
  msg.duration_s(0.5);
  plant_sim::Disturbance d;
  msg.start_time_s(12.5);
  EXPECT_EQ(ToSimDisturbance(msg, d), "");
  for (const double bad :
       {-1.0, std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    msg.start_time_s(bad);
    const std::string reason = ToSimDisturbance(msg, d);
    EXPECT_NE(reason.find("start_time_s"), std::string::npos) << bad << ": " << reason;
  }
}

}  // namespace
}  // namespace rwbc::plant
