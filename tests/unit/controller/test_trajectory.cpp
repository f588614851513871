#include <gtest/gtest.h>

#include <numbers>

#include "rwbc/core/common/trajectory.hpp"

namespace rwbc::core {
namespace {

TEST(TimeLaw, EndpointsAndMonotone) {
  for (TimeLaw law : {TimeLaw::kCubic, TimeLaw::kQuintic}) {
    EXPECT_EQ(EvaluateTimeLaw(law, 0.0).s, 0.0);
    EXPECT_EQ(EvaluateTimeLaw(law, 1.0).s, 1.0);
    EXPECT_NEAR(EvaluateTimeLaw(law, 1e-12).ds, 0.0, 1e-9);
    EXPECT_NEAR(EvaluateTimeLaw(law, 1.0 - 1e-12).ds, 0.0, 1e-9);
    EXPECT_NEAR(EvaluateTimeLaw(law, 0.5).s, 0.5, 1e-15);
    double previous = 0.0;
    for (int i = 1; i <= 1000; ++i) {
      const TimeLawSample x = EvaluateTimeLaw(law, i / 1000.0);
      EXPECT_GE(x.s, previous);
      EXPECT_GE(x.ds, 0.0);
      previous = x.s;
      // ds matches a central difference.
      const double h = 1e-6;
      const double tau = i / 1000.0 - 0.0005;
      const double fd =
          (EvaluateTimeLaw(law, tau + h).s - EvaluateTimeLaw(law, tau - h).s) / (2 * h);
      EXPECT_NEAR(EvaluateTimeLaw(law, tau).ds, fd, 1e-6);
    }
  }
  EXPECT_NEAR(EvaluateTimeLaw(TimeLaw::kQuintic, 1e-9).dds, 0.0, 1e-6);
}

TEST(SE3Trajectory, CubicFromStartToGoal) {
  Pose from;
  from.p_W = {0.5, -0.3, 1.0};
  from.q_WF = Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()));
  Pose to;
  to.p_W = {0.7, -0.3, 1.2};
  to.q_WF = Eigen::Quaterniond(Eigen::AngleAxisd(1.2, Eigen::Vector3d(0, 1, 1).normalized()));
  SE3Trajectory traj;
  traj.Start(from, to, 2.0, 4.0, TimeLaw::kCubic);

  const PoseSample start = traj.Sample(2.0);
  EXPECT_LT((start.pose.p_W - from.p_W).norm(), 1e-12);
  EXPECT_NEAR(start.pose.q_WF.angularDistance(from.q_WF), 0.0, 1e-9);
  EXPECT_LT(start.twist_W.norm(), 1e-12);
  const PoseSample end = traj.Sample(6.0);
  EXPECT_LT((end.pose.p_W - to.p_W).norm(), 1e-12);
  EXPECT_NEAR(end.pose.q_WF.angularDistance(to.q_WF), 0.0, 1e-9);
  EXPECT_LT(end.twist_W.norm(), 1e-12);
  EXPECT_TRUE(traj.Finished(6.0));
  EXPECT_FALSE(traj.Finished(5.9));

  double last_distance = (to.p_W - from.p_W).norm();
  double last_angle = from.q_WF.angularDistance(to.q_WF);
  for (int i = 1; i <= 400; ++i) {
    const double t = 2.0 + i * 0.01;
    const PoseSample x = traj.Sample(t);
    const double distance = (to.p_W - x.pose.p_W).norm();
    const double angle = x.pose.q_WF.angularDistance(to.q_WF);
    EXPECT_LE(distance, last_distance + 1e-12);
    EXPECT_LE(angle, last_angle + 1e-9);
    last_distance = distance;
    last_angle = angle;
    // Twist matches finite differences of the pose.
    const double h = 1e-6;
    const PoseSample a = traj.Sample(t - h);
    const PoseSample b = traj.Sample(t + h);
    if (t + h < 6.0) {
      const Eigen::Vector3d v_fd = (b.pose.p_W - a.pose.p_W) / (2 * h);
      const Eigen::AngleAxisd dR(b.pose.q_WF * a.pose.q_WF.conjugate());
      const Eigen::Vector3d w_fd = dR.axis() * dR.angle() / (2 * h);
      EXPECT_LT((x.twist_W.head<3>() - v_fd).norm(), 1e-6);
      EXPECT_LT((x.twist_W.tail<3>() - w_fd).norm(), 1e-5);
    }
  }
}

