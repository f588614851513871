#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>
#include <type_traits>
#include <vector>

#include "alloc_guard.hpp"
#include "justin_config.hpp"
#include "rwbc/core/controller/controller.hpp"
#include "rwbc/core/model/algorithms.hpp"
#include "rwbc/core/model/model.hpp"

namespace rwbc::core {
namespace {

// Justin as the controller models it (model.yaml).
const Model& Justin() { return rwbc_test::JustinControllerModel(); }

// A bent, well-conditioned pose away from all limits.
Eigen::VectorXd BentPose(const Model& model) {
  Eigen::VectorXd q = Eigen::VectorXd::Zero(model.nv());
  const auto set = [&](const std::string& name, double value) {
    q(model.CoordinateIndex(name)) = value;
  };
  set("torso_joint_2", 0.2);
  set("torso_joint_3", 0.6);
  for (const std::string side : {"right", "left"}) {
    const double sign = side == "right" ? 1.0 : -1.0;
    set(side + "_arm_joint_1", 0.3 * sign);
    set(side + "_arm_joint_2", 0.6);
    set(side + "_arm_joint_3", 0.2 * sign);
    set(side + "_arm_joint_4", 1.3);
    set(side + "_arm_joint_5", 0.3);
    set(side + "_arm_joint_6", 0.4);
    set(side + "_arm_joint_7", 0.3);
  }
  for (int k = 0; k < model.nv(); ++k) {
    const double lo = model.lower_limits()(k);
    const double hi = model.upper_limits()(k);
    if (std::isfinite(lo) && std::isfinite(hi) && (q(k) < lo + 0.3 || q(k) > hi - 0.3)) {
      q(k) = 0.5 * (lo + hi);  // fingers etc.: mid-range
    }
  }
  return q;
}

// Before the table, rwbc/diagnostics reported self_collision and obstacles at level 2 (the
// service's own ternary) although the controller adds them unprojected.
TEST(Controller, PriorityLevelsFollowTheHierarchy) {
  ControllerConfig config = rwbc_test::JustinController();
  config.limits_above_tcp = true;
  config.manipulability_constraint = true;
  const Controller above = Controller::Configure(Justin(), config);
  EXPECT_EQ(above.PriorityLevel(TaskId::kGravity), 1);
  EXPECT_EQ(above.PriorityLevel(TaskId::kSelfCollision), 1);
  EXPECT_EQ(above.PriorityLevel(TaskId::kObstacles), 1);
  EXPECT_EQ(above.PriorityLevel(TaskId::kCartesianRight), 1);
  EXPECT_EQ(above.PriorityLevel(TaskId::kJointLimits), 0);
  EXPECT_EQ(above.PriorityLevel(TaskId::kManipulabilityLeft), 0);
  EXPECT_EQ(above.PriorityLevel(TaskId::kTorso), 2);
  EXPECT_EQ(above.PriorityLevel(TaskId::kPosture), 2);
  config.manipulability_constraint = false;
  const Controller potential = Controller::Configure(Justin(), config);
  EXPECT_EQ(potential.PriorityLevel(TaskId::kJointLimits), 0);
  EXPECT_EQ(potential.PriorityLevel(TaskId::kManipulabilityLeft), 2);
  config.limits_above_tcp = false;
  config.manipulability_constraint = true;
  const Controller inside = Controller::Configure(Justin(), config);
  EXPECT_EQ(inside.PriorityLevel(TaskId::kJointLimits), 2);
  EXPECT_EQ(inside.PriorityLevel(TaskId::kManipulabilityRight), 2);
}

struct Fixture {
  explicit Fixture(const ControllerConfig& config = rwbc_test::JustinController())
      : controller(Controller::Configure(model, config)) {
    state.q = BentPose(model);
    EXPECT_EQ(controller.Activate(model, state, params, ws, refs), Status::kOk);
  }
  const Model& model = Justin();
  Controller controller;
  Workspace ws{model};
  RampedParameters params;
  RobotState state = controller.MakeState();
  References refs = controller.MakeReferences();
  Command command = controller.MakeCommand();

