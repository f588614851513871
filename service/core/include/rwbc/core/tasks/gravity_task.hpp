#pragma once
/// \file
/// Gravity compensation (control law §2).

#include <Eigen/Core>

#include "rwbc/core/tasks/task.hpp"

namespace rwbc::core {

/// Gravity compensation τ = g(q) on the torque-controlled joints.
class GravityTask : public TaskOutput {
 public:
  GravityTask() = default;
  /// \param torque_mask nv, 1 for torque-controlled coordinates, 0 otherwise
  explicit GravityTask(const Eigen::VectorXd& torque_mask)
      : TaskOutput(torque_mask), mask_(torque_mask) {}
  void Compute(const TaskContext& ctx) noexcept;

 private:
  Eigen::VectorXd mask_;
};

}  // namespace rwbc::core
