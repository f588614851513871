#include "rwbc/core/task_table.hpp"

namespace rwbc::core {

namespace {

using P = ParamId;
using T = TaskPlacement;

constexpr std::array<TaskInfo, kNumTasks> kTable{{
    {TaskId::kGravity, "gravity", T::kSuperposed, std::nullopt, {}},
    {TaskId::kCartesianRight,
     "cartesian.right",
     T::kTcp,
     P::kCartesianRightWeight,
     {P::kCartesianRightStiffnessTranslational, P::kCartesianRightStiffnessRotational}},
    {TaskId::kCartesianLeft,
     "cartesian.left",
     T::kTcp,
     P::kCartesianLeftWeight,
     {P::kCartesianLeftStiffnessTranslational, P::kCartesianLeftStiffnessRotational}},
    {TaskId::kTorso,
     "torso",
     T::kNullSpace,
     P::kTorsoWeight,
     {P::kTorsoStiffnessTranslational, P::kTorsoStiffnessRotational}},
    {TaskId::kBasePose,
     "base_pose",
     T::kNullSpace,
     P::kBasePoseWeight,
     {P::kBasePoseStiffnessTranslational, P::kBasePoseStiffnessRotational}},
    {TaskId::kPosture,
     "posture",
     T::kNullSpace,
     P::kPostureWeight,
     {P::kPostureStiffness, P::kPostureHandStiffness}},
    {TaskId::kJointLimits, "joint_limits", T::kConstraint, P::kJointLimitsWeight, {}},
    {TaskId::kManipulabilityRight,
     "manipulability.right",
     T::kConstraint,
     P::kManipulabilityWeight,
     {}},
    {TaskId::kManipulabilityLeft,
     "manipulability.left",
     T::kConstraint,
     P::kManipulabilityWeight,
     {}},
    {TaskId::kNullspaceDamping, "nullspace_damping", T::kNullSpace, std::nullopt, {}},
    {TaskId::kIcr, "icr", T::kSuperposed, P::kIcrWeight, {}},
    {TaskId::kLegs, "legs", T::kSuperposed, P::kLegsWeight, {}},
    {TaskId::kSelfCollision, "self_collision", T::kSuperposed, P::kSelfCollisionWeight, {}},
    {TaskId::kObstacles, "obstacles", T::kSuperposed, P::kObstaclesWeight, {}},
}};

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

}  // namespace rwbc::core