  Status Step() { return controller.Step(model, state, refs, params, ws, command); }
};

TEST(Controller, JustinHas46Coordinates) { EXPECT_EQ(Justin().nv(), 46); }

TEST(Controller, StepIsNoexcept) {
  static_assert(noexcept(std::declval<Controller&>().Step(
      std::declval<const Model&>(), std::declval<const RobotState&>(),
      std::declval<const References&>(), std::declval<const RampedParameters&>(),
      std::declval<Workspace&>(), std::declval<Command&>())));
}

TEST(Controller, NotActiveBeforeActivate) {
  const Model& model = Justin();
  Controller controller = Controller::Configure(model, rwbc_test::JustinController());
  Workspace ws(model);
  RampedParameters params;
  RobotState state = controller.MakeState();
  References refs = controller.MakeReferences();
  Command command = controller.MakeCommand();
  EXPECT_EQ(controller.Step(model, state, refs, params, ws, command), Status::kNotActive);
}

TEST(Controller, UnknownNamesThrowAtConfigure) {
  ControllerConfig config = rwbc_test::JustinController();
  config.tcp_frames[0] = "right_tcpx";
  EXPECT_THROW((void)Controller::Configure(Justin(), config), ModelError);
  config = rwbc_test::JustinController();
  config.base_joints[1] = "";
  EXPECT_THROW((void)Controller::Configure(Justin(), config), std::invalid_argument);
}

TEST(Controller, AtTheLatchedPoseTorqueIsGravity) {
  Fixture f;
  ASSERT_EQ(f.Step(), Status::kOk);
  const Eigen::VectorXd expected = f.controller.torque_mask().cwiseProduct(f.ws.g);
  EXPECT_LT((f.command.tau - expected).norm(), 1e-6 * expected.norm());
  EXPECT_LT(f.command.base_velocity_P.norm(), 1e-12);
  EXPECT_EQ(f.command.diagnostics.saturated_joints, 0);
  EXPECT_LT(f.command.diagnostics.tcp_position_error[0], 1e-12);
  // Neck held where it was.
  for (std::size_t i = 0; i < f.controller.position_controlled().size(); ++i) {
    EXPECT_NEAR(f.command.position(static_cast<Eigen::Index>(i)),
                f.state.q(f.controller.position_controlled()[i]), 1e-9);
  }
}

// The task table and the controller's task objects agree: every task but the three the stages
// compute inline has an output on Justin (which has every task), its report is the diagnostics',
// and the potential energy is the sum of the outputs' energies over the table's non-superposed
// rows.
TEST(Controller, EveryTaskOfTheTableHasItsOutputAndTheEnergyIsTheirSum) {
  Fixture f;
  Pose goal = f.refs.tcp[0].target();
  goal.p_W.x() += 0.05;
  f.refs.tcp[0].SetPoint(goal);
  f.refs.q_posture(*f.model.FindCoordinate("right_arm_joint_1")) += 0.1;
  f.refs.posture_active.setOnes();  // every joint's posture spring loaded
  f.state.v.setConstant(0.02);
  ASSERT_EQ(f.Step(), Status::kOk);
  const bool collision = !rwbc_test::JustinController().collision.hulls.empty();
  double energy = 0.0;
  for (const rwbc::core::TaskInfo& task : rwbc::core::TaskTable()) {
    const rwbc::core::TaskOutput* out = f.controller.Output(task.id);
    // Computed by the controller's stages without an object of their own.
    // The collision tasks exist with a collision model only.
    const bool own_object =
        task.id != TaskId::kNullspaceDamping && task.id != TaskId::kIcr &&
        task.id != TaskId::kLegs &&
        (collision || (task.id != TaskId::kSelfCollision && task.id != TaskId::kObstacles));
    EXPECT_EQ(out != nullptr, own_object) << task.name;
    if (out == nullptr) continue;
    const auto slot = static_cast<std::size_t>(task.id);
    EXPECT_EQ(out->report().torque_norm, f.command.diagnostics.tasks[slot].torque_norm)
        << task.name;
    if (task.placement != rwbc::core::TaskPlacement::kSuperposed) energy += out->Energy();
  }
  EXPECT_GT(energy, 0.0);
  EXPECT_DOUBLE_EQ(f.controller.PotentialEnergy(), energy);
  EXPECT_GT(f.controller.Output(TaskId::kCartesianRight)->Energy(), 0.0);
  EXPECT_GT(f.controller.Output(TaskId::kPosture)->Energy(), 0.0);
}

TEST(Controller, StepAllocatesNothing) {
  Fixture f;
  // Warm up with a moving goal, a ramp in progress and velocities.
  Pose goal = f.refs.tcp[0].target();
  goal.p_W.x() += 0.2;
  f.refs.tcp[0].Start(f.refs.tcp[0].target(), goal, 0.0, 1.0, TimeLaw::kCubic);
  ParameterSet target = ParameterSet::Defaults();
  target[ParamId::kPostureStiffness] = 20.0;
  ASSERT_FALSE(f.params.Request(target, 0.0, 0.5).has_value());
  f.state.v.setConstant(0.05);
  ASSERT_EQ(f.Step(), Status::kOk);
  test::CountAllocations guard;
  for (int i = 0; i < 50; ++i) {
    f.state.time += 1e-3;
    f.state.q += 1e-3 * f.state.v;
    ASSERT_EQ(f.Step(), Status::kOk);
  }
  EXPECT_EQ(guard.count(), 0u);
}

// The controller's data is its structure (fixed at Configure), the step's scratch (overwritten
// before it is read) and what persists between steps, in the controller and in its tasks.
// Activate resets all that persists: a controller that has run for a while, activated again,
// steps bit for bit like a new one activated at the same state, its old workspace and all.
TEST(Controller, ActivatedAgainItStepsLikeANewController) {
  ControllerConfig config = rwbc_test::JustinController();
  config.energy_tank = true;
  Fixture used(config);
  // Run it: a TCP goal on its way, a posture goal, velocities (end stops and admittances move).
  Pose goal = used.refs.tcp[0].target();
  goal.p_W += Eigen::Vector3d(0.2, -0.1, 0.1);
  used.refs.tcp[0].Start(used.refs.tcp[0].target(), goal, 0.0, 0.5, TimeLaw::kCubic);
  used.refs.q_posture.array() += 0.2;
  used.refs.posture_active.setOnes();
  used.refs.base_pose_W.x() += 0.3;
  for (int i = 0; i < 300; ++i) {
    used.state.time += 1e-3;
    used.state.v = 0.05 * Eigen::VectorXd::Ones(used.model.nv()) * std::sin(0.01 * i);
    used.state.q += 1e-3 * used.state.v;
    ASSERT_EQ(used.Step(), Status::kOk);
  }

  Fixture fresh(config);
  RobotState at = used.state;
  at.time += 1e-3;
  used.refs = used.controller.MakeReferences();
  ASSERT_EQ(used.controller.Activate(used.model, at, used.params, used.ws, used.refs), Status::kOk);
  ASSERT_EQ(fresh.controller.Activate(fresh.model, at, fresh.params, fresh.ws, fresh.refs),
            Status::kOk);
  used.state = at;
  fresh.state = at;
  goal = fresh.refs.tcp[1].target();
  goal.p_W.z() -= 0.1;
  for (Fixture* f : {&used, &fresh}) {
    f->refs.tcp[1].Start(f->refs.tcp[1].target(), goal, at.time, 0.2, TimeLaw::kCubic);
  }
  for (int i = 0; i < 200; ++i) {
    for (Fixture* f : {&used, &fresh}) {
      f->state.time += 1e-3;
      f->state.v = 0.1 * Eigen::VectorXd::Ones(f->model.nv()) * std::cos(0.02 * i);
      f->state.q += 1e-3 * f->state.v;
      ASSERT_EQ(f->Step(), Status::kOk);
    }
    ASSERT_TRUE((used.command.tau.array() == fresh.command.tau.array()).all()) << "step " << i;
    ASSERT_TRUE((used.command.position.array() == fresh.command.position.array()).all());
    ASSERT_TRUE((used.command.velocity.array() == fresh.command.velocity.array()).all());
    ASSERT_TRUE(used.command.base_velocity_P == fresh.command.base_velocity_P) << "step " << i;
    ASSERT_TRUE((used.command.leg_velocity.array() == fresh.command.leg_velocity.array()).all());
    ASSERT_EQ(used.controller.tank_energy(), fresh.controller.tank_energy()) << "step " << i;
  }
  EXPECT_GT(used.command.base_velocity_P.norm(), 0.0);
}

TEST(Controller, EnergyTankExcludesTheNullSpaceVelocityDamping) {
  ControllerConfig config = rwbc_test::JustinController();
  config.energy_tank = true;
  config.nullspace_velocity_damping = true;
  EXPECT_THROW((void)Controller::Configure(Justin(), config), std::invalid_argument);
}

// An empty tank that is never filled (energy_tank.fill_fraction 0, initial_energy 0): every
// step whose excess power Π would be positive blends towards the unprojected torque until
// Π = 0 (on the model, to rounding), the tank stays empty, and Step still allocates nothing.
// The state walks through velocities of both signs with a level-2 goal (posture) and a TCP
// goal off their set-points, so the projection injects on some steps and not on others.
TEST(Controller, EmptyEnergyTankBlendsEveryInjectingStepAndAllocatesNothing) {
  ControllerConfig config = rwbc_test::JustinController();
  config.energy_tank = true;
  Fixture f(config);
  ParameterSet set = ParameterSet::Defaults();
  set[ParamId::kEnergyTankFillFraction] = 0.0;
  set[ParamId::kEnergyTankInitialEnergy] = 0.0;
  // The finger posture at 1 Nm/rad (a former default): the light finger chains'
  // damping is what the projection turns into injecting steps here; at the shipped 0.1 these
  // 40 velocities inject nothing and the tank would have nothing to blend.
  set[ParamId::kPostureHandStiffness] = 1.0;
  ASSERT_FALSE(f.params.Request(set, f.state.time, 0.0).has_value());
  // The tank is filled at Activate: again, with initial_energy 0 now in force.
  ASSERT_EQ(f.controller.Activate(f.model, f.state, f.params, f.ws, f.refs), Status::kOk);
  Pose goal = f.refs.tcp[0].target();
  goal.p_W += Eigen::Vector3d(0.05, 0.0, -0.03);
  f.refs.tcp[0].SetPoint(goal);
  f.refs.q_posture.array() += 0.2;
  f.refs.posture_active.setOnes();
  const int n = f.model.nv();
  const Eigen::VectorXd pattern = Eigen::VectorXd::LinSpaced(n, -0.3, 0.3);
  ASSERT_EQ(f.Step(), Status::kOk);
  int blended = 0;
  int not_blended = 0;
  double max_power = -1e9;
  test::CountAllocations guard;
  for (int i = 0; i < 40; ++i) {
    f.state.time += 1e-3;
    f.state.v = std::cos(0.3 * i) * pattern;
    f.state.v.reverseInPlace();
    if (i % 2 == 0) f.state.v = -f.state.v;
    ASSERT_EQ(f.Step(), Status::kOk);
    const double beta = f.command.diagnostics.tank_blend;
    (beta > 0.0 ? blended : not_blended) += 1;
    max_power = std::max(max_power, f.controller.excess_power());
    EXPECT_EQ(f.controller.tank_energy(), 0.0);
    EXPECT_GE(beta, 0.0);
    EXPECT_LE(beta, 1.0);
  }
  EXPECT_EQ(guard.count(), 0u);
  std::printf("empty tank: %d of 40 steps blended, max excess power after it %.3g W\n", blended,
              max_power);
  EXPECT_GT(blended, 0);
  EXPECT_GT(not_blended, 0);
  EXPECT_LE(max_power, 1e-9);
}

TEST(Controller, Level2TorqueProducesNoTcpAcceleration) {
  Fixture f;
  f.state.v.setConstant(0.1);
  ASSERT_EQ(f.Step(), Status::kOk);
  const int n = f.model.nv();
  Eigen::VectorXd tau0 = Eigen::VectorXd::LinSpaced(n, -5.0, 5.0);
  const double before = tau0.norm();
  f.controller.projector().Apply(tau0);
  Eigen::LLT<Eigen::MatrixXd> llt(f.controller.Mt());
  const Eigen::VectorXd xdd = f.controller.tcp_jacobian() * llt.solve(tau0);
  EXPECT_LT(xdd.norm(), 1e-6 * before) << "regularised by hierarchy.regularisation";
  EXPECT_GT(tau0.norm(), 0.1 * before);  // not everything is removed

  // Without regularisation the leak is at round-off level.
  ParameterSet exact = ParameterSet::Defaults();
  exact[ParamId::kHierarchyRegularisation] = 0.0;
  ASSERT_FALSE(f.params.Request(exact, f.state.time, 0.0).has_value());
  ASSERT_EQ(f.Step(), Status::kOk);
  Eigen::VectorXd tau1 = Eigen::VectorXd::LinSpaced(n, -5.0, 5.0);
  f.controller.projector().Apply(tau1);
  const Eigen::VectorXd xdd1 = f.controller.tcp_jacobian() * llt.solve(tau1);
  EXPECT_LT(xdd1.norm(), 1e-9 * before);
}

TEST(Controller, TranslationalSpringPullsTowardTheGoal) {
  Fixture f;
  Pose goal = f.refs.tcp[0].target();
  const Eigen::Vector3d offset(0.05, -0.02, 0.03);
  goal.p_W += offset;
  f.refs.tcp[0].SetPoint(goal);
  ASSERT_EQ(f.Step(), Status::kOk);
  // Task-space acceleration caused by the torque beyond gravity points to the goal.
  const Eigen::VectorXd tau_task = f.command.tau - f.controller.torque_mask().cwiseProduct(f.ws.g);
  Eigen::LLT<Eigen::MatrixXd> llt(f.controller.Mt());
  const Eigen::Vector3d a = (f.controller.tcp_jacobian() * llt.solve(tau_task)).head<3>();
  EXPECT_GT(a.dot(offset), 0.9 * a.norm() * offset.norm() * 0.5);
  EXPECT_NEAR(f.command.diagnostics.tcp_position_error[0], offset.norm(), 1e-9);
}

TEST(Controller, RotationalMomentSign) {
  // Desired frame rotated +0.3 rad about world z relative to the TCP: the moment is +z,
  // magnitude k sin θ (quaternion spring, control law §2).
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const Eigen::Matrix3d R_d =
      Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()).toRotationMatrix() * R;
  const Eigen::Vector3d m_W =
      R * QuaternionSpringMoment(R, R_d, 100.0 * Eigen::Matrix3d::Identity());
  EXPECT_NEAR(m_W.x(), 0.0, 1e-12);
  EXPECT_NEAR(m_W.y(), 0.0, 1e-12);
  EXPECT_NEAR(m_W.z(), 100.0 * std::sin(0.3), 1e-12);
  // Sign of the quaternion does not matter; a 180° error still gives a finite, bounded moment.
  const Eigen::Matrix3d R_flip =
      Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const Eigen::Vector3d m_flip = QuaternionSpringMoment(Eigen::Matrix3d::Identity(), R_flip,
                                                        100.0 * Eigen::Matrix3d::Identity());
  EXPECT_TRUE(m_flip.allFinite());
  EXPECT_LE(m_flip.norm(), 200.0);
}

// The analytic ∂m/∂q of the arm \p arm (coordinates) at the right TCP against central finite
// differences along the coordinates \p along. \return m at q
double ExpectManipulabilityGradient(const Model& model, const Eigen::VectorXd& q,
                                    const std::vector<int>& arm, const std::vector<int>& along) {
  Workspace ws(model);
  const int tcp = model.FrameIndex("right_tcp");
  Matrix6Xd J(6, model.nv());
  const auto m_of = [&](const Eigen::VectorXd& x, Eigen::VectorXd& grad) {
    ForwardKinematics(model, ws, x);
    ComputeFrameJacobian(model, ws, tcp, J);
    return ManipulabilityTask::Manipulability(J, arm, 0.4, grad);
  };
  Eigen::VectorXd grad(model.nv());
  Eigen::VectorXd scratch(model.nv());
  const double m = m_of(q, grad);
  EXPECT_GT(m, 0.0);
  const double h = 1e-6;
  for (const int k : along) {
    Eigen::VectorXd qp = q;
    Eigen::VectorXd qm = q;
    qp(k) += h;
    qm(k) -= h;
    const double fd = (m_of(qp, scratch) - m_of(qm, scratch)) / (2 * h);
    EXPECT_NEAR(grad(k), fd, 1e-6 * std::max(1.0, std::abs(fd)) + 1e-7 * m)
        << model.coordinate_names()[k];
  }
  return m;
}

std::vector<int> RightArm(const Model& model, int joints) {
  std::vector<int> arm;
  for (int i = 0; i < joints; ++i) {
    arm.push_back(model.CoordinateIndex("right_arm_joint_" + std::to_string(i + 1)));
  }
  return arm;
}

// Along every coordinate: the arm is the whole chain to the TCP, so m does not depend on the
// others (a rigid motion of the chain leaves J_s J_sᵀ's determinant as it is).
TEST(Controller, ManipulabilityGradientMatchesFiniteDifferences) {
  const Model& model = Justin();
  std::vector<int> all(model.nv());
  for (int k = 0; k < model.nv(); ++k) all[k] = k;
  const double m = ExpectManipulabilityGradient(model, BentPose(model), RightArm(model, 7), all);
  std::printf("right-arm manipulability at the bent pose: %.4g\n", m);
}

// An arm of six joints (here the first six of Justin's right arm) has its manipulability and the
// analytic gradient along its joints; an arm of fewer has none (J_s J_sᵀ is singular everywhere),
// and one of more than kMaxArmJoints is refused at Configure.
TEST(Controller, ManipulabilityOfArmsOfOtherLengths) {
  const Model& model = Justin();
  const std::vector<int> arm = RightArm(model, 6);
  ExpectManipulabilityGradient(model, BentPose(model), arm, arm);
  std::vector<std::string> names;
  for (const int k : arm) names.push_back(model.coordinate_names()[k]);
  Workspace ws(model);
  const int tcp = model.FrameIndex("right_tcp");
  Matrix6Xd J(6, model.nv());
  Eigen::VectorXd scratch(model.nv());

  ControllerConfig config = rwbc_test::JustinController();
  config.arm_joints[0] = names;
  Fixture six(config);
  ASSERT_EQ(six.Step(), Status::kOk);
  const auto* task =
      static_cast<const ManipulabilityTask*>(six.controller.Output(TaskId::kManipulabilityRight));
  ASSERT_NE(task, nullptr);
  ForwardKinematics(model, ws, six.state.q);
  ComputeFrameJacobian(model, ws, tcp, J);
  const double length = Info(ParamId::kManipulabilityLengthScale).default_value;
  EXPECT_GT(task->manipulability(), 0.0);
  EXPECT_NEAR(task->manipulability(), ManipulabilityTask::Manipulability(J, arm, length, scratch),
              1e-12);
  config.arm_joints[0].pop_back();
  const Controller five = Controller::Configure(model, config);
  EXPECT_EQ(five.Output(TaskId::kManipulabilityRight), nullptr);
  config.arm_joints[0] = names;
  for (int i = 0; i < 5; ++i) config.arm_joints[0].push_back(names[i]);
  EXPECT_THROW((void)Controller::Configure(model, config), std::invalid_argument);
}

TEST(Controller, GoalsOutsideTheWorkspaceStayFiniteAndWithinLimits) {
  Fixture f;
  Pose far = f.refs.tcp[0].target();
  far.p_W += Eigen::Vector3d(5.0, -3.0, 4.0);
  far.q_WF =
      far.q_WF * Eigen::Quaterniond(Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitY()));
  f.refs.tcp[0].SetPoint(far);
  f.refs.tcp[1].SetPoint(far);
  ParameterSet stiff = ParameterSet::Defaults();
  stiff[ParamId::kCartesianRightStiffnessTranslational] = 5000.0;
  stiff[ParamId::kCartesianRightMaxForce] = 2000.0;
  stiff[ParamId::kSelfCollisionBarrierForce] = 6000.0;  // the safety margin: >= 2 (2000 + 450) N
  stiff[ParamId::kObstaclesBarrierForce] = 6000.0;
  ASSERT_FALSE(f.params.Request(stiff, 0.0, 0.0).has_value());
  f.state.v.setConstant(1.0);
  ASSERT_EQ(f.Step(), Status::kOk);
  EXPECT_TRUE(f.command.tau.allFinite());
  EXPECT_TRUE(f.command.base_velocity_P.allFinite());
  EXPECT_TRUE(f.command.position.allFinite());
  EXPECT_GT(f.command.diagnostics.saturated_joints, 0);
  for (int k = 0; k < f.model.nv(); ++k) {
    EXPECT_LE(std::abs(f.command.tau(k)), f.model.effort_limits()(k) + 1e-9) << k;
  }
  EXPECT_LE(std::hypot(f.command.base_velocity_P.x(), f.command.base_velocity_P.y()), 1.0 + 1e-12);
}

