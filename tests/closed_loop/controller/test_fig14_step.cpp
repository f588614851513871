// Paper Fig. 14 (METHOD.md §13): a step of the right TCP, Δx = 0.2 m, K_t = 500 N/m, ζ = 0.7,
// all part-1 tasks on, on the ODE Justin → within 1 cm of the final error by 0.5 s.
#include <gtest/gtest.h>

#include "closed_loop_fixture.hpp"

namespace {

namespace core = rwbc::core;
using Fig14 = rwbc_test::JustinClosedLoop;

TEST_F(Fig14, RightTcpStepSettlesWithinHalfASecond) {
  const double dt = plant_->time_step();
  for (int i = 0; i < static_cast<int>(0.5 / dt); ++i) ASSERT_EQ(Tick(), core::Status::kOk);
  const int tcp = model_->FrameIndex("right_tcp");
  core::Pose goal = refs_.tcp[0].target();
  goal.p_W.x() += 0.2;
  refs_.tcp[0].SetPoint(goal);
  const double t_step = state_.time;
  std::vector<double> t;
  std::vector<double> error;
  double overshoot = 0.0;
  for (int i = 0; i < static_cast<int>(3.0 / dt); ++i) {
    ASSERT_EQ(Tick(), core::Status::kOk) << "at t = " << state_.time;
    core::ForwardKinematics(*model_, *ws_, state_.q);
    const Eigen::Vector3d e = ws_->X_WF[tcp].translation() - goal.p_W;
    t.push_back(state_.time - t_step);
    error.push_back(e.norm());
    overshoot = std::max(overshoot, e.x());  // past the goal along the step
  }
  const double final_error = error.back();
  double worst_after = 0.0;
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (t[i] >= 0.5) worst_after = std::max(worst_after, std::abs(error[i] - final_error));
  }
  std::printf(
      "Fig. 14: error at 0.25 s %.4f m, 0.5 s %.4f m, final %.4f m; overshoot %.4f m; "
      "max |e - e_final| after 0.5 s %.4f m\n",
      error[static_cast<std::size_t>(0.25 / dt)], error[static_cast<std::size_t>(0.5 / dt)],
      final_error, overshoot, worst_after);
  EXPECT_LT(worst_after, 0.01);
  EXPECT_LT(final_error, 0.02);
}

}  // namespace
