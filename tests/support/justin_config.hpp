#pragma once
// Justin's controller structure as rwbc-service reads it: config/robots/justin/model.yaml through
// rwbc::config (the TCP and torso frames, the position-controlled joints, the wheel modules with
// the URDF's leg strokes). Tests take the robot's facts from its configuration, never from a copy.
#include <string>
#include <vector>

#include "rwbc/config/robot_config.hpp"
#include "rwbc/core/controller/controller.hpp"
#include "rwbc/core/model/model.hpp"

namespace rwbc_test {

inline const std::string kJustinModelYaml =
    std::string(RWBC_CONFIG_DIR) + "/robots/justin/model.yaml";
inline const std::string kJustinUrdf = std::string(RWBC_CONFIG_DIR) + "/robots/justin/justin.urdf";

/// The structure of the controller for `model` (a Justin model whose wheel joints are locked).
inline rwbc::core::ControllerConfig JustinControllerStructure(const rwbc::core::Model& model) {
  return rwbc::config::ControllerStructure(
      rwbc::config::LoadRobotDescriptionConfig(kJustinModelYaml), model, kJustinModelYaml);
}

/// Justin's model as the controller sees it (model.yaml's couplings and locked joints).
inline const rwbc::core::Model& JustinControllerModel() {
  static const rwbc::core::Model model = rwbc::core::Model::FromUrdfFile(
      kJustinUrdf, rwbc::config::LoadModelOptions(kJustinModelYaml, true));
  return model;
}

/// Justin's controller structure (hierarchy options at their defaults, no collision model).
inline rwbc::core::ControllerConfig JustinController() {
  return JustinControllerStructure(JustinControllerModel());
}

/// Justin's wheel modules in the plant's order.
inline std::vector<rwbc::core::WheelConfig> JustinWheels() { return JustinController().wheels; }

}  // namespace rwbc_test