// The bent pose with a nearly straight right elbow (m below m₀), its right-arm manipulability
// and ∇m (nv).
struct StraightElbow {
  Eigen::VectorXd q;
  Eigen::VectorXd grad;
  double m{0.0};
};
StraightElbow StraightRightElbow(const Model& model) {
  StraightElbow pose{BentPose(model), Eigen::VectorXd(model.nv()), 0.0};
  pose.q(model.CoordinateIndex("right_arm_joint_4")) = 0.05;
  std::array<int, 7> arm{};
  for (int i = 0; i < 7; ++i) {
    arm[i] = model.CoordinateIndex("right_arm_joint_" + std::to_string(i + 1));
  }
  Workspace ws(model);
  ForwardKinematics(model, ws, pose.q);
  Matrix6Xd J(6, model.nv());
  ComputeFrameJacobian(model, ws, model.FrameIndex("right_tcp"), J);
  pose.m = ManipulabilityTask::Manipulability(
      J, arm, ParameterSet::Defaults()[ParamId::kManipulabilityLengthScale], pose.grad);
  return pose;
}

// Control law §4, §10: below the threshold m₀ the right arm's ∇m row is fully active in the
// continuous projector, so nothing passed through it (TCP impedances, level 2) accelerates m:
// at rest, ∇m · M̃⁻¹ (τ − g) is exactly the manipulability potential's own k_m (1 − μ)² ∇μ
// M̃⁻¹ ∇m (μ = m / m_on), although the TCP spring pulls. Without the row
// (manipulability_constraint = false) the TCP pull shows up along ∇m.
TEST(Controller, ManipulabilityRowStopsTheTcpPullBelowTheThreshold) {
  const Model& model = Justin();
  const auto [q, grad, m] = StraightRightElbow(model);
  Workspace ws(model);
  const ParameterSet defaults = ParameterSet::Defaults();
  const double m0 = defaults[ParamId::kManipulabilityThreshold];
  const double m_on = defaults[ParamId::kManipulabilityOnsetFactor] * m0;
  const double mu = m / m_on;
  ASSERT_GT(m, 0.0);
  ASSERT_LT(m, m0) << "pose not below m0";

  double along[2] = {0.0, 0.0};  // ∇m · M̃⁻¹ (τ − g), with / without the row
  double expected = 0.0;         // the potential's share, with the row
  for (int variant = 0; variant < 2; ++variant) {
    ControllerConfig config = rwbc_test::JustinController();
    config.manipulability_constraint = variant == 0;
    Controller controller = Controller::Configure(model, config);
    // A weaker potential than the default so that no joint saturates at this pose.
    ParameterSet set = defaults;
    set[ParamId::kManipulabilityGain] = 10.0;
    RampedParameters params(set);
    RobotState state = controller.MakeState();
    state.q = q;
    References refs = controller.MakeReferences();
    Command command = controller.MakeCommand();
    ASSERT_EQ(controller.Activate(model, state, params, ws, refs), Status::kOk);
    Pose goal = refs.tcp[0].target();
    goal.p_W += Eigen::Vector3d(0.03, -0.02, 0.02);
    refs.tcp[0].SetPoint(goal);
    ASSERT_EQ(controller.Step(model, state, refs, params, ws, command), Status::kOk);
    const Diagnostics& d = command.diagnostics;
    ASSERT_EQ(d.saturated_joints, 0);
    ASSERT_EQ(d.tasks[static_cast<int>(TaskId::kJointLimits)].torque_norm, 0.0);
    EXPECT_GT(d.tasks[static_cast<int>(TaskId::kCartesianRight)].torque_norm, 1.0);
    EXPECT_NEAR(d.manipulability_activation[0], variant == 0 ? 1.0 : 0.0, 1e-12);
    const Eigen::VectorXd tau_task = command.tau - controller.torque_mask().cwiseProduct(ws.g);
    Eigen::LLT<Eigen::MatrixXd> llt(controller.Mt());
    const Eigen::VectorXd Minv_grad = llt.solve(grad);
    along[variant] = grad.dot(llt.solve(tau_task));
    if (variant == 0) {
      // With the ∇m row in the projector, Step still allocates nothing.
      RobotState later = state;
      later.time += 1e-3;
      Command scratch = controller.MakeCommand();
      test::CountAllocations guard;
      EXPECT_EQ(controller.Step(model, later, refs, params, ws, scratch), Status::kOk);
      EXPECT_EQ(guard.count(), 0u);
      EXPECT_GT(scratch.diagnostics.manipulability_activation[0], 0.99);
      expected =
          set[ParamId::kManipulabilityGain] * (1.0 - mu) * (1.0 - mu) / m_on * grad.dot(Minv_grad);
    }
  }
  std::printf(
      "m / m_on = %.3f; grad m . M^-1 (tau - g): with the row %.6g (potential alone %.6g), "
      "without %.6g\n",
      mu, along[0], expected, along[1]);
  EXPECT_GT(expected, 0.0);
  EXPECT_NEAR(along[0], expected, 1e-6 * expected);
  EXPECT_GT(std::abs(along[1] - expected), 0.05 * expected);
}

