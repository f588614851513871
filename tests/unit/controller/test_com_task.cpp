// The centre-of-mass impedance (com_task.hpp), the example of a plug-in level-2 task: its
// Jacobian against finite differences, its spring as the gradient of its energy, and its path
// through the controller (table row, diagnostics, potential energy), off by default.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "justin_config.hpp"
#include "rwbc/core/controller/controller.hpp"
#include "rwbc/core/model/algorithms.hpp"
#include "rwbc/core/tasks/com_task.hpp"

namespace rwbc::core {
namespace {

const Model& Justin() { return rwbc_test::JustinControllerModel(); }

/// A bent pose inside the limits (the arms forward, the torso leaning).
Eigen::VectorXd Pose(double lean) {
  const Model& model = Justin();
  Eigen::VectorXd q = Eigen::VectorXd::Zero(model.nv());
  for (int k = 0; k < model.nv(); ++k) {
    const double lo = model.lower_limits()(k);
    const double hi = model.upper_limits()(k);
    if (std::isfinite(lo) && std::isfinite(hi)) q(k) = lo + (0.4 + 0.1 * lean) * (hi - lo);
  }
  const auto set = [&](const std::string& name, double value) {
    q(model.CoordinateIndex(name)) = value;
  };
  set("torso_joint_2", 0.2 + lean);
  set("torso_joint_3", 0.5);
  set("right_arm_joint_2", 0.6 + lean);
  return q;
}

/// The kinematics, M̃ = M and its factor at q, and a task context over them.
struct Scene {
  explicit Scene(const Eigen::VectorXd& q_in, const Eigen::VectorXd& v_in) : q(q_in), v(v_in) {
    ForwardKinematics(Justin(), ws, q);
    ComputeMassMatrix(Justin(), ws);
    FactorizeMassMatrix(Justin(), ws);
    factor.Bind(Justin(), ws);
  }
  TaskContext Context() const { return TaskContext{Justin(), ws, ws.M, factor, q, v, p, 1e-3}; }
  Eigen::VectorXd q;
  Eigen::VectorXd v;
  Workspace ws{Justin()};
  MassMatrixFactor factor;
  ParameterSet p = ParameterSet::Defaults();
};

ComTask MakeTask() {
  const ControllerConfig config = rwbc_test::JustinController();
  static const Eigen::VectorXd mask = [&] {
    Eigen::VectorXd m = Eigen::VectorXd::Ones(Justin().nv());
    for (const std::string& name : config.position_controlled_joints) {
      m(Justin().CoordinateIndex(name)) = 0.0;
    }
    return m;
  }();
  std::array<int, 3> base{};
  for (int a = 0; a < 3; ++a) base[a] = Justin().CoordinateIndex(config.base_joints[a]);
  return ComTask(NullSpaceTaskSetup{Justin(), base, mask});
}

TEST(ComTask, JacobianMatchesFiniteDifferencesAndLeavesTheBaseOut) {
  ComTask task = MakeTask();
  const Eigen::VectorXd q0 = Pose(0.1);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(Justin().nv());
  Scene at(q0, zero);
  task.Activate(at.Context());
  const Eigen::MatrixXd JT = task.jacobian_transpose();
  const ControllerConfig config = rwbc_test::JustinController();
  const double h = 1e-6;
  double largest = 0.0;
  for (int k = 0; k < Justin().nv(); ++k) {
    Eigen::VectorXd qp = q0, qm = q0;
    qp(k) += h;
    qm(k) -= h;
    Scene plus(qp, zero), minus(qm, zero);
    task.Activate(plus.Context());
    const Eigen::Vector2d cp = task.position();
    task.Activate(minus.Context());
    const Eigen::Vector2d cm = task.position();
    const Eigen::Vector2d fd = (cp - cm) / (2.0 * h);
    const std::string& name = Justin().coordinate_names()[static_cast<std::size_t>(k)];
    const bool base = name == config.base_joints[0] || name == config.base_joints[1] ||
                      name == config.base_joints[2];
    bool position_controlled = false;
    for (const std::string& pc : config.position_controlled_joints) {
      position_controlled = position_controlled || pc == name;
    }
    if (base || position_controlled) {
      EXPECT_EQ(JT.row(k).norm(), 0.0) << name;  // left to the base pose task / the servo
      continue;
    }
    EXPECT_NEAR((JT.row(k).transpose() - fd).norm(), 0.0, 1e-7) << name;
    largest = std::max(largest, fd.norm());
  }
  EXPECT_GT(largest, 0.01);  // the torso and arms do move the CoM
  // The base's own motion leaves c_B as it is: c_B is relative to the base.
  Eigen::VectorXd shifted = q0;
  shifted(Justin().CoordinateIndex(config.base_joints[0])) += 0.7;
  shifted(Justin().CoordinateIndex(config.base_joints[2])) += 0.4;
  Scene a(q0, zero), b(shifted, zero);
  task.Activate(a.Context());
  const Eigen::Vector2d ca = task.position();
  task.Activate(b.Context());
  EXPECT_NEAR((task.position() - ca).norm(), 0.0, 1e-12);
}

TEST(ComTask, SpringIsTheNegativeGradientOfItsEnergyAndSaturates) {
  ComTask task = MakeTask();
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(Justin().nv());
  Scene latch(Pose(0.0), zero);
  task.Activate(latch.Context());
  const Eigen::VectorXd q = Pose(0.15);
  const auto energy = [&](const Eigen::VectorXd& at_q) {
    Scene s(at_q, zero);
    s.p[ParamId::kComWeight] = 1.0;
    task.Compute(s.Context());
    return task.Energy();
  };
  Scene s(q, zero);
  s.p[ParamId::kComWeight] = 1.0;
  task.Compute(s.Context());
  const Eigen::VectorXd tau = task.torque();
  const double e0 = task.Energy();
  ASSERT_GT(e0, 0.0);
  EXPECT_TRUE(task.report().active);
  ASSERT_LT((task.position() - task.reference()).norm() * s.p[ParamId::kComStiffness],
            s.p[ParamId::kComMaxForce]);  // the quadratic part
  const double h = 1e-6;
  for (const char* name : {"torso_joint_2", "right_arm_joint_2", "left_arm_joint_4"}) {
    const int k = Justin().CoordinateIndex(name);
    Eigen::VectorXd qp = q, qm = q;
    qp(k) += h;
    qm(k) -= h;
    const double gradient = (energy(qp) - energy(qm)) / (2.0 * h);
    EXPECT_NEAR(tau(k), -gradient, 1e-6 + 1e-5 * std::abs(gradient)) << name;
  }
  // A spring beyond F_max is cut to F_max: ‖F‖ = ‖(J⁺)ᵀ τ‖ is F_max where the linear spring
  // would give more, and the energy grows linearly.
  Scene far(Pose(0.6), zero);
  far.p[ParamId::kComWeight] = 1.0;
  far.p[ParamId::kComStiffness] = 5000.0;
  task.Compute(far.Context());
  const Eigen::MatrixXd JT = task.jacobian_transpose();
  const Eigen::Vector2d force = (JT.transpose() * JT).ldlt().solve(JT.transpose() * task.torque());
  EXPECT_NEAR(force.norm(), far.p[ParamId::kComMaxForce], 1e-6);
  // Off (the default weight 0): no torque, no energy.
  Scene off(q, zero);
  task.Compute(off.Context());
  EXPECT_EQ(task.torque().norm(), 0.0);
  EXPECT_EQ(task.Energy(), 0.0);
  EXPECT_FALSE(task.report().active);
}

// Through the controller: the table row makes it a level-2 task in the diagnostics and the
// potential energy, with no code of its own in the controller.
TEST(ComTask, TheControllerRunsItFromTheTaskTable) {
  const Model& model = Justin();
  Controller controller = Controller::Configure(model, rwbc_test::JustinController());
  EXPECT_EQ(controller.PriorityLevel(TaskId::kCom), 2);
  EXPECT_STREQ(TaskName(TaskId::kCom), "com");
  Workspace ws(model);
  RobotState state = controller.MakeState();
  References refs = controller.MakeReferences();
  Command command = controller.MakeCommand();
  state.q = Pose(0.0);
  ParameterSet on = ParameterSet::Defaults();
  on[ParamId::kComWeight] = 1.0;
  for (const bool enabled : {false, true}) {
    RampedParameters params(enabled ? on : ParameterSet::Defaults());
    state.q = Pose(0.0);
    state.time = 0.0;
    ASSERT_EQ(controller.Activate(model, state, params, ws, refs), Status::kOk);
    const double before = controller.PotentialEnergy();
    state.q = Pose(0.1);  // leaning out, references held
    state.time = 1e-3;
    ASSERT_EQ(controller.Step(model, state, refs, params, ws, command), Status::kOk);
    const TaskReport& report = command.diagnostics.tasks[static_cast<std::size_t>(TaskId::kCom)];
    EXPECT_EQ(report.active, enabled);
    EXPECT_EQ(report.torque_norm > 0.0, enabled);
    // The CoM spring's energy is in the controller's potential energy when it is on.
    ComTask task = MakeTask();
    Scene latch(Pose(0.0), Eigen::VectorXd::Zero(model.nv()));
    task.Activate(latch.Context());
    Scene now(Pose(0.1), Eigen::VectorXd::Zero(model.nv()));
    now.p[ParamId::kComWeight] = enabled ? 1.0 : 0.0;
    task.Compute(now.Context());
    EXPECT_GE(before, 0.0);
    if (enabled) {
      EXPECT_GT(task.Energy(), 0.0);
    }
    static double energy_off = 0.0;
    if (!enabled) {
      energy_off = controller.PotentialEnergy();
    } else {
      EXPECT_NEAR(controller.PotentialEnergy() - energy_off, task.Energy(),
                  1e-9 + 1e-9 * task.Energy());
    }
  }
}

}  // namespace
}  // namespace rwbc::core
