#pragma once
/// \file
/// The joint posture spring (control law §11).

#include <Eigen/Core>

#include "rwbc/core/common/damping.hpp"
#include "rwbc/core/tasks/task.hpp"

namespace rwbc::core {

/// Joint posture spring τ_i = −a_i k_i (q_i − q_d,i) − D_i q̇_i with D_i = 2ζ√(a_i k_i M̃_ii)
/// ([chosen]: the diagonal of M̃ as effective inertia), on a mask of joints, each with its
/// activation a_i ∈ [0, 1] (control law §11; the finger joints always at 1).
class JointPostureTask : public TaskOutput {
 public:
  JointPostureTask() = default;
  /// \param mask nv, 1 where the posture acts
  /// \param hand_mask nv, 1 for finger joints (their own stiffness)
  JointPostureTask(const Eigen::VectorXd& mask, const Eigen::VectorXd& hand_mask)
      : TaskOutput(Eigen::VectorXd::Zero(mask.size())),
        mask_(mask),
        hand_mask_(hand_mask),
        tau_joint_(Eigen::VectorXd::Zero(mask.size())),
        activation_(Eigen::VectorXd::Ones(mask.size())) {}
  /// \param activation nv, a_i (kept for ComputeJointDamping)
  void Compute(const TaskContext& ctx, const Eigen::Ref<const Eigen::VectorXd>& q_desired,
               const Eigen::Ref<const Eigen::VectorXd>& activation) noexcept;
  /// The joint damping −γ w D q̇ (γ = posture.joint_damping_fraction, D the posture damping) on
  /// ctx.v, into joint_damping(): dissipative for any q̇, applied unprojected (control law §11).
  void ComputeJointDamping(const TaskContext& ctx) noexcept;
  [[nodiscard]] const Eigen::VectorXd& joint_damping() const noexcept { return tau_joint_; }
  // Energy(): w Σ ½ k_i (q_i − q_d,i)² of the last step, J.

 private:
  Eigen::VectorXd mask_;
  Eigen::VectorXd hand_mask_;
  Eigen::VectorXd tau_joint_;
  Eigen::VectorXd activation_;
};

}  // namespace rwbc::core