// The ∇m row's anticipation and one-sided damper (ManipulabilityTask, manipulability_task.hpp), at
// the nearly straight elbow of the test above, one Step after Activate (at rest unless said
// otherwise). Anticipation: with m above the onset m_on the row stays off at rest and starts
// (rate-limited) when m falls fast enough that m + T_p ṁ < m₀; a rising m does not delay it.
// Damper: switching manipulability.brake_rate from 0 to r adds Δτ with ∇m M̃⁻¹ Δτ = −a r ∇m q̇ (the
// deceleration of m) and q̇ᵀ Δτ < 0 while m falls; nothing while m rises or the row is off.
// The braking Step allocates nothing.
TEST(Controller, ManipulabilityRowAnticipatesAFallingMAndItsDamperBrakesIt) {
  const Model& model = Justin();
  const auto [q, grad, m] = StraightRightElbow(model);
  Workspace ws(model);
  // A weaker potential than the default so that no joint saturates at this pose.
  ParameterSet defaults = ParameterSet::Defaults();
  defaults[ParamId::kManipulabilityGain] = 10.0;
  ASSERT_LT(m, defaults[ParamId::kManipulabilityThreshold]) << "pose not below m0";

  ControllerConfig config = rwbc_test::JustinController();
  config.manipulability_constraint = true;  // the row under test (off by default)
  Controller controller = Controller::Configure(model, config);
  struct Result {
    Eigen::VectorXd tau;
    double activation{-1.0};  // the right arm's row, after the Step
    int saturated{-1};
    std::size_t allocations{0};  // by the Step
  };
  const auto step = [&](const ParameterSet& set, const Eigen::VectorXd& v_activate,
                        const Eigen::VectorXd& v) {
    RampedParameters params(set);
    RobotState state = controller.MakeState();
    state.q = q;
    state.v = v_activate;
    References refs = controller.MakeReferences();
    Command command = controller.MakeCommand();
    EXPECT_EQ(controller.Activate(model, state, params, ws, refs), Status::kOk);
    state.v = v;
    Result r;
    Status status = Status::kNotActive;
    {
      test::CountAllocations guard;
      status = controller.Step(model, state, refs, params, ws, command);
      r.allocations = guard.count();
    }
    EXPECT_EQ(status, Status::kOk);
    r.tau = command.tau;
    r.activation = command.diagnostics.manipulability_activation[0];
    r.saturated = command.diagnostics.saturated_joints;
    return r;
  };
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(model.nv());
  step(defaults, zero, zero);  // M̃ at q
  Eigen::LLT<Eigen::MatrixXd> llt(controller.Mt());
  const Eigen::VectorXd Minv_grad = llt.solve(grad);
  // q̇ along M̃⁻¹ ∇m with ∇m q̇ = m_dot.
  const auto along = [&](double m_dot) -> Eigen::VectorXd {
    return (m_dot / grad.dot(Minv_grad)) * Minv_grad;
  };
  const double step_rate =
      defaults[ParamId::kControlPeriod] / defaults[ParamId::kManipulabilityActivationTime];

  // Anticipation. m₀ = m / 1.5: m is above m_on = 1.2 m₀ = 0.8 m. ṁ = −10 m per second brings
  // m + T_p ṁ (T_p = 0.1 s) to 0, below m₀.
  ParameterSet above = defaults;
  above[ParamId::kManipulabilityThreshold] = m / 1.5;
  EXPECT_EQ(step(above, zero, zero).activation, 0.0) << "at rest above the onset";
  EXPECT_EQ(step(above, zero, along(-10.0 * m)).activation, step_rate)
      << "falling fast above the onset: the row starts, rate-limited";
  EXPECT_EQ(step(above, zero, along(10.0 * m)).activation, 0.0) << "rising fast";
  ParameterSet no_anticipation = above;
  no_anticipation[ParamId::kManipulabilityAnticipationTime] = 0.0;
  EXPECT_EQ(step(no_anticipation, zero, along(-10.0 * m)).activation, 0.0)
      << "falling fast, anticipation off";
  // m₀ = m / 1.1: m is inside the band, a = smoothstep(1/2) = 1/2 at rest.
  ParameterSet inside = defaults;
  inside[ParamId::kManipulabilityThreshold] = m / 1.1;
  const double a_rest = step(inside, zero, zero).activation;
  EXPECT_NEAR(a_rest, 0.5, 1e-9);
  EXPECT_EQ(step(inside, zero, along(10.0 * m)).activation, a_rest) << "rising fast inside";

  // Damper, with the row fully active (below m₀), half active (inside the band) and off
  // (above the onset): ṁ = ∓0.01 m₀ per second.
  const double rate = defaults[ParamId::kManipulabilityBrakeRate];
  for (const ParameterSet* set : {&defaults, &inside, &above}) {
    ParameterSet no_brake = *set;
    no_brake[ParamId::kManipulabilityBrakeRate] = 0.0;
    const double m0 = (*set)[ParamId::kManipulabilityThreshold];
    for (const double sign : {-1.0, 1.0}) {
      const Eigen::VectorXd v = along(sign * 0.01 * m0);
      const Result braked = step(*set, v, v);
      const Result free = step(no_brake, v, v);
      ASSERT_EQ(braked.saturated, 0);
      ASSERT_EQ(free.saturated, 0);
      EXPECT_EQ(braked.allocations, 0u);
      const Eigen::VectorXd dtau = braked.tau - free.tau;
      const double m_dot = grad.dot(v);
      const double expected = sign < 0.0 ? -braked.activation * rate * m_dot : 0.0;
      std::printf(
          "m0 = m / %.2f, a %.3f, m dot %+.3g m0/s: grad m . M^-1 dtau %.6g (expected %.6g), "
          "qdot . dtau %.3g W\n",
          m / m0, braked.activation, m_dot / m0, grad.dot(llt.solve(dtau)), expected, v.dot(dtau));
      if (sign < 0.0 && braked.activation > 0.0) {
        EXPECT_NEAR(grad.dot(llt.solve(dtau)), expected, 1e-6 * std::abs(expected));
        EXPECT_LT(v.dot(dtau), 0.0);
      } else {
        EXPECT_EQ(dtau.norm(), 0.0) << "a rising m, or the row off: no braking";
      }
    }
  }
}

