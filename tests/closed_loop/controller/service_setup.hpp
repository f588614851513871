#pragma once
// Justin as rwbc-service and rwbc-plant run it out of the box, for the closed-loop tests that
// must match the shipped set-up (link rwbc::config): plant.yaml's start pose and decoupled
// fingers, collision.yaml's hulls, the controller's default parameters.
#include <string>
#include <utility>
#include <vector>

#include "../justin_fixture.hpp"
#include "rwbc/config/robot_config.hpp"
#include "rwbc/core/controller/controller.hpp"
#include "rwbc/core/model/model.hpp"
#include "rwbc/plant_sim/plant_sim.hpp"

namespace rwbc_test {

/// plant.yaml's initial_positions (torso_joint_4 = -q2 - q3).
inline const std::vector<std::pair<std::string, double>> kServiceStart = {
    {"torso_joint_1", 0.2},     {"torso_joint_2", 0.3},     {"torso_joint_3", 0.6},
    {"torso_joint_4", -0.9},    {"right_arm_joint_1", 0.3}, {"right_arm_joint_2", 0.5},
    {"right_arm_joint_4", 1.0}, {"right_arm_joint_6", 0.4}, {"left_arm_joint_1", -0.3},
    {"left_arm_joint_2", 0.5},  {"left_arm_joint_4", 1.0},  {"left_arm_joint_6", -0.4},
    {"neck_joint_2", 0.2}};

/// The plant as plant.yaml configures it: the service's start pose, each finger on a kinematic
/// copy of its hand.
inline rwbc::plant_sim::PlantConfig ServicePlant() {
  rwbc::plant_sim::PlantConfig config = JustinPlant(kServiceStart);
  for (const char* side : {"right", "left"}) {
    for (int f = 1; f <= 4; ++f) {
      config.decoupled_joints.push_back(std::string(side) + "_hand_finger_" + std::to_string(f) +
                                        "_joint_1");
    }
  }
  return config;
}

/// The controller as the service configures it by default: collision.yaml's hulls.
inline rwbc::core::ControllerConfig ServiceController(const rwbc::core::Model& model) {
  rwbc::core::ControllerConfig config = rwbc_test::JustinController();
  config.collision = rwbc::config::LoadCollisionModel(
      std::string(RWBC_CONFIG_DIR) + "/robots/justin/collision.yaml", model);
  return config;
}

}  // namespace rwbc_test
