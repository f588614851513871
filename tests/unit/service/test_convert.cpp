// msg <-> core converters of rwbc-service on the Justin model.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "justin_config.hpp"
#include "rwbc/config/robot_config.hpp"
#include "rwbc/core/controller/controller.hpp"
#include "rwbc/core/model/algorithms.hpp"
#include "rwbc/service/convert.hpp"
#include "rwbc/service/gaze.hpp"

namespace {

namespace core = rwbc::core;
namespace svc = rwbc::service;
const std::string kDir = std::string(RWBC_CONFIG_DIR) + "/robots/justin";
const double kNan = std::numeric_limits<double>::quiet_NaN();

class Convert : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    model_ = std::make_unique<core::Model>(core::Model::FromUrdfFile(
        kDir + "/justin.urdf", rwbc::config::LoadModelOptions(kDir + "/model.yaml", true)));
    controller_ = std::make_unique<core::Controller>(core::Controller::Configure(
        *model_, rwbc::config::ControllerStructure(
                     rwbc::config::LoadRobotDescriptionConfig(kDir + "/model.yaml"), *model_)));
    ws_ = std::make_unique<core::Workspace>(*model_);
  }
  static void TearDownTestSuite() {
    ws_.reset();
    controller_.reset();
    model_.reset();
  }
  svc::JointMapping Map() const {
    return svc::JointMapping::FromModel(*model_, *controller_, rwbc_test::JustinController(), 4);
  }
  svc::TcpGoalContext Context() const {
    core::ForwardKinematics(*model_, *ws_, Eigen::VectorXd::Zero(model_->nv()));
    svc::TcpGoalContext c;
    c.model = model_.get();
    c.X_WF = &ws_->X_WF;
    c.tcp_names = {"right", "left"};
    c.tcp_frames = {"right_tcp", "left_tcp"};
    c.reach_frame = model_->FrameIndex("base_link");
    return c;
  }
  static rwbc::TcpGoal Goal() {
    rwbc::TcpGoal g;
    g.goal_id(1);
    g.tcp_name("right");
    g.reference_frame("world");
    g.target_pose().position_m().x(0.6);
    g.target_pose().position_m().z(1.2);
    g.target_pose().orientation().w(1.0);
    g.duration_s(1.0);
    g.interpolation(rwbc::INTERPOLATION_CUBIC);
    return g;
  }
  static std::unique_ptr<core::Model> model_;
  static std::unique_ptr<core::Controller> controller_;
  static std::unique_ptr<core::Workspace> ws_;
};
std::unique_ptr<core::Model> Convert::model_;
std::unique_ptr<core::Controller> Convert::controller_;
std::unique_ptr<core::Workspace> Convert::ws_;

TEST_F(Convert, JointMappingFromModelHas43JointsAndPositionNeck) {
  const svc::JointMapping map = Map();
  ASSERT_EQ(map.size(), 43U);
  int position = 0;
  for (std::size_t i = 0; i < map.size(); ++i) {
    if (map.plant_modes[i] == rwbc::JOINT_MODE_POSITION) {
      ++position;
      EXPECT_EQ(map.plant_names[i].rfind("neck_joint_", 0), 0U) << map.plant_names[i];
      EXPECT_GE(map.position_slot_of_plant[i], 0);
    }
  }
  EXPECT_EQ(position, 2);
  for (int b : map.base_coordinates) EXPECT_GE(b, 0);
}

