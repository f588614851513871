#include "rwbc/core/tasks/joint_posture_task.hpp"

#include <cmath>

namespace rwbc::core {

namespace {
// Posture damping of one joint, 2ζ√(k M̃_ii) (control law §11) [chosen].
double PostureDamping(double k, double zeta, double m_ii) {
  return 2.0 * zeta * std::sqrt(k * std::max(0.0, m_ii));
}
}  // namespace

void JointPostureTask::Compute(const TaskContext& ctx,
                               const Eigen::Ref<const Eigen::VectorXd>& q_desired,
                               const Eigen::Ref<const Eigen::VectorXd>& activation) noexcept {
  // Control law §11: joint posture spring; damping 2ζ√(k M̃_ii) [chosen].
  const ParameterSet& p = ctx.p;
  const double weight = p[ParamId::kPostureWeight];
  const double k_arm = p[ParamId::kPostureStiffness];
  const double k_hand = p[ParamId::kPostureHandStiffness];
  const double zeta = p[ParamId::kPostureDampingRatio];
  double energy = 0.0;
  double power = 0.0;
  const auto v = ctx.measured_v();
  activation_ = activation;
  for (Eigen::Index i = 0; i < tau_.size(); ++i) {
    if (hand_mask_(i) != 0.0) activation_(i) = 1.0;
    if (mask_(i) == 0.0 || activation_(i) <= 0.0) {
      tau_(i) = 0.0;
      continue;
    }
    const double k = activation_(i) * (hand_mask_(i) != 0.0 ? k_hand : k_arm);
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
    if (mask_(i) == 0.0 || gain == 0.0 || activation_(i) <= 0.0) {
      tau_joint_(i) = 0.0;
      continue;
    }
    const double k = activation_(i) * (hand_mask_(i) != 0.0 ? p[ParamId::kPostureHandStiffness]
                                                            : p[ParamId::kPostureStiffness]);
    tau_joint_(i) = -gain * PostureDamping(k, zeta, ctx.Mt(i, i)) * ctx.v(i);
  }
}

}  // namespace rwbc::core
