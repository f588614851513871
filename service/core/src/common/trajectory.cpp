#include "rwbc/core/common/trajectory.hpp"

#include <cmath>

namespace rwbc::core {

TimeLawSample EvaluateTimeLaw(TimeLaw law, double tau) noexcept {
  // Control law §12: third-order polynomial (paper), fifth-order as an option.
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

namespace {

/// Hermite blend of an initial velocity (per unit τ): h(0) = h(1) = 0, h'(0) = 1, h'(1) = 0;
/// the quintic one also has h''(0) = h''(1) = 0, like its time law.
TimeLawSample EvaluateVelocityBlend(TimeLaw law, double tau) noexcept {
  if (!(tau > 0.0)) return {0.0, 1.0, law == TimeLaw::kQuintic ? 0.0 : -4.0};
  if (tau >= 1.0) return {0.0, 0.0, 0.0};
  const double t2 = tau * tau;
  const double t3 = t2 * tau;
  switch (law) {
    case TimeLaw::kQuintic:
      return {tau - 6.0 * t3 + 8.0 * t3 * tau - 3.0 * t3 * t2,
              1.0 - 18.0 * t2 + 32.0 * t3 - 15.0 * t2 * t2, -36.0 * tau + 96.0 * t2 - 60.0 * t3};
    case TimeLaw::kCubic:
    default:
      return {tau - 2.0 * t2 + t3, 1.0 - 4.0 * tau + 3.0 * t2, -4.0 + 6.0 * tau};
  }
}

}  // namespace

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

void SE3Trajectory::Start(const Pose& from, const Pose& to, double t0, double duration, TimeLaw law,
                          const Eigen::Matrix<double, 6, 1>& twist0_W) noexcept {
  from_ = from;
  to_ = to;
  from_.q_WF.normalize();
  to_.q_WF.normalize();
  // Shorter arc: q and −q are the same rotation.
  if (from_.q_WF.dot(to_.q_WF) < 0.0) to_.q_WF.coeffs() = -to_.q_WF.coeffs();
  twist_W_.setZero();
  twist0_W_ = twist0_W.allFinite() ? twist0_W : Eigen::Matrix<double, 6, 1>::Zero();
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
  if (!twist0_W_.isZero(0.0)) {
    // Initial-velocity blend: p += T h v0; R = exp(T h ω0) R_slerp (fixed axis ω0, so the
    // angular velocity of the exponential is h' ω0 and the composition is exact).
    const TimeLawSample h = EvaluateVelocityBlend(law_, (t - t0_) / duration_);
    const Eigen::Vector3d v0 = twist0_W_.head<3>();
    const Eigen::Vector3d w0 = twist0_W_.tail<3>();
    out.pose.p_W += duration_ * h.s * v0;
    out.twist_W.head<3>() += h.ds * v0;
    out.accel_W.head<3>() += (h.dds / duration_) * v0;
    const double phi = duration_ * h.s * w0.norm();
    if (phi > 0.0) {
      const Eigen::Quaterniond q_e(Eigen::AngleAxisd(phi, w0.normalized()));
      const Eigen::Vector3d w_slerp = q_e * out.twist_W.tail<3>().eval();
      const Eigen::Vector3d a_slerp = q_e * out.accel_W.tail<3>().eval();
      const Eigen::Vector3d w_e = h.ds * w0;
      out.pose.q_WF = (q_e * out.pose.q_WF).normalized();
      out.twist_W.tail<3>() = w_e + w_slerp;
      out.accel_W.tail<3>() = (h.dds / duration_) * w0 + a_slerp + w_e.cross(w_slerp);
    } else {
      out.twist_W.tail<3>() += h.ds * w0;
      out.accel_W.tail<3>() += (h.dds / duration_) * w0;
    }
  }
  return out;
}

}  // namespace rwbc::core
