// Unit tests of the ODE plant on the Justin model: steered-wheel base, torso coupling, neck.
#include <gtest/gtest.h>
#include <ode/ode.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "justin_plant.hpp"
#include "rwbc/plant_sim/plant_sim.hpp"

namespace rwbc::plant_sim {
namespace {

/// A figure for the test report (RecordProperty), three significant digits.
std::string Sci(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.3g", v);
  return buf;
}

std::string JustinPath() { return std::string(RWBC_CONFIG_DIR) + "/robots/justin/justin.urdf"; }

// Justin from config/robots/justin/model.yaml, standing with bent arms.
PlantConfig JustinConfig() {
  PlantConfig config = rwbc_test::JustinPlantModel();
  config.initial_positions = {{"torso_joint_2", 0.3},    {"torso_joint_3", 0.6},
                              {"torso_joint_4", -0.9},   {"right_arm_joint_2", 0.5},
                              {"left_arm_joint_2", 0.5}, {"right_arm_joint_4", 1.0},
                              {"left_arm_joint_4", 1.0}};
  return config;
}

class PlantJustin : public ::testing::Test {
 protected:
  static int Index(const PlantSim& plant, const std::string& name) {
    const auto j = plant.FindJoint(name);
    EXPECT_TRUE(j.has_value()) << name;
    return j.value_or(0);
  }
};

TEST_F(PlantJustin, BuildsWithTheExpectedJoints) {
  const auto plant = PlantSim::FromUrdfFile(JustinPath(), JustinConfig());
  EXPECT_EQ(plant->num_joints(), 3 + 12 + 4 + 2 * 7 + 2 * 12 + 2);
  EXPECT_EQ(plant->joint_names()[0], "base_x_joint");
  EXPECT_EQ(plant->joint_kind(Index(*plant, "torso_joint_4")), JointKind::kCoupled);
  EXPECT_EQ(plant->joint_kind(Index(*plant, "neck_joint_1")), JointKind::kPosition);
  EXPECT_EQ(plant->joint_kind(Index(*plant, "steer_fl_joint")), JointKind::kSteer);
  for (const std::string& w : plant->warnings()) std::cout << "warning: " << w << "\n";
}

TEST_F(PlantJustin, BaseVelocityIsTrackedWithinTheSteeringRateLimit) {
  PlantConfig config = JustinConfig();
  config.gravity_W.setZero();  // the upper body floats; this test is about the base
  const auto plant = PlantSim::FromUrdfFile(JustinPath(), config);
  ActuatorInput in = plant->ZeroInput();
  const Eigen::Vector3d commands[] = {{0.0, 0.3, 0.0}, {0.2, 0.1, 0.3}, {-0.3, 0.0, -0.2}};
  double max_rate = 0.0;
  for (const Eigen::Vector3d& nu : commands) {
    in.base_velocity = nu;
    for (int k = 0; k < 1500; ++k) {
      ASSERT_TRUE(plant->Step(in).ok);
      max_rate = std::max(max_rate, plant->sensors().steering_rate.cwiseAbs().maxCoeff());
    }
    // After the steering settled the platform moves as commanded.
    EXPECT_LT((plant->ground_truth().base_velocity - nu).norm(), 1e-3)
        << plant->ground_truth().base_velocity.transpose();
    EXPECT_LT((plant->sensors().odometry_velocity - nu).norm(), 1e-3);
  }
  EXPECT_LE(max_rate, 5.0 + 1e-6);
  EXPECT_GT(max_rate, 4.0);  // the first command needs a quarter turn: the limit is reached
  // Odometry integrates the wheels; it stays close to ground truth.
  EXPECT_LT((plant->sensors().odometry_pose - plant->ground_truth().base_pose).norm(), 5e-3);
}

TEST_F(PlantJustin, SteeringLagShowsAsTrackingError) {
  PlantConfig config = JustinConfig();
  config.gravity_W.setZero();
  const auto plant = PlantSim::FromUrdfFile(JustinPath(), config);
  ActuatorInput in = plant->ZeroInput();
  in.base_velocity = {0.0, 0.3, 0.0};  // wheels point along x at start
  ASSERT_TRUE(plant->Step(in).ok);
  ASSERT_TRUE(plant->Step(in).ok);
  EXPECT_GT((plant->ground_truth().base_velocity - in.base_velocity).norm(), 0.1);
}

TEST_F(PlantJustin, CoupledTorsoJointStaysAtMinusQ2MinusQ3) {
  const auto plant = PlantSim::FromUrdfFile(JustinPath(), JustinConfig());
  const int j2 = Index(*plant, "torso_joint_2");
  const int j3 = Index(*plant, "torso_joint_3");
  const int j4 = Index(*plant, "torso_joint_4");
  ActuatorInput in = plant->ZeroInput();
  double worst = 0.0;
  for (int k = 0; k < 1000; ++k) {
    // Shake the two independent joints; gravity acts on everything.
    in.tau[j2] = 80.0 * std::sin(0.01 * k);
    in.tau[j3] = -60.0 * std::cos(0.013 * k);
    in.tau[j4] = 500.0;  // ignored: the coupled joint takes no command
    ASSERT_TRUE(plant->Step(in).ok);
    const Eigen::VectorXd& q = plant->sensors().q;
    worst = std::max(worst, std::abs(q[j4] + q[j2] + q[j3]));
  }
  EXPECT_LT(worst, 1e-3);
  EXPECT_GT(std::abs(plant->sensors().q[j2] - 0.3), 0.01);  // it did move
}

TEST_F(PlantJustin, NeckTracksItsPositionCommand) {
  const auto plant = PlantSim::FromUrdfFile(JustinPath(), JustinConfig());
  ActuatorInput in = plant->ZeroInput();
  in.brake = false;
  in.position << 0.3, -0.2;
  const int n1 = Index(*plant, "neck_joint_1");
  const int n2 = Index(*plant, "neck_joint_2");
  for (int k = 0; k < 1000; ++k) {
    in.tau.setZero();
    ASSERT_TRUE(plant->Step(in).ok);
  }
  EXPECT_NEAR(plant->sensors().q[n1], 0.3, 2e-3);
  EXPECT_NEAR(plant->sensors().q[n2], -0.2, 2e-3);
}

TEST_F(PlantJustin, LegsExtendOnCommand) {
  PlantConfig config = JustinConfig();
  config.gravity_W.setZero();
  const auto plant = PlantSim::FromUrdfFile(JustinPath(), config);
  ActuatorInput in = plant->ZeroInput();
  in.leg_velocity.setConstant(0.05);
  for (int k = 0; k < 500; ++k) ASSERT_TRUE(plant->Step(in).ok);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(plant->sensors().leg_length[i], 0.025, 1e-3);
  // Legs moving out while the base stands: the platform must not move.
  EXPECT_LT(plant->ground_truth().base_velocity.norm(), 1e-3);
}

// The upper body feels the base's accelerations physically (d'Alembert): in the platform frame
// a base acceleration a acts like an extra gravity −a. Every upper-body joint is held by its
// position servo (ODE motor, so the torque sensors read the holding torque); plant A has no
// gravity and ramps the base velocity at a; plant B stands still under gravity −a. Their holding
// torques must agree. Run for the kinematic platform and for the old virtual-joint base.
class BaseAcceleration : public PlantJustin, public ::testing::WithParamInterface<bool> {};

TEST_P(BaseAcceleration, ReactionOnTheUpperBodyEqualsPseudoGravity) {
  constexpr double kAccel = 2.0;  // m/s², platform x
  auto make = [&](const Eigen::Vector3d& gravity) {
    PlantConfig config = JustinConfig();
    config.kinematic_platform = GetParam();
    config.gravity_W = gravity;
    config.position_joints.clear();
    const auto probe = PlantSim::FromUrdfFile(JustinPath(), JustinConfig());
    for (int j = 0; j < probe->num_joints(); ++j) {
      const JointKind kind = probe->joint_kind(j);
      if (kind == JointKind::kTorque || kind == JointKind::kPosition) {
        config.position_joints.push_back({probe->joint_names()[j], 40.0});
      }
    }
    return PlantSim::FromUrdfFile(JustinPath(), config);
  };
  const auto moving = make(Eigen::Vector3d::Zero());
  const auto pseudo = make(Eigen::Vector3d(-kAccel, 0.0, 0.0));
  const ActuatorInput hold_moving = moving->ZeroInput();
  const ActuatorInput hold_pseudo = pseudo->ZeroInput();
  ActuatorInput in = hold_moving;
  const int steps = 300;
  Eigen::VectorXd tau_moving = Eigen::VectorXd::Zero(moving->num_joints());
  Eigen::VectorXd tau_pseudo = Eigen::VectorXd::Zero(pseudo->num_joints());
  const int averaged = 50;
  for (int k = 0; k < steps; ++k) {
    in.base_velocity = {kAccel * moving->time_step() * (k + 1), 0.0, 0.0};
    ASSERT_TRUE(moving->Step(in).ok);
    ASSERT_TRUE(pseudo->Step(hold_pseudo).ok);
    if (k >= steps - averaged) {
      tau_moving += moving->sensors().tau / averaged;
      tau_pseudo += pseudo->sensors().tau / averaged;
    }
  }
  // The base did accelerate as commanded.
  EXPECT_NEAR(moving->ground_truth().base_velocity.x(), kAccel * moving->time_step() * steps, 0.01);
  for (const char* name : {"torso_joint_2", "torso_joint_3"}) {
    const int j = Index(*moving, name);
    EXPECT_GT(std::abs(tau_pseudo[j]), 2.0) << name;  // a real load, not noise
    EXPECT_NEAR(tau_moving[j], tau_pseudo[j], 0.05 * std::abs(tau_pseudo[j])) << name;
  }
  // And every other joint: same reaction within 5 % of the largest torque.
  EXPECT_LT((tau_moving - tau_pseudo).cwiseAbs().maxCoeff(),
            0.05 * tau_pseudo.cwiseAbs().maxCoeff());
}

INSTANTIATE_TEST_SUITE_P(Base, BaseAcceleration, ::testing::Values(true, false),
                         [](const ::testing::TestParamInfo<bool>& p) {
                           return p.param ? std::string("KinematicPlatform")
                                          : std::string("VirtualJoints");
                         });

std::vector<std::string> FingerRootJoints() {
  std::vector<std::string> joints;
  for (const char* hand : {"right", "left"}) {
    for (int f = 1; f <= 4; ++f) {
      joints.push_back(std::string(hand) + "_hand_finger_" + std::to_string(f) + "_joint_1");
    }
  }
  return joints;
}

// Decoupled fingers (each on a kinematic copy of its hand) against the fingers in one island
// with the arm: the arm and the wrist swing (no gravity) while a soft posture spring holds the
// fingers, as the controller's hand_stiffness (1 Nm/rad) does. The split model is not exact:
// the hand carries the fingers as if rigid and the fingers feel the hand one step late; the
// bounds are ~3x what was measured (arm 5.9 mrad, finger 0.8 mrad over 0.3 s).
TEST_F(PlantJustin, DecoupledFingersStayNearTheOneIslandModel) {
  PlantConfig config = JustinConfig();
  config.gravity_W.setZero();
  const auto exact = PlantSim::FromUrdfFile(JustinPath(), config);
  config.decoupled_joints = FingerRootJoints();
  const auto split = PlantSim::FromUrdfFile(JustinPath(), config);
  ASSERT_EQ(exact->num_joints(), split->num_joints());
  const int a1 = Index(*exact, "right_arm_joint_1");
  const int a4 = Index(*exact, "right_arm_joint_4");
  const int a7 = Index(*exact, "right_arm_joint_7");
  const int f2 = Index(*exact, "right_hand_finger_2_joint_2");
  std::vector<int> fingers;
  for (int j = 0; j < exact->num_joints(); ++j) {
    if (exact->joint_names()[j].find("finger") != std::string::npos) fingers.push_back(j);
  }
  ActuatorInput in = exact->ZeroInput();
  double worst_arm = 0.0;
  double worst_finger = 0.0;
  for (int k = 0; k < 300; ++k) {
    in.tau.setZero();
    for (int j : fingers) {  // the same torques for both: from the exact model's state
      in.tau[j] = -1.0 * exact->sensors().q[j] - 0.006 * exact->sensors().qd[j];
    }
    in.tau[a1] = 2.0 * std::sin(0.01 * k);
    in.tau[a4] = 1.0 * std::cos(0.012 * k);
    in.tau[a7] = 0.1 * std::sin(0.02 * k);
    in.tau[f2] += 0.005 * std::sin(0.015 * k);
    ASSERT_TRUE(exact->Step(in).ok);
    ASSERT_TRUE(split->Step(in).ok);
    for (int j : {a1, a4, a7}) {
      worst_arm = std::max(worst_arm, std::abs(exact->sensors().q[j] - split->sensors().q[j]));
    }
    worst_finger =
        std::max(worst_finger, std::abs(exact->sensors().q[f2] - split->sensors().q[f2]));
  }
  RecordProperty("worst_arm_difference_rad", Sci(worst_arm));
  RecordProperty("worst_finger_difference_rad", Sci(worst_finger));
  EXPECT_GT(std::abs(exact->sensors().q[a7]), 0.05);  // the wrist did swing
  EXPECT_LT(worst_arm, 0.02);
  EXPECT_LT(worst_finger, 0.003);
}

// Braked at rest, both finger models measure the same joint torques (arm and fingers).
TEST_F(PlantJustin, DecoupledFingersMeasureTheSameStaticTorques) {
  PlantConfig config = JustinConfig();
  config.initial_positions.emplace_back("right_hand_finger_1_joint_2", 0.4);
  const auto exact = PlantSim::FromUrdfFile(JustinPath(), config);
  config.decoupled_joints = FingerRootJoints();
  const auto split = PlantSim::FromUrdfFile(JustinPath(), config);
  ActuatorInput in = exact->ZeroInput();
  in.brake = true;
  for (int k = 0; k < 500; ++k) {
    ASSERT_TRUE(exact->Step(in).ok);
    ASSERT_TRUE(split->Step(in).ok);
  }
  for (int j = 0; j < exact->num_joints(); ++j) {
    const double t = exact->sensors().tau[j];
    EXPECT_NEAR(split->sensors().tau[j], t, 0.01 * std::abs(t) + 1e-3) << exact->joint_names()[j];
  }
}

TEST_F(PlantJustin, DecoupledJointsAreChecked) {
  auto error = [](std::vector<std::string> joints) {
    PlantConfig config = JustinConfig();
    config.decoupled_joints = std::move(joints);
    try {
      (void)PlantSim::FromUrdfFile(JustinPath(), config);
    } catch (const PlantError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(error({"thumb"}), "decoupled_joints: 'thumb' is not a movable joint of the URDF");
  EXPECT_EQ(error({"torso_joint_1"}),
            "decoupled_joints: 'torso_joint_1' hangs on a base body (already split)");
  EXPECT_EQ(error({"right_hand_finger_1_joint_1", "right_hand_finger_1_joint_2"}),
            "decoupled_joints: 'right_hand_finger_1_joint_2' lies inside another decoupled "
            "subtree");
  EXPECT_EQ(error({"steer_fl_joint"}),
            "decoupled_joints: 'steer_fl_joint' must be a torque or position joint");
}

}  // namespace
}  // namespace rwbc::plant_sim
