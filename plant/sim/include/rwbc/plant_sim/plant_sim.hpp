#pragma once
/// \file
/// The ODE plant: a robot built from URDF, with the actuators and sensors of the real hardware.
/// No DDS, no YAML, no controller.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "rwbc/plant_sim/plant_config.hpp"

namespace rwbc::plant_sim {

/// Thrown at construction when URDF or configuration cannot be simulated; names the culprit.
class PlantError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// How each movable joint is actuated.
enum class JointKind {
  kTorque,     ///< commanded torque/force, clipped to the URDF effort limit
  kPosition,   ///< position interface (ODE motor servo)
  kCoupled,    ///< passive, held by a coupling
  kBaseX,      ///< virtual base joint (odometry only)
  kBaseY,      ///< virtual base joint (odometry only)
  kBaseTheta,  ///< virtual base joint (odometry only)
  kLeg,        ///< wheel-module leg (velocity interface)
  kSteer,      ///< wheel-module steering (driven by the base velocity interface)
  kWheel,      ///< wheel-module drive (driven by the base velocity interface)
};

/// One actuator command, answering one sensor sample.
struct ActuatorInput {
  Eigen::VectorXd tau;       ///< size num_joints(), joint order; used for kTorque joints only, Nm/N
  Eigen::VectorXd position;  ///< size config.position_joints.size(), rad (clipped to limits)
  Eigen::Vector3d base_velocity{0.0, 0.0, 0.0};  ///< (v_x m/s, v_y m/s, ω rad/s), platform frame
  Eigen::VectorXd leg_velocity;                  ///< size config.wheel_modules.size(), m/s
  bool brake{false};                             ///< hold every joint and stop the base
};

/// What the robot's sensors report after a step. Joint order: movable URDF joints in the order of
/// the URDF text (PlantSim::joint_names()).
struct SensorReadout {
  std::uint64_t step{0};  ///< steps taken since construction
  double time_s{0.0};     ///< step · time_step
  /// Joint positions (rad/m). The three virtual base joints hold odometry (x, y, θ in the world,
  /// integrated from the wheel states), not ground truth.
  Eigen::VectorXd q;
  /// Joint velocities; for the virtual base joints the odometry rates (ẋ, ẏ, θ̇ in the world).
  Eigen::VectorXd qd;
  /// Measured joint torques (Nm/N), as a joint torque sensor between actuator and link: the
  /// torque applied by the actuator plus the axial part of the joint's constraint wrench (end
  /// stops, brake, servo motors) taken about the joint anchor. 0 for virtual base joints.
  Eigen::VectorXd tau;
  Eigen::Vector3d odometry_pose{0.0, 0.0, 0.0};      ///< (x m, y m, θ rad) in the world
  Eigen::Vector3d odometry_velocity{0.0, 0.0, 0.0};  ///< (v_x, v_y, ω), platform frame
  Eigen::VectorXd steering_angle;  ///< per wheel module: heading of rolling direction, rad
  Eigen::VectorXd steering_rate;   ///< rad/s
  Eigen::VectorXd wheel_speed;     ///< drive joint rate, rad/s
  Eigen::VectorXd leg_length;      ///< leg joint position, m
  bool braking{false};             ///< the last step was braked
};

/// A contact found in the last step.
struct ContactInfo {
  std::string a;  ///< link name, or "world:<object>" / "world:floor"
  std::string b;
  double depth_m{0.0};
  Eigen::Vector3d position_W{Eigen::Vector3d::Zero()};
  Eigen::Vector3d normal_W{Eigen::Vector3d::Zero()};
};

/// What a real robot would not know.
struct GroundTruth {
  Eigen::Isometry3d X_W_platform{Eigen::Isometry3d::Identity()};  ///< platform (base) link pose
  Eigen::Vector3d base_pose{0.0, 0.0, 0.0};      ///< (x, y, θ) of the virtual joints
  Eigen::Vector3d base_velocity{0.0, 0.0, 0.0};  ///< (v_x, v_y, ω), platform frame
  std::vector<ContactInfo> contacts;
};

/// An external wrench on a link for a duration (a human pushing the TCP).
struct Disturbance {
  std::string link;
  Eigen::Vector3d force_W{Eigen::Vector3d::Zero()};   ///< N, world frame
  Eigen::Vector3d torque_W{Eigen::Vector3d::Zero()};  ///< Nm, world frame
  Eigen::Vector3d point_L{Eigen::Vector3d::Zero()};   ///< point of application in the link frame
  double duration_s{0.1};
};

/// A world object within sensing range (simulated time-of-flight sensing).
struct Obstacle {
  WorldObject object;
  double distance_m{0.0};  ///< from the platform origin to the object's bounding sphere
};

/// Result of a step.
struct StepStatus {
  bool ok{true};
  std::string reason;  ///< empty when ok; names the field and the value otherwise
};

/// The simulated robot. Builds an ODE world from URDF: one ODE body per group of links rigidly
/// attached to each other (fixed joints merged, body frame at the merged centre of mass, axes of
/// the first link), hinges for revolute/continuous, sliders for prismatic joints, URDF limits as
/// ODE stops. The root link is welded to the world; a mobile base is three virtual joints
/// (x, y sliders, θ hinge) velocity-driven by ODE motors to the platform velocity that fits the
/// simulated steered wheels.
///
/// Couplings must be of the form of Justin's torso: the coupled joint and its sources are
/// parallel hinges forming a chain, multipliers ∓1 so that the relative rotation across the
/// chain is constant; the plant holds it with an ODE angular motor (a rigid mechanism, whose
/// constraint torque acts as Aᵀλ). Commanded torques on coupled joints are ignored.
///
/// Collisions: URDF <collision> boxes, spheres, cylinders; links without any get a fallback
/// capsule (PlantConfig::fallback_capsule_radius_m); meshes are ignored. Pairs on the same
/// body, on bodies joined by a joint, and pairs already touching in the initial pose are not
/// checked; platform, wheel modules and virtual links do not touch the floor (the base is
/// carried by the virtual joints).
class PlantSim {
 public:
  /// Builds from a URDF file. Throws PlantError naming the bad link, joint or config entry.
  static std::unique_ptr<PlantSim> FromUrdfFile(const std::string& path,
                                                const PlantConfig& config = {});
  /// Builds from URDF text. Throws PlantError naming the bad link, joint or config entry.
  PlantSim(const std::string& urdf_xml, const PlantConfig& config = {});
  ~PlantSim();
  PlantSim(const PlantSim&) = delete;
  PlantSim& operator=(const PlantSim&) = delete;
  PlantSim(PlantSim&&) = delete;
  PlantSim& operator=(PlantSim&&) = delete;

