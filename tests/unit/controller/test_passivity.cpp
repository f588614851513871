// Passivity of the closed loop, the manipulability threshold from workspace sampling, and
// hand-computed reference-frame and sign conventions (METHOD.md §2, §7, §8, §10).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "rwbc/core/algorithms.hpp"
#include "rwbc/core/controller.hpp"
#include "rwbc/core/model.hpp"

namespace rwbc::core {
namespace {

ModelOptions JustinOptions() {
  ModelOptions options;
  options.couplings.push_back(
      JointCoupling{"torso_joint_4", {{"torso_joint_2", -1.0}, {"torso_joint_3", -1.0}}, 0.0});
  for (const char* wheel : {"fl", "fr", "rl", "rr"}) {
    for (const char* kind : {"leg", "steer", "wheel"}) {
      options.locked_joints.push_back(LockedJoint{std::string(kind) + "_" + wheel + "_joint", 0.0});
    }
  }
  return options;
}

const Model& Justin() {
  static const Model model = Model::FromUrdfFile(
      std::string(RWBC_CONFIG_DIR) + "/robots/justin/justin.urdf", JustinOptions());
  return model;
}

Eigen::VectorXd BentPose(const Model& model) {
  Eigen::VectorXd q = Eigen::VectorXd::Zero(model.nv());
  const auto set = [&](const std::string& name, double value) {
    q(model.CoordinateIndex(name)) = value;
  };
  set("torso_joint_2", 0.2);
  set("torso_joint_3", 0.6);
  for (const std::string side : {"right", "left"}) {
    const double sign = side == "right" ? 1.0 : -1.0;
    const double arm[7] = {0.3 * sign, 0.6, 0.2 * sign, 1.3, 0.3, 0.4, 0.3};
    for (int i = 0; i < 7; ++i) set(side + "_arm_joint_" + std::to_string(i + 1), arm[i]);
  }
  for (int k = 0; k < model.nv(); ++k) {
    const double lo = model.lower_limits()(k);
    const double hi = model.upper_limits()(k);
    if (std::isfinite(lo) && std::isfinite(hi) && (q(k) < lo + 0.3 || q(k) > hi - 0.3)) {
      q(k) = 0.5 * (lo + hi);
    }
  }
  return q;
}

struct Fixture {
  const Model& model = Justin();
  Controller controller = Controller::Configure(model, ControllerConfig{});
  Workspace ws{model};
  RampedParameters params;
  RobotState state = controller.MakeState();
  References refs = controller.MakeReferences();
  Command command = controller.MakeCommand();

