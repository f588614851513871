#include "rwbc/core/tasks/spatial_impedance_task.hpp"

#include <algorithm>
#include <cmath>

namespace rwbc::core {

Eigen::Vector3d QuaternionSpringMoment(const Eigen::Matrix3d& R_WF, const Eigen::Matrix3d& R_WD,
                                       const Eigen::Matrix3d& K_o) noexcept {
  // Control law §2: R_e = Rᵀ R_d = (η, ε); the sign of (η, ε) does not matter for m_E.
  Eigen::Quaterniond q_e(R_WF.transpose() * R_WD);
  q_e.normalize();
  const double eta = q_e.w();
  const Eigen::Vector3d eps = q_e.vec();
  const Eigen::Vector3d K_eps = K_o * eps;
  // 2 (η I − [ε]×)ᵀ K ε = 2 (η K ε + ε × K ε).
  return 2.0 * (eta * K_eps + eps.cross(K_eps));
}

void SpatialImpedanceTask::Compute(const TaskContext& ctx, const Eigen::Ref<const Matrix6Xd>& J_WF,
                                   const Matrix6d& Lambda_inv, const PoseSample& desired) noexcept {
  const ParameterSet& p = ctx.p;
  const double weight = p[ids_.weight];
  const double k_t = p[ids_.stiffness_translational];
  const double k_r = p[ids_.stiffness_rotational];
  const Eigen::Isometry3d& X_WF = ctx.ws.X_WF[frame_];
  const Eigen::Matrix3d R_WF = X_WF.linear();
  const Eigen::Matrix3d R_WD = desired.pose.q_WF.normalized().toRotationMatrix();

  // Translational spring, stiffness fixed in the desired frame: f = −R_d K_t R_dᵀ (p − p_d).
  // The gains are isotropic, so R_d K_t R_dᵀ = k_t I. Saturated at max_force for far goals
  // (a potential with bounded gradient, still passive).
  const Eigen::Vector3d dp = X_WF.translation() - desired.pose.p_W;
  Eigen::Vector3d f = -k_t * dp;
  const double dp_norm = dp.norm();
  double v_t = 0.5 * k_t * dp_norm * dp_norm;
  if (ids_.has_max_force) {
    const double f_max = p[ids_.max_force];
    const double f_norm = f.norm();
    if (f_norm > f_max) {
      f *= f_max / f_norm;
      v_t = f_max * dp_norm - 0.5 * f_max * f_max / k_t;  // linear beyond r = f_max / k_t
    }
  }
  // Rotational quaternion spring, m = R m_E in world.
  const Eigen::Vector3d m =
      R_WF * QuaternionSpringMoment(R_WF, R_WD, k_r * Eigen::Matrix3d::Identity());
  wrench_ << f, m;

  // Damping by double diagonalisation (§1) on K = blkdiag(R_d K_t R_dᵀ, R K_o Rᵀ).
  Vector6d K;
  K << k_t, k_t, k_t, k_r, k_r, k_r;
  Matrix6d D;
  damping_.ComputeDiagonalStiffness(
      K, Lambda_inv, p[ParamId::kCartesianInverseInertiaRegularisation], p[ids_.damping_ratio], D);
  const Vector6d xdot = J_WF * ctx.v;
  const Vector6d xdot_err = xdot - desired.twist_W;
  const Vector6d F = weight * (wrench_ - D * xdot_err);
  spring_power_ =
      weight * (ctx.q_dot == nullptr ? wrench_.dot(xdot) : wrench_.dot(J_WF * *ctx.q_dot));
  tau_.noalias() = J_WF.transpose() * F;

  Eigen::Quaterniond q_e(R_WF.transpose() * R_WD);
  q_e.normalize();
  energy_ = weight * (v_t + 2.0 * k_r * q_e.vec().squaredNorm());
  position_error_ = dp_norm;
  rotation_error_ = 2.0 * std::atan2(q_e.vec().norm(), std::abs(q_e.w()));
  report_.torque_norm = tau_.norm();
  report_.active = weight > 0.0 && (k_t > 0.0 || k_r > 0.0);
}

}  // namespace rwbc::core
