#include "rwbc/core/tasks/manipulability_task.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace rwbc::core {

ManipulabilityTask::ManipulabilityTask(int nv, std::span<const int> arm)
    : TaskOutput(Eigen::VectorXd::Zero(nv)),
      num_arm_(static_cast<int>(arm.size())),
      grad_(Eigen::VectorXd::Zero(nv)),
      Minv_j_(Eigen::VectorXd::Zero(nv)) {
  if (num_arm_ < kMinArmJoints || num_arm_ > kMaxArmJoints) {
    throw std::invalid_argument("manipulability: an arm of " + std::to_string(num_arm_) +
                                " joints; expected " + std::to_string(kMinArmJoints) + " to " +
                                std::to_string(kMaxArmJoints));
  }
  std::copy(arm.begin(), arm.end(), arm_.begin());
}

double ManipulabilityTask::Manipulability(const Eigen::Ref<const Matrix6Xd>& J_WF,
                                          std::span<const int> arm, double length_scale,
                                          Eigen::Ref<Eigen::VectorXd> grad) noexcept {
  // Control law §10. Sized at most kMaxArmJoints columns, on the stack: no allocation.
  using Matrix6n = Eigen::Matrix<double, 6, Eigen::Dynamic, 0, 6, kMaxArmJoints>;
  const int n = std::min(static_cast<int>(arm.size()), kMaxArmJoints);
  Matrix6n Js(6, n);
  for (int i = 0; i < n; ++i) Js.col(i) = J_WF.col(arm[i]);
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
  Matrix6n Winv_Js = Js;
  for (int c = 0; c < n; ++c) {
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
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector3d z_k = J_WF.col(arm[k]).tail<3>();
    const Eigen::Vector3d Jv_k = J_WF.col(arm[k]).head<3>();
    double trace = 0.0;
    for (int i = 0; i < n; ++i) {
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
  m_ = Manipulability(J_WF, std::span<const int>(arm_.data(), num_arm_),
                      ctx.p[ParamId::kManipulabilityLengthScale], grad_);
  m_dot_ = grad_.dot(ctx.v);
  activation_ = TargetActivation(ctx.p);
}

void ManipulabilityTask::Compute(const TaskContext& ctx, const Eigen::Ref<const Matrix6Xd>& J_WF,
                                 bool row_in_projector) noexcept {
  const ParameterSet& p = ctx.p;
  const double weight = p[ParamId::kManipulabilityWeight];
  const double m_on = p[ParamId::kManipulabilityOnsetFactor] * p[ParamId::kManipulabilityThreshold];
  const double k_m = p[ParamId::kManipulabilityGain];
  m_ = Manipulability(J_WF, std::span<const int>(arm_.data(), num_arm_),
                      p[ParamId::kManipulabilityLengthScale], grad_);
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
