#pragma once
/// \file
/// The spatial impedance of a frame on SE(3): both TCPs and the torso (control law §2, §11).

#include <Eigen/Core>

#include "rwbc/core/common/damping.hpp"
#include "rwbc/core/common/trajectory.hpp"
#include "rwbc/core/tasks/task.hpp"

namespace rwbc::core {

/// Parameter ids of one spatial impedance.
struct SpatialGainIds {
  ParamId stiffness_translational{};
  ParamId stiffness_rotational{};
  ParamId damping_ratio{};
  ParamId weight{};
  ParamId max_force{};
  bool has_max_force{false};
};

/// Spatial impedance of a frame on SE(3) (control law §2): translational spring with stiffness
/// fixed in the desired frame, f = −R_d K_t R_dᵀ (p − p_d) (isotropic gains here, so no extra
/// moment); rotational quaternion spring with R_e = Rᵀ R_d = (η, ε),
/// m_E = 2 (η I − [ε]×)ᵀ K_o ε in the TCP frame, m = R m_E in world; damping
/// −Jᵀ D (J q̇ − ẋ_d) with D from §1 on Λ = (J M̃⁻¹ Jᵀ + ε² I)⁻¹ and
/// K = blkdiag(R_d K_t R_dᵀ, R K_o Rᵀ). Used for both TCPs (level 1) and the torso frame (§11).
class SpatialImpedanceTask : public TaskOutput {
 public:
  SpatialImpedanceTask() = default;
  SpatialImpedanceTask(int nv, int frame, SpatialGainIds ids)
      : TaskOutput(Eigen::VectorXd::Zero(nv)), frame_(frame), ids_(ids) {}

  /// \param J_WF frame Jacobian, 6 × nv, world-aligned at the frame origin
  /// \param Lambda_inv J M̃⁻¹ Jᵀ, 6 × 6
  /// \param desired desired frame and twist (world)
  void Compute(const TaskContext& ctx, const Eigen::Ref<const Matrix6Xd>& J_WF,
               const Matrix6d& Lambda_inv, const PoseSample& desired) noexcept;

  [[nodiscard]] int frame() const noexcept { return frame_; }
  /// Spring wrench [f; m] in world of the last step (before damping), N and Nm.
  [[nodiscard]] const Vector6d& spring_wrench_W() const noexcept { return wrench_; }
  /// ‖p − p_d‖ of the last step, m.
  [[nodiscard]] double position_error() const noexcept { return position_error_; }
  /// Rotation angle of Rᵀ R_d of the last step, rad.
  [[nodiscard]] double rotation_error() const noexcept { return rotation_error_; }
  // Energy(): Spring potential of the last step, J: w (V_t + 2 k_r ‖ε‖²), V_t = ½ k_t ‖Δp‖²,
  // continued linearly beyond the force saturation (so that −∂V/∂p is the saturated force).

 private:
  int frame_{-1};
  SpatialGainIds ids_{};
  Vector6d wrench_{Vector6d::Zero()};
  DampingDesign6 damping_;
  double position_error_{0.0};
  double rotation_error_{0.0};
};

/// Rotational quaternion spring moment in the frame F (control law §2):
/// m_E = 2 (η I − [ε]×)ᵀ K_o ε with (η, ε) the unit quaternion of R_e = R_WFᵀ R_WD.
[[nodiscard]] Eigen::Vector3d QuaternionSpringMoment(const Eigen::Matrix3d& R_WF,
                                                     const Eigen::Matrix3d& R_WD,
                                                     const Eigen::Matrix3d& K_o) noexcept;

}  // namespace rwbc::core