TEST_F(Convert, JointMappingRejectsUnknownMissingAndModeMismatch) {
  const svc::JointMapping ok = Map();
  auto names = ok.plant_names;
  auto modes = ok.plant_modes;
  names[3] = "no_such_joint";
  EXPECT_THROW(svc::JointMapping::Resolve(*model_, *controller_, rwbc_test::JustinController(),
                                          names, modes, 4),
               std::invalid_argument);
  names = ok.plant_names;
  names.pop_back();
  modes.pop_back();
  try {
    svc::JointMapping::Resolve(*model_, *controller_, rwbc_test::JustinController(), names, modes,
                               4);
    FAIL() << "a missing joint was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(ok.plant_names.back()), std::string::npos) << e.what();
  }
  modes = ok.plant_modes;
  modes[0] = rwbc::JOINT_MODE_POSITION;
  EXPECT_THROW(svc::JointMapping::Resolve(*model_, *controller_, rwbc_test::JustinController(),
                                          ok.plant_names, modes, 4),
               std::invalid_argument);
  // Another order is fine and maps by name.
  names = ok.plant_names;
  modes = ok.plant_modes;
  std::swap(names[0], names[1]);
  std::swap(modes[0], modes[1]);
  const auto swapped = svc::JointMapping::Resolve(*model_, *controller_,
                                                  rwbc_test::JustinController(), names, modes, 4);
  EXPECT_EQ(swapped.coordinate_of_plant[0], ok.coordinate_of_plant[1]);
}

TEST_F(Convert, SensorsToStateMapsByNameAndRotatesTheBaseTwist) {
  const svc::JointMapping map = Map();
  rwbc::SensorState s;
  s.sim_time_s(1.5);
  for (std::size_t i = 0; i < map.size(); ++i) {
    s.positions_rad().push_back(0.01 * static_cast<double>(i));
    s.velocities_rad_per_s().push_back(-0.02 * static_cast<double>(i));
  }
  s.base_odometry().x_m(1.0);
  s.base_odometry().y_m(2.0);
  s.base_odometry().theta_rad(M_PI / 2);
  s.base_twist().vx_m_per_s(0.5);  // forward in the base frame = +y in the world
  s.base_twist().vtheta_rad_per_s(0.1);
  core::RobotState state = controller_->MakeState();
  ASSERT_EQ(svc::SensorsToState(s, map, state), "");
  EXPECT_EQ(state.time, 1.5);
  for (std::size_t i = 0; i < map.size(); ++i) {
    EXPECT_EQ(state.q(map.coordinate_of_plant[i]), 0.01 * static_cast<double>(i));
    EXPECT_EQ(state.v(map.coordinate_of_plant[i]), -0.02 * static_cast<double>(i));
  }
  EXPECT_EQ(state.q(map.base_coordinates[0]), 1.0);
  EXPECT_EQ(state.q(map.base_coordinates[2]), M_PI / 2);
  EXPECT_NEAR(state.v(map.base_coordinates[0]), 0.0, 1e-12);
  EXPECT_NEAR(state.v(map.base_coordinates[1]), 0.5, 1e-12);
  EXPECT_EQ(state.v(map.base_coordinates[2]), 0.1);

  // A rejected sample leaves the state as it was, also the joints before the bad entry.
  rwbc::SensorState bad = s;
  for (std::size_t i = 0; i < map.size(); ++i) bad.positions_rad()[i] += 1.0;
  bad.sim_time_s(2.0);
  bad.positions_rad()[5] = kNan;
  const core::RobotState before = state;
  EXPECT_NE(svc::SensorsToState(bad, map, state).find("positions_rad[5] (" + map.plant_names[5]),
            std::string::npos);
  EXPECT_EQ(state.q, before.q);
  EXPECT_EQ(state.v, before.v);
  EXPECT_EQ(state.time, before.time);
  bad = s;
  for (std::size_t i = 0; i < map.size(); ++i) bad.positions_rad()[i] += 1.0;
  bad.base_twist().vy_m_per_s(kNan);
  EXPECT_NE(svc::SensorsToState(bad, map, state).find("base_odometry / base_twist"),
            std::string::npos);
  EXPECT_EQ(state.q, before.q);
  bad = s;
  bad.velocities_rad_per_s().pop_back();
  EXPECT_NE(svc::SensorsToState(bad, map, state).find("velocities_rad_per_s has 42"),
            std::string::npos);
  // The measured leg lengths reach the controller's state (the ICR geometry and the leg
  // admittance follow them); none = not measured; a wrong count or a NaN is refused.
  ASSERT_EQ(state.leg_length.size(), 4);
  EXPECT_FALSE(state.leg_length.allFinite()) << "the sample has no leg lengths: not measured";
  rwbc::SensorState legs = s;
  legs.leg_lengths_m({0.01, 0.02, 0.03, 0.04});
  EXPECT_EQ(svc::SensorsToState(legs, map, state), "");
  EXPECT_EQ(state.leg_length(2), 0.03);
  legs.leg_lengths_m({0.01, 0.02});
  EXPECT_NE(
      svc::SensorsToState(legs, map, state).find("leg_lengths_m has 2 entries, expected 0 or 4"),
      std::string::npos);
  EXPECT_EQ(state.leg_length(2), 0.03);
  legs.leg_lengths_m({0.01, kNan, 0.03, 0.04});
  EXPECT_NE(svc::SensorsToState(legs, map, state).find("leg_lengths_m[1] is"), std::string::npos);
  legs.leg_lengths_m({});
  EXPECT_EQ(svc::SensorsToState(legs, map, state), "");
  EXPECT_FALSE(state.leg_length.allFinite());
}

