#pragma once
/// \file
/// Centre-of-mass impedance, a plug-in level-2 task (null_space_task.hpp; off by default).
///
/// Keeps the horizontal centre of mass, seen from the base, where it was at ACTIVATE: a robot
/// leaning out to reach is pulled back over its wheels. With c_W = Σ m_b c_b / M over the
/// bodies the base carries (the virtual base links' masses stay out) and the base at (x, y, θ),
/// c_B = R(θ)ᵀ (c_W − p_base) in the plane, moved by the torque-controlled
/// upper-body joints only (the base columns are left out: the base pose task places the base,
/// and a world CoM spring would anchor it). Spring and damper in the base frame,
///   F = sat_{F_max}(−k (c_B − c_B,d)) − D J q̇,  D = 2 ζ √k Λ^{1/2},  Λ = (J M̃⁻¹ Jᵀ)⁻¹
/// (the isotropic case of control law §1), τ = w Jᵀ F.
/// Parameters: com.stiffness, com.damping_ratio, com.max_force, com.weight.

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "rwbc/core/tasks/null_space_task.hpp"

namespace rwbc::core {

class ComTask final : public NullSpaceTask {
 public:
  explicit ComTask(const NullSpaceTaskSetup& setup);
  /// The task table's factory.
  static std::unique_ptr<NullSpaceTask> Make(const NullSpaceTaskSetup& setup);

  [[nodiscard]] std::unique_ptr<NullSpaceTask> Clone() const override {
    return std::make_unique<ComTask>(*this);
  }
  void Activate(const TaskContext& ctx) noexcept override;
  void Compute(const TaskContext& ctx) noexcept override;

  /// c_B (m) at the last Compute or Activate, and its reference.
  [[nodiscard]] const Eigen::Vector2d& position() const noexcept { return c_B_; }
  [[nodiscard]] const Eigen::Vector2d& reference() const noexcept { return c_ref_; }
  /// ∂c_B/∂q, nv × 2, at the last Compute or Activate.
  [[nodiscard]] const Eigen::Matrix<double, Eigen::Dynamic, 2>& jacobian_transpose()
      const noexcept {
    return JT_;
  }

 private:
  /// c_B_ and JT_ from the kinematics of ctx.
  void Kinematics(const TaskContext& ctx) noexcept;

  std::array<int, 3> base_{-1, -1, -1};
  std::vector<int> bodies_;  ///< the bodies the base carries (all without a base)
  double mass_{0.0};         ///< their mass, kg
  Eigen::VectorXd mask_;     ///< torque-controlled, non-base coordinates
  Eigen::Matrix<double, Eigen::Dynamic, 2> JT_;
  Eigen::Matrix<double, Eigen::Dynamic, 2> Minv_JT_;
  Eigen::Vector2d c_B_{Eigen::Vector2d::Zero()};
  Eigen::Vector2d c_ref_{Eigen::Vector2d::Zero()};
};

}  // namespace rwbc::core
