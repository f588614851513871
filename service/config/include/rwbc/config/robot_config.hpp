#pragma once
/// \file
/// Loaders for a robot's YAML configuration: `model.yaml` (couplings, locked and
/// position-controlled joints, TCP and torso frames, wheel modules) and `collision.yaml` (the
/// sphere-swept convex hulls of control law §5). Read once at start; every error names the file,
/// the key path, the value and what was expected, e.g.
/// `collision.yaml: hulls[3].radius = -0.1: expected a number >= 0`.

#include <Eigen/Core>
#include <array>
#include <stdexcept>
#include <string>
#include <vector>

#include "rwbc/config/config_error.hpp"
#include "rwbc/core/collision/collision_model.hpp"
#include "rwbc/core/controller/controller.hpp"
#include "rwbc/core/model/model.hpp"

namespace rwbc::config {

/// A named TCP (Cartesian impedance end point) and the model frame it is.
struct TcpFrameConfig {
  std::string name;   ///< e.g. "right"
  std::string frame;  ///< URDF link name
};

/// One steered-wheel module of the mobile base.
struct WheelModuleConfig {
  std::string name;         ///< e.g. "fl"
  std::string leg_joint;    ///< prismatic, moves the wheel radially (+ = outward)
  std::string steer_joint;  ///< continuous, about the vertical
  std::string wheel_joint;  ///< continuous, the drive
  Eigen::Vector2d nominal_xy_B{
      Eigen::Vector2d::Zero()};  ///< contact point in the platform's frame at q = 0, m
  double wheel_radius{0.0};      ///< m, > 0
};

/// The joints of one arm, shoulder to wrist (its manipulability task), named like its TCP.
struct ArmJointsConfig {
  std::string name;                 ///< "right" or "left"
  std::vector<std::string> joints;  ///< 7, URDF joint names
};

/// The parts of model.yaml that are not model options.
struct RobotDescriptionConfig {
  std::vector<std::string> position_controlled_joints;  ///< joints commanded by position (neck)
  std::vector<TcpFrameConfig> tcp_frames;               ///< in file order
  std::string torso_frame;                              ///< frame of the torso posture task
  std::vector<WheelModuleConfig> base_wheels;           ///< in file order
  /// Virtual planar base joints x, y, θ; all "" = a fixed base.
  std::array<std::string, 3> base_joints{};
  std::vector<ArmJointsConfig> arm_joints;       ///< in file order
  std::vector<std::string> hand_joint_prefixes;  ///< finger joints (their own posture stiffness)
  std::vector<core::LinearLimitConfig> linear_limits;  ///< row limits beyond the URDF's
};

/// Everything model.yaml says, as parsed (both processes read it through this one parser).
struct ModelYaml {
  std::vector<core::JointCoupling> couplings;
  std::vector<core::LockedJoint> locked;  ///< controller_locked_joints
  RobotDescriptionConfig description;
};

/// Parses model.yaml text; `source` names it in messages. Throws ConfigError.
ModelYaml ParseModelYaml(const std::string& text, const std::string& source);

/// The files of a robot package: a folder with service.yaml (which names the URDF, model.yaml,
/// collision.yaml and controller.yaml) and plant.yaml. rwbc-service and rwbc-plant take it as
/// --robot DIR.
struct RobotPackage {
  std::string service_yaml;
  std::string plant_yaml;
  std::string urdf;   ///< as service.yaml names it (relative to the folder, ${VAR} expanded)
  std::string model;  ///< model.yaml, likewise
};
/// \throws ConfigError naming the file and key for a missing folder, file or key.
RobotPackage FindRobotPackage(const std::string& dir);

/// Reads the model options from model.yaml: the couplings and, if `for_controller`, the
/// controller's locked joints (the plant simulates them). Gravity and mimic mode keep their
/// defaults. Throws ConfigError.
core::ModelOptions LoadModelOptions(const std::string& model_yaml_path, bool for_controller);

/// Reads the rest of model.yaml. Throws ConfigError.
RobotDescriptionConfig LoadRobotDescriptionConfig(const std::string& model_yaml_path);

/// Checks that the description's frames and position-controlled joints exist in `model`
/// (`source` names the file in messages). Wheel-module joints are not checked: the controller's
/// model locks them. Throws ConfigError.
void ValidateRobotDescription(const RobotDescriptionConfig& description, const core::Model& model,
                              const std::string& source = "model.yaml");

/// The controller's robot structure from model.yaml's description (the hierarchy options keep
/// their defaults): the TCP frames and arm joints (named "right" and "left"), the torso frame,
/// the base joints, the position-controlled joints, the hand joint prefixes, the linear limits
/// and the wheel modules, whose leg stroke is the URDF limit of the leg joint. `source` names the
/// file in messages. Throws ConfigError.
core::ControllerConfig ControllerStructure(const RobotDescriptionConfig& description,
                                           const core::Model& model,
                                           const std::string& source = "model.yaml");

/// Reads collision.yaml and validates it against `model` (links resolved to frames, exclusions
/// expanded to hull index pairs, same-body pairs excluded). Throws ConfigError.
core::CollisionModel LoadCollisionModel(const std::string& path, const core::Model& model);

/// As LoadCollisionModel, from YAML text; `source` names it in messages.
core::CollisionModel ParseCollisionModel(const std::string& yaml_text, const std::string& source,
                                         const core::Model& model);

}  // namespace rwbc::config