TEST_F(Convert, CommandToActuatorTorquesNeckPositionsBaseVelocity) {
  const svc::JointMapping map = Map();
  core::Command cmd = controller_->MakeCommand();
  for (int k = 0; k < model_->nv(); ++k) cmd.tau(k) = 0.1 * k;
  cmd.position.setConstant(0.25);
  cmd.base_velocity_P = {0.1, -0.2, 0.3};
  rwbc::ActuatorCommand out;
  svc::CommandToActuator(cmd, map, 42, out);
  EXPECT_EQ(out.step(), 42U);
  EXPECT_FALSE(out.brake());
  ASSERT_EQ(out.torques_nm().size(), map.size());
  for (std::size_t i = 0; i < map.size(); ++i) {
    if (map.plant_modes[i] == rwbc::JOINT_MODE_POSITION) {
      EXPECT_EQ(out.positions_rad()[i], 0.25);
      EXPECT_EQ(out.torques_nm()[i], 0.0);
    } else {
      EXPECT_EQ(out.torques_nm()[i], 0.1 * map.coordinate_of_plant[i]);
    }
    EXPECT_EQ(out.modes()[i], map.plant_modes[i]);
  }
  EXPECT_EQ(out.base_velocity().vy_m_per_s(), -0.2);
  // The leg admittance's velocities reach the plant (until the fix they were always 0, so the
  // leg repulsion of Fig. 13 never moved a leg through the service).
  ASSERT_EQ(cmd.leg_velocity.size(), 4);
  cmd.leg_velocity << 0.01, -0.02, 0.03, -0.04;
  svc::CommandToActuator(cmd, map, 42, out);
  ASSERT_EQ(out.leg_velocities_m_per_s().size(), 4U);
  EXPECT_EQ(out.leg_velocities_m_per_s()[1], -0.02);
  EXPECT_EQ(out.leg_velocities_m_per_s()[3], -0.04);
  svc::BrakeActuator(map, 43, out);
  EXPECT_EQ(out.leg_velocities_m_per_s()[1], 0.0);
  EXPECT_TRUE(out.brake());
  EXPECT_EQ(out.step(), 43U);
}

TEST_F(Convert, ValidTcpGoalIsAcceptedInWorldAndInAModelFrame) {
  svc::TcpTarget t;
  ASSERT_FALSE(svc::ToTcpTarget(Goal(), Context(), t).has_value());
  EXPECT_EQ(t.side, core::Side::kRight);
  EXPECT_DOUBLE_EQ(t.X_W.p_W.x(), 0.6);
  rwbc::TcpGoal g = Goal();
  g.tcp_name("left_tcp");
  g.reference_frame("base_link");
  g.interpolation(rwbc::INTERPOLATION_STREAMED);
  g.duration_s(0.0);
  ASSERT_FALSE(svc::ToTcpTarget(g, Context(), t).has_value());
  EXPECT_EQ(t.side, core::Side::kLeft);
  EXPECT_TRUE(t.streamed);
  const Eigen::Vector3d base = ws_->X_WF[model_->FrameIndex("base_link")].translation();
  EXPECT_NEAR(t.X_W.p_W.z(), base.z() + 1.2, 1e-12);
}

