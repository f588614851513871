#pragma once
/// \file
/// Converters between the public messages (rwbc::*, generated from idl/rwbc.idl) and the core's
/// types (rwbc::core). Free functions, no DDS entities: the control loop calls them, unit tests
/// call them directly. Functions used every control step are allocation-free once their outputs
/// are sized; goal and gain conversions run when a sample arrives and report the first problem
/// as a reason naming the field and the value.

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "rwbc.h"  // generated from idl/rwbc.idl
#include "rwbc/core/common/params.hpp"
#include "rwbc/core/controller/controller.hpp"
#include "rwbc/core/model/model.hpp"
#include "rwbc/service/config.hpp"

namespace rwbc::service {

/// Plant joint order (rwbc/plant/description) ↔ the controller model's coordinates, resolved
/// once by name.
struct JointMapping {
  std::vector<std::string> plant_names;      ///< plant joint i (command order)
  std::vector<rwbc::JointMode> plant_modes;  ///< plant joint i
  std::vector<int> coordinate_of_plant;      ///< plant joint i → model coordinate
  std::vector<int> position_slot_of_plant;   ///< plant joint i → Command::position index or -1
  std::array<int, 3> base_coordinates{-1, -1, -1};  ///< model coordinates of base x, y, θ
  std::size_t num_wheels{0};                        ///< wheel modules (leg velocity entries)

  /// Resolves \p names (with \p modes) against \p model and \p controller: every plant joint must
  /// be a model coordinate and every non-base coordinate a plant joint; a joint is POSITION for
  /// the plant exactly when the controller treats it as position-controlled.
  /// \throws std::invalid_argument naming the first mismatch.
  static JointMapping Resolve(const core::Model& model, const core::Controller& controller,
                              const core::ControllerConfig& config,
                              const std::vector<std::string>& names,
                              const std::vector<rwbc::JointMode>& modes, std::size_t num_wheels);

  /// The order a plant built from the same URDF publishes (model coordinates without the base),
  /// for the robot description before the plant's own has arrived.
  static JointMapping FromModel(const core::Model& model, const core::Controller& controller,
                                const core::ControllerConfig& config, std::size_t num_wheels);

