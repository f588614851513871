#include <gtest/gtest.h>

#include <string>

#include "rwbc/dds/enum_names.hpp"

namespace {

TEST(EnumNames, EveryModeAndGoalStateIsNamed) {
  EXPECT_STREQ(rwbc::dds::ModeName(rwbc::SERVICE_MODE_INACTIVE), "INACTIVE");
  EXPECT_STREQ(rwbc::dds::ModeName(rwbc::SERVICE_MODE_ACTIVE), "ACTIVE");
  EXPECT_STREQ(rwbc::dds::ModeName(rwbc::SERVICE_MODE_GRAVITY_COMPENSATION),
               "GRAVITY_COMPENSATION");
  EXPECT_STREQ(rwbc::dds::ModeName(rwbc::SERVICE_MODE_FAULT), "FAULT");
  EXPECT_STREQ(rwbc::dds::GoalStateName(rwbc::GOAL_STATE_ACCEPTED), "ACCEPTED");
  EXPECT_STREQ(rwbc::dds::GoalStateName(rwbc::GOAL_STATE_REJECTED), "REJECTED");
  EXPECT_STREQ(rwbc::dds::GoalStateName(rwbc::GOAL_STATE_ACTIVE), "ACTIVE");
  EXPECT_STREQ(rwbc::dds::GoalStateName(rwbc::GOAL_STATE_SUCCEEDED), "SUCCEEDED");
  EXPECT_STREQ(rwbc::dds::GoalStateName(rwbc::GOAL_STATE_PREEMPTED), "PREEMPTED");
  EXPECT_STREQ(rwbc::dds::GoalStateName(rwbc::GOAL_STATE_ABORTED), "ABORTED");
}

TEST(EnumNames, ValuesOutsideTheEnumAreUnknown) {
  // A sample from a newer peer can carry an enumerator this build does not know.
  EXPECT_STREQ(rwbc::dds::ModeName(static_cast<rwbc::ServiceMode>(97)), "UNKNOWN");
  EXPECT_STREQ(rwbc::dds::GoalStateName(static_cast<rwbc::GoalState>(97)), "UNKNOWN");
}

}  // namespace
