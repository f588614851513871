#pragma once
/// \file
/// The plant as its users see it: the robot's hardware interface (joints and their modes,
/// actuator commands, sensors, wheel modules, brake) plus the extras only a simulation has
/// (ground truth, contacts, disturbances, world objects in sensing range). The bridge, the
/// plant process and the tests hold a Plant; the physics engine behind it is chosen by the
/// factory (MakePlant, LoadPlant), which today builds the ODE backend (plant_sim.hpp).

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
/// the URDF text (Plant::joint_names()).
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

/// A simulated robot. Joint order everywhere: the movable URDF joints in URDF text order.
class Plant {
 public:
  virtual ~Plant() = default;
  Plant() = default;
  Plant(const Plant&) = delete;
  Plant& operator=(const Plant&) = delete;
  Plant(Plant&&) = delete;
  Plant& operator=(Plant&&) = delete;

  // ---- the hardware

  /// The robot's hardware configuration (roles of joints, servo, wheel and brake settings).
  [[nodiscard]] virtual const RobotConfig& hardware() const = 0;
  /// Movable joints in URDF text order (the order of every joint vector).
  [[nodiscard]] virtual const std::vector<std::string>& joint_names() const = 0;
  [[nodiscard]] virtual JointKind joint_kind(int j) const = 0;
  [[nodiscard]] int num_joints() const { return static_cast<int>(joint_names().size()); }
  /// Index of a movable joint, or nullopt.
  [[nodiscard]] std::optional<int> FindJoint(std::string_view name) const;
  [[nodiscard]] double time_step() const { return hardware().time_step_s; }

  /// A command of the right sizes that applies zero torque, holds the position joints where
  /// they are, and keeps the base still.
  [[nodiscard]] virtual ActuatorInput ZeroInput() const = 0;
  /// Advances one time step. A command with wrong sizes or non-finite numbers is not applied:
  /// the step is braked and the status names the field. \return ok or the reason
  virtual StepStatus Step(const ActuatorInput& input) = 0;
  /// Sensor values after the last step (or at construction).
  [[nodiscard]] virtual const SensorReadout& sensors() const = 0;
  /// Non-fatal findings while building (inertia repairs, excluded collision pairs, ...).
  [[nodiscard]] virtual const std::vector<std::string>& warnings() const = 0;

  // ---- simulation only

  /// The world around the robot.
  [[nodiscard]] virtual const WorldConfig& world() const = 0;
  /// Ground truth after the last step.
  [[nodiscard]] virtual const GroundTruth& ground_truth() const = 0;
  /// Pose of a link frame in the world (ground truth). Throws PlantError for an unknown link.
  [[nodiscard]] virtual Eigen::Isometry3d LinkPose(std::string_view link) const = 0;
  /// Starts an external wrench on a link, lasting duration_s from the next step.
  /// Throws PlantError for an unknown link or non-finite numbers.
  virtual void ApplyDisturbance(const Disturbance& disturbance) = 0;
  /// World objects whose bounding sphere lies within range_m of the platform origin.
  [[nodiscard]] virtual std::vector<Obstacle> ObstaclesInRange(double range_m) const = 0;
};

/// Builds a plant from URDF text with the default backend (ODE). Throws PlantError naming the
/// bad link, joint or config entry.
std::unique_ptr<Plant> MakePlant(const std::string& urdf_xml, const PlantConfig& config = {});
/// As MakePlant, from a URDF file.
std::unique_ptr<Plant> LoadPlant(const std::string& urdf_path, const PlantConfig& config = {});

/// The world objects whose bounding sphere lies within range_m of origin_W (what a backend's
/// ObstaclesInRange reports), in the order of objects.
std::vector<Obstacle> ObjectsInRange(const std::vector<WorldObject>& objects,
                                     const Eigen::Vector3d& origin_W, double range_m);

}  // namespace rwbc::plant_sim
