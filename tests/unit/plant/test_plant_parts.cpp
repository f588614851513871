// Unit tests of the plant's engine-independent parts (plant/sim/src): command validation, the
// torque-sensor rule, wheel-module steering and odometry, link grouping and inertia merging.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "command_check.hpp"
#include "link_groups.hpp"
#include "rwbc/plant_sim/plant.hpp"
#include "steering.hpp"
#include "torque_sensor.hpp"

namespace rwbc::plant_sim::detail {
namespace {

constexpr double kPi = 3.14159265358979323846;
const double kNan = std::numeric_limits<double>::quiet_NaN();

// ------------------------------------------------------------------------- command check

ActuatorInput Command(int joints, int positions, int legs) {
  ActuatorInput in;
  in.tau = Eigen::VectorXd::Zero(joints);
  in.position = Eigen::VectorXd::Zero(positions);
  in.leg_velocity = Eigen::VectorXd::Zero(legs);
  return in;
}

TEST(CommandCheck, AcceptsAWellFormedCommand) {
  EXPECT_EQ(CheckCommand(Command(2, 1, 4), {"a", "b"}, 1, 4), "");
}

TEST(CommandCheck, NamesTheFirstWrongSize) {
  EXPECT_EQ(CheckCommand(Command(1, 0, 0), {"a", "b"}, 0, 0), "tau has size 1, expected 2");
  EXPECT_EQ(CheckCommand(Command(2, 2, 0), {"a", "b"}, 1, 0), "position has size 2, expected 1");
  EXPECT_EQ(CheckCommand(Command(2, 1, 3), {"a", "b"}, 1, 4),
            "leg_velocity has size 3, expected 4");
}

TEST(CommandCheck, NamesTheFirstNonFiniteNumberWithItsJoint) {
  ActuatorInput in = Command(2, 1, 1);
  in.base_velocity.z() = kNan;
  EXPECT_EQ(CheckCommand(in, {"a", "b"}, 1, 1), "base_velocity[2] is nan");
  in.leg_velocity[0] = std::numeric_limits<double>::infinity();
  EXPECT_EQ(CheckCommand(in, {"a", "b"}, 1, 1), "leg_velocity[0] is inf");
  in.position[0] = kNan;
  EXPECT_EQ(CheckCommand(in, {"a", "b"}, 1, 1), "position[0] is nan");
  in.tau[1] = kNan;
  EXPECT_EQ(CheckCommand(in, {"a", "b"}, 1, 1), "tau[1] (b) is nan");
}

TEST(CommandCheck, ChecksABrakingCommandToo) {
  ActuatorInput in = Command(1, 0, 0);
  in.brake = true;
  in.tau[0] = kNan;
  EXPECT_EQ(CheckCommand(in, {"a"}, 0, 0), "tau[0] (a) is nan");
}

// -------------------------------------------------------------------------- torque sensor

TEST(TorqueSensor, AMotorOnAStopActsWithItsFullForceTowardItsTarget) {
  // Lower stop at -1, upper at 1; fmax 5.
  EXPECT_EQ(MotorTorqueOnStop(-1.0, -1.0, 1.0, 0.0, 5.0), -5.0);  // holding: into the stop
  EXPECT_EQ(MotorTorqueOnStop(1.0, -1.0, 1.0, 0.0, 5.0), 5.0);
  EXPECT_EQ(MotorTorqueOnStop(-1.2, -1.0, 1.0, 2.0, 5.0), 5.0);  // driving off the stop
  EXPECT_EQ(MotorTorqueOnStop(1.2, -1.0, 1.0, -2.0, 5.0), -5.0);
  EXPECT_EQ(MotorTorqueOnStop(-1.0, -1.0, 1.0, -2.0, 5.0), -5.0);  // driving into it
  EXPECT_EQ(MotorTorqueOnStop(1.0, -1.0, 1.0, 2.0, 5.0), 5.0);
}

TEST(TorqueSensor, NothingOffTheStopsUnpoweredOrWithoutRange) {
  EXPECT_EQ(MotorTorqueOnStop(0.0, -1.0, 1.0, 1.0, 5.0), 0.0);
  EXPECT_EQ(MotorTorqueOnStop(-1.0, -1.0, 1.0, 1.0, 0.0), 0.0);
  EXPECT_EQ(MotorTorqueOnStop(0.0, 0.0, 0.0, 1.0, 5.0), 0.0);
}

TEST(TorqueSensor, SumsTheActuatorAndTheConstraintButNotOnBaseJoints) {
  EXPECT_EQ(SensedJointTorque(JointKind::kTorque, 1.0, 2.0, 4.0), 7.0);
  EXPECT_EQ(SensedJointTorque(JointKind::kWheel, 1.0, 2.0, 4.0), 7.0);
  for (JointKind k : {JointKind::kBaseX, JointKind::kBaseY, JointKind::kBaseTheta}) {
    EXPECT_EQ(SensedJointTorque(k, 1.0, 2.0, 4.0), 0.0);
  }
}

// ------------------------------------------------------------------------------- steering

ModuleState Module(double x, double y, double heading) {
  ModuleState m;
  m.radius = 0.1;
  m.rate_limit = 5.0;
  m.speed_limit = 2.0;
  m.gain = 30.0;
  m.hysteresis = 0.2;
  m.p = {x, y};
  m.heading = heading;
  return m;
}

TEST(Steering, DrivesStraightAheadWithoutSteering) {
  ModuleState m = Module(0.3, 0.2, 0.0);
  const ModuleDrive d = SteerModule(m, {1.0, 0.0, 0.0}, 0.0);
  EXPECT_DOUBLE_EQ(d.steer_rate, 0.0);
  EXPECT_DOUBLE_EQ(d.drive, 10.0);
  EXPECT_FALSE(m.flipped);
}

TEST(Steering, ReversesTheWheelRatherThanTurningAround) {
  ModuleState m = Module(0.3, 0.2, 0.0);
  const ModuleDrive d = SteerModule(m, {-1.0, 0.0, 0.0}, 0.0);
  EXPECT_TRUE(m.flipped);
  EXPECT_NEAR(d.steer_rate, 0.0, 1e-12);
  EXPECT_DOUBLE_EQ(d.drive, -10.0);
}

TEST(Steering, SwitchesBranchOnlyBeyondTheHysteresis) {
  // Heading 0, the command at 95°: the reversed branch needs 85°, better by less than 0.2 rad.
  ModuleState m = Module(0.0, 0.0, 0.0);
  const double near = 95.0 * kPi / 180.0;
  SteerModule(m, {std::cos(near), std::sin(near), 0.0}, 0.0);
  EXPECT_FALSE(m.flipped);
  // At 100° it needs 80°: better by more than 0.2 rad (11.5°).
  const double far = 100.0 * kPi / 180.0;
  const ModuleDrive d = SteerModule(m, {std::cos(far), std::sin(far), 0.0}, 0.0);
  EXPECT_TRUE(m.flipped);
  EXPECT_DOUBLE_EQ(d.steer_rate, -5.0);  // toward −80°, at the rate limit
}

TEST(Steering, LimitsTheWheelSpeedAndStopsBelowAMicrometrePerSecond) {
  ModuleState m = Module(0.0, 0.0, 0.0);
  EXPECT_DOUBLE_EQ(SteerModule(m, {5.0, 0.0, 0.0}, 0.0).drive, 20.0);
  const ModuleDrive still = SteerModule(m, {1e-7, 0.0, 0.0}, 0.0);
  EXPECT_EQ(still.steer_rate, 0.0);
  EXPECT_EQ(still.drive, 0.0);
}

TEST(Steering, TheLegRateAddsToTheWheelVelocity) {
  ModuleState m = Module(0.3, 0.0, 0.0);
  m.leg_axis = {1.0, 0.0};
  EXPECT_DOUBLE_EQ(SteerModule(m, {0.5, 0.0, 0.0}, 0.5).drive, 10.0);
}

TEST(PlatformVelocityFit, RecoversTheRigidVelocityOfConsistentWheels) {
  const Eigen::Vector3d nu(0.3, -0.1, 0.5);
  PlatformVelocityFit fit;
  for (const auto& [x, y] :
       {std::pair{0.3, 0.2}, std::pair{0.3, -0.2}, std::pair{-0.3, 0.2}, std::pair{-0.3, -0.2}}) {
    const Eigen::Vector2d v(nu.x() - nu.z() * y, nu.y() + nu.z() * x);
    ModuleState m = Module(x, y, std::atan2(v.y(), v.x()));
    m.wheel_rate = v.norm() / m.radius;
    fit.Add(m);
  }
  EXPECT_TRUE(fit.Solve().isApprox(nu, 1e-12)) << fit.Solve().transpose();
}

TEST(PlatformVelocityFit, IsZeroWhenTheWheelsDoNotDetermineIt) {
  PlatformVelocityFit fit;
  ModuleState m = Module(0.3, 0.2, 0.0);
  m.wheel_rate = 3.0;
  fit.Add(m);
  EXPECT_EQ(fit.Solve(), Eigen::Vector3d::Zero());
  EXPECT_EQ(PlatformVelocityFit().Solve(), Eigen::Vector3d::Zero());
}

TEST(Odometry, IntegratesInTheWorldWithTheMidStepHeading) {
  Eigen::Vector3d pose(1.0, 2.0, kPi / 2.0);
  const Eigen::Vector3d rate = IntegrateOdometry(pose, {1.0, 0.0, 0.0}, 0.1);
  EXPECT_NEAR(rate.x(), 0.0, 1e-15);
  EXPECT_DOUBLE_EQ(rate.y(), 1.0);
  EXPECT_NEAR(pose.x(), 1.0, 1e-15);
  EXPECT_DOUBLE_EQ(pose.y(), 2.1);
  // Turning at 1 rad/s for 0.2 s: the step's chord points at θ + 0.1.
  Eigen::Vector3d turning(0.0, 0.0, 0.0);
  IntegrateOdometry(turning, {1.0, 0.0, 1.0}, 0.2);
  EXPECT_DOUBLE_EQ(turning.x(), 0.2 * std::cos(0.1));
  EXPECT_DOUBLE_EQ(turning.y(), 0.2 * std::sin(0.1));
  EXPECT_DOUBLE_EQ(turning.z(), 0.2);
}

// ---------------------------------------------------------------------------- link groups

LinkInertial PointLike(double mass) {
  LinkInertial in;
  in.mass = mass;
  in.I = Eigen::Vector3d(0.1, 0.1, 0.1).asDiagonal();
  return in;
}

Eigen::Isometry3d At(double x, double y, double z) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(x, y, z);
  return X;
}

// root —fixed→ a —joint 0→ b —fixed→ c —joint 1→ d, along x.
std::vector<TreeLink> Chain() {
  std::vector<TreeLink> links(5);
  const char* names[] = {"root", "a", "b", "c", "d"};
  for (int l = 0; l < 5; ++l) {
    links[l].name = names[l];
    links[l].parent = l - 1;
    links[l].X_WL = At(l, 0.0, 0.0);
  }
  links[2].joint = 0;
  links[4].joint = 1;
  links[2].inertial = PointLike(1.0);
  links[3].inertial = PointLike(1.0);
  links[4].inertial = PointLike(2.0);
  return links;
}

TEST(LinkGroups, FixedJointsJoinLinksMovableJointsStartBodies) {
  const LinkGroups g = GroupLinks(Chain());
  EXPECT_EQ(g.link_body, (std::vector<int>{0, 0, 1, 1, 2}));
  ASSERT_EQ(g.bodies.size(), 3U);
  EXPECT_EQ(g.bodies[1].principal_link, 2);
  EXPECT_EQ(g.bodies[1].parent_body, 0);
  EXPECT_EQ(g.bodies[2].principal_link, 4);
  EXPECT_EQ(g.bodies[2].parent_body, 1);
}

TEST(LinkGroups, MergesInertiasAboutTheCommonCentreOfMass) {
  const std::vector<TreeLink> links = Chain();
  LinkGroups g = GroupLinks(links);
  std::vector<std::string> warnings;
  MergeInertias(links, 0.01, g, warnings);
  EXPECT_TRUE(warnings.empty());
  const RigidBody& b = g.bodies[1];
  EXPECT_DOUBLE_EQ(b.mass, 2.0);
  EXPECT_TRUE(b.com_P.isApprox(Eigen::Vector3d(0.5, 0.0, 0.0)));
  // 2 · 0.1 each, plus 2 · 1 kg · 0.5² about y and z.
  EXPECT_TRUE(b.inertia_P.isApprox(Eigen::Matrix3d(Eigen::Vector3d(0.2, 0.7, 0.7).asDiagonal())))
      << b.inertia_P;
  EXPECT_DOUBLE_EQ(g.bodies[2].mass, 2.0);
  // Link c sits 0.5 m ahead of the body frame (its com, b's axes).
  const std::vector<Eigen::Isometry3d> X_BL = LinkFramesInBodies(links, g);
  EXPECT_TRUE(X_BL[3].translation().isApprox(Eigen::Vector3d(0.5, 0.0, 0.0)));
  EXPECT_TRUE(X_BL[1].isApprox(At(1.0, 0.0, 0.0)));  // the root group keeps the root's frame
}

TEST(LinkGroups, RepairsLightBodiesAndReportsUnphysicalInertia) {
  std::vector<TreeLink> links = Chain();
  links[4].inertial->mass = 0.001;
  links[2].inertial->I(2, 2) = 0.5;  // 0.1 + 0.1 < 0.5: violates the triangle inequality
  LinkGroups g = GroupLinks(links);
  std::vector<std::string> warnings;
  MergeInertias(links, 0.01, g, warnings);
  ASSERT_EQ(warnings.size(), 2U);
  EXPECT_NE(warnings[0].find("link 'b': inertia is not physical"), std::string::npos);
  EXPECT_EQ(warnings[1], "body of link 'd': mass 0.001 kg raised to 0.01 kg");
  EXPECT_DOUBLE_EQ(g.bodies[2].mass, 0.01);
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(g.bodies[2].inertia_P)
                .eigenvalues()
                .minCoeff(),
            0.0);
}

