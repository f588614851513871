#pragma once
/// \file
/// The controller's tasks (control law §2, §9, §10, §11), one file pair each; this header
/// gathers them.

#include "rwbc/core/tasks/base_pose_task.hpp"
#include "rwbc/core/tasks/gravity_task.hpp"
#include "rwbc/core/tasks/joint_limit_task.hpp"
#include "rwbc/core/tasks/joint_posture_task.hpp"
#include "rwbc/core/tasks/manipulability_task.hpp"
#include "rwbc/core/tasks/spatial_impedance_task.hpp"
#include "rwbc/core/tasks/task.hpp"