TEST_F(Convert, MalformedTcpGoalsNameTheField) {
  const struct {
    const char* what;
    std::function<void(rwbc::TcpGoal&)> spoil;
    const char* field;
  } cases[] = {
      {"NaN", [](rwbc::TcpGoal& g) { g.target_pose().position_m().y(kNan); },
       "target_pose.position_m"},
      {"inf", [](rwbc::TcpGoal& g) { g.target_pose().position_m().y(INFINITY); },
       "target_pose.position_m"},
      {"non-unit", [](rwbc::TcpGoal& g) { g.target_pose().orientation().w(1.01); },
       "target_pose.orientation has norm"},
      {"unknown TCP", [](rwbc::TcpGoal& g) { g.tcp_name("nose"); }, "tcp_name = 'nose'"},
      {"zero duration", [](rwbc::TcpGoal& g) { g.duration_s(0.0); }, "duration_s = 0"},
      {"negative duration", [](rwbc::TcpGoal& g) { g.duration_s(-2.0); }, "duration_s = -2"},
      {"too long", [](rwbc::TcpGoal& g) { g.duration_s(1e6); }, "duration_s = 1e+06"},
      {"far", [](rwbc::TcpGoal& g) { g.target_pose().position_m().x(30.0); },
       "outside the workspace"},
      {"frame", [](rwbc::TcpGoal& g) { g.reference_frame("moon"); }, "reference_frame = 'moon'"},
      {"goal id", [](rwbc::TcpGoal& g) { g.goal_id(0); }, "goal_id"},
  };
  for (const auto& c : cases) {
    rwbc::TcpGoal g = Goal();
    c.spoil(g);
    svc::TcpTarget t;
    const auto why = svc::ToTcpTarget(g, Context(), t);
    ASSERT_TRUE(why.has_value()) << c.what;
    EXPECT_NE(why->find(c.field), std::string::npos) << c.what << ": " << *why;
  }
  // Within 1e-3 of unit is accepted (and normalised).
  rwbc::TcpGoal g = Goal();
  g.target_pose().orientation().w(1.0009);
  svc::TcpTarget t;
  EXPECT_FALSE(svc::ToTcpTarget(g, Context(), t).has_value());
  EXPECT_NEAR(t.X_W.q_WF.norm(), 1.0, 1e-12);
}

TEST_F(Convert, PostureGoalValidation) {
  rwbc::PostureGoal g;
  g.goal_id(3);
  g.joint_names({"neck_joint_1", "torso_joint_1"});
  g.joint_positions_rad({0.2, 0.1});
  g.duration_s(1.0);
  svc::PostureTarget t;
  const auto base = Map().base_coordinates;
  ASSERT_FALSE(svc::ToPostureTarget(g, *model_, base, true, {}, t).has_value());
  EXPECT_EQ(t.coordinates.size(), 2U);
  rwbc::PostureGoal bad = g;
  bad.joint_positions_rad({0.2});
  EXPECT_NE(svc::ToPostureTarget(bad, *model_, base, true, {}, t)->find("joint_positions_rad"),
            std::string::npos);
  bad = g;
  bad.joint_positions_rad({0.2, 100.0});
  EXPECT_NE(svc::ToPostureTarget(bad, *model_, base, true, {}, t)->find("torso_joint_1"),
            std::string::npos);
  bad = g;
  bad.joint_names({"neck_joint_1", "base_x_joint"});
  EXPECT_NE(svc::ToPostureTarget(bad, *model_, base, true, {}, t)->find("not a controlled joint"),
            std::string::npos);
  bad = g;
  bad.joint_names({"neck_joint_1", "neck_joint_1"});
  EXPECT_NE(svc::ToPostureTarget(bad, *model_, base, true, {}, t)->find("repeated"),
            std::string::npos);
}