TEST(LinkGroups, TheParentCarriesADecoupledSubtree) {
  const std::vector<TreeLink> links = Chain();
  LinkGroups g = GroupLinks(links);
  std::vector<std::string> warnings;
  MergeInertias(links, 0.01, g, warnings);
  const std::vector<CarriedBody> carried = CarrySubtree(links, 2, g);
  ASSERT_EQ(carried.size(), 1U);
  EXPECT_EQ(carried[0].body, 2);
  EXPECT_EQ(carried[0].parent_body, 1);
  EXPECT_DOUBLE_EQ(carried[0].mass, 2.0);
  EXPECT_TRUE(carried[0].com_ref_P.isApprox(Eigen::Vector3d(2.0, 0.0, 0.0)));
  EXPECT_DOUBLE_EQ(g.bodies[1].mass, 4.0);
  EXPECT_TRUE(g.bodies[1].com_P.isApprox(Eigen::Vector3d(1.25, 0.0, 0.0)));
  EXPECT_DOUBLE_EQ(g.bodies[2].mass, 2.0);  // the subtree keeps its own mass
}

// ---------------------------------------------------------------------------- world objects

TEST(ObjectsInRange, MeasuresToTheBoundingSphere) {
  WorldObject ball;
  ball.name = "ball";
  ball.shape = ShapeKind::kSphere;
  ball.radius_m = 0.5;
  ball.X_WO = At(2.0, 0.0, 0.0);
  WorldObject far = ball;
  far.name = "far";
  far.X_WO = At(10.0, 0.0, 0.0);
  const std::vector<Obstacle> found = ObjectsInRange({ball, far}, Eigen::Vector3d::Zero(), 2.0);
  ASSERT_EQ(found.size(), 1U);
  EXPECT_EQ(found[0].object.name, "ball");
  EXPECT_DOUBLE_EQ(found[0].distance_m, 1.5);
}

}  // namespace
}  // namespace rwbc::plant_sim::detail
