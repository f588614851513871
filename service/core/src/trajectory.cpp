#include "rwbc/core/trajectory.hpp"

#include <cmath>

namespace rwbc::core {

TimeLawSample EvaluateTimeLaw(TimeLaw law, double tau) noexcept {
  // METHOD.md §12: third-order polynomial (paper), fifth-order as an option.
  if (!(tau > 0.0)) return {0.0, 0.0, 0.0};
  if (tau >= 1.0) return {1.0, 0.0, 0.0};
  const double t2 = tau * tau;
  const double t3 = t2 * tau;
  switch (law) {
    case TimeLaw::kQuintic:
      return {10.0 * t3 - 15.0 * t3 * tau + 6.0 * t3 * t2, 30.0 * t2 - 60.0 * t3 + 30.0 * t2 * t2,
              60.0 * tau - 180.0 * t2 + 120.0 * t3};
    case TimeLaw::kCubic:
    default:
      return {3.0 * t2 - 2.0 * t3, 6.0 * tau - 6.0 * t2, 6.0 - 12.0 * tau};
  }
}

void SE3Trajectory::SetPoint(const Pose& pose,
                             const Eigen::Matrix<double, 6, 1>& twist_W) noexcept {
  from_ = pose;
  to_ = pose;
  to_.q_WF.normalize();
  from_.q_WF = to_.q_WF;
  twist_W_ = twist_W;
  duration_ = 0.0;
  t0_ = -1e300;
  interpolating_ = false;
}

void SE3Trajectory::Start(const Pose& from, const Pose& to, double t0, double duration,
                          TimeLaw law) noexcept {
  from_ = from;
  to_ = to;
  from_.q_WF.normalize();
  to_.q_WF.normalize();
  // Shorter arc: q and −q are the same rotation.
  if (from_.q_WF.dot(to_.q_WF) < 0.0) to_.q_WF.coeffs() = -to_.q_WF.coeffs();
  twist_W_.setZero();
  t0_ = t0;
  duration_ = duration > 0.0 ? duration : 0.0;
  law_ = law;
  interpolating_ = duration_ > 0.0;
}

PoseSample SE3Trajectory::Sample(double t) const noexcept {
  PoseSample out;
  if (!interpolating_ || t >= t0_ + duration_) {
    out.pose = to_;
    if (!interpolating_) out.twist_W = twist_W_;
    return out;
  }
  const TimeLawSample law = EvaluateTimeLaw(law_, (t - t0_) / duration_);
  const double ds = law.ds / duration_;
  const double dds = law.dds / (duration_ * duration_);
  const Eigen::Vector3d dp = to_.p_W - from_.p_W;
  out.pose.p_W = from_.p_W + law.s * dp;
  out.pose.q_WF = from_.q_WF.slerp(law.s, to_.q_WF).normalized();
  // Relative rotation R_0ᵀ R_1 = exp(θ a) in the start frame; ω_W = R_0 a θ ṡ (the axis is
  // fixed along a slerp).
  const Eigen::AngleAxisd rel(from_.q_WF.conjugate() * to_.q_WF);
  const Eigen::Vector3d axis_angle_W = from_.q_WF * (rel.axis() * rel.angle());
  out.twist_W.head<3>() = ds * dp;
  out.twist_W.tail<3>() = ds * axis_angle_W;
  out.accel_W.head<3>() = dds * dp;
  out.accel_W.tail<3>() = dds * axis_angle_W;
  return out;
}

}  // namespace rwbc::core