// Torso and base targets far away: without a bound, a torso target 1e307 m away made the torso
// spring's force infinite (it has no saturation) and the step's torques NaN.
TEST_F(Convert, PostureGoalTorsoAndBaseTargetsMustBeWithinReach) {
  svc::GoalLimits limits;  // max_distance_m 2.5, max_base_distance_m 10
  limits.reach_frame = "base_link";
  svc::PostureReach reach;
  reach.reach_origin_W = {1.0, 2.0, 0.0};
  reach.base_xy_W = {1.0, 2.0};
  const auto base = Map().base_coordinates;
  rwbc::PostureGoal g;
  g.goal_id(4);
  g.duration_s(1.0);
  g.use_torso_pose(true);
  g.torso_pose().orientation().w(1.0);
  g.torso_pose().position_m().x(1.5);
  g.torso_pose().position_m().y(2.0);
  g.torso_pose().position_m().z(1.0);
  g.use_base_pose(true);
  g.base_pose().x_m(9.0);  // 8 m from the base
  g.base_pose().y_m(2.0);
  svc::PostureTarget t;
  ASSERT_FALSE(svc::ToPostureTarget(g, *model_, base, true, limits, t, nullptr, &reach));
  EXPECT_TRUE(t.use_torso);
  EXPECT_TRUE(t.use_base);

  rwbc::PostureGoal bad = g;
  bad.torso_pose().position_m().x(1e307);
  auto why = svc::ToPostureTarget(bad, *model_, base, true, limits, t, nullptr, &reach);
  ASSERT_TRUE(why.has_value());
  EXPECT_NE(why->find("torso_pose.position_m is 1e+307 m from the robot (base_link)"),
            std::string::npos)
      << *why;
  bad = g;
  bad.base_pose().x_m(12.0);  // 11 m
  why = svc::ToPostureTarget(bad, *model_, base, true, limits, t, nullptr, &reach);
  ASSERT_TRUE(why.has_value());
  EXPECT_NE(why->find("base_pose is 11 m from where the base is: expected <= 10 m"),
            std::string::npos)
      << *why;
  // Without a reach (the robot's position unknown) only the numbers are checked.
  EXPECT_FALSE(svc::ToPostureTarget(bad, *model_, base, true, limits, t).has_value());
}

rwbc::Parameter P(const std::string& name, std::vector<double> v) {
  rwbc::Parameter p;
  p.name(name);
  p.values(v);
  return p;
}

TEST(GainConvert, ValidSetAppliedInvalidSetsRejectedWhole) {
  const core::ParameterSet current = core::ParameterSet::Defaults();
  rwbc::GainUpdate u;
  u.ramp_time_s(0.5);
  u.parameters(
      {P("cartesian.right.stiffness_translational", {1000.0}), P("posture.stiffness", {20.0})});
  core::ParameterSet out = current;
  ASSERT_FALSE(svc::ToParameterSet(u, current, 10.0, out).has_value());
  EXPECT_EQ(out[core::ParamId::kCartesianRightStiffnessTranslational], 1000.0);
  EXPECT_EQ(out[core::ParamId::kPostureStiffness], 20.0);

  const struct {
    rwbc::Parameter bad;
    const char* field;
  } cases[] = {
      {P("cartesian.right.stiffness_translational", {-1.0}), "stiffness_translational"},
      {P("cartesian.right.stiffnes", {1.0}), "parameters[1].name = 'cartesian.right.stiffnes'"},
      {P("posture.stiffness", {kNan}), "posture.stiffness) = nan"},
      {P("posture.stiffness", {1.0, 2.0}), "2 values, expected 1"},
      {P("posture.stiffness", {}), "0 values, expected 1"},
      {P("torso.weight", {1.0}), ""},  // valid: control case below
  };
  for (const auto& c : cases) {
    rwbc::GainUpdate bad;
    bad.ramp_time_s(0.1);
    bad.parameters({P("cartesian.left.stiffness_translational", {900.0}), c.bad});
    core::ParameterSet result = current;
    const auto why = svc::ToParameterSet(bad, current, 10.0, result);
    if (std::string(c.field).empty()) {
      EXPECT_FALSE(why.has_value());
      continue;
    }
    ASSERT_TRUE(why.has_value()) << c.field;
    EXPECT_NE(why->find(c.field), std::string::npos) << *why;
    EXPECT_EQ(result.values, current.values) << "a rejected set changed something";
  }
  rwbc::GainUpdate repeated;
  repeated.parameters({P("posture.stiffness", {1.0}), P("posture.stiffness", {2.0})});
  EXPECT_NE(svc::ToParameterSet(repeated, current, 10.0, out)->find("repeated"), std::string::npos);
  rwbc::GainUpdate ramp;
  ramp.parameters({P("posture.stiffness", {1.0})});
  ramp.ramp_time_s(-1.0);
  EXPECT_NE(svc::ToParameterSet(ramp, current, 10.0, out)->find("ramp_time_s"), std::string::npos);
  rwbc::GainUpdate empty;
  EXPECT_TRUE(svc::ToParameterSet(empty, current, 10.0, out).has_value());
}

