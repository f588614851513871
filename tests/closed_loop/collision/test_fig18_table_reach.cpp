// Paper Fig. 18 (METHOD.md §6, §12, §13): Justin with the full controller on the ODE plant
// reaches for an object on a table with a cubic 6-DOF TCP trajectory. The table is a world box
// of the plant (contacts are reported) and a box in References::obstacles for the controller
// (§6: repels the base hulls and the arm hulls).
//   - the right TCP reaches the object (final error reported and bounded);
//   - no contact between the robot and the table, every obstacle distance > 0;
//   - the base is repelled by the table: it stops short of where it goes without the obstacle
//     (that run has no table in the plant either), with the obstacle task active on the base.
// A second test (§6): a sphere obstacle driven into the base from the side → the base gives
// way, the distance stays > 0 and the obstacle task is active.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "justin_collision.hpp"
#include "rwbc/core/algorithms.hpp"
#include "rwbc/core/controller.hpp"
#include "rwbc/plant_sim/plant_sim.hpp"

namespace {

using rwbc::plant_sim::ActuatorInput;
using rwbc::plant_sim::PlantConfig;
using rwbc::plant_sim::PlantSim;
namespace core = rwbc::core;

const std::string kUrdf = std::string(RWBC_CONFIG_DIR) + "/robots/justin/justin.urdf";
const char* const kModules[] = {"fl", "fr", "rl", "rr"};

// The table: front face at x = kTableFront, top at kTableHeight, in front of the robot.
constexpr double kTableFront = 0.65;  // m
constexpr double kTableDepth = 0.6;   // m
constexpr double kTableWidth = 1.4;   // m
constexpr double kTableHeight = 0.72;
constexpr double kReachDuration = 4.0;  // s, cubic (the paper took ~13 s)
constexpr double kSettle = 2.0;         // s after the trajectory

// The initial posture of the closed-loop fixture (arms in front, torso bent).
const std::vector<std::pair<std::string, double>> kInitial = {
    {"torso_joint_2", 0.2},     {"torso_joint_3", 0.6},     {"torso_joint_4", -0.8},
    {"right_arm_joint_1", 0.3}, {"right_arm_joint_2", 0.6}, {"right_arm_joint_3", 0.2},
    {"right_arm_joint_4", 1.3}, {"right_arm_joint_5", 0.3}, {"right_arm_joint_6", 0.4},
    {"right_arm_joint_7", 0.3}, {"left_arm_joint_1", -0.3}, {"left_arm_joint_2", 0.6},
    {"left_arm_joint_3", -0.2}, {"left_arm_joint_4", 1.3},  {"left_arm_joint_5", 0.3},
    {"left_arm_joint_6", 0.4},  {"left_arm_joint_7", 0.3}};

Eigen::Isometry3d TablePose() {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(kTableFront + 0.5 * kTableDepth, 0.0, 0.5 * kTableHeight);
  return X;
}

PlantConfig PlantFor(bool table) {
  PlantConfig config;
  config.couplings = {{"torso_joint_4", {{"torso_joint_2", -1.0}, {"torso_joint_3", -1.0}}, 0.0}};
  config.position_joints = {{"neck_joint_1", 40.0}, {"neck_joint_2", 40.0}};
  const double xy[4][2] = {{0.343, 0.257}, {0.343, -0.257}, {-0.343, 0.257}, {-0.343, -0.257}};
  for (int i = 0; i < 4; ++i) {
    rwbc::plant_sim::WheelModule m;
    m.leg_joint = std::string("leg_") + kModules[i] + "_joint";
    m.steer_joint = std::string("steer_") + kModules[i] + "_joint";
    m.wheel_joint = std::string("wheel_") + kModules[i] + "_joint";
    m.nominal_contact_xy_m = {xy[i][0], xy[i][1]};
    m.wheel_radius_m = 0.08;
    config.wheel_modules.push_back(m);
  }
  for (const auto& [name, value] : kInitial) config.initial_positions.push_back({name, value});
  if (table) {
    rwbc::plant_sim::WorldObject box;
    box.name = "table";
    box.shape = rwbc::plant_sim::ShapeKind::kBox;
    box.box_size_m = {kTableDepth, kTableWidth, kTableHeight};
    box.X_WO = TablePose();
    config.world_objects.push_back(box);
  }
  return config;
}

// Controller + plant in one process, with the collision model (self-collision and §6).
struct Loop {
  explicit Loop(bool table) : plant(PlantSim::FromUrdfFile(kUrdf, PlantFor(table))) {
    core::ControllerConfig config;
    config.collision = j.collision;
    controller = std::make_unique<core::Controller>(core::Controller::Configure(j.model, config));
    ws = std::make_unique<core::Workspace>(j.model);
    for (int k = 0; k < j.model.nv(); ++k) {
      index.push_back(*plant->FindJoint(j.model.coordinate_names()[k]));
    }
    state = controller->MakeState();
    refs = controller->MakeReferences();
    command = controller->MakeCommand();
    input = plant->ZeroInput();
    Read();
  }

