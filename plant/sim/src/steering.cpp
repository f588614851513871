#include "steering.hpp"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>

namespace rwbc::plant_sim::detail {
namespace {

constexpr double kPi = 3.14159265358979323846;

double WrapAngle(double a) { return std::remainder(a, 2.0 * kPi); }

}  // namespace

ModuleDrive SteerModule(ModuleState& m, const Eigen::Vector3d& nu_cmd, double leg_rate) {
  const Eigen::Vector2d pd = m.leg_axis * leg_rate;
  const Eigen::Vector2d v(nu_cmd.x() - nu_cmd.z() * m.p.y() + pd.x(),
                          nu_cmd.y() + nu_cmd.z() * m.p.x() + pd.y());
  const double speed = v.norm();
  ModuleDrive out;
  if (speed > 1e-6) {
    const double beta = std::atan2(v.y(), v.x());
    const double err_direct = WrapAngle(beta - m.heading);
    const double err_flipped = WrapAngle(beta + kPi - m.heading);
    const double err_current = m.flipped ? err_flipped : err_direct;
    const double err_other = m.flipped ? err_direct : err_flipped;
    if (std::abs(err_other) + m.hysteresis < std::abs(err_current)) m.flipped = !m.flipped;
    const double err = m.flipped ? err_flipped : err_direct;
    out.steer_rate = std::clamp(m.gain * err, -m.rate_limit, m.rate_limit);
    out.drive = (m.flipped ? -1.0 : 1.0) * std::min(speed, m.speed_limit) / m.radius;
  }
  return out;
}

void PlatformVelocityFit::Add(const ModuleState& m) {
  const double speed = m.radius * m.wheel_rate;
  const Eigen::Vector2d u(speed * std::cos(m.heading), speed * std::sin(m.heading));
  const Eigen::Vector2d pd =
      m.has_leg ? Eigen::Vector2d(m.leg_axis * m.leg_rate) : Eigen::Vector2d::Zero();
  Eigen::Matrix<double, 2, 3> A;
  A << 1.0, 0.0, -m.p.y(), 0.0, 1.0, m.p.x();
  AtA_ += A.transpose() * A;
  Atb_ += A.transpose() * (u - pd);
}

Eigen::Vector3d PlatformVelocityFit::Solve() const {
  if (std::abs(AtA_.determinant()) < 1e-12) return Eigen::Vector3d::Zero();
  return AtA_.ldlt().solve(Atb_);
}

Eigen::Vector3d IntegrateOdometry(Eigen::Vector3d& pose, const Eigen::Vector3d& nu, double dt) {
  const double theta_mid = pose.z() + 0.5 * nu.z() * dt;
  const double c = std::cos(theta_mid);
  const double s = std::sin(theta_mid);
  const Eigen::Vector3d rate_W(c * nu.x() - s * nu.y(), s * nu.x() + c * nu.y(), nu.z());
  pose += rate_W * dt;
  return rate_W;
}

}  // namespace rwbc::plant_sim::detail
