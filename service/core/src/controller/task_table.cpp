#include "rwbc/core/controller/task_table.hpp"

#include "rwbc/core/tasks/com_task.hpp"

namespace rwbc::core {

namespace {

using P = ParamId;
using T = TaskPlacement;

// Designated initializers: a row names what its task has, every other member keeps its default
// (GCC 12 warns about the omitted ones even so).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
constexpr std::array<TaskInfo, kNumTasks> kTable{{
    {.id = TaskId::kGravity, .name = "gravity", .placement = T::kSuperposed},
    {.id = TaskId::kCartesianRight,
     .name = "cartesian.right",
     .placement = T::kTcp,
     .weight = P::kCartesianRightWeight,
     .springs = {P::kCartesianRightStiffnessTranslational, P::kCartesianRightStiffnessRotational},
     .max_force = P::kCartesianRightMaxForce},
    {.id = TaskId::kCartesianLeft,
     .name = "cartesian.left",
     .placement = T::kTcp,
     .weight = P::kCartesianLeftWeight,
     .springs = {P::kCartesianLeftStiffnessTranslational, P::kCartesianLeftStiffnessRotational},
     .max_force = P::kCartesianLeftMaxForce},
    {.id = TaskId::kTorso,
     .name = "torso",
     .placement = T::kNullSpace,
     .weight = P::kTorsoWeight,
     .springs = {P::kTorsoStiffnessTranslational, P::kTorsoStiffnessRotational},
     .max_force = P::kTorsoMaxForce},
    {.id = TaskId::kBasePose,
     .name = "base_pose",
     .placement = T::kNullSpace,
     .weight = P::kBasePoseWeight,
     .springs = {P::kBasePoseStiffnessTranslational, P::kBasePoseStiffnessRotational},
     .max_force = P::kBasePoseMaxForce},
    {.id = TaskId::kPosture,
     .name = "posture",
     .placement = T::kNullSpace,
     .weight = P::kPostureWeight,
     .springs = {P::kPostureStiffness, P::kPostureHandStiffness}},
    {.id = TaskId::kJointLimits,
     .name = "joint_limits",
     .placement = T::kConstraint,
     .weight = P::kJointLimitsWeight},
    {.id = TaskId::kManipulabilityRight,
     .name = "manipulability.right",
     .placement = T::kConstraint,
     .weight = P::kManipulabilityWeight},
    {.id = TaskId::kManipulabilityLeft,
     .name = "manipulability.left",
     .placement = T::kConstraint,
     .weight = P::kManipulabilityWeight},
    {.id = TaskId::kNullspaceDamping, .name = "nullspace_damping", .placement = T::kNullSpace},
    {.id = TaskId::kIcr, .name = "icr", .placement = T::kNullSpace, .weight = P::kIcrWeight},
    {.id = TaskId::kLegs, .name = "legs", .placement = T::kSuperposed, .weight = P::kLegsWeight},
    {.id = TaskId::kSelfCollision,
     .name = "self_collision",
     .placement = T::kSuperposed,
     .weight = P::kSelfCollisionWeight},
    {.id = TaskId::kObstacles,
     .name = "obstacles",
     .placement = T::kSuperposed,
     .weight = P::kObstaclesWeight},
    {.id = TaskId::kCom,
     .name = "com",
     .placement = T::kNullSpace,
     .weight = P::kComWeight,
     .springs = {P::kComStiffness},
     .max_force = P::kComMaxForce,
     .make = ComTask::Make},
}};
#pragma GCC diagnostic pop

constexpr bool IndexedById() {
  for (int i = 0; i < kNumTasks; ++i) {
    if (static_cast<int>(kTable[static_cast<std::size_t>(i)].id) != i) return false;
  }
  return true;
}
static_assert(IndexedById(), "task table rows must be in TaskId order");

}  // namespace

const std::array<TaskInfo, kNumTasks>& TaskTable() noexcept { return kTable; }

const TaskInfo& Info(TaskId id) noexcept { return kTable[static_cast<std::size_t>(id)]; }

const char* TaskName(TaskId id) noexcept {
  if (static_cast<int>(id) < 0 || id >= TaskId::kCount) return "unknown";
  return Info(id).name.data();  // the names are literals, NUL-terminated
}

std::optional<TaskId> FindTask(std::string_view name) noexcept {
  for (const TaskInfo& t : kTable) {
    if (t.name == name) return t.id;
  }
  return std::nullopt;
}

std::optional<ParamError> Validate(const ParameterSet& set) {
  if (auto error = CheckRanges(set)) return error;
  // Every saturated spring of the task table, at its weight: the force all of them together can
  // press one hull pair with (Σ w F_max), which each barrier must outplay.
  double springs = 0.0;
  std::ostringstream terms;
  const char* separator = "";
  for (const TaskInfo& task : TaskTable()) {
    if (!task.max_force) continue;
    const double w = task.weight ? set[*task.weight] : 1.0;
    if (w == 0.0) continue;
    springs += w * set[*task.max_force];
    terms << separator;
    separator = " + ";
    if (w != 1.0) terms << w << " x ";
    terms << Info(*task.max_force).name;
  }
  for (const ParamId safety :
       {ParamId::kSelfCollisionBarrierForce, ParamId::kObstaclesBarrierForce}) {
    if (set[safety] >= kSafetyForceMargin * springs) continue;
    std::ostringstream reason;
    reason << "value " << set[safety] << " N is below " << kSafetyForceMargin << " x ("
           << terms.str() << ") = " << kSafetyForceMargin * springs
           << " N: the barrier must outplay every saturated spring";
    return ParamError{std::string(Info(safety).name), reason.str()};
  }
  return std::nullopt;
}

}  // namespace rwbc::core