  void Read() {
    const auto& s = plant->sensors();
    state.time = s.time_s;
    for (int k = 0; k < j.model.nv(); ++k) {
      state.q(k) = s.q[static_cast<std::size_t>(index[static_cast<std::size_t>(k)])];
      state.v(k) = s.qd[static_cast<std::size_t>(index[static_cast<std::size_t>(k)])];
    }
    state.leg_length = s.leg_length;
  }

  bool Tick() {
    if (controller->Step(j.model, state, refs, params, *ws, command) != core::Status::kOk) {
      return false;
    }
    for (int k = 0; k < j.model.nv(); ++k) {
      input.tau[static_cast<std::size_t>(index[static_cast<std::size_t>(k)])] = command.tau(k);
    }
    input.position = command.position;
    input.base_velocity = command.base_velocity_P;
    input.leg_velocity = command.leg_velocity;
    if (!plant->Step(input).ok) return false;
    Read();
    return true;
  }

  rwbc::test::JustinCollision j;
  std::unique_ptr<PlantSim> plant;
  std::unique_ptr<core::Controller> controller;
  std::unique_ptr<core::Workspace> ws;
  std::vector<int> index;
  core::RampedParameters params;
  core::RobotState state;
  core::References refs;
  core::Command command;
  ActuatorInput input;
};

core::ObstacleShape TableObstacle() {
  core::ObstacleShape o;
  o.type = core::ObstacleShape::Type::kBox;
  o.X_WO = TablePose();
  o.half_extents = 0.5 * Eigen::Vector3d(kTableDepth, kTableWidth, kTableHeight);
  return o;
}

struct ReachResult {
  bool ok{true};
  double final_error{0.0};               // right TCP vs the object, m
  double final_base_x{0.0};              // m
  double max_base_x{0.0};                // m
  double min_obstacle_distance{1e9};     // controller's obstacle pairs, m
  double min_base_table_distance{1e9};   // base hulls ↔ table (controller's hull model), m
  double max_obstacle_torque{0.0};       // obstacle task torque norm
  double max_base_obstacle_wrench{0.0};  // obstacle task force on the base joints, N
  int steps_obstacle_active{0};
  int table_contacts{0};  // plant contacts robot ↔ table
  bool penetration{false};
};

ReachResult Reach(bool obstacle) {
  Loop loop(obstacle);
  ReachResult r;
  if (loop.controller->Activate(loop.j.model, loop.state, loop.params, *loop.ws, loop.refs) !=
      core::Status::kOk) {
    r.ok = false;
    return r;
  }
  if (obstacle) {
    loop.refs.obstacles.items[0] = TableObstacle();
    loop.refs.obstacles.count = 1;
  }
  const int tcp = loop.j.model.FrameIndex("right_tcp");
  // The object: on the table, 0.7 m behind its front edge (out of the arm's reach from the
  // start: the base has to come forward), the TCP 0.5 m above the top (a tall object, grasped
  // near its top); the hand turned 30° about the world z axis (a 6-DOF goal). Lower goals
  // (0.2–0.35 m above the top) end 0.13–0.2 m short in this 6 s run, with or without the table.
  const core::Pose start = loop.refs.tcp[0].target();
  core::Pose goal;
  goal.p_W = Eigen::Vector3d(kTableFront + 0.7, start.p_W.y(), kTableHeight + 0.5);
  std::printf("Fig. 18: TCP start (%.3f, %.3f, %.3f) m → goal (%.3f, %.3f, %.3f) m\n",
              start.p_W.x(), start.p_W.y(), start.p_W.z(), goal.p_W.x(), goal.p_W.y(),
              goal.p_W.z());
  goal.q_WF = (Eigen::AngleAxisd(-0.5236, Eigen::Vector3d::UnitZ()) * start.q_WF).normalized();
  loop.refs.tcp[0].Start(start, goal, loop.state.time, kReachDuration, core::TimeLaw::kCubic);

  std::vector<int> base_hulls;
  for (const char* name :
       {"base_platform", "base_wheel_fl", "base_wheel_fr", "base_wheel_rl", "base_wheel_rr"}) {
    base_hulls.push_back(loop.j.hulls.Find(name));
  }
  const double dt = loop.plant->time_step();
  const int base_x = 0;  // the first virtual base joint is x (checked below)
  EXPECT_EQ(loop.j.model.coordinate_names()[base_x], "base_x_joint");
  const int steps = static_cast<int>((kReachDuration + kSettle) / dt);
  for (int i = 0; i < steps; ++i) {
    if (!loop.Tick()) {
      r.ok = false;
      break;
    }
    const core::Diagnostics& d = loop.command.diagnostics;
    r.min_obstacle_distance = std::min(r.min_obstacle_distance, d.obstacles.min_distance);
    r.penetration = r.penetration || d.obstacles.penetration || d.self_collision.penetration;
    const core::TaskReport& task = d.tasks[static_cast<std::size_t>(core::TaskId::kObstacles)];
    if (task.active && task.torque_norm > 0.0) ++r.steps_obstacle_active;
    r.max_obstacle_torque = std::max(r.max_obstacle_torque, task.torque_norm);
    for (int k = 0; k < std::min(d.obstacles.active_pairs, core::kMaxReportedPairs); ++k) {
      const core::ActivePair& pair = d.obstacles.pairs[static_cast<std::size_t>(k)];
      if (std::find(base_hulls.begin(), base_hulls.end(), pair.hull_a) != base_hulls.end()) {
        r.max_base_obstacle_wrench = std::max(r.max_base_obstacle_wrench, pair.force);
        r.min_base_table_distance = std::min(r.min_base_table_distance, pair.distance);
      }
    }
    r.max_base_x = std::max(r.max_base_x, loop.state.q(base_x));
    for (const auto& c : loop.plant->ground_truth().contacts) {
      if (c.a == "world:table" || c.b == "world:table") ++r.table_contacts;
    }
  }
  core::ForwardKinematics(loop.j.model, *loop.ws, loop.state.q);
  r.final_error = (loop.ws->X_WF[static_cast<std::size_t>(tcp)].translation() - goal.p_W).norm();
  r.final_base_x = loop.state.q(base_x);
  return r;
}

TEST(Fig18, ReachOverATableTheBaseIsRepelledAndNothingTouches) {
  const ReachResult with = Reach(true);
  const ReachResult without = Reach(false);
  for (const auto& [name, r] :
       {std::pair<const char*, const ReachResult&>{"table", with}, {"no table", without}}) {
    std::printf(
        "Fig. 18 %-8s: final TCP error %.4f m; base x final %.3f max %.3f m; min obstacle "
        "distance %.4f m (base-table %.4f m); obstacle task active %d steps, max |tau| %.1f, "
        "max force on a base hull %.1f N; plant table contacts %d\n",
        name, r.final_error, r.final_base_x, r.max_base_x, r.min_obstacle_distance,
        r.min_base_table_distance, r.steps_obstacle_active, r.max_obstacle_torque,
        r.max_base_obstacle_wrench, r.table_contacts);
  }
  ASSERT_TRUE(with.ok);
  ASSERT_TRUE(without.ok);
  EXPECT_LT(with.final_error, 0.05);
  EXPECT_EQ(with.table_contacts, 0);
  EXPECT_FALSE(with.penetration);
  EXPECT_GT(with.min_obstacle_distance, 0.0);
  // The base hulls enter the table's field and are pushed back: the base stops short.
  EXPECT_GT(with.max_base_obstacle_wrench, 0.0);
  EXPECT_GT(with.min_base_table_distance, 0.0);
  EXPECT_LT(with.max_base_x, without.max_base_x - 0.02);
}

// §6: a sphere (r = 0.15 m, controller obstacle only: the plant has no moving objects) comes at
// the left side of the base at 0.15 m/s and stops where it would overlap the wheel hulls by
// 0.18 m. (The base can flee at most F_max / D_b = 100 N / 300 Ns/m ≈ 0.33 m/s.)
TEST(Obstacles, SphereDrivenIntoTheBasePushesItAwayWithoutContact) {
  Loop loop(false);
  ASSERT_EQ(loop.controller->Activate(loop.j.model, loop.state, loop.params, *loop.ws, loop.refs),
            core::Status::kOk);
  core::ObstacleShape ball;
  ball.type = core::ObstacleShape::Type::kSphere;
  ball.radius = 0.15;
  constexpr double kStartY = 0.9;  // m
  constexpr double kStopY = 0.35;  // m: the platform's side is at y ≈ 0.3 (wheel hulls 0.38)
  constexpr double kSpeed = 0.15;  // m/s
  loop.refs.obstacles.count = 1;
  const double dt = loop.plant->time_step();
  double min_distance = 1e9;
  double max_base_y = 0.0;
  double max_force = 0.0;
  int active = 0;
  bool penetration = false;
  for (int i = 0; i < static_cast<int>(5.0 / dt); ++i) {
    const double y = std::max(kStopY, kStartY - kSpeed * loop.state.time);
    ball.X_WO.translation() = Eigen::Vector3d(0.0, y, 0.25);
    loop.refs.obstacles.items[0] = ball;
    ASSERT_TRUE(loop.Tick()) << "at t = " << loop.state.time;
    const core::Diagnostics& d = loop.command.diagnostics;
    min_distance = std::min(min_distance, d.obstacles.min_distance);
    penetration = penetration || d.obstacles.penetration;
    max_force = std::max(max_force, d.obstacles.max_force);
    if (d.tasks[static_cast<std::size_t>(core::TaskId::kObstacles)].torque_norm > 0.0) ++active;
    max_base_y = std::max(max_base_y, -loop.state.q(1));
  }
  std::printf(
      "Obstacle sphere into the base: min distance %.4f m, base pushed %.3f m to -y, max pair "
      "force %.1f N, obstacle task active %d steps\n",
      min_distance, max_base_y, max_force, active);
  EXPECT_FALSE(penetration);
  EXPECT_GT(min_distance, 0.0);
  EXPECT_GT(active, 100);
  EXPECT_GT(max_base_y, 0.05) << "the base must give way";
}

}  // namespace
