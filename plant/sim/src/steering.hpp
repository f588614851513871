#pragma once
// Wheel-module steering and base odometry (engine-independent): how the plant's drive
// electronics turn a platform velocity command into steering and wheel motor targets, and how
// it estimates the platform velocity and pose from the measured wheel states.
#include <Eigen/Core>

namespace rwbc::plant_sim::detail {

// One steered, driven wheel: its settings, the drive branch it is on, and its geometry in the
// platform frame as last measured.
struct ModuleState {
  double radius{0.06};      // wheel radius, m
  double rate_limit{5.0};   // steering rate limit, rad/s
  double speed_limit{2.0};  // wheel rim speed limit, m/s
  double gain{30.0};        // steering rate = gain · angle error, 1/s
  double hysteresis{0.2};   // margin before switching to the other drive branch, rad
  bool flipped{false};      // driving on the β + π branch (wheel turning backwards)
  bool has_leg{false};      // the wheel sits on an extendable leg
  Eigen::Vector2d p{Eigen::Vector2d::Zero()};         // wheel centre (drive-joint anchor)
  Eigen::Vector2d leg_axis{Eigen::Vector2d::Zero()};  // direction of leg extension
  double heading{0.0};                                // rolling direction, rad
  double steer_sign{1.0};                             // d heading / d q_steer
  double wheel_rate{0.0};                             // drive joint rate, rad/s
  double leg_rate{0.0};                               // leg joint rate, m/s (0 without a leg)
};

// Motor targets of one module for one step.
struct ModuleDrive {
  double steer_rate{0.0};  // heading rate, rad/s (the steering joint turns at steer_sign · this)
  double drive{0.0};       // wheel joint rate, rad/s
};

// Steers toward the rolling direction the commanded platform velocity \p nu_cmd = (v_x, v_y, ω)
// and leg rate \p leg_rate need at the module, on the drive branch (forward or reversed wheel)
// with the smaller steering error; switches branch only when the other one is better by more
// than the hysteresis. Below 1 µm/s the module holds its heading and stops.
ModuleDrive SteerModule(ModuleState& m, const Eigen::Vector3d& nu_cmd, double leg_rate);

// Least-squares rigid platform velocity (v_x, v_y, ω) that fits the measured wheel rim and
// leg velocities of the modules added; zero if they do not determine it.
class PlatformVelocityFit {
 public:
  void Add(const ModuleState& m);
  [[nodiscard]] Eigen::Vector3d Solve() const;

 private:
  Eigen::Matrix3d AtA_{Eigen::Matrix3d::Zero()};
  Eigen::Vector3d Atb_{Eigen::Vector3d::Zero()};
};

// Advances the odometry pose (x, y, θ in the world) by one step \p dt at platform velocity
// \p nu (platform frame), with the heading at mid-step. \return the pose rate in the world
Eigen::Vector3d IntegrateOdometry(Eigen::Vector3d& pose, const Eigen::Vector3d& nu, double dt);

}  // namespace rwbc::plant_sim::detail
