#include "rwbc/core/tasks.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <utility>

namespace rwbc::core {

namespace {

double WrapAngle(double a) noexcept {
  return std::remainder(a, 2.0 * std::numbers::pi);  // (−π, π]
}

// Quintic smoothstep, C² at both ends (control law §4 [chosen]).
double Smoothstep5(double s) noexcept {
  s = std::clamp(s, 0.0, 1.0);
  return s * s * s * (10.0 + s * (-15.0 + 6.0 * s));
}

}  // namespace

void GravityTask::Compute(const TaskContext& ctx) noexcept {
  tau_ = mask_.cwiseProduct(ctx.ws.g);
  report_.torque_norm = tau_.norm();
  report_.active = true;
}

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

void BasePoseTask::Compute(const TaskContext& ctx, const Eigen::Vector3d& desired) noexcept {
  // Control law §11, planar form of §2 on the virtual base joints.
  const ParameterSet& p = ctx.p;
  const double weight = p[ParamId::kBasePoseWeight];
  const double k_t = p[ParamId::kBasePoseStiffnessTranslational];
  const double k_r = p[ParamId::kBasePoseStiffnessRotational];
  const double zeta = p[ParamId::kBasePoseDampingRatio];
  const double d_t = 2.0 * zeta * std::sqrt(k_t * p[ParamId::kBaseMassTranslational]);
  const double d_r = 2.0 * zeta * std::sqrt(k_r * p[ParamId::kBaseInertiaRotational]);
  const Eigen::Vector2d dxy(ctx.q(base_[0]) - desired(0), ctx.q(base_[1]) - desired(1));
  // Translational spring saturated at max_force for far goals, like the TCP springs: a potential
  // with bounded gradient, linear beyond r = f_max / k_t, so the obstacle repulsion outplays it.
  Eigen::Vector2d f = -k_t * dxy;
  const double r = dxy.norm();
  double v_t = 0.5 * k_t * r * r;
  const double f_max = p[ParamId::kBasePoseMaxForce];
  if (f.norm() > f_max) {
    f *= f_max / f.norm();
    v_t = f_max * r - 0.5 * f_max * f_max / k_t;
  }
  tau_.setZero();
  for (int a = 0; a < 2; ++a) {
    const int i = base_[a];
    tau_(i) = weight * (f(a) - d_t * ctx.v(i));
  }
  const int i = base_[2];
  const double dtheta = WrapAngle(desired(2) - ctx.q(i));
  tau_(i) = weight * (k_r * std::sin(dtheta) - d_r * ctx.v(i));
  energy_ = weight * (v_t + k_r * (1.0 - std::cos(dtheta)));
  const auto v = ctx.measured_v();
  spring_power_ =
      weight * (f.dot(Eigen::Vector2d(v(base_[0]), v(base_[1]))) + k_r * std::sin(dtheta) * v(i));
  report_.torque_norm = tau_.norm();
  report_.active = weight > 0.0 && (k_t > 0.0 || k_r > 0.0);
}

namespace {
// Posture damping of one joint, 2ζ√(k M̃_ii) (control law §11) [chosen].
double PostureDamping(double k, double zeta, double m_ii) {
  return 2.0 * zeta * std::sqrt(k * std::max(0.0, m_ii));
}
}  // namespace

void JointPostureTask::Compute(const TaskContext& ctx,
                               const Eigen::Ref<const Eigen::VectorXd>& q_desired) noexcept {
  // Control law §11: joint posture spring; damping 2ζ√(k M̃_ii) [chosen].
  const ParameterSet& p = ctx.p;
  const double weight = p[ParamId::kPostureWeight];
  const double k_arm = p[ParamId::kPostureStiffness];
  const double k_hand = p[ParamId::kPostureHandStiffness];
  const double zeta = p[ParamId::kPostureDampingRatio];
  double energy = 0.0;
  double power = 0.0;
  const auto v = ctx.measured_v();
  for (Eigen::Index i = 0; i < tau_.size(); ++i) {
    if (mask_(i) == 0.0) {
      tau_(i) = 0.0;
      continue;
    }
    const double k = hand_mask_(i) != 0.0 ? k_hand : k_arm;
    const double d = PostureDamping(k, zeta, ctx.Mt(i, i));
    const double e = ctx.q(i) - q_desired(i);
    tau_(i) = weight * (-k * e - d * ctx.v(i));
    energy += 0.5 * k * e * e;
    power -= k * e * v(i);
  }
  energy_ = weight * energy;
  spring_power_ = weight * power;
  report_.torque_norm = tau_.norm();
  report_.active = weight > 0.0 && (k_arm > 0.0 || k_hand > 0.0);
}

void JointPostureTask::ComputeJointDamping(const TaskContext& ctx) noexcept {
  const ParameterSet& p = ctx.p;
  const double gain = p[ParamId::kPostureJointDampingFraction] * p[ParamId::kPostureWeight];
  const double zeta = p[ParamId::kPostureDampingRatio];
  for (Eigen::Index i = 0; i < tau_joint_.size(); ++i) {
    if (mask_(i) == 0.0 || gain == 0.0) {
      tau_joint_(i) = 0.0;
      continue;
    }
    const double k =
        hand_mask_(i) != 0.0 ? p[ParamId::kPostureHandStiffness] : p[ParamId::kPostureStiffness];
    tau_joint_(i) = -gain * PostureDamping(k, zeta, ctx.Mt(i, i)) * ctx.v(i);
  }
}

JointLimitTask::JointLimitTask(int nv, std::vector<LimitRow> rows)
    : TaskOutput(Eigen::VectorXd::Zero(nv)),
      rows_(std::move(rows)),
      activation_(rows_.size(), 0.0),
      JT_(Eigen::MatrixXd::Zero(nv, static_cast<Eigen::Index>(rows_.size()))),
      Minv_JT_(Eigen::MatrixXd::Zero(nv, static_cast<Eigen::Index>(rows_.size()))),
      a_active_(Eigen::VectorXd::Zero(static_cast<Eigen::Index>(rows_.size()))),
      col_(Eigen::VectorXd::Zero(nv)) {}

double JointLimitTask::RowValue(const LimitRow& row,
                                const Eigen::Ref<const Eigen::VectorXd>& x) const noexcept {
  double value = 0.0;
  for (int t = 0; t < row.terms; ++t) value += row.coefficient[t] * x(row.coordinate[t]);
  return value;
}

double JointLimitTask::TargetActivation(const LimitRow& row, double value,
                                        double band) const noexcept {
  // Fully active at half the band (control law §4 activation, d₀ = q_a, d₁ = q_a/2).
  const double d = std::min(value - row.lower, row.upper - value);
  return Smoothstep5((band - d) / (0.5 * band));
}

void JointLimitTask::ResetActivations(const TaskContext& ctx) noexcept {
  const double band = ctx.p[ParamId::kJointLimitsActivationBand];
  for (std::size_t r = 0; r < rows_.size(); ++r) {
    activation_[r] = TargetActivation(rows_[r], RowValue(rows_[r], ctx.q), band);
  }
}

void JointLimitTask::Compute(const TaskContext& ctx) noexcept {
  const ParameterSet& p = ctx.p;
  const double weight = p[ParamId::kJointLimitsWeight];
  const double band = p[ParamId::kJointLimitsActivationBand];
  const double tau_max = p[ParamId::kJointLimitsMaxTorque];
  const double zeta = p[ParamId::kJointLimitsDampingRatio];
  const double rate = ctx.dt / p[ParamId::kJointLimitsActivationTime];
  tau_.setZero();
  k_ = 0;
  bool any = false;
  double energy = 0.0;
  double power = 0.0;
  // V(s) = τ_max q_a s³/3, continued with slope τ_max beyond s = 1 (the clipped force).
  const auto potential = [&](double s_raw) {
    if (s_raw <= 0.0) return 0.0;
    if (s_raw <= 1.0) return tau_max * band * s_raw * s_raw * s_raw / 3.0;
    return tau_max * band * (1.0 / 3.0 + (s_raw - 1.0));
  };
  for (std::size_t r = 0; r < rows_.size(); ++r) {
    const LimitRow& row = rows_[r];
    const double x = RowValue(row, ctx.q);
    // Control law §9: unilateral potential in the band, τ = ±τ_max s², k = (2τ_max/q_a) s.
    double force = 0.0;
    double stiffness = 0.0;
    const double s_lo_raw = (row.lower + band - x) / band;
    const double s_hi_raw = (x - (row.upper - band)) / band;
    energy += potential(s_lo_raw) + potential(s_hi_raw);
    const double s_lo = std::min(1.0, s_lo_raw);
    const double s_hi = std::min(1.0, s_hi_raw);
    if (s_lo > 0.0) {
      force += tau_max * s_lo * s_lo;
      stiffness += 2.0 * tau_max / band * s_lo;
    }
    if (s_hi > 0.0) {
      force -= tau_max * s_hi * s_hi;
      stiffness += 2.0 * tau_max / band * s_hi;
    }
    const double a_target = weight * TargetActivation(row, x, band);
    activation_[r] += std::clamp(a_target - activation_[r], -rate, rate);
    const bool in_band = s_lo > 0.0 || s_hi > 0.0;
    if (!in_band && activation_[r] <= 0.0) continue;

    col_.setZero();
    for (int t = 0; t < row.terms; ++t) col_(row.coordinate[t]) += row.coefficient[t];
    auto JT = JT_.col(k_);
    auto Minv_JT = Minv_JT_.col(k_);
    JT = col_;
    Minv_JT = col_;
    ctx.Mt_llt.solveInPlace(Minv_JT);
    if (in_band) {
      any = true;
      const double r_Minv_rT = col_.dot(Minv_JT);
      const double damping = DampingDesign1(stiffness, r_Minv_rT, zeta);
      const double f = weight * (force - damping * RowValue(row, ctx.v));
      power += force * RowValue(row, ctx.measured_v());
      tau_.noalias() += f * col_;
    }
    if (activation_[r] > 0.0) {
      a_active_(k_) = activation_[r];
      ++k_;
    }
  }
  energy_ = weight * energy;
  spring_power_ = weight * power;
  report_.torque_norm = tau_.norm();
  report_.active = any && weight > 0.0;
}

double ManipulabilityTask::Manipulability(const Eigen::Ref<const Matrix6Xd>& J_WF,
                                          const std::array<int, kArmJoints>& arm,
                                          double length_scale,
                                          Eigen::Ref<Eigen::VectorXd> grad) noexcept {
  // Control law §10.
  using Matrix67 = Eigen::Matrix<double, 6, kArmJoints>;
  Matrix67 Js;
  for (int i = 0; i < kArmJoints; ++i) Js.col(i) = J_WF.col(arm[i]);
  Js.bottomRows<3>() *= length_scale;
  Matrix6d W = Js * Js.transpose();
  Eigen::LLT<Matrix6d> llt(W);
  grad.setZero();
  double m = 0.0;
  if (llt.info() == Eigen::Success) {
    m = 1.0;
    for (int i = 0; i < 6; ++i) m *= llt.matrixLLT()(i, i);
  }
  if (!(m > 0.0)) return 0.0;
  // (J_s⁺)ᵀ = W⁻¹ J_s by substitution with L Lᵀ = W (Eigen's triangular solve for a 6 × 7
  // right-hand side goes through its blocked kernel and costs several times as much).
  const Matrix6d& L = llt.matrixLLT();  // lower triangle holds L
  Matrix67 Winv_Js = Js;
  for (int c = 0; c < kArmJoints; ++c) {
    auto x = Winv_Js.col(c);
    for (int i = 0; i < 6; ++i) {
      double v = x(i);
      for (int j = 0; j < i; ++j) v -= L(i, j) * x(j);
      x(i) = v / L(i, i);
    }
    for (int i = 5; i >= 0; --i) {
      double v = x(i);
      for (int j = i + 1; j < 6; ++j) v -= L(j, i) * x(j);
      x(i) = v / L(i, i);
    }
  }
  for (int k = 0; k < kArmJoints; ++k) {
    const Eigen::Vector3d z_k = J_WF.col(arm[k]).tail<3>();
    const Eigen::Vector3d Jv_k = J_WF.col(arm[k]).head<3>();
    double trace = 0.0;
    for (int i = 0; i < kArmJoints; ++i) {
      const Eigen::Vector3d z_i = J_WF.col(arm[i]).tail<3>();
      const Eigen::Vector3d Jv_i = J_WF.col(arm[i]).head<3>();
      Vector6d dJ;
      if (k <= i) {
        dJ << z_k.cross(Jv_i), length_scale * z_k.cross(z_i);
      } else {
        dJ << z_i.cross(Jv_k), Eigen::Vector3d::Zero();
      }
      trace += dJ.dot(Winv_Js.col(i));
    }
    grad(arm[k]) = m * trace;
  }
  return m;
}

double ManipulabilityTask::TargetActivation(const ParameterSet& p) const noexcept {
  // Control law §4 activation with d = m + T_p min(0, ṁ), d₀ = m_on = onset_factor · m₀,
  // d₁ = m₀ [chosen; see the class comment].
  const double m0 = p[ParamId::kManipulabilityThreshold];
  const double m_on = p[ParamId::kManipulabilityOnsetFactor] * m0;
  const double d = m_ + p[ParamId::kManipulabilityAnticipationTime] * std::min(0.0, m_dot_);
  return p[ParamId::kManipulabilityWeight] * Smoothstep5((m_on - d) / (m_on - m0));
}

void ManipulabilityTask::ResetActivation(const TaskContext& ctx,
                                         const Eigen::Ref<const Matrix6Xd>& J_WF) noexcept {
  m_ = Manipulability(J_WF, arm_, ctx.p[ParamId::kManipulabilityLengthScale], grad_);
  m_dot_ = grad_.dot(ctx.v);
  activation_ = TargetActivation(ctx.p);
}

void ManipulabilityTask::Compute(const TaskContext& ctx, const Eigen::Ref<const Matrix6Xd>& J_WF,
                                 bool row_in_projector) noexcept {
  const ParameterSet& p = ctx.p;
  const double weight = p[ParamId::kManipulabilityWeight];
  const double m_on = p[ParamId::kManipulabilityOnsetFactor] * p[ParamId::kManipulabilityThreshold];
  const double k_m = p[ParamId::kManipulabilityGain];
  m_ = Manipulability(J_WF, arm_, p[ParamId::kManipulabilityLengthScale], grad_);
  m_dot_ = grad_.dot(ctx.v);
  const double mu = m_ / m_on;
  grad_ /= m_on;  // ∇μ = ∇m / m_on
  const double rate = ctx.dt / p[ParamId::kManipulabilityActivationTime];
  activation_ += std::clamp(TargetActivation(p) - activation_, -rate, rate);
  if (activation_ < 1e-12) activation_ = 0.0;
  tau_.setZero();
  report_.active = false;
  energy_ = 0.0;
  spring_power_ = 0.0;
  const bool potential = mu < 1.0 && weight > 0.0 && k_m > 0.0;
  if (potential || activation_ > 0.0) {
    Minv_j_ = grad_;
    ctx.Mt_llt.solveInPlace(Minv_j_);
  }
  if (potential) {
    energy_ = weight * k_m / 3.0 * (1.0 - mu) * (1.0 - mu) * (1.0 - mu);
    // τ = k_m (1 − μ)² ∇μ − ∇μ D (∇μ · q̇).
    const double damping = DampingDesign1(2.0 * k_m * (1.0 - mu), grad_.dot(Minv_j_),
                                          p[ParamId::kManipulabilityDampingRatio]);
    const double spring = k_m * (1.0 - mu) * (1.0 - mu);
    const double f = weight * (spring - damping * grad_.dot(ctx.v));
    spring_power_ = weight * spring * grad_.dot(ctx.measured_v());
    tau_.noalias() = f * grad_;
    report_.active = true;
  }
  const double mu_dot = m_dot_ / m_on;
  const double brake_rate = p[ParamId::kManipulabilityBrakeRate];
  if (row_in_projector && activation_ > 0.0 && brake_rate > 0.0 && mu_dot < 0.0) {
    // One-sided damper along ∇μ (class comment): μ̈ = ∇μ M̃⁻¹ τ_brake = −a r μ̇.
    const double lambda = 1.0 / std::max(grad_.dot(Minv_j_), 1e-12);
    tau_.noalias() += (-activation_ * lambda * brake_rate * mu_dot) * grad_;
    report_.active = true;
  }
  report_.torque_norm = tau_.norm();
}

}  // namespace rwbc::core