TEST(Controller, SingularArmStaysFinite) {
  Fixture f;
  f.state.q = Eigen::VectorXd::Zero(f.model.nv());  // arms stretched: singular
  for (int k = 0; k < f.model.nv(); ++k) {
    const double lo = f.model.lower_limits()(k);
    if (std::isfinite(lo) && lo > 0.0) f.state.q(k) = lo;
  }
  Pose goal = f.refs.tcp[0].target();
  f.refs.tcp[0].SetPoint(goal);
  ASSERT_EQ(f.Step(), Status::kOk);
  EXPECT_TRUE(f.command.tau.allFinite());
  EXPECT_TRUE(f.command.diagnostics.tasks[static_cast<int>(TaskId::kManipulabilityRight)].active);
}

TEST(Controller, InvalidStateIsRejected) {
  Fixture f;
  f.state.v(5) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(f.Step(), Status::kInvalidState);
  EXPECT_EQ(f.command.base_velocity_P, Eigen::Vector3d::Zero());
  RobotState wrong(3);
  EXPECT_EQ(f.controller.Step(f.model, wrong, f.refs, f.params, f.ws, f.command),
            Status::kInvalidState);
}

// A torso set-point 1e307 m away makes the torso spring's force infinite (it has no
// saturation), and 0 · inf in Jᵀ F makes NaN torques: the step says so and hands out nothing
// of it; the previous command stands, the base stops, and the next sane step works again.
TEST(Controller, NonFiniteCommandIsNeverHandedOut) {
  Fixture f;
  ASSERT_EQ(f.Step(), Status::kOk);
  const Command good = f.command;
  Pose far = f.refs.torso.target();
  const Pose held = far;
  far.p_W.x() = 1e307;
  f.refs.torso.SetPoint(far);
  f.state.time += 1e-3;
  EXPECT_EQ(f.Step(), Status::kNonFiniteCommand);
  EXPECT_EQ(f.command.tau, good.tau);
  EXPECT_EQ(f.command.position, good.position);
  EXPECT_EQ(f.command.velocity, good.velocity);
  EXPECT_EQ(f.command.base_velocity_P, Eigen::Vector3d::Zero());
  EXPECT_TRUE(f.command.leg_velocity.isZero());
  EXPECT_STREQ(ToString(Status::kNonFiniteCommand),
               "non-finite command (a task's output overflowed; are the references in range?)");
  f.refs.torso.SetPoint(held);
  f.state.time += 1e-3;
  ASSERT_EQ(f.Step(), Status::kOk);
  EXPECT_TRUE(f.command.tau.allFinite());
  EXPECT_TRUE(f.command.position.allFinite());
}

