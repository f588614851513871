#include "rwbc/core/tasks/joint_limit_task.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

namespace rwbc::core {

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

}  // namespace rwbc::core