TEST(GainConvert, ParameterMessages) {
  const auto msgs = svc::ToMsgParameters(core::ParameterSet::Defaults());
  EXPECT_EQ(msgs.size(), std::min<std::size_t>(core::kNumParams, rwbc::MAX_PARAMS));
  EXPECT_EQ(msgs[0].values().size(), 1U);
}

TEST_F(Convert, ObstaclesValidatedAllOrNothingAndPlacedInTheWorld) {
  core::ForwardKinematics(*model_, *ws_, Eigen::VectorXd::Zero(model_->nv()));
  rwbc::ObstacleArray a;
  a.frame_name("base_link");
  rwbc::Obstacle o;
  o.id(5);
  o.kind(rwbc::OBSTACLE_KIND_CAPSULE);
  o.pose().position_m().x(1.0);
  o.pose().orientation().w(1.0);
  o.dimensions_m().x(0.1);
  o.dimensions_m().z(0.4);
  a.obstacles().push_back(o);
  svc::ObstacleSet set;
  ASSERT_FALSE(svc::ToObstacleSet(a, *model_, &ws_->X_WF, set).has_value());
  ASSERT_EQ(set.count, 1);
  EXPECT_EQ(set.ids[0], 5U);
  EXPECT_EQ(set.shapes[0].type, core::ObstacleShape::Type::kCapsule);
  EXPECT_DOUBLE_EQ(set.shapes[0].half_length, 0.2);
  const Eigen::Vector3d expected =
      ws_->X_WF[static_cast<std::size_t>(model_->FrameIndex("base_link"))] *
      Eigen::Vector3d(1.0, 0.0, 0.0);
  EXPECT_LT((set.shapes[0].X_WO.translation() - expected).norm(), 1e-12);

  struct Case {
    const char* field;
    std::function<void(rwbc::ObstacleArray&)> spoil;
  };
  const std::vector<Case> cases = {
      {"frame_name = 'nowhere'", [](rwbc::ObstacleArray& m) { m.frame_name("nowhere"); }},
      {"obstacles[0].kind = 9",
       [](rwbc::ObstacleArray& m) { m.obstacles()[0].kind(static_cast<rwbc::ObstacleKind>(9)); }},
      {"obstacles[0].pose.position_m",
       [](rwbc::ObstacleArray& m) { m.obstacles()[0].pose().position_m().y(kNan); }},
      {"obstacles[0].pose.orientation",
       [](rwbc::ObstacleArray& m) { m.obstacles()[0].pose().orientation().w(2.0); }},
      {"obstacles[0].dimensions_m.x = -0.1: capsule radius",
       [](rwbc::ObstacleArray& m) { m.obstacles()[0].dimensions_m().x(-0.1); }},
      {"obstacles[0].dimensions_m.z = nan: capsule cap distance",
       [](rwbc::ObstacleArray& m) { m.obstacles()[0].dimensions_m().z(kNan); }},
  };
  for (const Case& c : cases) {
    rwbc::ObstacleArray bad = a;
    c.spoil(bad);
    svc::ObstacleSet kept = set;
    const auto why = svc::ToObstacleSet(bad, *model_, &ws_->X_WF, kept);
    ASSERT_TRUE(why.has_value()) << c.field;
    EXPECT_NE(why->find(c.field), std::string::npos) << *why;
    EXPECT_EQ(kept.count, 1) << "a rejected sample changed the set";
  }
  // A robot frame needs a state to be placed.
  EXPECT_NE(svc::ToObstacleSet(a, *model_, nullptr, set)->find("no robot state"),
            std::string::npos);
}