// A preempting goal starts with the twist of the goal it replaces: pose and twist continuous at
// the switch, at rest on the target at the end, twist and acceleration the derivatives of the
// pose throughout (both laws, translation and rotation).
TEST(SE3Trajectory, StartWithInitialTwistIsContinuousAndEndsAtRest) {
  Pose from;
  from.p_W = {0.5, -0.3, 1.0};
  from.q_WF = Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()));
  Pose to;
  to.p_W = {0.6, -0.2, 1.1};
  to.q_WF = Eigen::Quaterniond(Eigen::AngleAxisd(0.8, Eigen::Vector3d(0, 1, 1).normalized()));
  Eigen::Matrix<double, 6, 1> twist0;
  twist0 << 0.15, -0.05, 0.02, 0.3, -0.1, 0.2;
  for (TimeLaw law : {TimeLaw::kCubic, TimeLaw::kQuintic}) {
    SCOPED_TRACE(law == TimeLaw::kCubic ? "cubic" : "quintic");
    SE3Trajectory traj;
    const double t0 = 1.0;
    const double T = 1.5;
    traj.Start(from, to, t0, T, law, twist0);
    const PoseSample start = traj.Sample(t0);
    EXPECT_LT((start.pose.p_W - from.p_W).norm(), 1e-12);
    EXPECT_NEAR(start.pose.q_WF.angularDistance(from.q_WF), 0.0, 1e-9);
    EXPECT_LT((start.twist_W - twist0).norm(), 1e-12);
    const PoseSample end = traj.Sample(t0 + T);
    EXPECT_LT((end.pose.p_W - to.p_W).norm(), 1e-12);
    EXPECT_NEAR(end.pose.q_WF.angularDistance(to.q_WF), 0.0, 1e-9);
    EXPECT_LT(end.twist_W.norm(), 1e-12);
    // Just before the end the twist has gone to zero continuously.
    EXPECT_LT(traj.Sample(t0 + T - 1e-6).twist_W.norm(), 1e-4);
    for (int i = 1; i < 150; ++i) {
      const double t = t0 + i * 0.01;
      const double h = 1e-6;
      const PoseSample x = traj.Sample(t);
      const PoseSample a = traj.Sample(t - h);
      const PoseSample b = traj.Sample(t + h);
      const Eigen::Vector3d v_fd = (b.pose.p_W - a.pose.p_W) / (2 * h);
      const Eigen::AngleAxisd dR(b.pose.q_WF * a.pose.q_WF.conjugate());
      const Eigen::Vector3d w_fd = dR.axis() * dR.angle() / (2 * h);
      EXPECT_LT((x.twist_W.head<3>() - v_fd).norm(), 1e-6) << "t = " << t;
      EXPECT_LT((x.twist_W.tail<3>() - w_fd).norm(), 1e-5) << "t = " << t;
      const Eigen::Matrix<double, 6, 1> acc_fd = (b.twist_W - a.twist_W) / (2 * h);
      EXPECT_LT((x.accel_W - acc_fd).norm(), 1e-4) << "t = " << t;
    }
  }
}

TEST(SE3Trajectory, ShortestArcAndSetPoint) {
  Pose from;
  Pose to;
  to.q_WF.coeffs() = -Eigen::Quaterniond(Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ())).coeffs();
  SE3Trajectory traj;
  traj.Start(from, to, 0.0, 1.0, TimeLaw::kQuintic);
  EXPECT_NEAR(traj.Sample(0.5).pose.q_WF.angularDistance(from.q_WF), 0.2, 1e-9);

  Eigen::Matrix<double, 6, 1> twist;
  twist << 0.1, 0, 0, 0, 0, 0.2;
  traj.SetPoint(to, twist);
  EXPECT_TRUE(traj.Finished(-100.0));
  EXPECT_EQ(traj.Sample(3.0).twist_W, twist);
  EXPECT_NEAR(traj.Sample(3.0).pose.q_WF.angularDistance(to.q_WF), 0.0, 1e-12);
}

}  // namespace
}  // namespace rwbc::core
