// Robot packages other than Justin's through the real processes: `rwbc-plant --robot DIR` and
// `rwbc-service --robot DIR` over DDS. The third-party URDFs stay in RWBC_SHARED_DIR; without
// them the tests skip with the reason.
#include <gtest/gtest.h>

#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "service_fixture.hpp"
#include "shared_models.hpp"

namespace rwbc::test {
namespace {

constexpr auto kLong = 90s;  // the lock-step plant runs below real time on a loaded host

class RobotPackageTest : public ::testing::Test {
 protected:
  void SetUp() override {
    RWBC_SKIP_WITHOUT_SHARED_MODELS();
    // The packages name their URDF as ${RWBC_SHARED_DIR}/models/...: the children inherit it.
    const std::string shared = std::filesystem::path(SharedModelsDir()).parent_path().string();
    setenv("RWBC_SHARED_DIR", shared.c_str(), 1);
    domain_ = IntegrationDomain(8);
    processes_ = std::make_unique<Processes>(domain_);
    participant_ = std::make_unique<rwbc::dds::Participant>(
        domain_, rwbc::dds::ParticipantOptions{LoopbackProfile(), "", "rwbc-package-test"});
  }
  void TearDown() override {
    client_.reset();
    participant_.reset();
    processes_.reset();
  }

  /// Plant and service on the package \p name of config/robots, ACTIVE.
  RobotClient& StartRobot(const std::string& name) {
    const std::string dir = std::string(RWBC_CONFIG_DIR) + "/robots/" + name;
    processes_->StartPlant("", "plant", true, {"--robot", dir});
    processes_->StartService("", "service", 500.0, {"--robot", dir});
    client_ = std::make_unique<RobotClient>(*participant_, "");
    EXPECT_TRUE(client_->Activate()) << processes_->Log("service") << processes_->Log("plant");
    return *client_;
  }

  /// The TCP \p name of the newest rwbc/state.
  static rwbc::TcpState Tcp(RobotClient& c, const std::string& name) {
    const auto named = [&name](const Observed& o) {
      for (const rwbc::TcpState& t : o.state.tcps()) {
        if (t.name().to_string() == name) return std::optional<rwbc::TcpState>(t);
      }
      return std::optional<rwbc::TcpState>();
    };
    EXPECT_TRUE(c.WaitFor([&](const Observed& o) { return o.states > 0 && named(o); }, kLong))
        << "no TCP " << name << " in rwbc/state";
    return c.With([&](Observed& o) { return named(o).value_or(rwbc::TcpState{}); });
  }

