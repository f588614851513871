#pragma once
/// \file
/// The base pose impedance (control law §11).

#include <Eigen/Core>
#include <array>

#include "rwbc/core/common/damping.hpp"
#include "rwbc/core/tasks/task.hpp"

namespace rwbc::core {

/// Base pose impedance on the virtual base joints (x, y, θ in world; control law §11):
/// f = −k_t (p_xy − p_d), m = k_θ sin(wrap(θ_d − θ)) (the planar quaternion spring),
/// damping 2ζ√(k m_b) per axis (Λ = M_b on the base block of M̃).
class BasePoseTask : public TaskOutput {
 public:
  BasePoseTask() = default;
  BasePoseTask(int nv, std::array<int, 3> base)
      : TaskOutput(Eigen::VectorXd::Zero(nv)), base_(base) {}
  /// \param desired (x, y, θ) desired base pose in world, m and rad
  /// \param desired_rate its rate (the damping acts on the velocity relative to it)
  void Compute(const TaskContext& ctx, const Eigen::Vector3d& desired,
               const Eigen::Vector3d& desired_rate = Eigen::Vector3d::Zero()) noexcept;
  // Energy(): w (½ k_t ‖Δp_xy‖² + k_θ (1 − cos Δθ)) of the last step, J.

 private:
  std::array<int, 3> base_{-1, -1, -1};
};

}  // namespace rwbc::core
