// Paper Figs. 16 and 17 and far goals (control law §13) with the whole-body controller on the
// ODE Justin, in one process.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>

#include "closed_loop_fixture.hpp"

namespace {

namespace core = rwbc::core;
using Loop = rwbc_test::JustinClosedLoop;

constexpr double kDeg = std::numbers::pi / 180.0;

// Coordinates of the upper body with finite limits (no virtual base joints).
bool IsBase(const core::Model& model, int k) {
  return model.coordinate_names()[k].starts_with("base_");
}

// Worst violation of the joint limits by the measured state, rad (≤ 0: inside).
double WorstLimitViolation(const core::Model& model, const Eigen::VectorXd& q, int* which) {
  double worst = -1e9;
  for (int k = 0; k < model.nv(); ++k) {
    const double lo = model.lower_limits()(k);
    const double hi = model.upper_limits()(k);
    if (IsBase(model, k) || !std::isfinite(lo) || !std::isfinite(hi)) continue;
    const double v = std::max(lo - q(k), q(k) - hi);
    if (v > worst) {
      worst = v;
      *which = k;
    }
  }
  return worst;
}

std::filesystem::path OutputDir() {
  std::filesystem::path dir(RWBC_TEST_OUTPUT_DIR);
  std::filesystem::create_directories(dir);
  return dir;
}

// Fig. 16: the right TCP 1 m forward and back on cubic trajectories (2 s each way), in the paper's
// null space (no joint posture spring on the arms and torso). Measured with the joint posture held
// (before the paper's null space was an option): the largest tracking error was 0.146 m while the
// manipulability potential and row started at m₀; from 1.2 m₀ (manipulability.onset_factor, which
// keeps far goals above m₀) it is 0.151 m, from 2 m₀ it was 0.178 m: the arm stretches less, and
// the hand waits for the base.
TEST_F(Loop, Fig16OneMetreForwardAndBack) {
  // The paper's null space: no joint posture spring on the arms and torso (hold_posture false).
  core::ControllerConfig config = rwbc_test::JustinController();
  config.hold_posture = false;
  UseController(config);
  const int tcp = model_->FrameIndex("right_tcp");
  const Eigen::VectorXd q_initial = state_.q;
  const std::filesystem::path csv_path = OutputDir() / "fig16_task_torques.csv";
  std::ofstream csv(csv_path);
  csv << "t_s,tracking_error_m,base_x_m,base_y_m";
  for (int i = 0; i < core::kNumTasks; ++i)
    csv << ',' << core::TaskName(static_cast<core::TaskId>(i));
  csv << ",limit_rows,saturated\n";

  const core::Pose start = refs_.tcp[0].target();
  core::Pose far = start;
  far.p_W.x() += 1.0;
  const double t0 = state_.time + 0.5;
  const double duration = 2.0;
  bool started_out = false;
  bool started_back = false;
  double max_error = 0.0;
  double worst_violation = -1e9;
  int worst_joint = -1;
  double max_limit_torque_out = 0.0;
  double max_limit_torque_back = 0.0;
  // The return ends at t0 + 4.5 s; 20 s more show whether the configuration stays changed.
  const double t_end = t0 + 2.0 * duration + 0.5 + 20.0;
  double reconfiguration_at_return = -1.0;
  const auto reconfigured = [&] {
    double sum = 0.0;
    for (int k = 0; k < model_->nv(); ++k) {
      if (!IsBase(*model_, k)) sum += std::pow(state_.q(k) - q_initial(k), 2);
    }
    return std::sqrt(sum);
  };
  while (state_.time < t_end) {
    if (!started_out && state_.time >= t0) {
      refs_.tcp[0].Start(start, far, state_.time, duration, core::TimeLaw::kCubic);
      started_out = true;
    }
    if (!started_back && state_.time >= t0 + duration + 0.5) {
      refs_.tcp[0].Start(far, start, state_.time, duration, core::TimeLaw::kCubic);
      started_back = true;
    }
    ASSERT_EQ(Tick(), core::Status::kOk) << "at t = " << state_.time;
    if (reconfiguration_at_return < 0.0 && state_.time >= t0 + 2.0 * duration + 0.5) {
      reconfiguration_at_return = reconfigured();
    }
    core::ForwardKinematics(*model_, *ws_, state_.q);
    const double error =
        (ws_->X_WF[tcp].translation() - refs_.tcp[0].Sample(state_.time).pose.p_W).norm();
    max_error = std::max(max_error, error);
    int k = -1;
    const double v = WorstLimitViolation(*model_, state_.q, &k);
    if (v > worst_violation) {
      worst_violation = v;
      worst_joint = k;
    }
    const auto& d = command_.diagnostics;
    const double limit_torque =
        d.tasks[static_cast<std::size_t>(core::TaskId::kJointLimits)].torque_norm;
    (started_back ? max_limit_torque_back : max_limit_torque_out) =
        std::max(started_back ? max_limit_torque_back : max_limit_torque_out, limit_torque);
    csv << state_.time << ',' << error << ',' << state_.q(model_->CoordinateIndex("base_x_joint"))
        << ',' << state_.q(model_->CoordinateIndex("base_y_joint"));
    for (const auto& task : d.tasks) csv << ',' << task.torque_norm;
    csv << ',' << d.limit_rows_in_projector << ',' << d.saturated_joints << '\n';
  }
  csv.close();
  const double reconfiguration = reconfigured();
  core::ForwardKinematics(*model_, *ws_, state_.q);
  const double final_error = (ws_->X_WF[tcp].translation() - start.p_W).norm();
  std::printf(
      "Fig. 16: max tracking error %.4f m, final error %.4f m, base travelled to x = %.3f m, "
      "worst limit violation %.5f rad (%s), |q - q_initial| (upper body) %.3f rad at the return's "
      "end, %.3f rad 20 s later, "
      "end-stop torque max out %.2f / back %.2f Nm\n  per-task torque norms: %s\n",
      max_error, final_error, state_.q(model_->CoordinateIndex("base_x_joint")), worst_violation,
      worst_joint >= 0 ? model_->coordinate_names()[worst_joint].c_str() : "-",
      reconfiguration_at_return, reconfiguration, max_limit_torque_out, max_limit_torque_back,
      csv_path.c_str());
  // 0.308 m in the paper's free null space (0.240 m with the manipulability as a level-2
  // potential too); 0.133 m with the joint posture held (the default): nothing of level 2 then
  // holds the arm's self-motion, which the reach excites.
  EXPECT_LT(max_error, 0.35);
  EXPECT_LT(final_error, 0.02);
  EXPECT_LE(worst_violation, 0.5 * kDeg);
  // The paper: "a totally different configuration when approaching the initial frame again":
  // 3.83 rad at the return's end, 3.84 rad 20 s later. With the joint posture spring on every
  // joint (hierarchy.hold_posture, the default) 1.30 rad fell to 0.20 rad: it pulls the null
  // space back.
  EXPECT_GT(reconfiguration_at_return, 0.5);
  EXPECT_GT(reconfiguration, 0.8 * reconfiguration_at_return) << "20 s after the return";
}

// Fig. 17: 40 N pushes on the right TCP for 1 s at t = 1 s (world x) and t = 5 s (world y).
TEST_F(Loop, Fig17PushesOnTheRightTcp) {
  const double dt = plant_->time_step();
  const int tcp = model_->FrameIndex("right_tcp");
  const core::Pose goal = refs_.tcp[0].target();
  const double k_t = params_.target()[core::ParamId::kCartesianRightStiffnessTranslational];
  const double force = 40.0;
  struct Push {
    double t;
    Eigen::Vector3d direction;
  };
  const Push pushes[2] = {{1.0, Eigen::Vector3d::UnitX()}, {5.0, Eigen::Vector3d::UnitY()}};
  const double t_start = state_.time;
  int next = 0;
  double deflection[2] = {0.0, 0.0};
  double residual_p[2] = {0.0, 0.0};
  double residual_r[2] = {0.0, 0.0};
  double base_travel = 0.0;
  const Eigen::Vector2d base0(state_.q(model_->CoordinateIndex("base_x_joint")),
                              state_.q(model_->CoordinateIndex("base_y_joint")));
  for (int i = 0; i < static_cast<int>(8.0 / dt); ++i) {
    const double t = state_.time - t_start;
    if (next < 2 && t >= pushes[next].t) {
      rwbc::plant_sim::Disturbance d;
      d.link = "right_tcp";
      d.force_W = force * pushes[next].direction;
      d.duration_s = 1.0;
      plant_->ApplyDisturbance(d);
      ++next;
    }
    ASSERT_EQ(Tick(), core::Status::kOk) << "at t = " << state_.time;
    core::ForwardKinematics(*model_, *ws_, state_.q);
    const Eigen::Vector3d e = ws_->X_WF[tcp].translation() - goal.p_W;
    const double t_after = state_.time - t_start;
    base_travel =
        std::max(base_travel, (Eigen::Vector2d(state_.q(model_->CoordinateIndex("base_x_joint")),
                                               state_.q(model_->CoordinateIndex("base_y_joint"))) -
                               base0)
                                  .norm());
    for (int k = 0; k < 2; ++k) {
      // End of the push: the quasi-static deflection along the force.
      if (std::abs(t_after - (pushes[k].t + 1.0)) < 0.5 * dt) {
        deflection[k] = e.dot(pushes[k].direction);
      }
      // Just before the next push (or the end): back at the goal?
      const double t_check = k == 0 ? pushes[1].t : 8.0;
      if (std::abs(t_after - (t_check - dt)) < 0.5 * dt) {
        residual_p[k] = e.norm();
        residual_r[k] = command_.diagnostics.tcp_rotation_error[0];
      }
    }
  }
  const double expected = force / k_t;
  std::printf(
      "Fig. 17: F/K = %.4f m; deflection at the end of push 1 (x) %.4f m (%.1f %%), push 2 (y) "
      "%.4f m (%.1f %%); residual after push 1 %.4f m / %.3f deg, after push 2 %.4f m / %.3f "
      "deg; max base travel %.3f m\n",
      expected, deflection[0], 100.0 * (deflection[0] / expected - 1.0), deflection[1],
      100.0 * (deflection[1] / expected - 1.0), residual_p[0], residual_r[0] / kDeg, residual_p[1],
      residual_r[1] / kDeg, base_travel);
  for (int k = 0; k < 2; ++k) {
    EXPECT_NEAR(deflection[k], expected, 0.2 * expected) << "push " << k + 1;
    EXPECT_LT(residual_p[k], 0.01) << "push " << k + 1;
    EXPECT_LT(residual_r[k], 1.0 * kDeg) << "push " << k + 1;
  }
}

// Goals far outside the workspace, set as steps 1.2–2 m away (the arms are flung at them):
// limits, manipulability, torques and finiteness on the plant. The ∇m rows of the continuous
// projector (control law §4, §10), fully active at m₀, anticipated and braked
// (ManipulabilityTask), keep both arms above the threshold m₀.
struct FarGoal {
  const char* name;
  Eigen::Vector3d right;  // offsets from the TCPs' start positions, world, m
  Eigen::Vector3d left;
};

class FarGoals : public rwbc_test::JustinClosedLoop,
                 public ::testing::WithParamInterface<FarGoal> {};

TEST_P(FarGoals, LimitsManipulabilityAndTorquesHold) {
  // The options for goals outside the workspace (control law §3): end stops and the arms' ∇m
  // rows above the TCP impedances.
  core::ControllerConfig config = rwbc_test::JustinController();
  config.limits_above_tcp = true;
  config.manipulability_constraint = true;
  UseController(config);
  const double dt = plant_->time_step();
  core::Pose right = refs_.tcp[0].target();
  right.p_W += GetParam().right;
  core::Pose left = refs_.tcp[1].target();
  left.p_W += GetParam().left;
  refs_.tcp[0].SetPoint(right);
  refs_.tcp[1].SetPoint(left);
  const double m0 = params_.target()[core::ParamId::kManipulabilityThreshold];
  const double m_on = params_.target()[core::ParamId::kManipulabilityOnsetFactor] * m0;
  double worst_violation = -1e9;
  int worst_joint = -1;
  double min_m[2] = {1e9, 1e9};
  double t_min_m[2] = {0.0, 0.0};
  double max_a[2] = {0.0, 0.0};
  double max_ratio = 0.0;
  int saturated_steps = 0;
  bool finite = true;
  for (int i = 0; i < static_cast<int>(4.0 / dt); ++i) {
    ASSERT_EQ(Tick(), core::Status::kOk) << "at t = " << state_.time;
    const auto& d = command_.diagnostics;
    finite = finite && command_.tau.allFinite() && command_.base_velocity_P.allFinite() &&
             command_.position.allFinite() && state_.q.allFinite() && state_.v.allFinite();
    for (int k = 0; k < model_->nv(); ++k) {
      const double limit = model_->effort_limits()(k);
      if (std::isfinite(limit) && limit > 0.0) {
        max_ratio = std::max(max_ratio, std::abs(command_.tau(k)) / limit);
      }
    }
    if (d.saturated_joints > 0) ++saturated_steps;
    for (int s = 0; s < 2; ++s) {
      if (d.manipulability[s] < min_m[s]) {
        min_m[s] = d.manipulability[s];
        t_min_m[s] = state_.time;
      }
      max_a[s] = std::max(max_a[s], d.manipulability_activation[s]);
    }
    int k = -1;
    const double v = WorstLimitViolation(*model_, state_.q, &k);
    if (v > worst_violation) {
      worst_violation = v;
      worst_joint = k;
    }
  }
  std::printf(
      "Far goals (%s): worst limit violation %.5f rad (%s); min manipulability right %.3g at t "
      "= %.3f s, left %.3g at t = %.3f s (m / m0 %.2f / %.2f, m0 = %.3g, onset %.2f m0); max "
      "activation of the grad m rows %.2f / %.2f; max |tau|/limit %.3f; steps with saturation "
      "%d\n",
      GetParam().name, worst_violation,
      worst_joint >= 0 ? model_->coordinate_names()[worst_joint].c_str() : "-", min_m[0],
      t_min_m[0], min_m[1], t_min_m[1], min_m[0] / m0, min_m[1] / m0, m0, m_on / m0, max_a[0],
      max_a[1], max_ratio, saturated_steps);
  EXPECT_TRUE(finite);
  // The end stops are bounded potentials (τ_max at the limit) above the TCP impedances; the
  // largest overshoot into the plant's hard stop measured over these goals was 0.41° (a finger).
  EXPECT_LE(worst_violation, 1.0 * kDeg);
  EXPECT_LE(max_ratio, 1.0 + 1e-9);
  // Measured on the diagnostics of every step (the m of the state the controller saw). Since the
  // ICR repulsion is a level-2 task (projected with the rest), down_and_up's left arm dips to
  // 0.99 m0 for a moment at t = 0.42 s (before, with the ICR force straight into the admittance,
  // it stayed above m0).
  EXPECT_GE(min_m[0], 0.98 * m0);
  EXPECT_GE(min_m[1], 0.98 * m0);
}

INSTANTIATE_TEST_SUITE_P(
    Loop, FarGoals,
    ::testing::Values(FarGoal{"up_and_out", {1.0, -0.5, 1.5}, {0.5, 1.5, -1.0}},
                      FarGoal{"both_forward", {1.5, 0.0, 0.0}, {1.5, 0.0, 0.0}},
                      FarGoal{"both_sideways_out", {0.0, -1.5, 0.0}, {0.0, 1.5, 0.0}},
                      FarGoal{"down_and_up", {0.3, -0.3, -1.5}, {0.3, 0.3, 1.5}},
                      FarGoal{"behind_and_forward", {-0.5, -1.0, 0.5}, {2.0, 0.0, 0.0}}),
    [](const ::testing::TestParamInfo<FarGoal>& p) { return std::string(p.param.name); });

// A far goal with the paper's hierarchy: the end stops and the manipulability
// potential sit in the TCPs' null space, so a TCP spring saturated towards a goal out of reach
// stretches its arm through m₀ (why the options above exist; docs/control-law.md §3); everything
// stays finite.
TEST_F(Loop, FarGoalsWithThePapersHierarchyStretchAnArmBelowTheThreshold) {
  core::ControllerConfig config = rwbc_test::JustinController();
  config.limits_above_tcp = false;
  config.manipulability_constraint = false;
  UseController(config);
  const double dt = plant_->time_step();
  core::Pose right = refs_.tcp[0].target();
  right.p_W += Eigen::Vector3d(1.0, -0.5, 1.5);
  refs_.tcp[0].SetPoint(right);
  const double m0 = params_.target()[core::ParamId::kManipulabilityThreshold];
  double min_m = 1e9;
  bool finite = true;
  for (int i = 0; i < static_cast<int>(4.0 / dt); ++i) {
    ASSERT_EQ(Tick(), core::Status::kOk) << "at t = " << state_.time;
    finite = finite && command_.tau.allFinite() && state_.q.allFinite();
    min_m = std::min(min_m, command_.diagnostics.manipulability[0]);
  }
  std::printf("Far goal (up_and_out, right) with the paper's hierarchy: min m / m0 %.3f\n",
              min_m / m0);
  EXPECT_TRUE(finite);
  EXPECT_LT(min_m, m0);
}

// The ICR repulsion is a level-2 task (paper Sec. IV, control law §7): its wrench on the base
// passes through the TCPs' null space, so the arms move with the base as it turns the ICR away
// from the wheels, and the TCPs stay where they are. Fig. 11's base motion (rotation about an
// ICR that sweeps past the left wheels at 5.7 cm) on the whole robot, the base driven by its
// reference's rate, the TCP and torso references carried rigidly with the nominal base; run with
// the ICR task on and off.
struct IcrRun {
  double rms_tcp_error{0.0};          // both TCPs, m
  double min_icr_wheel{1e9};          // closest commanded ICR to a wheel, m
  std::vector<Eigen::Vector3d> base;  // measured base pose per step
};

class IcrInTheNullSpace : public rwbc_test::JustinClosedLoop {
 protected:
  IcrRun RunIcrMotion(bool icr) {
    core::ParameterSet set = params_.target();
    set[core::ParamId::kIcrWeight] = icr ? 1.0 : 0.0;
    set[core::ParamId::kBaseMaxVelocityTranslational] = 2.0;
    set[core::ParamId::kBaseMaxVelocityRotational] = 3.0;
    params_ = core::RampedParameters(set);
    const double dt = plant_->time_step();
    const core::Model& model = *model_;
    constexpr double kOmega = 0.5, kIcrY = 0.2, kSpeed = 0.6, kStart = 0.3, kRamp = 0.5;
    const auto velocity = [&](double t) {  // ν in the platform frame
      if (t < kStart) return Eigen::Vector3d(Eigen::Vector3d::Zero());
      const double s = std::min(1.0, (t - kStart) / kRamp);
      const Eigen::Vector2d c(1.5 - kSpeed * (t - kStart), kIcrY);
      return Eigen::Vector3d(s * s * (3.0 - 2.0 * s) *
                             Eigen::Vector3d(kOmega * c.y(), -kOmega * c.x(), kOmega));
    };
    const std::array<core::Pose, 2> tcp0{refs_.tcp[0].target(), refs_.tcp[1].target()};
    const core::Pose torso0 = refs_.torso.target();
    const Eigen::Vector3d base0 = refs_.base_pose_W;
    Eigen::Vector3d nominal = base0;
    const auto carried = [&](const core::Pose& from) {
      const Eigen::AngleAxisd turn(nominal.z() - base0.z(), Eigen::Vector3d::UnitZ());
      const Eigen::Vector3d b0(base0.x(), base0.y(), 0.0), b1(nominal.x(), nominal.y(), 0.0);
      core::Pose to;
      to.p_W = b1 + turn * (from.p_W - b0);
      to.q_WF = (Eigen::Quaterniond(turn) * from.q_WF).normalized();
      return to;
    };
    std::vector<Eigen::Vector2d> wheels;
    for (const core::WheelConfig& w : rwbc_test::JustinWheels()) wheels.push_back(w.nominal_xy_P);
    IcrRun run;
    double sum = 0.0;
    int samples = 0;
    for (int i = 0; i < static_cast<int>(4.0 / dt); ++i) {
      const double t = state_.time;
      const Eigen::Vector3d nu = velocity(t + 0.5 * dt);
      const Eigen::Vector2d v_W =
          Eigen::Rotation2Dd(nominal.z() + 0.5 * dt * nu.z()) * nu.head<2>();
      nominal.head<2>() += v_W * dt;
      nominal.z() += nu.z() * dt;
      refs_.base_pose_W = nominal;
      refs_.base_rate_W << v_W, nu.z();
      for (int s = 0; s < 2; ++s) refs_.tcp[s].SetPoint(carried(tcp0[s]));
      refs_.torso.SetPoint(carried(torso0));
      EXPECT_EQ(Tick(), core::Status::kOk) << "at t = " << t;
      const core::Diagnostics& d = command_.diagnostics;
      for (int s = 0; s < 2; ++s) sum += d.tcp_position_error[s] * d.tcp_position_error[s];
      samples += 2;
      if (t > kStart + kRamp && !d.base.icr_at_infinity) {
        for (const Eigen::Vector2d& w : wheels) {
          run.min_icr_wheel = std::min(run.min_icr_wheel, (d.base.icr_position_P - w).norm());
        }
      }
      run.base.emplace_back(state_.q(model.CoordinateIndex("base_x_joint")),
                            state_.q(model.CoordinateIndex("base_y_joint")),
                            state_.q(model.CoordinateIndex("base_theta_joint")));
    }
    run.rms_tcp_error = std::sqrt(sum / samples);
    return run;
  }
};

TEST_F(IcrInTheNullSpace, RepulsionMovesTheBaseAndLeavesTheTcpErrorsAsTheyAre) {
  const IcrRun on = RunIcrMotion(true);
  Build(rwbc_test::JustinPlant(rwbc_test::kArmsInFront), rwbc_test::JustinController());
  const IcrRun off = RunIcrMotion(false);
  ASSERT_EQ(on.base.size(), off.base.size());
  double base_difference = 0.0;
  for (std::size_t i = 0; i < on.base.size(); ++i) {
    base_difference =
        std::max(base_difference, (on.base[i].head<2>() - off.base[i].head<2>()).norm());
  }
  std::printf(
      "ICR task on / off: rms TCP error %.5f / %.5f m; closest ICR to a wheel %.4f / %.4f m; "
      "largest base position difference %.4f m\n",
      on.rms_tcp_error, off.rms_tcp_error, on.min_icr_wheel, off.min_icr_wheel, base_difference);
  // The task acts: the ICR stays farther from the wheels and the base takes another path.
  EXPECT_GT(on.min_icr_wheel, off.min_icr_wheel + 0.02);
  EXPECT_GT(base_difference, 0.01);
  // And the TCPs do not see it.
  EXPECT_NEAR(on.rms_tcp_error, off.rms_tcp_error, 0.1 * off.rms_tcp_error + 1e-3);
}

// The torso impedance acts on the upper-body joints relative to the base, the paper's H_t(q_ub)
// (control law §11): a base goal 1 m forward with no torso goal is not held back by it. The base
// is driven as the service drives a base goal (its reference's remaining error over 0.5 s as a
// feed-forward rate, goals.base_correction_s), the TCPs switched off (their springs would hold
// the base by the arms). The negative control: the torso as a world pose
// (torso_on_upper_body false) anchors the base where it was at Activate.
class TorsoOnTheBase : public rwbc_test::JustinClosedLoop {
 protected:
  double BaseGoalError(bool torso_on_upper_body) {
    core::ControllerConfig config = rwbc_test::JustinController();
    config.torso_on_upper_body = torso_on_upper_body;
    UseController(config);
    core::ParameterSet set = params_.target();
    set[core::ParamId::kCartesianRightWeight] = 0.0;
    set[core::ParamId::kCartesianLeftWeight] = 0.0;
    params_ = core::RampedParameters(set);
    const std::array<int, 3> base{model_->CoordinateIndex("base_x_joint"),
                                  model_->CoordinateIndex("base_y_joint"),
                                  model_->CoordinateIndex("base_theta_joint")};
    Eigen::Vector3d goal = refs_.base_pose_W;
    goal.x() += 1.0;
    refs_.base_pose_W = goal;
    for (int i = 0; i < static_cast<int>(6.0 / plant_->time_step()); ++i) {
      const Eigen::Vector3d q(state_.q(base[0]), state_.q(base[1]), state_.q(base[2]));
      refs_.base_rate_W = (goal - q) / 0.5;
      const double speed = refs_.base_rate_W.head<2>().norm();
      if (speed > 0.5) refs_.base_rate_W *= 0.5 / speed;
      EXPECT_EQ(Tick(), core::Status::kOk) << "at t = " << state_.time;
    }
    return (Eigen::Vector2d(state_.q(base[0]), state_.q(base[1])) - goal.head<2>()).norm();
  }
};

TEST_F(TorsoOnTheBase, AOneMetreBaseGoalIsNotHeldBackByTheTorso) {
  const double on_base = BaseGoalError(true);
  Build(rwbc_test::JustinPlant(rwbc_test::kArmsInFront), rwbc_test::JustinController());
  const double in_world = BaseGoalError(false);
  std::printf(
      "1 m base goal after 6 s: base error %.4f m with the torso on the upper body, "
      "%.4f m with the torso a world pose\n",
      on_base, in_world);
  EXPECT_LT(on_base, 0.01);
  EXPECT_GT(in_world, 5.0 * on_base + 0.02);
}

}  // namespace
