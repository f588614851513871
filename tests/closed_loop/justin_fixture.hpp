#pragma once
// The Justin set-up shared by the closed-loop tests (rwbc::core and rwbc::plant_sim in one
// process, no DDS): the URDF, the plant's torso coupling, position-controlled neck and wheel
// modules, the controller model's options, and the arms-in-front posture of the paper figures.
#include <string>
#include <utility>
#include <vector>

#include "justin_config.hpp"
#include "justin_plant.hpp"
#include "rwbc/core/controller/controller.hpp"
#include "rwbc/core/model/model.hpp"
#include "rwbc/plant_sim/plant.hpp"

namespace rwbc_test {

inline const std::string kUrdf = std::string(RWBC_CONFIG_DIR) + "/robots/justin/justin.urdf";

/// Arms in front of the body, torso bent (the posture of the paper-figure tests).
inline const std::vector<std::pair<std::string, double>> kArmsInFront = {
    {"torso_joint_2", 0.2},     {"torso_joint_3", 0.6},     {"torso_joint_4", -0.8},
    {"right_arm_joint_1", 0.3}, {"right_arm_joint_2", 0.6}, {"right_arm_joint_3", 0.2},
    {"right_arm_joint_4", 1.3}, {"right_arm_joint_5", 0.3}, {"right_arm_joint_6", 0.4},
    {"right_arm_joint_7", 0.3}, {"left_arm_joint_1", -0.3}, {"left_arm_joint_2", 0.6},
    {"left_arm_joint_3", -0.2}, {"left_arm_joint_4", 1.3},  {"left_arm_joint_5", 0.3},
    {"left_arm_joint_6", 0.4},  {"left_arm_joint_7", 0.3}};

/// Appends Justin's steered wheel modules (model.yaml's base_wheels) to `config`.
inline void AddJustinWheels(rwbc::plant_sim::PlantConfig& config) {
  for (const auto& m : JustinPlantModel().wheel_modules) config.wheel_modules.push_back(m);
}

/// The whole Justin on the plant (model.yaml: torso coupling q4 = −q2 − q3, the neck
/// position-controlled, the wheel modules, the base joints) with the given initial joint
/// positions (rad; the rest start at 0).
inline rwbc::plant_sim::PlantConfig JustinPlant(
    const std::vector<std::pair<std::string, double>>& initial) {
  rwbc::plant_sim::PlantConfig config = JustinPlantModel();
  for (const auto& [name, value] : initial) config.initial_positions.push_back({name, value});
  return config;
}

/// The controller model's options (model.yaml: the torso coupling, the wheel-module joints
/// locked).
inline rwbc::core::ModelOptions JustinModel() {
  return rwbc::config::LoadModelOptions(kJustinModelYaml, true);
}

/// Copies the plant's sensors into `state`: time, q and q̇ (model coordinate k is plant joint
/// index[k]) and, with `legs`, the measured leg lengths.
inline void ReadState(const rwbc::plant_sim::Plant& plant, const std::vector<int>& index,
                      rwbc::core::RobotState& state, bool legs) {
  const auto& s = plant.sensors();
  state.time = s.time_s;
  for (std::size_t k = 0; k < index.size(); ++k) {
    const auto i = static_cast<std::size_t>(index[k]);
    state.q(static_cast<Eigen::Index>(k)) = s.q[i];
    state.v(static_cast<Eigen::Index>(k)) = s.qd[i];
  }
  if (legs) state.leg_length = s.leg_length;
}

/// Writes a controller command into the plant's input: torques (model coordinate k on plant
/// joint index[k]), position commands, the base velocity and, with `legs`, the leg velocities.
inline void WriteCommand(const rwbc::core::Command& command, const std::vector<int>& index,
                         rwbc::plant_sim::ActuatorInput& input, bool legs) {
  for (std::size_t k = 0; k < index.size(); ++k) {
    input.tau[static_cast<std::size_t>(index[k])] = command.tau(static_cast<Eigen::Index>(k));
  }
  input.position = command.position;
  input.base_velocity = command.base_velocity_P;
  if (legs) input.leg_velocity = command.leg_velocity;
}

}  // namespace rwbc_test
