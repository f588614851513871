#pragma once
/// \file
/// Tasks that plug into level 2 without code in the controller: each is one file pair, one row
/// of the task table (with its factory) and its parameters. The controller builds every such
/// task at Configure, latches it at Activate, computes it in the level-2 stage (its torque in
/// the null space of the TCP impedances, its damping on the null-space velocity like the
/// posture tasks), and counts its spring in the potential energy and the passivity observer.
/// The paper's tasks keep their own stage code where the hierarchy treats them specially (the
/// torso's and the posture's base drive, the end stops' continuous projector).

#include <Eigen/Core>
#include <array>
#include <memory>
#include <utility>

#include "rwbc/core/model/model.hpp"
#include "rwbc/core/tasks/task.hpp"

namespace rwbc::core {

/// What a plug-in task may know of the robot when it is built.
struct NullSpaceTaskSetup {
  const Model& model;
  std::array<int, 3> base{-1, -1, -1};  ///< virtual base coordinates (x, y, θ), -1: no base
  const Eigen::VectorXd& torque_mask;   ///< 1 for torque-controlled coordinates
};

/// A level-2 task. Compute and Activate run in the control cycle: allocation-free, noexcept.
class NullSpaceTask : public TaskOutput {
 public:
  explicit NullSpaceTask(int nv) : TaskOutput(Eigen::VectorXd::Zero(nv)) {}
  virtual ~NullSpaceTask() = default;
  NullSpaceTask& operator=(const NullSpaceTask&) = delete;
  NullSpaceTask& operator=(NullSpaceTask&&) = delete;

  /// A copy of the task with its state (a Controller is copyable).
  [[nodiscard]] virtual std::unique_ptr<NullSpaceTask> Clone() const = 0;

  /// Latches the task's reference to the measured state (kinematics of ctx current).
  virtual void Activate(const TaskContext& ctx) noexcept = 0;
  /// Fills torque(), report(), Energy() and SpringPower() for ctx (damping on ctx.v, the spring's
  /// power on ctx.measured_v()).
  virtual void Compute(const TaskContext& ctx) noexcept = 0;

  // Energy(): The spring's potential energy at the last Compute, J.

 protected:
  NullSpaceTask(const NullSpaceTask&) = default;
  NullSpaceTask(NullSpaceTask&&) = default;
};

/// Builds a plug-in task (at Configure: may allocate and throw std::invalid_argument).
using NullSpaceTaskFactory = std::unique_ptr<NullSpaceTask> (*)(const NullSpaceTaskSetup& setup);

}  // namespace rwbc::core
