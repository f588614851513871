// Unit tests of the ODE plant on small models: gravity, holding torque, measured torques,
// disturbances, command validation and brake.
#include <gtest/gtest.h>
#include <ode/ode.h>

#include <cmath>
#include <string>

#include "rwbc/plant_sim/plant_sim.hpp"
#include "shared_models.hpp"

namespace rwbc::plant_sim {
namespace {

constexpr double kMass = 2.0;    // kg
constexpr double kLength = 0.5;  // m, pivot to com
constexpr double kG = 9.81;

// A 1-link pendulum about world y; at q = 0 the com lies at +x (horizontal).
std::string PendulumUrdf(const std::string& limits = "lower=\"-3\" upper=\"3\"") {
  return R"(<?xml version="1.0"?>
<robot name="pendulum">
  <link name="world"/>
  <link name="arm">
    <inertial>
      <origin xyz=")" +
         std::to_string(kLength) + R"( 0 0" rpy="0 0 0"/>
      <mass value=")" +
         std::to_string(kMass) + R"("/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/>
    </inertial>
  </link>
  <joint name="pivot" type="revolute">
    <parent link="world"/>
    <child link="arm"/>
    <origin xyz="0 0 1.0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit )" +
         limits + R"( effort="100" velocity="10"/>
  </joint>
</robot>)";
}

std::string IiwaPath() { return test::SharedModel("drake_iiwa14_spheres_collision.urdf"); }

// Gravity torque about +y at angle q: r × F with r = l (cos q, 0, −sin q), F = (0, 0, −m g).
double GravityTorque(double q) { return kMass * kG * kLength * std::cos(q); }

TEST(PlantSimPendulum, ZeroTorqueFallsUnderGravity) {
  PlantSim plant(PendulumUrdf());
  ActuatorInput in = plant.ZeroInput();
  for (int k = 0; k < 100; ++k) ASSERT_TRUE(plant.Step(in).ok);
  // Angular acceleration about the pivot: m g l / (I_com + m l²), positive about +y.
  const double I_pivot = 0.01 + kMass * kLength * kLength;
  const double expected = 0.5 * (kMass * kG * kLength / I_pivot) * 0.1 * 0.1;
  EXPECT_NEAR(plant.sensors().q[0], expected, 0.03 * expected);
  EXPECT_GT(plant.sensors().qd[0], 0.0);
}

TEST(PlantSimPendulum, HoldingTorqueKeepsItStill) {
  PlantConfig config;
  config.initial_positions = {{"pivot", 0.3}};
  PlantSim plant(PendulumUrdf(), config);
  ActuatorInput in = plant.ZeroInput();
  for (int k = 0; k < 2000; ++k) {
    in.tau[0] = -GravityTorque(plant.sensors().q[0]);
    ASSERT_TRUE(plant.Step(in).ok);
  }
  EXPECT_NEAR(plant.sensors().q[0], 0.3, 1e-4);
  // The arm's com must sit where the URDF puts it: l (cos q, 0, −sin q) below the pivot.
  const Eigen::Isometry3d X_WA = plant.LinkPose("arm");
  EXPECT_NEAR(X_WA.translation().z(), 1.0, 1e-9);
  const Eigen::Vector3d com_W = X_WA * Eigen::Vector3d(kLength, 0, 0);
  EXPECT_NEAR(com_W.x(), kLength * std::cos(0.3), 1e-4);
  EXPECT_NEAR(com_W.z(), 1.0 - kLength * std::sin(0.3), 1e-4);
  // Torque joint: measured = applied (nothing else acts about the axis).
  EXPECT_NEAR(plant.sensors().tau[0], -GravityTorque(0.3), 1e-6);
}

TEST(PlantSimPendulum, MeasuredServoTorqueAtRestEqualsMgl) {
  PlantConfig config;
  config.position_joints = {{"pivot", 40.0}};
  PlantSim plant(PendulumUrdf(), config);
  ActuatorInput in = plant.ZeroInput();
  in.position[0] = 0.0;
  for (int k = 0; k < 1000; ++k) ASSERT_TRUE(plant.Step(in).ok);
  EXPECT_NEAR(plant.sensors().qd[0], 0.0, 1e-6);
  // The servo's torque comes only through ODE's joint feedback (taken about the com, shifted
  // to the anchor here): it must equal the static m g l cos q.
  const double q = plant.sensors().q[0];
  EXPECT_NEAR(plant.sensors().tau[0], -GravityTorque(q), 0.01 * GravityTorque(q));
}

TEST(PlantSimPendulum, MeasuredStopTorqueAtRestEqualsGravity) {
  // Hanging onto an end stop at 0.4 rad: the stop holds m g l cos(0.4).
  PlantSim plant(PendulumUrdf("lower=\"-1\" upper=\"0.4\""));
  ActuatorInput in = plant.ZeroInput();
  for (int k = 0; k < 2000; ++k) ASSERT_TRUE(plant.Step(in).ok);
  const double q = plant.sensors().q[0];
  EXPECT_NEAR(q, 0.4, 2e-3);
  EXPECT_NEAR(plant.sensors().tau[0], -GravityTorque(q), 0.01 * GravityTorque(q));
}

TEST(PlantSimIiwa, ZeroTorqueFalls) {
  RWBC_SKIP_WITHOUT_SHARED_MODELS();
  PlantConfig config;
  config.initial_positions = {{"iiwa_joint_2", 0.6}, {"iiwa_joint_4", -0.8}};
  const auto plant = PlantSim::FromUrdfFile(IiwaPath(), config);
  ASSERT_EQ(plant->num_joints(), 7);
  EXPECT_EQ(plant->joint_names()[0], "iiwa_joint_1");
  EXPECT_NEAR(plant->sensors().q[1], 0.6, 1e-12);
  const double z0 = plant->LinkPose("iiwa_link_7").translation().z();
  ActuatorInput in = plant->ZeroInput();
  for (int k = 0; k < 300; ++k) ASSERT_TRUE(plant->Step(in).ok);
  EXPECT_GT(std::abs(plant->sensors().q[1] - 0.6), 0.05);
  EXPECT_LT(plant->LinkPose("iiwa_link_7").translation().z(), z0 - 0.05);
}

TEST(PlantSimIiwa, DisturbanceMovesTheNamedLink) {
  RWBC_SKIP_WITHOUT_SHARED_MODELS();
  PlantConfig config;
  config.gravity_W.setZero();
  config.initial_positions = {{"iiwa_joint_2", 0.6}, {"iiwa_joint_4", -0.8}};
  const auto plant = PlantSim::FromUrdfFile(IiwaPath(), config);
  const ActuatorInput in = plant->ZeroInput();
  const Eigen::Vector3d p0 = plant->LinkPose("iiwa_link_7").translation();
  for (int k = 0; k < 100; ++k) ASSERT_TRUE(plant->Step(in).ok);
  EXPECT_LT((plant->LinkPose("iiwa_link_7").translation() - p0).norm(), 1e-9);
  Disturbance push;
  push.link = "iiwa_link_7";
  push.force_W = Eigen::Vector3d(0.0, 30.0, 0.0);
  push.duration_s = 0.1;
  plant->ApplyDisturbance(push);
  for (int k = 0; k < 200; ++k) ASSERT_TRUE(plant->Step(in).ok);
  const Eigen::Vector3d moved = plant->LinkPose("iiwa_link_7").translation() - p0;
  EXPECT_GT(moved.y(), 0.01);
  EXPECT_THROW(plant->ApplyDisturbance({.link = "no_such_link"}), PlantError);
}

TEST(PlantSimIiwa, BadCommandIsRejectedAndBrakes) {
  RWBC_SKIP_WITHOUT_SHARED_MODELS();
  PlantConfig config;
  config.initial_positions = {{"iiwa_joint_2", 0.6}};
  const auto plant = PlantSim::FromUrdfFile(IiwaPath(), config);
  ActuatorInput in = plant->ZeroInput();
  in.tau[2] = std::nan("");
  const Eigen::VectorXd q0 = plant->sensors().q;
  for (int k = 0; k < 500; ++k) {
    const StepStatus status = plant->Step(in);
    ASSERT_FALSE(status.ok);
    EXPECT_NE(status.reason.find("tau[2] (iiwa_joint_3)"), std::string::npos) << status.reason;
    EXPECT_TRUE(plant->sensors().braking);
  }
  // Held by the brake against gravity.
  EXPECT_LT((plant->sensors().q - q0).cwiseAbs().maxCoeff(), 1e-3);
  // The brake torque shows on the torque sensor of the loaded joint.
  EXPECT_GT(std::abs(plant->sensors().tau[1]), 10.0);

  ActuatorInput short_input = plant->ZeroInput();
  short_input.tau.resize(3);
  const StepStatus status = plant->Step(short_input);
  EXPECT_FALSE(status.ok);
  EXPECT_EQ(status.reason, "tau has size 3, expected 7");

  ActuatorInput inf_base = plant->ZeroInput();
  inf_base.base_velocity.x() = INFINITY;
  EXPECT_FALSE(plant->Step(inf_base).ok);
  EXPECT_TRUE(plant->Step(plant->ZeroInput()).ok);
  EXPECT_FALSE(plant->sensors().braking);
}

// A URDF <mimic> joint is coupled in the plant as the controller's model couples it: the Panda's
// second finger (a slider beside the first, not in a chain with it) is a passive, coupled joint,
// and it follows the first as the first opens and closes under its force command.
TEST(PlantSimPanda, MimicFingerFollowsItsSource) {
  RWBC_SKIP_WITHOUT_SHARED_MODELS();
  PlantConfig config;
  config.gravity_W.setZero();
  config.initial_positions = {{"panda_finger_joint1", 0.01}, {"panda_finger_joint2", 0.01}};
  config.self_collision = false;  // closed, the fingers touch
  const auto plant = PlantSim::FromUrdfFile(test::SharedModel("erd_panda_collision.urdf"), config);
  ASSERT_EQ(plant->num_joints(), 9);
  EXPECT_EQ(plant->joint_kind(*plant->FindJoint("panda_finger_joint2")), JointKind::kCoupled);
  const int finger = *plant->FindJoint("panda_finger_joint1");
  // In the hand's frame the fingers sit at y = +q1 and y = -q2 (axes +y and -y).
  const auto opening = [&] {
    const Eigen::Isometry3d X_WH = plant->LinkPose("panda_hand");
    const double left = (X_WH.inverse() * plant->LinkPose("panda_leftfinger")).translation().y();
    const double right = (X_WH.inverse() * plant->LinkPose("panda_rightfinger")).translation().y();
    return std::pair{left, right};
  };
  ActuatorInput in = plant->ZeroInput();
  const Eigen::VectorXd q0 = plant->sensors().q;
  for (const double force : {0.5, -0.5}) {
    in.tau[finger] = force;
    for (int k = 0; k < 400; ++k) {
      // The arm held by a joint PD, as a controller holds it.
      for (int i = 0; i < 7; ++i) {
        in.tau[i] = -200.0 * (plant->sensors().q[i] - q0[i]) - 20.0 * plant->sensors().qd[i];
      }
      ASSERT_TRUE(plant->Step(in).ok);
    }
    const auto [left, right] = opening();
    const double q1 = plant->sensors().q[finger];
    EXPECT_NEAR(left, q1, 1e-6) << force;
    EXPECT_NEAR(right, -q1, 3e-4) << "the second finger follows the first, force " << force;
    // The force drove the first finger to its stop: open at 0.04 m, closed at 0.
    EXPECT_NEAR(q1, force > 0.0 ? 0.04 : 0.0, 2e-3) << force;
  }
}

TEST(PlantSimIiwa, ContactsWithWorldBoxesAreReported) {
  RWBC_SKIP_WITHOUT_SHARED_MODELS();
  PlantConfig config;
  config.initial_positions = {{"iiwa_joint_2", 1.2}};
  WorldObject table;
  table.name = "table";
  table.box_size_m = Eigen::Vector3d(0.6, 1.0, 0.4);
  table.X_WO.translation() = Eigen::Vector3d(0.75, 0.0, 0.2);
  config.world_objects = {table};
  const auto plant = PlantSim::FromUrdfFile(IiwaPath(), config);
  const ActuatorInput in = plant->ZeroInput();
  bool touched = false;
  for (int k = 0; k < 1500 && !touched; ++k) {
    ASSERT_TRUE(plant->Step(in).ok);
    for (const ContactInfo& c : plant->ground_truth().contacts) {
      touched = touched || c.a == "world:table" || c.b == "world:table";
    }
  }
  EXPECT_TRUE(touched);
  EXPECT_EQ(plant->ObstaclesInRange(5.0).size(), 1U);
  EXPECT_EQ(plant->ObstaclesInRange(0.01).size(), 0U);
}

// ODE's solver messages ("LCP internal error", a warning it goes on after) name the plant step,
// the bodies and the contacts of the step being solved; ODE's own handler said only the text.
TEST(PlantSimPendulum, OdeMessagesNameTheStepBodiesAndContacts) {
  std::string urdf = PendulumUrdf();
  urdf.insert(urdf.find("</link>", urdf.find("name=\"arm\"")),
              "<collision><origin xyz=\"0.5 0 0\"/><geometry><sphere radius=\"0.05\"/>"
              "</geometry></collision>");
  PlantConfig config;
  WorldObject block;  // under the pendulum's tip, touching it at q = 0
  block.name = "block";
  block.box_size_m = Eigen::Vector3d(0.2, 0.2, 0.12);
  block.X_WO.translation() = Eigen::Vector3d(0.5, 0.0, 0.9);
  config.world_objects = {block};
  PlantSim plant(urdf, config);
  for (int k = 0; k < 5; ++k) ASSERT_TRUE(plant.Step(plant.ZeroInput()).ok);
  ASSERT_FALSE(plant.ground_truth().contacts.empty());
  ::testing::internal::CaptureStderr();
  dMessage(2, "LCP internal error, s <= 0 (s=%.4e)", -1.5e-3);  // as ODE's lcp.cpp words it
  const std::string text = ::testing::internal::GetCapturedStderr();
  std::printf("%s", text.c_str());
  EXPECT_NE(text.find("LCP internal error, s <= 0 (s=-1.5000e-03)"), std::string::npos);
  EXPECT_NE(text.find("plant step 5, t = 0.004 s"), std::string::npos);
  EXPECT_NE(text.find("arm - world:block"), std::string::npos);
}

TEST(PlantSimConfig, BadConfigurationThrowsWithTheName) {
  PlantConfig config;
  config.initial_positions = {{"nope_joint", 0.1}};
  try {
    PlantSim plant(PendulumUrdf(), config);
    FAIL() << "expected PlantError";
  } catch (const PlantError& e) {
    EXPECT_NE(std::string(e.what()).find("nope_joint"), std::string::npos) << e.what();
  }
  EXPECT_THROW(PlantSim("<robot", {}), PlantError);
}

TEST(PlantSimConfig, SeveralPlantsShareOdeInOneProcess) {
  auto a = std::make_unique<PlantSim>(PendulumUrdf());
  { const PlantSim b(PendulumUrdf()); }
  // ODE must still be initialised for `a` after `b` closed its handle.
  ActuatorInput in = a->ZeroInput();
  for (int k = 0; k < 10; ++k) EXPECT_TRUE(a->Step(in).ok);
}

}  // namespace
}  // namespace rwbc::plant_sim