TEST(Controller, BaseAdmittanceHasAForceThreshold) {
  Fixture f;
  // A small TCP offset: the base torque stays below the stiction threshold → base at rest.
  Pose goal = f.refs.tcp[0].target();
  goal.p_W.x() += 0.005;
  f.refs.tcp[0].SetPoint(goal);
  ASSERT_EQ(f.Step(), Status::kOk);
  EXPECT_TRUE(f.command.diagnostics.base_at_rest);
  EXPECT_EQ(f.command.base_velocity_P, Eigen::Vector3d::Zero());
  // A large one moves the base forward (platform x) within a few steps.
  goal.p_W.x() += 0.3;
  f.refs.tcp[0].SetPoint(goal);
  for (int i = 0; i < 20; ++i) {
    f.state.time += 1e-3;
    ASSERT_EQ(f.Step(), Status::kOk);
  }
  EXPECT_FALSE(f.command.diagnostics.base_at_rest);
  EXPECT_GT(f.command.base_velocity_P.x(), 0.0);
}

TEST(Controller, GainRampKeepsTorqueContinuous) {
  Fixture f;
  Pose goal = f.refs.tcp[0].target();
  goal.p_W.y() += 0.1;
  f.refs.tcp[0].SetPoint(goal);
  ASSERT_EQ(f.Step(), Status::kOk);
  ParameterSet target = ParameterSet::Defaults();
  target[ParamId::kCartesianRightStiffnessTranslational] = 2000.0;
  ASSERT_FALSE(f.params.Request(target, f.state.time, 0.5).has_value());
  Eigen::VectorXd previous = f.command.tau;
  double max_jump = 0.0;
  for (int i = 0; i < 600; ++i) {
    f.state.time += 1e-3;
    ASSERT_EQ(f.Step(), Status::kOk);
    max_jump = std::max(max_jump, (f.command.tau - previous).cwiseAbs().maxCoeff());
    previous = f.command.tau;
  }
  EXPECT_LT(max_jump, 0.5);  // Nm per ms; an instant switch would jump by ~150 N × lever
}

