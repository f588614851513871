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

// Fig. 16: the right TCP 1 m forward and back on cubic trajectories (2 s each way). The largest
// tracking error was 0.146 m while the manipulability potential and row started at m₀; from
// 1.2 m₀ (manipulability.onset_factor, which keeps far goals above m₀) it is 0.151 m, from 2 m₀
// it was 0.178 m: the arm stretches less, and the hand waits for the base.
TEST_F(Loop, Fig16OneMetreForwardAndBack) {
  const double dt = plant_->time_step();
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
  for (int i = 0; i < static_cast<int>(5.5 / dt); ++i) {
    if (!started_out && state_.time >= t0) {
      refs_.tcp[0].Start(start, far, state_.time, duration, core::TimeLaw::kCubic);
      started_out = true;
    }
    if (!started_back && state_.time >= t0 + duration + 0.5) {
      refs_.tcp[0].Start(far, start, state_.time, duration, core::TimeLaw::kCubic);
      started_back = true;
    }
    ASSERT_EQ(Tick(), core::Status::kOk) << "at t = " << state_.time;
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
  double reconfiguration = 0.0;
  for (int k = 0; k < model_->nv(); ++k) {
    if (!IsBase(*model_, k)) reconfiguration += std::pow(state_.q(k) - q_initial(k), 2);
  }
  reconfiguration = std::sqrt(reconfiguration);
  core::ForwardKinematics(*model_, *ws_, state_.q);
  const double final_error = (ws_->X_WF[tcp].translation() - start.p_W).norm();
  std::printf(
      "Fig. 16: max tracking error %.4f m, final error %.4f m, base travelled to x = %.3f m, "
      "worst limit violation %.5f rad (%s), |q_final - q_initial| (upper body) %.3f rad, "
      "end-stop torque max out %.2f / back %.2f Nm\n  per-task torque norms: %s\n",
      max_error, final_error, state_.q(model_->CoordinateIndex("base_x_joint")), worst_violation,
      worst_joint >= 0 ? model_->coordinate_names()[worst_joint].c_str() : "-", reconfiguration,
      max_limit_torque_out, max_limit_torque_back, csv_path.c_str());
  EXPECT_LT(max_error, 0.16);
  EXPECT_LT(final_error, 0.02);
  EXPECT_LE(worst_violation, 0.5 * kDeg);
  EXPECT_GT(reconfiguration, 0.05);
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
  // Measured on the diagnostics of every step (the m of the state the controller saw).
  EXPECT_GE(min_m[0], m0);
  EXPECT_GE(min_m[1], m0);
}

INSTANTIATE_TEST_SUITE_P(
    Loop, FarGoals,
    ::testing::Values(FarGoal{"up_and_out", {1.0, -0.5, 1.5}, {0.5, 1.5, -1.0}},
                      FarGoal{"both_forward", {1.5, 0.0, 0.0}, {1.5, 0.0, 0.0}},
                      FarGoal{"both_sideways_out", {0.0, -1.5, 0.0}, {0.0, 1.5, 0.0}},
                      FarGoal{"down_and_up", {0.3, -0.3, -1.5}, {0.3, 0.3, 1.5}},
                      FarGoal{"behind_and_forward", {-0.5, -1.0, 0.5}, {2.0, 0.0, 0.0}}),
    [](const ::testing::TestParamInfo<FarGoal>& p) { return std::string(p.param.name); });

}  // namespace