  /// Advances one time step. A command with wrong sizes or non-finite numbers is not applied:
  /// the step is braked and the status names the field. \return ok or the reason
  StepStatus Step(const ActuatorInput& input);

  /// A command of the right sizes that applies zero torque, holds the position joints where
  /// they are, and keeps the base still.
  [[nodiscard]] ActuatorInput ZeroInput() const;

  /// Starts an external wrench on a link, lasting duration_s from the next step.
  /// Throws PlantError for an unknown link or non-finite numbers.
  void ApplyDisturbance(const Disturbance& disturbance);

  /// Sensor values after the last step (or at construction).
  [[nodiscard]] const SensorReadout& sensors() const { return sensors_; }
  /// Ground truth after the last step.
  [[nodiscard]] const GroundTruth& ground_truth() const { return truth_; }
  /// World objects whose bounding sphere lies within range_m of the platform origin.
  [[nodiscard]] std::vector<Obstacle> ObstaclesInRange(double range_m) const;

  [[nodiscard]] int num_joints() const { return static_cast<int>(joint_names_.size()); }
  /// Movable joints in URDF text order (the order of every joint vector).
  [[nodiscard]] const std::vector<std::string>& joint_names() const { return joint_names_; }
  [[nodiscard]] JointKind joint_kind(int j) const { return joint_kinds_[j]; }
  /// Index of a movable joint, or nullopt.
  [[nodiscard]] std::optional<int> FindJoint(std::string_view name) const;
  /// Pose of a link frame in the world (ground truth). Throws PlantError for an unknown link.
  [[nodiscard]] Eigen::Isometry3d LinkPose(std::string_view link) const;
  [[nodiscard]] const PlantConfig& config() const { return config_; }
  /// Non-fatal findings while building (inertia repairs, excluded collision pairs, ...).
  [[nodiscard]] const std::vector<std::string>& warnings() const { return warnings_; }
  [[nodiscard]] double time_step() const { return config_.time_step_s; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  PlantConfig config_;
  std::vector<std::string> joint_names_;
  std::vector<JointKind> joint_kinds_;
  std::vector<std::string> warnings_;
  SensorReadout sensors_;
  GroundTruth truth_;
};

}  // namespace rwbc::plant_sim
