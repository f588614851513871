#pragma once
/// \file
/// Arm manipulability avoidance (control law §10).

#include <Eigen/Core>
#include <array>
#include <span>

#include "rwbc/core/common/damping.hpp"
#include "rwbc/core/common/trajectory.hpp"
#include "rwbc/core/tasks/task.hpp"

namespace rwbc::core {

/// Arm manipulability avoidance (control law §10): m = √det(J_s J_sᵀ) of the arm's TCP Jacobian
/// columns with the angular rows scaled by a length ℓ; analytic ∂m/∂q_k = m tr(∂J_s/∂q_k J_s⁺)
/// from ∂J_i/∂q_k = [z_k × J_v,i; z_k × z_i] (k ≤ i), [z_i × J_v,k; 0] (k > i); potential
/// V = (k_m/3)(1 − μ)³, μ = m/m_on < 1 ([chosen], normalised), τ = k_m (1 − μ)² ∇μ, damped
/// along j = ∇μ with the 1-D design of §1 (k = 2 k_m (1 − μ)).
///
/// Also provides j = ∇μ as a unilateral row of the continuous projector (§4) with activation
/// a = smoothstep((m_on − m)/(m_on − m₀)), rate-limited to |ȧ| ≤ 1/T
/// (manipulability.activation_time): with the row fully active, the torques passed through the
/// projector (the TCP impedances) cannot accelerate along ∇μ, only the potential above it can.
///
/// m₀ (manipulability.threshold, the 15 % quantile of §10) is where the row is fully active;
/// the potential and the row start a little above it, at m_on = onset_factor · m₀ [chosen], so
/// that an arm pulled towards a goal outside the workspace stays above m₀. A step goal about
/// 2 m away flings the arm: m fell by 0.7 m₀ in 10 ms in the far-goal tests. So [chosen]:
///   - the row's activation is evaluated at m + T_p min(0, ṁ) (manipulability.anticipation_time):
///     a fast-falling m activates the row early, a slow reach sees the band only at m_on;
///   - the activation rate limit is 0.01 s (manipulability.activation_time), shorter than the
///     0.1–0.3 s of control law §4: at 0.05 s the row was at 0.6 when m turned;
///   - while the row is active, a one-sided damper −a λ r min(0, ∇μ q̇) ∇μ (λ = 1/(∇μ M̃⁻¹ ∇μᵀ),
///     r = manipulability.brake_rate) decelerates a falling m at the rate a r. Its power is
///     −a λ r (∇μ q̇)² ≤ 0: dissipative. The row itself removes the TCP damping along ∇m, which
///     was braking; without the damper, anticipation and a faster activation went deeper.
///     The controller adds it unprojected with the row (limits_above_tcp, the default); with
///     limits_above_tcp false it passes through N with the rest of level 2, and its power then
///     has no sign.
///
/// An arm has kMinArmJoints to kMaxArmJoints joints: with fewer than six, J_s J_sᵀ is singular
/// everywhere and m is 0, so such an arm has no manipulability task (the controller's
/// Configure leaves it out).
class ManipulabilityTask : public TaskOutput {
 public:
  static constexpr int kMinArmJoints = 6;
  static constexpr int kMaxArmJoints = 10;
  ManipulabilityTask() = default;
  /// \param arm coordinates of the arm joints from shoulder to wrist, kMinArmJoints to
  ///        kMaxArmJoints of them (std::invalid_argument otherwise)
  ManipulabilityTask(int nv, std::span<const int> arm);

  /// \param J_WF TCP Jacobian of this arm, 6 × nv, world-aligned
  /// \param row_in_projector the ∇μ row goes into the continuous projector
  ///        (ControllerConfig::manipulability_constraint); the damper acts only then
  void Compute(const TaskContext& ctx, const Eigen::Ref<const Matrix6Xd>& J_WF,
               bool row_in_projector) noexcept;
  /// Sets the projector activation to its target without rate limit (on activation).
  void ResetActivation(const TaskContext& ctx, const Eigen::Ref<const Matrix6Xd>& J_WF) noexcept;

  /// m and ∂m/∂q (nv) of a Jacobian (exposed for tests). \param grad output, nv
  static double Manipulability(const Eigen::Ref<const Matrix6Xd>& J_WF, std::span<const int> arm,
                               double length_scale, Eigen::Ref<Eigen::VectorXd> grad) noexcept;

  [[nodiscard]] double manipulability() const noexcept { return m_; }
  // Energy(): w (k_m/3)(1 − μ)³ for μ < 1 of the last step, J.
  /// Rate-limited activation a ∈ [0, 1] of the projector row after the last step.
  [[nodiscard]] double activation() const noexcept { return activation_; }
  /// The projector row j = ∇μ as a column (nv, 1/rad); valid while activation() > 0.
  [[nodiscard]] const Eigen::VectorXd& row_T() const noexcept { return grad_; }
  /// M̃⁻¹ jᵀ (nv); valid while activation() > 0.
  [[nodiscard]] const Eigen::VectorXd& Minv_row_T() const noexcept { return Minv_j_; }

 private:
  double TargetActivation(const ParameterSet& p) const noexcept;

  std::array<int, kMaxArmJoints> arm_{};
  int num_arm_{0};
  Eigen::VectorXd grad_;    // ∇μ = ∇m / m_on
  Eigen::VectorXd Minv_j_;  // M̃⁻¹ ∇μ
  double m_{0.0};
  double m_dot_{0.0};  // ṁ = ∇m q̇
  double activation_{0.0};
};

}  // namespace rwbc::core
