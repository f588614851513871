// Passivity of the closed loop, the manipulability threshold from workspace sampling, and
// hand-computed reference-frame and sign conventions (control law §2, §7, §8, §10).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "justin_config.hpp"
#include "rwbc/core/controller/controller.hpp"
#include "rwbc/core/model/algorithms.hpp"
#include "rwbc/core/model/model.hpp"

namespace rwbc::core {
namespace {

// Justin as the controller models it (model.yaml).
const Model& Justin() { return rwbc_test::JustinControllerModel(); }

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
  Controller controller = Controller::Configure(model, rwbc_test::JustinController());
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
// (M q̈ + C q̇ + g = τ, semi-implicit Euler, controller every step). Base and neck are locked
// (they move through their admittances, which are dissipative by construction: damping and
// Coulomb friction), every torque-controlled joint is free. With gravity compensated exactly,
// the storage function is E = ½ q̇ᵀ M q̇ + Σ task potentials.
struct EnergyRun {
  double e0{0.0};
  double e_end{0.0};
  double max_rise{0.0};  // max over t of E(t) − min_{s ≤ t} E(s), J
  double t_worst{0.0};
  // max over t of W(t) − min_{s ≤ t} W(s) for W = ∫ q̇ᵀ (N − I) τ_rest dt: the work the level-1
  // projection does on the (unprojected) level-2 impedance torques, J
  double projection_work_rise{0.0};
  // With ControllerConfig::energy_tank: max over t of the rise of E + T above its running
  // minimum (T the tank before the step that pays for the coming interval), J.
  double max_rise_with_tank{0.0};
  int blended_steps{0};  // steps on which the tank made the hierarchy yield
  // Rows of the continuous projector seen active (end stops, ∇m): N_c = I while both are 0.
  int max_limit_rows{0};
  double max_manipulability_activation{0.0};
  // The last state, its kinetic energy and the larger TCP position error of the two sides.
  Eigen::VectorXd q_end;
  Eigen::VectorXd v_end;
  double kinetic_end{0.0};
  double tcp_error_end{0.0};
};

// `from`: start at the last state of that run (same goals, posture latched at BentPose)
// instead of at rest at BentPose.
EnergyRun RunFromOffsetGoals(const ParameterSet& set, const ControllerConfig& config, double dt,
                             double duration, const EnergyRun* from = nullptr) {
  const Model& model = Justin();
  Controller controller = Controller::Configure(model, config);
  Workspace ws(model);
  RampedParameters params(set);
  RobotState state = controller.MakeState();
  References refs = controller.MakeReferences();
  Command command = controller.MakeCommand();
  state.q = BentPose(model);
  EXPECT_EQ(controller.Activate(model, state, params, ws, refs), Status::kOk);
  const int n = model.nv();
  // Start away from the goals: both TCP goals offset and turned, posture at the latched pose.
  for (int s = 0; s < kNumSides; ++s) {
    Pose goal = refs.tcp[s].target();
    goal.p_W += Eigen::Vector3d(0.06, s == 0 ? -0.04 : 0.04, -0.05);
    goal.q_WF = Eigen::Quaterniond(Eigen::AngleAxisd(0.25, Eigen::Vector3d(1, 1, 0).normalized())) *
                goal.q_WF;
    refs.tcp[s].SetPoint(goal);
  }
  if (from != nullptr) {
    state.q = from->q_end;
    state.v = from->v_end;
  }
  const Eigen::VectorXd& free = controller.torque_mask();
  std::vector<int> idx;
  for (int k = 0; k < n; ++k) {
    if (free(k) != 0.0) idx.push_back(k);
  }
  const int m = static_cast<int>(idx.size());
  Workspace sim(model);
  Eigen::MatrixXd M_ff(m, m);
  Eigen::VectorXd rhs(m);
  Eigen::VectorXd N_tau_rest(n);
  EnergyRun run;
  double e_min = 0.0;
  double work = 0.0;
  double work_min = 0.0;
  double s_min = 0.0;  // running minimum of E + T
  for (int i = 0; i <= static_cast<int>(duration / dt); ++i) {
    const double tank = controller.tank_energy();
    EXPECT_EQ(controller.Step(model, state, refs, params, ws, command), Status::kOk)
        << "t = " << state.time;
    run.blended_steps += command.diagnostics.tank_blend > 0.0 ? 1 : 0;
    run.max_limit_rows = std::max(run.max_limit_rows, command.diagnostics.limit_rows_in_projector);
    for (const double a : command.diagnostics.manipulability_activation) {
      run.max_manipulability_activation = std::max(run.max_manipulability_activation, a);
    }
    NonlinearEffects(model, sim, state.q, state.v);
    ComputeMassMatrix(model, sim);
    run.kinetic_end = KineticEnergy(sim, state.v);
    const double energy = run.kinetic_end + controller.PotentialEnergy();
    if (i == 0) {
      run.e0 = energy;
      e_min = energy;
      s_min = energy + tank;
    }
    run.max_rise_with_tank = std::max(run.max_rise_with_tank, energy + tank - s_min);
    s_min = std::min(s_min, energy + tank);
    run.tcp_error_end = std::max(command.diagnostics.tcp_position_error[0],
                                 command.diagnostics.tcp_position_error[1]);
    if (energy - e_min > run.max_rise) {
      run.max_rise = energy - e_min;
      run.t_worst = state.time;
    }
    e_min = std::min(e_min, energy);
    run.e_end = energy;
    N_tau_rest = controller.rest_torque();
    controller.projector().Apply(N_tau_rest);
    work += dt * state.v.dot(N_tau_rest - controller.rest_torque());
    run.projection_work_rise = std::max(run.projection_work_rise, work - work_min);
    work_min = std::min(work_min, work);
    for (int a = 0; a < m; ++a) {
      rhs(a) = command.tau(idx[a]) - sim.nle(idx[a]);
      for (int b = 0; b < m; ++b) M_ff(a, b) = sim.M(idx[a], idx[b]);
    }
    const Eigen::VectorXd qdd = M_ff.llt().solve(rhs);
    for (int a = 0; a < m; ++a) state.v(idx[a]) += dt * qdd(a);
    state.q += dt * state.v;
    state.time += dt;
  }
  run.q_end = state.q;
  run.v_end = state.v;
  return run;
}

void Report(const char* what, const EnergyRun& r, double duration) {
  std::printf(
      "%s over %.0f s: E(0) = %.4f J, E(end) = %.6f J, max rise above the running minimum "
      "%.3g J (%.2g of E(0)) at t = %.3f s; work of N on the level-2 torques rises by %.3g J\n",
      what, duration, r.e0, r.e_end, r.max_rise, r.max_rise / r.e0, r.t_worst,
      r.projection_work_rise);
}

// Paper gains (ζ = 0.7), 4 kHz, the paper's law (rwbc_test::JustinController()): the projected
// level-2 impedances damp q̇, so their damping reaches the joints as −N D q̇, whose power q̇ᵀ N D q̇
// has no sign while the TCPs move (ProjectedDampingOfLevel2IsDissipative), and their springs
// pass through N too (next test). Measured: rise 1.22 mJ (1.2e-4 E(0)) at t = 1.78 s, 1.19 mJ
// at 1 kHz: it does not shrink with the step, it is the law's. Switched off one at a time (in
// a measurement build): N = I 0, level 2 off 36 µJ (the integrator), posture off 27 µJ, torso
// off 0.17 mJ, static N 4.4 mJ, level-2 damping ratios 0 4.8 mJ, end stops, manipulability,
// N_c, frozen activations: unchanged (no row is active here). Tolerance 3e-4 E(0): 2.5 times
// the measured rise, a regression of the projection shows; it is not a passivity guarantee
// (none exists for this hierarchy: NoStrictHierarchyKeepsTheTotalEnergyFromRising).
TEST(Passivity, TotalEnergyRiseFromOffsetGoalsIsBounded) {
  const double duration = 10.0;
  const EnergyRun r =
      RunFromOffsetGoals(ParameterSet::Defaults(), rwbc_test::JustinController(), 2.5e-4, duration);
  Report("Passivity", r, duration);
  EXPECT_GT(r.e0, 1.0);
  // It settles (the remaining energy is the potential of the compromise between the offset TCP
  // goals and the latched posture in the null space).
  EXPECT_LT(r.e_end, 0.2 * r.e0);
  EXPECT_LT(r.max_rise, 3e-4 * r.e0);
}

// The same with the level-2 damping on Nᵀ q̇ (nullspace_velocity_damping, control law §11):
// −N D Nᵀ q̇ on the upper body. Measured: rise 7 µJ (7e-7 E(0), the late settling, at the
// level of the integrator). Tolerance 2e-5 E(0) (0.2 mJ): above the integrator's share, six
// times below the rise of the paper's law.
TEST(Passivity, TotalEnergyBarelyRisesFromOffsetGoalsWithNullSpaceVelocityDamping) {
  ControllerConfig config = rwbc_test::JustinController();
  config.nullspace_velocity_damping = true;
  const double duration = 10.0;
  const EnergyRun r = RunFromOffsetGoals(ParameterSet::Defaults(), config, 2.5e-4, duration);
  Report("Passivity, damping on N^T v", r, duration);
  EXPECT_LT(r.e_end, 0.2 * r.e0);
  EXPECT_LT(r.max_rise, 2e-5 * r.e0);
}

// What the paper's law does not guarantee: the springs of the level-2 tasks pass through the
// configuration-dependent N, and the work q̇ᵀ (N − I)(−∂V₂/∂q) = (J q̇)ᵀ Λ J M̃⁻¹ ∂V₂/∂q (task
// velocity times the part of the level-2 force that N removes) has no sign, while V₂ is still
// part of E. With the paper's ζ = 0.7 the TCP damping absorbs it (above); with weak TCP damping
// (ζ = 0.1) E rises even with the damping on Nᵀ q̇ (so that only the springs remain):
// measured 0.66 J (6.5 % of E(0)) at t = 0.054 s at 1 kHz (0.60 J at 4 kHz; 0.16 J with the
// damping on q̇), while the work of N on the level-2 torques rises by 5.1 J. No tolerance
// makes this passive, so the test pins the mechanism: the rise is bounded by that work and the
// loop still settles.
TEST(Passivity, ProjectedLevel2SpringsAreNotPassiveInGeneral) {
  ParameterSet set = ParameterSet::Defaults();
  set[ParamId::kCartesianRightDampingRatio] = 0.1;
  set[ParamId::kCartesianLeftDampingRatio] = 0.1;
  ControllerConfig config = rwbc_test::JustinController();
  config.nullspace_velocity_damping = true;
  const double duration = 10.0;
  const EnergyRun r = RunFromOffsetGoals(set, config, 1e-3, duration);
  Report("Weak TCP damping", r, duration);
  EXPECT_GT(r.max_rise, 1e-3 * r.e0) << "passive now? update the comments here and above";
  EXPECT_LT(r.max_rise, r.projection_work_rise + 1e-5 * r.e0);
  EXPECT_LT(r.e_end, 0.2 * r.e0);
}

// Why no tolerance makes the hierarchy passive in E = ½ q̇ᵀ M q̇ + Σ task potentials, whatever its
// damping (core model, base and neck locked, no collision hulls: every potential of the law is
// in PotentialEnergy()). With the level-2 tasks superposed (N = I; no end-stop or ∇m row active,
// so N_c = I too) the law is −∂V/∂q − D q̇: E never rises and the robot comes to rest at a local
// minimum q* of V, the compromise between the offset TCP goals and the latched posture, with the
// TCPs off their goals where the posture pulls them. There ∂V/∂q = 0, so at rest a law of the
// hierarchy applies −∂V₁/∂q − N ∂V₂/∂q = −(I − N) ∂V₁/∂q ≠ 0 (V₁ the TCP springs): the robot
// moves. Near q* V ≥ V(q*) = E(0), so E = ½ q̇ᵀ M q̇ + V > E(0) as soon as it does: E rises,
// whatever the damping (zero at rest). So no law with the hierarchy's priorities is passive in E
// from every start; only a storage outside E can pay for the rise (the energy tank: E + T).
//
// Measured (1 kHz): N = I settles at E = 0.7013 J (never rises, TCP error 13.0 mm, kinetic
// 5e-14 J). From rest there the paper's law, the passive option and the energy tank all come to
// rest at the same configuration with E = 0.7954 J (TCP error 0.9 mm): E peaks 0.100 J above
// E(q*) on the way and ends 0.094 J (13 %) above it, against the 1.2e-4 E(0) of
// TotalEnergyRiseFromOffsetGoalsIsBounded, whose start is far above both rest points. With the
// tank E + T rises by 4.0 mJ (0.92 mJ with dt = 0.25 ms, measured once): Π is sampled at the
// start of each step while the torque, held over the step, accelerates the robot; the tank pays
// the other 96 %, and the blend never acts because the tank's 0.5 J at the start exceeds the rise.
TEST(Passivity, NoStrictHierarchyKeepsTheTotalEnergyFromRising) {
  const double dt = 1e-3;
  const double duration = 10.0;
  ControllerConfig superposed = rwbc_test::JustinController();
  superposed.projector = ProjectorType::kNone;
  const EnergyRun minimum = RunFromOffsetGoals(ParameterSet::Defaults(), superposed, dt, duration);
  Report("Level 2 superposed (N = I)", minimum, duration);
  std::printf("  at rest at the minimum of V: E = %.6f J, kinetic %.3g J, TCP error %.4f m\n",
              minimum.e_end, minimum.kinetic_end, minimum.tcp_error_end);
  EXPECT_LT(minimum.max_rise, 1e-5 * minimum.e0);
  EXPECT_LT(minimum.kinetic_end, 1e-9);
  EXPECT_GT(minimum.tcp_error_end, 5e-3) << "the posture no longer pulls the TCPs: no conflict";
  EXPECT_EQ(minimum.max_limit_rows, 0);
  EXPECT_EQ(minimum.max_manipulability_activation, 0.0);

  ParameterSet passive_set = ParameterSet::Defaults();
  passive_set[ParamId::kPostureJointDampingFraction] = 0.2;
  ControllerConfig passive = rwbc_test::JustinController();
  passive.nullspace_velocity_damping = true;
  ControllerConfig tank = rwbc_test::JustinController();
  tank.energy_tank = true;
  Eigen::VectorXd rest_q;  // the hierarchy's rest point and its E, from the first law
  double rest_energy = 0.0;
  struct Law {
    const char* name;
    ParameterSet set;
    ControllerConfig config = rwbc_test::JustinController();
  };
  for (const Law& law :
       {Law{"The paper's law", ParameterSet::Defaults(), rwbc_test::JustinController()},
        Law{"The passive option", passive_set, passive},
        Law{"The energy tank", ParameterSet::Defaults(), tank}}) {
    SCOPED_TRACE(law.name);
    const EnergyRun r = RunFromOffsetGoals(law.set, law.config, dt, duration, &minimum);
    Report(law.name, r, duration);
    std::printf(
        "  from rest at the minimum of V: E %.6f -> %.6f J (kinetic %.3g J), TCP error %.4f -> "
        "%.4f m; rise of E + T %.3g J, %d blended steps\n",
        r.e0, r.e_end, r.kinetic_end, minimum.tcp_error_end, r.tcp_error_end, r.max_rise_with_tank,
        r.blended_steps);
    EXPECT_NEAR(r.e0, minimum.e_end, 1e-9);
    EXPECT_LT(r.kinetic_end, 1e-9);                           // at rest again ...
    EXPECT_LT(r.tcp_error_end, 0.2 * minimum.tcp_error_end);  // ... with the TCPs at their goals
    EXPECT_GT(r.e_end - r.e0, 0.1 * r.e0);                    // and E higher by 13 %
    EXPECT_EQ(r.max_limit_rows, 0);
    EXPECT_EQ(r.max_manipulability_activation, 0.0);
    if (rest_q.size() == 0) {
      rest_q = r.q_end;
      rest_energy = r.e_end;
    } else {
      const double dq = (r.q_end - rest_q).lpNorm<Eigen::Infinity>();
      std::printf("  rest point: max |q - q(the paper's law)| = %.3g rad\n", dq);
      EXPECT_LT(dq, 1e-3) << "not the rest point of the paper's law";
      EXPECT_NEAR(r.e_end, rest_energy, 1e-5);
    }
    if (law.config.energy_tank) {
      EXPECT_EQ(r.blended_steps, 0);
      EXPECT_LT(r.max_rise_with_tank, 0.05 * r.max_rise);
    }
  }
}

// With the level-2 springs at rest (goals and posture at the current state), N τ_rest is pure
// damping: its power q̇ᵀ N τ_rest = −(Nᵀq̇)ᵀ D (Nᵀq̇) ≤ 0 for every q̇ (control law §11). With the
// damping on q̇ instead (nullspace_velocity_damping = false) some q̇ make it positive.
TEST(Passivity, ProjectedDampingOfLevel2IsDissipative) {
  for (const bool on_null_velocity : {true, false}) {
    ControllerConfig config = rwbc_test::JustinController();
    config.nullspace_velocity_damping = on_null_velocity;
    const Model& model = Justin();
    Controller controller = Controller::Configure(model, config);
    Workspace ws(model);
    RampedParameters params;
    // The finger posture at 1 Nm/rad (a former default): with the shipped 0.1 the
    // light finger chains' damping is too small for these 50 velocities to find an injecting one.
    ParameterSet set = ParameterSet::Defaults();
    set[ParamId::kPostureHandStiffness] = 1.0;
    ASSERT_FALSE(params.Request(set, 0.0, 0.0).has_value());
    RobotState state = controller.MakeState();
    References refs = controller.MakeReferences();
    Command command = controller.MakeCommand();
    state.q = BentPose(model);
    ASSERT_EQ(controller.Activate(model, state, params, ws, refs), Status::kOk);
    std::mt19937 rng(4);
    std::normal_distribution<double> normal(0.0, 0.3);
    double max_power = -1e300;
    for (int trial = 0; trial < 50; ++trial) {
      for (int k = 0; k < model.nv(); ++k) {
        state.v(k) = controller.torque_mask()(k) != 0.0 ? normal(rng) : 0.0;
      }
      state.time += 1e-3;
      ASSERT_EQ(controller.Step(model, state, refs, params, ws, command), Status::kOk);
      ASSERT_EQ(command.diagnostics.limit_rows_in_projector, 0);
      // N_c is inactive here, so level 2 is N τ_rest + τ_c: the power of N τ_rest.
      max_power = std::max(
          max_power, state.v.dot(controller.level2_torque() - controller.constraint_torque()));
    }
    std::printf("level-2 power, damping on %s: max over 50 velocities %.4g W\n",
                on_null_velocity ? "N^T v" : "v", max_power);
    if (on_null_velocity) {
      EXPECT_LE(max_power, 1e-9);
    } else {
      EXPECT_GT(max_power, 0.0);
    }
  }
}

// m₀ (control law §10): the 15 % quantile of the right arm's manipulability over uniformly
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