  [[nodiscard]] std::size_t size() const { return plant_names.size(); }
  bool operator==(const JointMapping& other) const = default;
};

/// Base odometry (x, y, θ) and base-frame twist → the base coordinates of \p state.
void OdometryToBase(const rwbc::Pose2D& odometry, const rwbc::Twist2D& twist_B,
                    const std::array<int, 3>& base_coordinates, core::RobotState& state) noexcept;

/// Sensor sample → measured state (model order). Allocation-free.
/// \return "" or the first problem: a sequence of the wrong length or a non-finite value, e.g.
///   "positions_rad[3] (<joint name>) is nan".
std::string SensorsToState(const rwbc::SensorState& sensors, const JointMapping& map,
                           core::RobotState& state);

/// Controller command → actuator command answering plant step \p step: torques for torque
/// joints, positions for position-controlled joints, base velocity, zero leg velocities.
/// Allocation-free once \p out is sized (by a first call).
void CommandToActuator(const core::Command& command, const JointMapping& map, std::uint64_t step,
                       rwbc::ActuatorCommand& out);

/// A braking actuator command answering \p step (the service does not command).
void BrakeActuator(const JointMapping& map, std::uint64_t step, rwbc::ActuatorCommand& out);

/// Message pose → core pose. Does not validate.
core::Pose ToCorePose(const rwbc::Pose& pose);
/// Core pose → message pose.
rwbc::Pose ToMsgPose(const core::Pose& pose);

/// \return "" if \p q is a finite unit quaternion (| |q| − 1 | ≤ 1e-3), else why not, with
///   \p field as prefix.
std::string CheckQuaternion(const rwbc::Quaternion& q, const std::string& field);

/// What a TcpGoal is checked against.
struct TcpGoalContext {
  const core::Model* model{nullptr};
  const std::vector<Eigen::Isometry3d>* X_WF{nullptr};  ///< current frame poses (world)
  std::array<std::string, core::kNumSides> tcp_names;   ///< e.g. "right", "left" ("" = none)
  std::array<std::string, core::kNumSides> tcp_frames;  ///< URDF links
  int reach_frame{-1};                                  ///< model frame of the reach check
  GoalLimits limits;
};

/// A validated TCP goal in world coordinates.
struct TcpTarget {
  core::Side side{core::Side::kRight};
  core::Pose X_W;  ///< target pose, world
  double duration_s{0.0};
  bool streamed{false};
  core::TimeLaw law{core::TimeLaw::kCubic};
};

/// Validates \p goal: goal id, finite numbers, unit quaternion, known TCP (config name or frame),
/// known reference frame ("world" or a model frame), duration in [min, max] unless STREAMED, the
/// target within the reach limit. \return the rejection reason, or nullopt (then \p out is set).
std::optional<std::string> ToTcpTarget(const rwbc::TcpGoal& goal, const TcpGoalContext& context,
                                       TcpTarget& out);

/// A validated posture goal.
struct PostureTarget {
  bool use_torso{false};
  core::Pose torso_W;
  bool use_base{false};
  Eigen::Vector3d base_W{Eigen::Vector3d::Zero()};  ///< x, y, θ
  std::vector<int> coordinates;                     ///< model coordinates of the joints
  std::vector<double> positions;                    ///< their targets, rad or m
  bool use_gaze{false};
  Eigen::Vector3d gaze_W{Eigen::Vector3d::Zero()};  ///< gaze point, world, m
  double duration_s{0.0};
  bool streamed{false};
  core::TimeLaw law{core::TimeLaw::kCubic};
};

/// Where the robot is now, for the distance checks of a posture goal.
struct PostureReach {
  Eigen::Vector3d reach_origin_W{Eigen::Vector3d::Zero()};  ///< GoalLimits::reach_frame's origin
  Eigen::Vector2d base_xy_W{Eigen::Vector2d::Zero()};       ///< the base's measured x, y
};

/// Validates \p goal against \p model (joints must be controlled, non-base coordinates inside
/// their limits; lengths equal; finite numbers; unit quaternion; no duplicates; a gaze point
/// finite, only with \p gaze_coordinates (pan, tilt; nullptr: no gaze) and not together with a
/// joint target for those joints). With \p reach, a torso target must lie within
/// GoalLimits::max_distance_m of the reach frame where it is now (as TCP targets do; also when
/// the same goal moves the base, so a torso target far along a base move needs a base goal
/// first) and a base target within GoalLimits::max_base_distance_m of the base's position now.
/// \return the rejection reason, or nullopt.
std::optional<std::string> ToPostureTarget(const rwbc::PostureGoal& goal, const core::Model& model,
                                           const std::array<int, 3>& base_coordinates,
                                           bool has_torso, const GoalLimits& limits,
                                           PostureTarget& out,
                                           const std::array<int, 2>* gaze_coordinates = nullptr,
                                           const PostureReach* reach = nullptr);

/// Obstacles of one source (rwbc/obstacles or rwbc/plant/obstacles) in world coordinates.
/// Fixed capacity (the message's bound): filling one allocates nothing.
struct ObstacleSet {
  std::array<core::ObstacleShape, static_cast<std::size_t>(rwbc::MAX_OBSTACLES)> shapes{};
  std::array<std::uint32_t, static_cast<std::size_t>(rwbc::MAX_OBSTACLES)> ids{};  ///< msg ids
  int count{0};
};

/// Validates \p msg and converts it into \p out (world frame), all or nothing: frame_name
/// "world" or a frame of \p model (then placed with \p X_WF, the current frame placements;
/// nullptr: no state yet, robot frames rejected); per obstacle a known kind, a finite position,
/// a unit quaternion and finite dimensions > 0 (sphere x = radius; box x, y, z = edge lengths;
/// capsule x = radius > 0, z = cap distance >= 0). Allocates only to word a rejection.
/// \return the rejection reason naming the field, e.g. "obstacles[2].dimensions_m.x = -0.1:
///   sphere radius, expected a finite number > 0", or nullopt (then \p out holds the set).
std::optional<std::string> ToObstacleSet(const rwbc::ObstacleArray& msg, const core::Model& model,
                                         const std::vector<Eigen::Isometry3d>* X_WF,
                                         ObstacleSet& out);

/// Where an obstacle of the merged set came from.
struct ObstacleOrigin {
  int source{0};        ///< index of the ObstacleSet it came from
  std::uint32_t id{0};  ///< Obstacle.id in that source
};

/// Merges \p sets into \p out (capacity core::Obstacles::kCapacity): when they hold more, the
/// obstacles nearest to \p p_W (bounding-sphere surface distance) are kept. \p origin[i] says
/// where out.items[i] came from. Allocation-free.
/// \return the number of obstacles left out.
int MergeObstacles(const std::array<const ObstacleSet*, 2>& sets, const Eigen::Vector3d& p_W,
                   core::Obstacles& out,
                   std::array<ObstacleOrigin, core::Obstacles::kCapacity>& origin);

/// Applies \p update to a copy of \p current, all or nothing: 1..MAX_PARAMS parameters, each
/// known by name, not repeated, exactly one finite value inside its range; the ramp time finite
/// and in [0, max_ramp_s]; the whole set valid. \return the reason naming the field, or nullopt
/// (then \p out holds the new set).
std::optional<std::string> ToParameterSet(const rwbc::GainUpdate& update,
                                          const core::ParameterSet& current, double max_ramp_s,
                                          core::ParameterSet& out);

/// Every parameter of \p set (table order, at most MAX_PARAMS) as messages.
std::vector<rwbc::Parameter> ToMsgParameters(const core::ParameterSet& set);

}  // namespace rwbc::service
