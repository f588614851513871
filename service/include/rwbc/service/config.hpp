#pragma once
/// \file
/// rwbc-service configuration: `service.yaml` (paths of the robot's files, namespace, domain,
/// publish rates, watchdog, goal limits) and `controller.yaml` (the controller's ParameterSet by
/// dotted name). Read once at start into typed structs; every error names the file, the key path,
/// the value and what was expected, e.g. `service.yaml: watchdog.timeout_ms = -3: expected a
/// number > 0`.

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "rwbc/config/config_error.hpp"
#include "rwbc/core/common/params.hpp"
#include "rwbc/core/common/projection.hpp"

namespace rwbc::service {

/// Thrown for unreadable, malformed or invalid service configuration (the one configuration
/// error type, rwbc/config/config_error.hpp).
using ServiceConfigError = config::ConfigError;

/// Limits a goal must respect to be accepted.
struct GoalLimits {
  double max_distance_m{2.5};        ///< TCP and torso targets to the reach frame's origin, m
  double max_base_distance_m{10.0};  ///< base pose target to the base's position now, m
  std::string
      reach_frame;  ///< model frame the distance is measured from; empty: the URDF's root link
  double min_duration_s{0.05};        ///< interpolated goals, s
  double max_duration_s{60.0};        ///< s
  double position_tolerance_m{0.01};  ///< SUCCEEDED when the final error is below, m
  double orientation_tolerance_rad{0.05};
  double joint_tolerance_rad{0.05};  ///< posture goals, rad (m for prismatic joints)
  double settle_timeout_s{3.0};      ///< after the trajectory ends: ABORTED if not within
  /// Base goals: the base follows its reference's rate plus the remaining error over this time
  /// constant (beside the admittance, whose stiction would stop it short), s.
  double base_correction_s{0.5};
};

/// Which joints aim the head and which ray of the head looks (gaze goals, service/gaze.hpp).
/// No joints named (the default): the robot takes no gaze goals.
struct GazeConfig {
  std::array<std::string, 2> joints;           ///< pan, then tilt
  std::string frame;                           ///< frame on the tilt joint's body with the ray
  Eigen::Vector3d eye_F{0.0, 0.0, 0.0};        ///< ray origin in that frame, m
  Eigen::Vector3d direction_F{1.0, 0.0, 0.0};  ///< viewing direction in that frame
  double tolerance_rad{0.05};                  ///< SUCCEEDED below this pointing error, rad
};

/// The controller's structure (rwbc::core::ControllerConfig), fixed at start: how the task levels
/// are combined (control law §3, §4, §10, §11). The defaults are the ControllerConfig defaults.
struct HierarchyConfig {
  core::ProjectorType projector{core::ProjectorType::kDynamicallyConsistent};
  bool limits_above_tcp{true};           ///< end stops above the TCP impedances (N_c)
  bool manipulability_constraint{true};  ///< ∇m rows in the continuous projector
  bool torso_on_upper_body{true};  ///< ControllerConfig::torso_on_upper_body (paper's H_t(q_ub))
  bool hold_posture{true};         ///< ControllerConfig::hold_posture (joint posture from ACTIVATE)
  /// Level-2 damping on Nᵀ q̇ (passive; ControllerConfig::nullspace_velocity_damping).
  bool nullspace_velocity_damping{false};
  /// Energy tank over the hierarchy (ControllerConfig::energy_tank).
  bool energy_tank{false};
};

/// Everything in service.yaml, paths made absolute (relative to the file's folder).
struct ServiceConfig {
  std::string source;                ///< the file it was read from
  std::string urdf_path;             ///< robot URDF
  std::string model_path;            ///< model.yaml
  std::string collision_path;        ///< collision.yaml
  std::string controller_path;       ///< controller.yaml
  std::string robot_namespace;       ///< topic prefix, "" for none
  std::uint32_t domain_id{0};        ///< DDS domain, 0..232
  double state_rate_hz{100.0};       ///< rwbc/state, decimated from the control rate
  double diagnostics_rate_hz{10.0};  ///< rwbc/diagnostics
  double status_rate_hz{2.0};        ///< periodic rwbc/status (it is also sent on every change)
  double watchdog_timeout_s{0.03};   ///< no sensor sample for this long → FAULT
  bool resume_on_recovery{false};    ///< after a watchdog fault: ACTIVE again when sensors return
  /// SCHED_FIFO priority of the control thread, 1..99; 0 keeps the default scheduler. When the
  /// process may not raise it (no CAP_SYS_NICE, no RLIMIT_RTPRIO), the service warns and runs on.
  int control_thread_priority{0};
  double mode_ramp_s{0.5};       ///< stiffness ramp into / out of GRAVITY_COMPENSATION, s
  double task_ramp_s{0.2};       ///< weight ramp of ENABLE_TASK / DISABLE_TASK, s
  double max_gain_ramp_s{30.0};  ///< longest GainUpdate.ramp_time_s accepted
  GoalLimits goals;
  GazeConfig gaze;
  bool use_plant_obstacles{true};  ///< merge rwbc/plant/obstacles (ToF) with rwbc/obstacles
  HierarchyConfig hierarchy;
};

/// Reads service.yaml. Unknown keys are errors. \throws ServiceConfigError.
ServiceConfig LoadServiceConfig(const std::string& path);

/// Reads controller.yaml: nested maps whose leaf paths are parameter names
/// (`cartesian: {right: {stiffness_translational: 500}}` →
/// "cartesian.right.stiffness_translational"), starting from the defaults in code. \throws
/// ServiceConfigError naming the file and key for an unknown name, a non-number or a value out of
/// range.
core::ParameterSet LoadControllerParameters(const std::string& path);

/// As LoadControllerParameters, from YAML text; \p source names it in messages.
core::ParameterSet ParseControllerParameters(const std::string& yaml_text,
                                             const std::string& source);

}  // namespace rwbc::service
