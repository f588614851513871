#pragma once
/// \file
/// The one list of the controller's tasks: id, name, where its torque enters the control law, the
/// weight parameter ENABLE_TASK / DISABLE_TASK ramp and the spring stiffnesses gravity
/// compensation switches off. The diagnostics, the service's task commands, its
/// gravity-compensation mode and the priority levels all read this table.

#include <array>
#include <optional>
#include <string_view>

#include "rwbc/core/common/params.hpp"
#include "rwbc/core/tasks/null_space_task.hpp"

namespace rwbc::core {

/// Tasks reported in the diagnostics, in this order.
enum class TaskId : int {
  kGravity,
  kCartesianRight,
  kCartesianLeft,
  kTorso,
  kBasePose,
  kPosture,
  kJointLimits,
  kManipulabilityRight,
  kManipulabilityLeft,
  kNullspaceDamping,
  kIcr,            ///< ICR singularity avoidance on the base admittance (§7)
  kLegs,           ///< leg repulsion (§7)
  kSelfCollision,  ///< self-collision avoidance (§5)
  kObstacles,      ///< external collision avoidance (§6)
  kCom,            ///< centre-of-mass impedance (com_task.hpp), a plug-in level-2 task
  kCount
};
inline constexpr int kNumTasks = static_cast<int>(TaskId::kCount);

/// Where a task's torque enters the control law.
enum class TaskPlacement {
  kSuperposed,  ///< added unprojected (gravity, collision avoidance, base and leg admittances)
  kTcp,         ///< the Cartesian impedances, level 1
  kConstraint,  ///< end stops and manipulability: above level 1 or inside level 2, by config
  kNullSpace,   ///< level 2, in the null space of level 1
};

/// One row of the task table.
struct TaskInfo {
  TaskId id{};
  std::string_view name;  ///< stable lower-case name (diagnostics, task commands)
  TaskPlacement placement{};
  /// Weight parameter ramped by ENABLE_TASK / DISABLE_TASK; nullopt: the task cannot be switched.
  /// Tasks may share one (both arms' manipulability).
  std::optional<ParamId> weight;
  /// Stiffnesses set to 0 in gravity-compensation mode (the task's springs), unused slots nullopt.
  std::array<std::optional<ParamId>, 2> springs{};
  /// The saturation of the task's spring, N: the safety barriers must outplay the sum of these
  /// (core::Validate); nullopt for a task without a saturated spring.
  std::optional<ParamId> max_force;
  /// A plug-in level-2 task (null_space_task.hpp): its factory; nullptr for the tasks the
  /// controller's stages compute themselves.
  NullSpaceTaskFactory make{nullptr};
};

/// All tasks, indexed by TaskId.
[[nodiscard]] const std::array<TaskInfo, kNumTasks>& TaskTable() noexcept;
/// The row of one task.
[[nodiscard]] const TaskInfo& Info(TaskId id) noexcept;
/// Stable lower-case name of a task.
[[nodiscard]] const char* TaskName(TaskId id) noexcept;
/// The task of that name, or nullopt.
[[nodiscard]] std::optional<TaskId> FindTask(std::string_view name) noexcept;

/// The safety tasks must be able to outplay every goal (Sec. IV of the paper: the Cartesian
/// impedance "is designed to be outplayed by the safety tasks if necessary"). Every spring a goal
/// drives is saturated (cartesian.*.max_force, torso.max_force, base_pose.max_force), and the
/// barriers self_collision.barrier_force and obstacles.barrier_force must each be at least
/// kSafetyForceMargin times the sum of those saturations: all goals pushing one pair of hulls
/// together at once meet the barrier F_b (1 - d/d_b)^2 at d >= (1 - 1/sqrt(2)) d_b = 0.29 d_b,
/// not inside each other.
inline constexpr double kSafetyForceMargin = 2.0;

/// Checks every value (CheckRanges), then the safety margin above over the table's springs.
/// \return the first error, or nullopt.
[[nodiscard]] std::optional<ParamError> Validate(const ParameterSet& set);

}  // namespace rwbc::core
