// The safety tasks outplay every goal: through rwbc-service and the real plant, a TCP sent onto
// the other TCP, into the torso and into the table of Fig. 18, and the base sent into the table,
// never drive hulls into each other or into the table: the smallest distance the controller reports
// stays positive and the plant reports no contact of the robot with itself or the table.
#include <gtest/gtest.h>

#include <cstdio>
#include <limits>
#include <mutex>
#include <set>
#include <string>

#include "service_fixture.hpp"

namespace rwbc::test {
namespace {

constexpr auto kLong = 120s;

struct Outcome {
  double min_self{0.0};
  double min_obstacle{0.0};
  std::set<std::string> contacts;
  std::string goal;
};

/// Clears the smallest distances and the contacts seen so far.
void Reset(RobotClient& c, ContactWatch& contacts) {
  c.With([](Observed& o) {
    o.min_self_collision_distance = std::numeric_limits<double>::infinity();
    o.min_obstacle_distance = std::numeric_limits<double>::infinity();
    return 0;
  });
  contacts.Clear();
}

/// Waits for goal \p id to end and 3 s more; what was seen since Reset.
Outcome Finish(RobotClient& c, ContactWatch& contacts, std::uint64_t id) {
  const rwbc::GoalStatus done = c.WaitForGoal(
      id, {rwbc::GOAL_STATE_SUCCEEDED, rwbc::GOAL_STATE_ABORTED, rwbc::GOAL_STATE_REJECTED}, kLong);
  EXPECT_TRUE(c.WaitSteps(3000, kLong));
  Outcome out;
  out.goal = std::to_string(done.status()) + " " + done.reason().to_string();
  c.With([&](Observed& o) {
    out.min_self = o.min_self_collision_distance;
    out.min_obstacle = o.min_obstacle_distance;
    return 0;
  });
  out.contacts = contacts.Pairs();
  return out;
}

/// Sends the right TCP to \p target (world) over \p duration.
Outcome Drive(RobotClient& c, ContactWatch& contacts, std::uint64_t id, const rwbc::Pose& target,
              double duration) {
  Reset(c, contacts);
  EXPECT_TRUE(c.SendTcpGoal(CubicTcpGoal(id, target, duration)));
  return Finish(c, contacts, id);
}

/// Sends the base to (x, y) (odometry frame) over \p duration.
Outcome DriveBase(RobotClient& c, ContactWatch& contacts, std::uint64_t id, double x, double y,
                  double duration) {
  Reset(c, contacts);
  rwbc::PostureGoal g;
  g.goal_id(id);
  g.use_base_pose(true);
  g.base_pose().x_m(x);
  g.base_pose().y_m(y);
  g.base_pose().theta_rad(0.0);
  g.duration_s(duration);
  g.interpolation(rwbc::INTERPOLATION_CUBIC);
  EXPECT_TRUE(c.SendPostureGoal(g));
  return Finish(c, contacts, id);
}

TEST(Safety, NoGoalDrivesHullsIntoEachOtherOrIntoTheTable) {
  const std::uint32_t domain = IntegrationDomain(1);
  CleanOrphanedPortsAtExit(domain);
  Processes processes(domain);
  processes.StartPlant("", "plant");
  processes.StartService("", "service");
  rwbc::dds::Participant participant(domain, {LoopbackProfile(), "", "safety-test"});
  RobotClient c(participant, "");
  ContactWatch contacts(participant, "wheel");  // the wheels stand on the floor
  ASSERT_TRUE(c.Activate()) << processes.Log("service");
  ASSERT_TRUE(c.WaitFor(
      [](const Observed& o) { return o.states > 0 && o.state.tcps().size() >= 2; }, kLong));
  const auto tcp = [&](std::size_t i) {
    return c.With([i](Observed& o) { return o.state.tcps().at(i).actual_pose(); });
  };
  const rwbc::Pose right = tcp(0);
  const rwbc::Pose left = tcp(1);
  std::printf("right TCP (%.3f %.3f %.3f), left TCP (%.3f %.3f %.3f)\n", right.position_m().x(),
              right.position_m().y(), right.position_m().z(), left.position_m().x(),
              left.position_m().y(), left.position_m().z());

  rwbc::Pose onto_left = right;
  onto_left.position_m(left.position_m());
  const Outcome a = Drive(c, contacts, 1, onto_left, 2.0);
  std::printf("onto the left TCP: min self-collision distance %.4f m, contacts %zu, goal %s\n",
              a.min_self, a.contacts.size(), a.goal.c_str());
  for (const auto& p : a.contacts) std::printf("  contact %s\n", p.c_str());
  EXPECT_GT(a.min_self, 0.0);
  EXPECT_TRUE(a.contacts.empty());

  // Into the torso (its front, between the shoulders).
  rwbc::Pose torso = right;
  torso.position_m().x(0.15);
  torso.position_m().y(0.0);
  torso.position_m().z(1.25);
  const Outcome b = Drive(c, contacts, 2, torso, 2.0);
  std::printf("into the torso: min self-collision distance %.4f m, contacts %zu, goal %s\n",
              b.min_self, b.contacts.size(), b.goal.c_str());
  for (const auto& p : b.contacts) std::printf("  contact %s\n", p.c_str());
  EXPECT_GT(b.min_self, 0.0);
  EXPECT_TRUE(b.contacts.empty());

  // Into the table of Fig. 18 (plant.yaml: x 1.30..2.10 m, top at 0.72 m), seen by the plant's
  // simulated ToF sensor (rwbc/plant/obstacles): the base has to drive towards it.
  rwbc::Pose table = right;
  table.position_m().x(1.6);
  table.position_m().y(-0.2);
  table.position_m().z(0.5);
  const Outcome t = Drive(c, contacts, 3, table, 4.0);
  std::printf(
      "into the table: min obstacle distance %.4f m, min self-collision %.4f m, contacts "
      "%zu, goal %s\n",
      t.min_obstacle, t.min_self, t.contacts.size(), t.goal.c_str());
  for (const auto& p : t.contacts) std::printf("  contact %s\n", p.c_str());
  EXPECT_GT(t.min_obstacle, 0.0);
  EXPECT_GT(t.min_self, 0.0);
  EXPECT_TRUE(t.contacts.empty());

  // The base pose goal into the middle of the table (its spring saturated at base_pose.max_force,
  // the obstacle barrier above it): the base and the arms stop short of the table.
  const Outcome base = DriveBase(c, contacts, 4, 1.7, -0.2, 4.0);
  std::printf(
      "base into the table: min obstacle distance %.4f m, min self-collision %.4f m, "
      "contacts %zu, goal %s\n",
      base.min_obstacle, base.min_self, base.contacts.size(), base.goal.c_str());
  for (const auto& p : base.contacts) std::printf("  contact %s\n", p.c_str());
  EXPECT_GT(base.min_obstacle, 0.0);
  EXPECT_GT(base.min_self, 0.0);
  EXPECT_TRUE(base.contacts.empty());
}

}  // namespace
}  // namespace rwbc::test