  std::uint32_t domain_{0};
  std::unique_ptr<Processes> processes_;
  std::unique_ptr<rwbc::dds::Participant> participant_;
  std::unique_ptr<RobotClient> client_;
};

// A package of a robot on a fixed base (no gaze, no hulls): the joints its plant reports and its
// TCPs.
struct FixedBase {
  const char* package;
  std::size_t joints;  ///< in the plant's description (a mimic joint is not one)
  std::vector<std::string> tcps;
  /// A posture goal on joints outside every TCP's chain (the TCPs hold their poses at level 1, so
  /// a goal on an arm joint is reached only in the arm's null space): a gripper, a head.
  std::vector<std::pair<std::string, double>> posture;
};

class FixedBasePackageTest : public RobotPackageTest,
                             public ::testing::WithParamInterface<FixedBase> {};

// KUKA iiwa14 (one arm), Franka Panda (one arm and a gripper whose second finger mimics the first)
// and Baxter (two arms with such grippers, a one-joint head): each holds still under gravity,
// reaches three TCP goals per TCP within 5 mm and 2 degrees and a posture goal (where it has
// joints outside the arms), and rejects a goal for a TCP it does not have and one with a NaN in
// its target, each with the reason, staying ACTIVE.
TEST_P(FixedBasePackageTest, HoldsStillReachesGoalsAndRejectsAnUnknownTcp) {
  const FixedBase& robot = GetParam();
  RobotClient& c = StartRobot(robot.package);
  ASSERT_TRUE(c.WaitFor([](const Observed& o) { return o.have_description; }, kLong));
  EXPECT_EQ(c.With([](Observed& o) { return o.description.joint_names().size(); }), robot.joints);
  const std::string& first_tcp = robot.tcps.front();
  const rwbc::TcpState first = Tcp(c, first_tcp);
  EXPECT_EQ(c.With([](Observed& o) { return o.state.tcps().size(); }), robot.tcps.size());
  const std::uint64_t step0 = c.With([](Observed& o) { return o.state.step(); });
  ASSERT_TRUE(c.WaitSteps(5000, kLong)) << processes_->Log("service");
  const rwbc::TcpState held = Tcp(c, first_tcp);
  const std::uint64_t step1 = c.With([](Observed& o) { return o.state.step(); });
  const rwbc::Vector3& a = first.actual_pose().position_m();
  const rwbc::Vector3& b = held.actual_pose().position_m();
  const double drift = std::hypot(b.x() - a.x(), b.y() - a.y(), b.z() - a.z());
  std::printf("%s: TCP %s drift over 5000 steps under gravity %.2e m (steps %llu to %llu)\n",
              robot.package, first_tcp.c_str(), drift, static_cast<unsigned long long>(step0),
              static_cast<unsigned long long>(step1));
  EXPECT_LT(drift, 1e-3);

  const std::vector<std::array<double, 3>> offsets{
      {0.05, 0.0, 0.0}, {0.0, 0.05, 0.03}, {-0.03, -0.04, -0.03}};
  std::uint64_t id = 1;
  for (const std::string& tcp : robot.tcps) {
    for (const auto& d : offsets) {
      const rwbc::Pose start = Tcp(c, tcp).actual_pose();
      ASSERT_TRUE(c.SendTcpGoal(CubicTcpGoal(id, Offset(start, d[0], d[1], d[2]), 1.5, tcp)));
      const rwbc::GoalStatus done = c.WaitForGoal(
          id, {rwbc::GOAL_STATE_SUCCEEDED, rwbc::GOAL_STATE_ABORTED, rwbc::GOAL_STATE_REJECTED},
          kLong);
      ASSERT_EQ(done.status(), rwbc::GOAL_STATE_SUCCEEDED) << tcp << ": " << done.reason();
      ASSERT_TRUE(c.WaitSteps(500, kLong));  // settled
      const rwbc::TcpState now = Tcp(c, tcp);
      const double e = Norm(now.position_error_m());
      const double r = Norm(now.orientation_error_rad());
      std::printf("%s: %s goal %llu (%.2f, %.2f, %.2f) m: error %.4f m, %.4f rad\n", robot.package,
                  tcp.c_str(), static_cast<unsigned long long>(id), d[0], d[1], d[2], e, r);
      EXPECT_LT(e, 0.005) << tcp;
      EXPECT_LT(r, 2.0 * M_PI / 180.0) << tcp;
      ++id;
    }
  }

  if (!robot.posture.empty()) {
    rwbc::PostureGoal g;
    g.goal_id(id);
    std::vector<rwbc::Name> names;
    std::vector<double> positions;
    for (const auto& [joint, position] : robot.posture) {
      names.emplace_back(joint.c_str());
      positions.push_back(position);
    }
    g.joint_names(names);
    g.joint_positions_rad(positions);
    g.duration_s(1.5);
    g.interpolation(rwbc::INTERPOLATION_CUBIC);
    ASSERT_TRUE(c.SendPostureGoal(g));
    const rwbc::GoalStatus done = c.WaitForGoal(
        id, {rwbc::GOAL_STATE_SUCCEEDED, rwbc::GOAL_STATE_ABORTED, rwbc::GOAL_STATE_REJECTED},
        kLong);
    ASSERT_EQ(done.status(), rwbc::GOAL_STATE_SUCCEEDED) << done.reason();
    std::printf("%s: posture goal %llu: largest joint error %.4f\n", robot.package,
                static_cast<unsigned long long>(id), done.orientation_error_rad());
    ++id;
  }

  ASSERT_TRUE(c.SendTcpGoal(CubicTcpGoal(id, Tcp(c, first_tcp).actual_pose(), 1.5, "no_such_tcp")));
  const rwbc::GoalStatus rejected = c.WaitForGoal(id, {rwbc::GOAL_STATE_REJECTED}, kLong);
  ASSERT_EQ(rejected.status(), rwbc::GOAL_STATE_REJECTED);
  EXPECT_NE(rejected.reason().to_string().find("unknown TCP"), std::string::npos)
      << rejected.reason();
  ++id;
  rwbc::Pose malformed = Tcp(c, first_tcp).actual_pose();
  malformed.position_m().y(std::numeric_limits<double>::quiet_NaN());
  ASSERT_TRUE(c.SendTcpGoal(CubicTcpGoal(id, malformed, 1.5, first_tcp)));
  const rwbc::GoalStatus nan_goal = c.WaitForGoal(id, {rwbc::GOAL_STATE_REJECTED}, kLong);
  ASSERT_EQ(nan_goal.status(), rwbc::GOAL_STATE_REJECTED);
  EXPECT_NE(nan_goal.reason().to_string().find("target_pose.position_m"), std::string::npos)
      << nan_goal.reason();
  EXPECT_EQ(c.With([](Observed& o) { return o.status.mode(); }), rwbc::SERVICE_MODE_ACTIVE);
}

INSTANTIATE_TEST_SUITE_P(
    Packages, FixedBasePackageTest,
    ::testing::Values(FixedBase{"iiwa14", 7, {"right"}, {}},
                      FixedBase{"panda", 8, {"right"}, {{"panda_finger_joint1", 0.035}}},
                      FixedBase{"baxter",
                                17,
                                {"right", "left"},
                                {{"head_pan", 0.3}, {"r_gripper_l_finger_joint", 0.015}}}),
    [](const ::testing::TestParamInfo<FixedBase>& p) { return std::string(p.param.package); });

// Baxter's arms avoid each other (its collision.yaml: sphere-swept hulls from the URDF's collision
// cylinders): both TCPs sent across the middle, onto each other's side, stop short. The smallest
// hull distance the controller reports stays positive, the plant reports no contact between the
// arms, and neither goal succeeds.
TEST_F(RobotPackageTest, BaxterArmsSentAcrossEachOtherStopShort) {
  RobotClient& c = StartRobot("baxter");
  ContactWatch contacts(*participant_);
  const rwbc::Pose right = Tcp(c, "right").actual_pose();
  const rwbc::Pose left = Tcp(c, "left").actual_pose();
  c.With([](Observed& o) {
    o.min_self_collision_distance = std::numeric_limits<double>::infinity();
    return 0;
  });
  rwbc::Pose right_goal = right;
  right_goal.position_m().x(0.75);
  right_goal.position_m().y(0.1);
  right_goal.position_m().z(0.0);
  rwbc::Pose left_goal = left;
  left_goal.position_m().x(0.75);
  left_goal.position_m().y(-0.1);
  left_goal.position_m().z(0.0);
  ASSERT_TRUE(c.SendTcpGoal(CubicTcpGoal(1, right_goal, 2.0, "right")));
  ASSERT_TRUE(c.SendTcpGoal(CubicTcpGoal(2, left_goal, 2.0, "left")));
  const std::vector<rwbc::GoalState> ended{rwbc::GOAL_STATE_SUCCEEDED, rwbc::GOAL_STATE_ABORTED,
                                           rwbc::GOAL_STATE_REJECTED};
  const rwbc::GoalStatus a = c.WaitForGoal(1, ended, kLong);
  const rwbc::GoalStatus b = c.WaitForGoal(2, ended, kLong);
  ASSERT_TRUE(c.WaitSteps(1000, kLong));
  const double min_self = c.With([](Observed& o) { return o.min_self_collision_distance; });
  std::printf("baxter: arms across each other: smallest hull distance %.4f m; right %s, left %s\n",
              min_self, a.reason().to_string().c_str(), b.reason().to_string().c_str());
  EXPECT_GT(min_self, 0.0);
  EXPECT_LT(min_self, 0.15) << "the hulls never came within the activation distance";
  EXPECT_EQ(a.status(), rwbc::GOAL_STATE_ABORTED) << a.reason();
  EXPECT_EQ(b.status(), rwbc::GOAL_STATE_ABORTED) << b.reason();
  const auto side = [](const std::string& link) {
    return link.rfind("right", 0) == 0 || link.rfind("r_", 0) == 0  ? 'r'
           : link.rfind("left", 0) == 0 || link.rfind("l_", 0) == 0 ? 'l'
                                                                    : '-';
  };
  for (const std::string& pair : contacts.Pairs()) {
    const std::size_t cut = pair.find(" / ");
    const char sa = side(pair.substr(0, cut));
    const char sb = side(pair.substr(cut + 3));
    EXPECT_FALSE(sa != '-' && sb != '-' && sa != sb) << "the arms touched: " << pair;
    if (sa == sb)
      std::printf("baxter: contact within one arm (no hulls there): %s\n", pair.c_str());
  }
}

// One arm folded onto itself: the TCP sent to a point next to the arm's own lower links (its hulls,
// from rwbc-model init, keep the links apart). The smallest hull distance stays positive and no new
// plant contact appears between links (the pairs in contact at rest, before the goal, are the
// plant's coarse geometry touching itself at the joints).
struct FoldedArm {
  const char* package;
  std::array<double, 3> target;  ///< world: next to the arm's lower links, clear of the floor
};

class SelfCollisionPackageTest : public RobotPackageTest,
                                 public ::testing::WithParamInterface<FoldedArm> {};

TEST_P(SelfCollisionPackageTest, ATcpSentOntoItsOwnBaseStopsShort) {
  const FoldedArm& arm = GetParam();
  RobotClient& c = StartRobot(arm.package);
  ContactWatch contacts(*participant_);
  ASSERT_TRUE(c.WaitSteps(500, kLong));
  const std::set<std::string> at_rest = contacts.Pairs();
  contacts.Clear();
  c.With([](Observed& o) {
    o.min_self_collision_distance = std::numeric_limits<double>::infinity();
    return 0;
  });
  rwbc::Pose goal = Tcp(c, "right").actual_pose();
  goal.position_m().x(arm.target[0]);
  goal.position_m().y(arm.target[1]);
  goal.position_m().z(arm.target[2]);
  ASSERT_TRUE(c.SendTcpGoal(CubicTcpGoal(1, goal, 2.0, "right")));
  const rwbc::GoalStatus done = c.WaitForGoal(
      1, {rwbc::GOAL_STATE_SUCCEEDED, rwbc::GOAL_STATE_ABORTED, rwbc::GOAL_STATE_REJECTED}, kLong);
  ASSERT_TRUE(c.WaitSteps(1000, kLong));
  const double min_self = c.With([](Observed& o) { return o.min_self_collision_distance; });
  std::printf("%s: TCP onto its own base: smallest hull distance %.4f m; goal %s (%s)\n",
              arm.package, min_self,
              done.status() == rwbc::GOAL_STATE_SUCCEEDED ? "SUCCEEDED" : "not reached",
              done.reason().to_string().c_str());
  EXPECT_GT(min_self, 0.0);
  EXPECT_LT(min_self, 0.1) << "the hulls never came near each other: the goal tested nothing";
  for (const std::string& pair : contacts.Pairs()) {
    EXPECT_TRUE(at_rest.count(pair) > 0) << "links touched: " << pair;
  }
}

INSTANTIATE_TEST_SUITE_P(Packages, SelfCollisionPackageTest,
                         ::testing::Values(FoldedArm{"iiwa14", {-0.12, 0.0, 0.30}},
                                           FoldedArm{"panda", {0.12, 0.0, 0.15}}),
                         [](const ::testing::TestParamInfo<FoldedArm>& p) {
                           return std::string(p.param.package);
                         });

}  // namespace
}  // namespace rwbc::test
