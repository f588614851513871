#pragma once
/// \file
/// The controller's tasks (control law §2, §9, §10, §11), one file pair each; this header
/// gathers them.

#include "rwbc/core/base_pose_task.hpp"
#include "rwbc/core/gravity_task.hpp"
#include "rwbc/core/joint_limit_task.hpp"
#include "rwbc/core/joint_posture_task.hpp"
#include "rwbc/core/manipulability_task.hpp"
#include "rwbc/core/spatial_impedance_task.hpp"
#include "rwbc/core/task.hpp"