TEST_F(Convert, MergeKeepsTheNearestObstacles) {
  svc::ObstacleSet near;
  svc::ObstacleSet far;
  for (int i = 0; i < 10; ++i) {
    near.shapes[static_cast<std::size_t>(i)].X_WO.translation() = Eigen::Vector3d(1.0 + i, 0, 0);
    near.shapes[static_cast<std::size_t>(i)].radius = 0.1;
    near.ids[static_cast<std::size_t>(i)] = static_cast<std::uint32_t>(i);
    far.shapes[static_cast<std::size_t>(i)].X_WO.translation() = Eigen::Vector3d(0, 5.5 + i, 0);
    far.shapes[static_cast<std::size_t>(i)].radius = 0.1;
    far.ids[static_cast<std::size_t>(i)] = static_cast<std::uint32_t>(100 + i);
  }
  near.count = 10;
  far.count = 10;
  core::Obstacles out;
  std::array<svc::ObstacleOrigin, core::Obstacles::kCapacity> origin{};
  EXPECT_EQ(svc::MergeObstacles({&near, &far}, Eigen::Vector3d::Zero(), out, origin), 4);
  EXPECT_EQ(out.count, core::Obstacles::kCapacity);
  int from_near = 0;
  for (int i = 0; i < out.count; ++i) from_near += origin[static_cast<std::size_t>(i)].source == 0;
  EXPECT_EQ(from_near, 10);  // surface distances 0.9..9.9 m vs 5.4..14.4 m: the 4 farthest go
  far.count = 0;
  EXPECT_EQ(svc::MergeObstacles({&near, &far}, Eigen::Vector3d::Zero(), out, origin), 0);
  EXPECT_EQ(out.count, 10);
}

TEST_F(Convert, GazeSolverPointsTheHeadRayAtTheTarget) {
  const svc::GazeConfig config =
      svc::LoadServiceConfig(std::string(RWBC_CONFIG_DIR) + "/robots/justin/service.yaml").gaze;
  const svc::GazeSolver gaze(*model_, config);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(model_->nv());
  q(model_->CoordinateIndex("torso_joint_1")) = 0.2;
  q(model_->CoordinateIndex("torso_joint_2")) = 0.3;
  q(model_->CoordinateIndex("torso_joint_3")) = 0.6;
  core::ForwardKinematics(*model_, *ws_, q);
  const Eigen::Vector3d target(1.5, 0.8, 0.8);
  const svc::GazeSolution s = gaze.Solve(*ws_, target, {0.0, 0.0});
  EXPECT_LT(s.error_rad, 1e-6);
  EXPECT_FALSE(s.clamped[0] || s.clamped[1]);
  // The solver's ray agrees with full forward kinematics of the head frame at the solution.
  q(gaze.coordinates()[0]) = s.q[0];
  q(gaze.coordinates()[1]) = s.q[1];
  core::ForwardKinematics(*model_, *ws_, q);
  const Eigen::Isometry3d& X = ws_->X_WF[static_cast<std::size_t>(model_->FrameIndex("head_link"))];
  const Eigen::Vector3d eye = X * config.eye_F;
  const Eigen::Vector3d dir = X.linear() * config.direction_F;
  EXPECT_LT(std::acos(std::min(1.0, dir.dot((target - eye).normalized()))), 1e-6);
  // Behind the robot: held at a limit, the error left reported.
  const svc::GazeSolution behind = gaze.Solve(*ws_, Eigen::Vector3d(-2.0, -0.5, 1.4), s.q);
  EXPECT_TRUE(behind.clamped[0] || behind.clamped[1]);
  EXPECT_GT(behind.error_rad, 0.5);
  svc::GazeConfig swapped = config;
  std::swap(swapped.joints[0], swapped.joints[1]);
  EXPECT_THROW(svc::GazeSolver(*model_, swapped), std::invalid_argument);
}

}  // namespace