  explicit Fixture(const Eigen::VectorXd& q) {
    state.q = q;
    EXPECT_EQ(controller.Activate(model, state, params, ws, refs), Status::kOk);
  }
  Fixture() : Fixture(BentPose(Justin())) {}
  Status Step() { return controller.Step(model, state, refs, params, ws, command); }
};

// Goals fixed, no disturbance: the controller on the rigid-body model of the core itself
// (M q̈ + C q̇ + g = τ, semi-implicit Euler at 4 kHz, controller every step). Base and neck
// are locked (they move through their admittances, which are dissipative by construction:
// damping and Coulomb friction), every torque-controlled joint is free. With gravity
// compensated exactly, the storage function is ½ q̇ᵀ M q̇ + Σ task potentials.
TEST(Passivity, TotalEnergyNeverIncreases) {
  Fixture f;
  const Model& model = f.model;
  const int n = model.nv();
  // Start away from the goals: both TCP goals offset and turned, posture at the latched pose.
  for (int s = 0; s < kNumSides; ++s) {
    Pose goal = f.refs.tcp[s].target();
    goal.p_W += Eigen::Vector3d(0.06, s == 0 ? -0.04 : 0.04, -0.05);
    goal.q_WF = Eigen::Quaterniond(Eigen::AngleAxisd(0.25, Eigen::Vector3d(1, 1, 0).normalized())) *
                goal.q_WF;
    f.refs.tcp[s].SetPoint(goal);
  }
  const Eigen::VectorXd& free = f.controller.torque_mask();
  std::vector<int> idx;
  for (int k = 0; k < n; ++k) {
    if (free(k) != 0.0) idx.push_back(k);
  }
  const int m = static_cast<int>(idx.size());
  Workspace sim(model);
  Eigen::MatrixXd M_ff(m, m);
  Eigen::VectorXd rhs(m);
  const double dt = 2.5e-4;
  const double duration = 10.0;
  double e_min = 0.0;
  double max_rise = 0.0;
  double e0 = 0.0;
  double e_end = 0.0;
  double t_worst = 0.0;
  for (int i = 0; i <= static_cast<int>(duration / dt); ++i) {
    ASSERT_EQ(f.Step(), Status::kOk) << "t = " << f.state.time;
    NonlinearEffects(model, sim, f.state.q, f.state.v);
    ComputeMassMatrix(model, sim);
    const double energy = KineticEnergy(sim, f.state.v) + f.controller.PotentialEnergy();
    if (i == 0) {
      e0 = energy;
      e_min = energy;
    }
    if (energy - e_min > max_rise) {
      max_rise = energy - e_min;
      t_worst = f.state.time;
    }
    e_min = std::min(e_min, energy);
    e_end = energy;
    for (int a = 0; a < m; ++a) {
      rhs(a) = f.command.tau(idx[a]) - sim.nle(idx[a]);
      for (int b = 0; b < m; ++b) M_ff(a, b) = sim.M(idx[a], idx[b]);
    }
    const Eigen::VectorXd qdd = M_ff.llt().solve(rhs);
    for (int a = 0; a < m; ++a) f.state.v(idx[a]) += dt * qdd(a);
    f.state.q += dt * f.state.v;
    f.state.time += dt;
  }
  std::printf(
      "Passivity over %.0f s: E(0) = %.4f J, E(end) = %.6f J, max rise above the running "
      "minimum %.3g J (%.2g of E(0)) at t = %.3f s\n",
      duration, e0, e_end, max_rise, max_rise / e0, t_worst);
  EXPECT_GT(e0, 1.0);
  // It settles (the remaining energy is the potential of the compromise between the offset TCP
  // goals and the latched posture in the null space).
  EXPECT_LT(e_end, 0.2 * e0);
  EXPECT_LT(max_rise, 1e-3 * e0);
}

// m₀ (METHOD.md §10): the 15 % quantile of the right arm's manipulability over uniformly
// sampled configurations inside the joint limits (torso and arm; fixed seed).
TEST(Manipulability, ThresholdIsTheFifteenPercentQuantile) {
  const Model& model = Justin();
  Workspace ws(model);
  std::array<int, 7> arm{};
  for (int i = 0; i < 7; ++i) {
    arm[i] = model.CoordinateIndex("right_arm_joint_" + std::to_string(i + 1));
  }
  const int tcp = model.FrameIndex("right_tcp");
  const double length = ParameterSet::Defaults()[ParamId::kManipulabilityLengthScale];
  std::mt19937 rng(20120601);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Matrix6Xd J(6, model.nv());
  Eigen::VectorXd grad(model.nv());
  std::vector<double> samples;
  const int q2 = model.CoordinateIndex("torso_joint_2");
  const int q3 = model.CoordinateIndex("torso_joint_3");
  while (samples.size() < 4000) {
    Eigen::VectorXd q = BentPose(model);
    for (int k = 0; k < model.nv(); ++k) {
      const std::string& name = model.coordinate_names()[k];
      if (!name.starts_with("right_arm_") && !name.starts_with("torso_")) continue;
      const double lo = model.lower_limits()(k);
      const double hi = model.upper_limits()(k);
      q(k) = lo + (hi - lo) * u(rng);
    }
    const double sum = q(q2) + q(q3);
    if (sum < 0.0 || sum > 2.356194490192345) continue;  // the coupled torso row
    ForwardKinematics(model, ws, q);
    ComputeFrameJacobian(model, ws, tcp, J);
    samples.push_back(ManipulabilityTask::Manipulability(J, arm, length, grad));
  }
  std::sort(samples.begin(), samples.end());
  const double q15 = samples[samples.size() * 15 / 100];
  const double median = samples[samples.size() / 2];
  const double m0 = ParameterSet::Defaults()[ParamId::kManipulabilityThreshold];
  std::printf(
      "right-arm manipulability over %zu samples: 15 %% quantile %.4g, median %.4g, "
      "max %.4g; manipulability.threshold = %.4g\n",
      samples.size(), q15, median, samples.back(), m0);
  EXPECT_NEAR(m0, q15, 0.05 * q15) << "update params.hpp and controller.yaml";
}

// §2: translational spring f = −K_t (p − p_d) in world and the quaternion moment k_r sin θ about
// the error axis, read from the task's spring wrench for a hand-computed offset.
TEST(Conventions, CartesianSpringWrenchIsHandComputed) {
  Fixture f;
  Pose goal = f.refs.tcp[0].target();
  const Eigen::Vector3d offset(0.04, -0.03, 0.02);
  goal.p_W += offset;
  const double angle = 0.2;
  goal.q_WF = Eigen::Quaterniond(Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitY())) * goal.q_WF;
  f.refs.tcp[0].SetPoint(goal);
  ASSERT_EQ(f.Step(), Status::kOk);
  const Vector6d& w = f.controller.cartesian(Side::kRight).spring_wrench_W();
  const ParameterSet p = ParameterSet::Defaults();
  const double k_t = p[ParamId::kCartesianRightStiffnessTranslational];
  const double k_r = p[ParamId::kCartesianRightStiffnessRotational];
  EXPECT_NEAR((w.head<3>() - k_t * offset).norm(), 0.0, 1e-9);
  EXPECT_NEAR((w.tail<3>() - k_r * std::sin(angle) * Eigen::Vector3d::UnitY()).norm(), 0.0, 1e-9);
  // Its energy: ½ k_t |Δp|² + 2 k_r sin²(θ/2).
  const double expected =
      0.5 * k_t * offset.squaredNorm() + 2.0 * k_r * std::pow(std::sin(0.5 * angle), 2);
  EXPECT_NEAR(f.controller.cartesian(Side::kRight).Energy(), expected, 1e-9);
  // At rest the torque beyond gravity is Jᵀ F on the arm (no velocity: no damping).
  const Eigen::VectorXd tau_task = f.command.tau - f.controller.torque_mask().cwiseProduct(f.ws.g);
  const int j1 = f.model.CoordinateIndex("right_arm_joint_1");
  const Eigen::VectorXd jt = f.controller.tcp_jacobian().topRows<6>().transpose() * w;
  EXPECT_GT(std::abs(jt(j1)), 1e-3);
  EXPECT_NEAR(tau_task(j1), jt(j1), 0.05 * std::abs(jt(j1)) + 0.05);
}

// §7: the base admittance works in the world and commands in the platform frame. With the base
// turned by +90°, a pull of the TCP along world +x is platform −y.
TEST(Conventions, BaseAdmittanceDirectionInThePlatformFrame) {
  Eigen::VectorXd q = BentPose(Justin());
  q(Justin().CoordinateIndex("base_theta_joint")) = std::numbers::pi / 2.0;
  Fixture f(q);
  Pose goal = f.refs.tcp[0].target();
  goal.p_W.x() += 0.3;
  f.refs.tcp[0].SetPoint(goal);
  for (int i = 0; i < 50; ++i) {
    f.state.time += 1e-3;
    ASSERT_EQ(f.Step(), Status::kOk);
  }
  const Eigen::Vector3d& v = f.command.base_velocity_P;
  const Eigen::Vector3d& w = f.command.diagnostics.base_wrench_P;
  EXPECT_LT(w.y(), -10.0);
  EXPECT_LT(std::abs(w.x()), 0.3 * std::abs(w.y()));
  EXPECT_LT(v.y(), 0.0);
  EXPECT_LT(std::abs(v.x()), 0.3 * std::abs(v.y()));
}

// §8: the neck admittance M q̈_d + D q̇_d + K (q_d − q_r) = τ, implicit Euler; the first step is
// hand-computed and the command converges to q_r.
TEST(Conventions, NeckAdmittanceFollowsItsReference) {
  Fixture f;
  const int neck = f.model.CoordinateIndex("neck_joint_1");
  std::size_t slot = 0;
  while (f.controller.position_controlled()[slot] != neck) ++slot;
  const double q_start = f.state.q(neck);
  const double step = 0.2;
  f.refs.q_posture(neck) = q_start + step;
  f.state.time += 1e-3;
  ASSERT_EQ(f.Step(), Status::kOk);
  const ParameterSet p = ParameterSet::Defaults();
  const double m = p[ParamId::kNeckInertia];
  const double d = p[ParamId::kNeckDamping];
  const double k = p[ParamId::kNeckStiffness];
  const double dt = 1e-3;
  // Only the neck spring acts on this joint at rest (it is outside both TCP chains).
  const double qd1 = dt * k * step / (m + dt * d + dt * dt * k);
  const auto s = static_cast<Eigen::Index>(slot);
  EXPECT_NEAR(f.command.velocity(s), qd1, 1e-6 * qd1);
  EXPECT_NEAR(f.command.position(s), q_start + dt * qd1, 1e-9);
  for (int i = 0; i < 3000; ++i) {
    f.state.time += dt;
    ASSERT_EQ(f.Step(), Status::kOk);
  }
  EXPECT_NEAR(f.command.position(s), q_start + step, 1e-3);
}

}  // namespace
}  // namespace rwbc::core