TEST(Controller, EndStopPushesAwayFromTheLimit) {
  Fixture f;
  const int k = f.model.CoordinateIndex("right_arm_joint_4");
  f.state.q(k) = f.model.upper_limits()(k) - 0.02;
  f.refs.q_posture(k) = f.state.q(k);
  ASSERT_EQ(f.Step(), Status::kOk);
  EXPECT_TRUE(f.command.diagnostics.tasks[static_cast<int>(TaskId::kJointLimits)].active);
  EXPECT_GT(f.command.diagnostics.limit_rows_in_projector, 0);
  // The coupled torso row: q2 + q3 near 135°.
  Fixture g;
  const int q2 = g.model.CoordinateIndex("torso_joint_2");
  const int q3 = g.model.CoordinateIndex("torso_joint_3");
  g.state.q(q2) = 1.0;
  g.state.q(q3) = 2.356194490192345 - 1.0 - 0.02;
  g.refs.q_posture = g.state.q;
  ASSERT_EQ(g.Step(), Status::kOk);
  EXPECT_TRUE(g.command.diagnostics.tasks[static_cast<int>(TaskId::kJointLimits)].active);
}

// The paper's hierarchy (Sec. IV, the default): end stops, manipulability, torso, base pose,
// posture and ICR act in the null space of the Cartesian impedances, so with an end stop active
// and the TCPs off their goals nothing but the TCP impedances accelerates the TCPs:
// J M̃⁻¹ (τ − τ_tcp) ≈ 0 (gravity and the collision tasks aside, the first cancelled by the
// model, the second absent here). With the end stops above the TCPs (limits_above_tcp) their
// torque reaches the TCP space: the negative control.
TEST(Controller, EndStopInTheNullSpaceLeavesTheTcpAccelerationToTheTcps) {
  double leak[2] = {0.0, 0.0};
  double tcp_share[2] = {0.0, 0.0};
  for (int variant = 0; variant < 2; ++variant) {
    ControllerConfig config = rwbc_test::JustinController();
    config.limits_above_tcp = variant == 1;
    Fixture f(config);
    const int k = f.model.CoordinateIndex("right_arm_joint_4");
    f.state.q(k) = f.model.upper_limits()(k) - 0.02;  // inside the end stop's band
    f.state.v.setConstant(0.05);
    ASSERT_EQ(f.controller.Activate(f.model, f.state, f.params, f.ws, f.refs), Status::kOk);
    Pose right = f.refs.tcp[0].target();
    right.p_W += Eigen::Vector3d(0.05, -0.03, 0.02);
    f.refs.tcp[0].SetPoint(right);
    Pose left = f.refs.tcp[1].target();
    left.p_W += Eigen::Vector3d(-0.02, 0.04, 0.0);
    f.refs.tcp[1].SetPoint(left);
    f.refs.q_posture(k) -= 0.1;  // the posture and the end stop both load level 2
    f.refs.posture_active(k) = 1.0;
    ASSERT_EQ(f.Step(), Status::kOk);
    ASSERT_TRUE(f.command.diagnostics.tasks[static_cast<int>(TaskId::kJointLimits)].active);
    ASSERT_GT(f.controller.constraint_torque().norm(), 1.0);
    Eigen::LLT<Eigen::MatrixXd> llt(f.controller.Mt());
    const Eigen::MatrixXd& J = f.controller.tcp_jacobian();
    const Eigen::VectorXd others = f.controller.level2_torque() + f.controller.damping_torque();
    leak[variant] = (J * llt.solve(others)).norm();
    tcp_share[variant] = (J * llt.solve(f.controller.level1_torque())).norm();
  }
  std::printf(
      "TCP acceleration from all but the TCP impedances: %.3g (paper) / %.3g "
      "(limits_above_tcp), from the TCP impedances %.3g / %.3g\n",
      leak[0], leak[1], tcp_share[0], tcp_share[1]);
  EXPECT_LT(leak[0], 1e-6 * tcp_share[0]);
  EXPECT_GT(leak[1], 1e-2 * tcp_share[1]);
}

