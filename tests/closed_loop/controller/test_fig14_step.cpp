// Paper Fig. 14 (control law §13): a step of the right TCP, Δx = 0.2 m, K_t = 500 N/m, ζ = 0.7,
// all part-1 tasks on, on the ODE Justin → within 1 cm of the final error by 0.5 s.
#include <gtest/gtest.h>

#include "closed_loop_fixture.hpp"

namespace {

namespace core = rwbc::core;
// Members public for StepResponse.
class Fig14 : public rwbc_test::JustinClosedLoop {
 public:
  using rwbc_test::JustinClosedLoop::model_;
  using rwbc_test::JustinClosedLoop::plant_;
  using rwbc_test::JustinClosedLoop::refs_;
  using rwbc_test::JustinClosedLoop::state_;
  using rwbc_test::JustinClosedLoop::Tick;
  using rwbc_test::JustinClosedLoop::ws_;
};

// The step on the robot as configured; prints and checks the paper's figures.
void StepResponse(Fig14& f, const char* label) {
  const double dt = f.plant_->time_step();
  for (int i = 0; i < static_cast<int>(0.5 / dt); ++i) ASSERT_EQ(f.Tick(), core::Status::kOk);
  const int tcp = f.model_->FrameIndex("right_tcp");
  core::Pose goal = f.refs_.tcp[0].target();
  goal.p_W.x() += 0.2;
  f.refs_.tcp[0].SetPoint(goal);
  const double t_step = f.state_.time;
  std::vector<double> t;
  std::vector<double> error;
  double overshoot = 0.0;
  for (int i = 0; i < static_cast<int>(3.0 / dt); ++i) {
    ASSERT_EQ(f.Tick(), core::Status::kOk) << "at t = " << f.state_.time;
    core::ForwardKinematics(*f.model_, *f.ws_, f.state_.q);
    const Eigen::Vector3d e = f.ws_->X_WF[tcp].translation() - goal.p_W;
    t.push_back(f.state_.time - t_step);
    error.push_back(e.norm());
    overshoot = std::max(overshoot, e.x());  // past the goal along the step
  }
  const double final_error = error.back();
  double worst_after = 0.0;
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (t[i] >= 0.5) worst_after = std::max(worst_after, std::abs(error[i] - final_error));
  }
  std::printf(
      "Fig. 14 (%s): error at 0.25 s %.4f m, 0.5 s %.4f m, final %.4f m; overshoot %.4f m; "
      "max |e - e_final| after 0.5 s %.4f m\n",
      label, error[static_cast<std::size_t>(0.25 / dt)], error[static_cast<std::size_t>(0.5 / dt)],
      final_error, overshoot, worst_after);
  EXPECT_LT(worst_after, 0.01);
  EXPECT_LT(final_error, 0.02);
}

// The paper's law. Measured: 6.4 mm at 0.5 s, overshoot 7.1 mm, max |e - e_final| after 0.5 s
// 5.5 mm.
TEST_F(Fig14, RightTcpStepSettlesWithinHalfASecond) { StepResponse(*this, "paper's law"); }

// The passive option (damping on Nᵀ q̇, posture.joint_damping_fraction 0.2). Measured:
// overshoot 5.8 mm, max |e - e_final| after 0.5 s 7.1 mm; with the fraction 0 it overshot
// 12.9 mm and missed (16 mm).
TEST_F(Fig14, PassiveOptionSettlesWithinHalfASecond) {
  UsePassiveOption();
  StepResponse(*this, "passive option");
}

}  // namespace
