#pragma once
// Validation of an actuator command before a backend applies it (engine-independent).
#include <Eigen/Core>
#include <string>
#include <vector>

#include "rwbc/plant_sim/plant.hpp"

namespace rwbc::plant_sim::detail {

// Names the first problem of \p in: a vector of the wrong size (tau: one per joint in
// \p joint_names, position: \p n_position, leg_velocity: \p n_legs), then the first non-finite
// number in the order tau, position, leg_velocity, base_velocity. Empty if the command is fine.
// A braking command is checked like any other.
std::string CheckCommand(const ActuatorInput& in, const std::vector<std::string>& joint_names,
                         Eigen::Index n_position, Eigen::Index n_legs);

}  // namespace rwbc::plant_sim::detail