// Controller::excess_power() Π = q̇ᵀτ − Σ spring powers: the springs' share Σ = q̇ᵀτ − Π must be
// −dV/dt of PotentialEnergy() along q̇ (central differences), with every potential loaded: both
// TCPs off their goals, the base and the posture off theirs, the right arm below the
// manipulability threshold, an elbow and the coupled torso row in their end-stop bands. Both
// damping variants (with nullspace_velocity_damping the torso and posture damp Nᵀq̇, and their
// spring power must still use q̇).
TEST(Controller, ExcessPowerSpringShareIsTheRateOfThePotentials) {
  for (const bool null_damping : {false, true}) {
    ControllerConfig config = rwbc_test::JustinController();
    config.nullspace_velocity_damping = null_damping;
    Fixture f(config);
    const Model& model = f.model;
    Controller& controller = f.controller;
    RobotState& state = f.state;
    References& refs = f.refs;
    Eigen::VectorXd q = BentPose(model);
    q(model.CoordinateIndex("right_arm_joint_4")) = 0.05;  // nearly straight: m < m0
    q(model.CoordinateIndex("left_arm_joint_4")) =
        model.upper_limits()(model.CoordinateIndex("left_arm_joint_4")) - 0.03;
    q(model.CoordinateIndex("torso_joint_2")) = 1.0;
    q(model.CoordinateIndex("torso_joint_3")) = 2.356194490192345 - 1.0 - 0.03;
    state.q = q;
    ASSERT_EQ(controller.Activate(model, state, f.params, f.ws, refs), Status::kOk);
    for (int s = 0; s < kNumSides; ++s) {
      Pose goal = refs.tcp[s].target();
      goal.p_W += Eigen::Vector3d(0.05, -0.03, 0.04);
      goal.q_WF = Eigen::Quaterniond(Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitZ())) * goal.q_WF;
      refs.tcp[s].SetPoint(goal);
    }
    refs.base_pose_W += Eigen::Vector3d(0.1, -0.05, 0.1);
    for (Eigen::Index i = 0; i < refs.q_posture.size(); ++i) refs.q_posture(i) += 0.05;
    refs.posture_active.setOnes();
    Eigen::VectorXd v(model.nv());
    for (Eigen::Index i = 0; i < v.size(); ++i)
      v(i) = 0.3 * std::sin(1.7 * static_cast<double>(i) + 0.4);
    state.v = v;
    const auto potential_at = [&](const Eigen::VectorXd& q_at) {
      state.q = q_at;
      state.time += 1e-3;
      EXPECT_EQ(f.Step(), Status::kOk);
      return controller.PotentialEnergy();
    };
    const double h = 1e-6;
    const double v_plus = potential_at(q + h * v);
    const double v_minus = potential_at(q - h * v);
    (void)potential_at(q);
    const auto& d = f.command.diagnostics;
    ASSERT_TRUE(d.tasks[static_cast<int>(TaskId::kJointLimits)].active);
    ASSERT_TRUE(d.tasks[static_cast<int>(TaskId::kManipulabilityRight)].active);
    const Eigen::VectorXd tau = controller.level1_torque() + controller.level2_torque() +
                                controller.damping_torque() + controller.joint_damping_torque();
    const double springs = v.dot(tau) - controller.excess_power();
    const double expected = -(v_plus - v_minus) / (2.0 * h);
    std::printf("null-space velocity damping %d: spring power %.6f W, -dV/dt %.6f W, Pi %.6f W\n",
                null_damping ? 1 : 0, springs, expected, controller.excess_power());
    EXPECT_GT(std::abs(expected), 1.0) << "the potentials should be loaded";
    EXPECT_NEAR(springs, expected, 1e-5 * std::abs(expected) + 1e-6);
  }
}

}  // namespace
}  // namespace rwbc::core
