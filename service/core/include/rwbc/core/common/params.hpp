#pragma once
/// \file
/// The controller's typed parameter set: every gain and threshold with a dotted name, a unit, a
/// range and a default; validation; and atomic, ramped switching between two sets.
///
/// Names are resolved to a ParamId once (FindParameter); the cyclic path indexes a flat array.

#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

namespace rwbc::core {

// X(id, name, unit, min, max, default, description). The order defines ParamId.
// Defaults: control law §2 (paper experiment gains K_t = 500 N/m, K_r = 100 Nm/rad, ζ = 0.7),
// §9 (q_a = 10°), the rest [chosen] and listed in config/robots/justin/controller.yaml.
#define RWBC_CONTROLLER_PARAMETERS(X)                                                             \
  X(kCartesianRightStiffnessTranslational, "cartesian.right.stiffness_translational", "N/m", 0.0, \
    5000.0, 500.0, "right TCP translational stiffness (isotropic, desired frame)")                \
  X(kCartesianRightStiffnessRotational, "cartesian.right.stiffness_rotational", "Nm/rad", 0.0,    \
    500.0, 100.0, "right TCP rotational stiffness (quaternion spring)")                           \
  X(kCartesianRightDampingRatio, "cartesian.right.damping_ratio", "1", 0.0, 2.0, 0.7,             \
    "right TCP damping ratio (double diagonalisation)")                                           \
  X(kCartesianRightMaxForce, "cartesian.right.max_force", "N", 1.0, 2000.0, 250.0,                \
    "right TCP spring force saturation (goals far away)")                                         \
  X(kCartesianRightWeight, "cartesian.right.weight", "1", 0.0, 1.0, 1.0,                          \
    "right TCP impedance on (1) / off (0), ramped")                                               \
  X(kCartesianLeftStiffnessTranslational, "cartesian.left.stiffness_translational", "N/m", 0.0,   \
    5000.0, 500.0, "left TCP translational stiffness (isotropic, desired frame)")                 \
  X(kCartesianLeftStiffnessRotational, "cartesian.left.stiffness_rotational", "Nm/rad", 0.0,      \
    500.0, 100.0, "left TCP rotational stiffness (quaternion spring)")                            \
  X(kCartesianLeftDampingRatio, "cartesian.left.damping_ratio", "1", 0.0, 2.0, 0.7,               \
    "left TCP damping ratio (double diagonalisation)")                                            \
  X(kCartesianLeftMaxForce, "cartesian.left.max_force", "N", 1.0, 2000.0, 250.0,                  \
    "left TCP spring force saturation (goals far away)")                                          \
  X(kCartesianLeftWeight, "cartesian.left.weight", "1", 0.0, 1.0, 1.0,                            \
    "left TCP impedance on (1) / off (0), ramped")                                                \
  X(kCartesianInverseInertiaRegularisation, "cartesian.inverse_inertia_regularisation", "1/kg",   \
    0.0, 1.0, 1e-4, "eps^2 added to J M^-1 J^T before inverting (singularities)")                 \
  X(kTorsoStiffnessTranslational, "torso.stiffness_translational", "N/m", 0.0, 5000.0, 100.0,     \
    "torso frame translational stiffness (level 2)")                                              \
  X(kTorsoStiffnessRotational, "torso.stiffness_rotational", "Nm/rad", 0.0, 500.0, 30.0,          \
    "torso frame rotational stiffness (level 2)")                                                 \
  X(kTorsoDampingRatio, "torso.damping_ratio", "1", 0.0, 2.0, 0.7, "torso frame damping ratio")   \
  X(kTorsoMaxForce, "torso.max_force", "N", 1.0, 2000.0, 100.0,                                   \
    "torso frame spring force saturation (goals far away)")                                       \
  X(kTorsoWeight, "torso.weight", "1", 0.0, 1.0, 1.0, "torso impedance on / off, ramped")         \
  X(kBasePoseStiffnessTranslational, "base_pose.stiffness_translational", "N/m", 0.0, 5000.0,     \
    20.0, "base pose translational stiffness (level 2)")                                          \
  X(kBasePoseStiffnessRotational, "base_pose.stiffness_rotational", "Nm/rad", 0.0, 1000.0, 10.0,  \
    "base pose rotational stiffness (level 2)")                                                   \
  X(kBasePoseDampingRatio, "base_pose.damping_ratio", "1", 0.0, 2.0, 0.7,                         \
    "base pose damping ratio")                                                                    \
  X(kBasePoseMaxForce, "base_pose.max_force", "N", 1.0, 2000.0, 100.0,                            \
    "base pose spring force saturation (goals far away)")                                         \
  X(kBasePoseWeight, "base_pose.weight", "1", 0.0, 1.0, 1.0, "base pose impedance on / off")      \
  X(kPostureStiffness, "posture.stiffness", "Nm/rad", 0.0, 1000.0, 10.0,                          \
    "joint posture stiffness (torso, arms)")                                                      \
  X(kPostureHandStiffness, "posture.hand_stiffness", "Nm/rad", 0.0, 100.0, 0.1,                   \
    "joint posture stiffness of the finger joints")                                               \
  X(kPostureDampingRatio, "posture.damping_ratio", "1", 0.0, 2.0, 0.7, "joint posture damping")   \
  X(kPostureWeight, "posture.weight", "1", 0.0, 1.0, 1.0, "joint posture on / off")               \
  X(kPostureJointDampingFraction, "posture.joint_damping_fraction", "1", 0.0, 1.0, 0.0,           \
    "share of the posture damping also applied unprojected, as joint damping")                    \
  X(kComStiffness, "com.stiffness", "N/m", 0.0, 5000.0, 200.0,                                    \
    "centre-of-mass stiffness, horizontal, base frame (level 2)")                                 \
  X(kComDampingRatio, "com.damping_ratio", "1", 0.0, 2.0, 0.7, "centre-of-mass damping ratio")    \
  X(kComMaxForce, "com.max_force", "N", 1.0, 500.0, 50.0,                                         \
    "centre-of-mass spring force saturation")                                                     \
  X(kComWeight, "com.weight", "1", 0.0, 1.0, 0.0, "centre-of-mass impedance on / off")            \
  X(kJointLimitsActivationBand, "joint_limits.activation_band", "rad", 0.01, 0.8,                 \
    0.17453292519943, "end-stop band q_a inside each limit")                                      \
  X(kJointLimitsMaxTorque, "joint_limits.max_torque", "Nm", 0.0, 300.0, 30.0,                     \
    "end-stop torque at the limit (tau_max)")                                                     \
  X(kJointLimitsDampingRatio, "joint_limits.damping_ratio", "1", 0.0, 2.0, 0.7,                   \
    "end-stop damping ratio")                                                                     \
  X(kJointLimitsActivationTime, "joint_limits.activation_time", "s", 0.01, 2.0, 0.2,              \
    "continuous projector: activation rate limit, |da/dt| <= 1/T")                                \
  X(kJointLimitsWeight, "joint_limits.weight", "1", 0.0, 1.0, 1.0, "end stops on / off")          \
  X(kManipulabilityThreshold, "manipulability.threshold", "m^6", 1e-9, 10.0, 1.2e-3,              \
    "threshold m0 of sqrt(det(J J^T)) (scaled arm Jacobian): the arm stays above it")             \
  X(kManipulabilityGain, "manipulability.gain", "Nm", 0.0, 200.0, 150.0,                          \
    "manipulability potential gain k_m")                                                          \
  X(kManipulabilityLengthScale, "manipulability.length_scale", "m", 0.01, 5.0, 0.4,               \
    "length that scales the angular rows of the arm Jacobian")                                    \
  X(kManipulabilityDampingRatio, "manipulability.damping_ratio", "1", 0.0, 2.0, 0.7,              \
    "manipulability damping ratio")                                                               \
  X(kManipulabilityWeight, "manipulability.weight", "1", 0.0, 1.0, 1.0,                           \
    "manipulability avoidance on / off")                                                          \
  X(kManipulabilityOnsetFactor, "manipulability.onset_factor", "1", 1.05, 10.0, 1.2,              \
    "potential and grad m row start at m_on = factor * m0; the row is fully active at m0")        \
  X(kManipulabilityActivationTime, "manipulability.activation_time", "s", 0.005, 2.0, 0.01,       \
    "continuous projector: activation rate limit of the grad m rows, |da/dt| <= 1/T")             \
  X(kManipulabilityAnticipationTime, "manipulability.anticipation_time", "s", 0.0, 1.0, 0.1,      \
    "the grad m row's activation is taken at m + T min(0, dm/dt)")                                \
  X(kManipulabilityBrakeRate, "manipulability.brake_rate", "1/s", 0.0, 1000.0, 50.0,              \
    "while the row is active, one-sided damping decelerates a falling m at this rate")            \
  X(kNullspaceDampingGain, "nullspace_damping.gain", "Nms/rad", 0.0, 200.0, 2.0,                  \
    "null-space damping D_n (upper body)")                                                        \
  X(kHierarchyRegularisation, "hierarchy.regularisation", "1/kg", 0.0, 1.0, 1e-8,                 \
    "eps^2 added to J M^-1 J^T (or J J^T) in the null-space projector")                           \
  X(kEnergyTankFillFraction, "energy_tank.fill_fraction", "1", 0.0, 1.0, 0.1,                     \
    "share of the dissipated power -Pi stored in the energy tank (hierarchy.energy_tank)")        \
  X(kEnergyTankMaxEnergy, "energy_tank.max_energy", "J", 0.0, 1000.0, 2.0,                        \
    "energy tank capacity: what it holds beyond is dissipated")                                   \
  X(kEnergyTankInitialEnergy, "energy_tank.initial_energy", "J", 0.0, 1000.0, 0.5,                \
    "energy in the tank at activation")                                                           \
  X(kBaseMassTranslational, "base.mass_translational", "kg", 1.0, 2000.0, 60.0,                   \
    "base admittance virtual mass M_b (x, y)")                                                    \
  X(kBaseInertiaRotational, "base.inertia_rotational", "kg m^2", 0.1, 1000.0, 15.0,               \
    "base admittance virtual inertia (theta)")                                                    \
  X(kBaseDampingTranslational, "base.damping_translational", "Ns/m", 1.0, 10000.0, 300.0,         \
    "base admittance damping D_b (x, y)")                                                         \
  X(kBaseDampingRotational, "base.damping_rotational", "Nms/rad", 0.1, 10000.0, 60.0,             \
    "base admittance damping (theta)")                                                            \
  X(kBaseForceThreshold, "base.force_threshold", "N", 0.0, 500.0, 10.0,                           \
    "virtual stiction F_s: no motion while |tau_b,xy| < F_s")                                     \
  X(kBaseMomentThreshold, "base.moment_threshold", "Nm", 0.0, 200.0, 3.0,                         \
    "virtual stiction M_s: no rotation while |tau_b,theta| < M_s")                                \
  X(kBaseMaxVelocityTranslational, "base.max_velocity_translational", "m/s", 0.0, 2.0, 1.0,       \
    "base velocity command limit (x, y)")                                                         \
  X(kBaseMaxVelocityRotational, "base.max_velocity_rotational", "rad/s", 0.0, 3.0, 1.0,           \
    "base velocity command limit (theta)")                                                        \
  X(kNeckInertia, "neck.inertia", "kg m^2", 1e-3, 10.0, 0.05, "neck admittance inertia M_n")      \
  X(kNeckDamping, "neck.damping", "Nms/rad", 1e-3, 100.0, 1.0, "neck admittance damping D_n")     \
  X(kNeckStiffness, "neck.stiffness", "Nm/rad", 0.0, 1000.0, 10.0,                                \
    "neck admittance stiffness K_n towards q_r")                                                  \
  X(kSelfCollisionMaxForce, "self_collision.max_force", "N", 0.0, 1000.0, 100.0,                  \
    "self-collision repulsion F_max at contact (F = F_max (1 - d/d0)^2)")                         \
  X(kSelfCollisionBarrierForce, "self_collision.barrier_force", "N", 0.0, 20000.0, 1500.0,        \
    "safety barrier F_b at contact (F_b (1 - d/d_b)^2 on top); >= 2 x the saturated springs")     \
  X(kSelfCollisionBarrierDistance, "self_collision.barrier_distance", "m", 0.005, 0.2, 0.05,      \
    "safety barrier layer d_b")                                                                   \
  X(kSelfCollisionActivationDistance, "self_collision.activation_distance", "m", 0.01, 0.5, 0.15, \
    "self-collision activation distance d0")                                                      \
  X(kSelfCollisionDampingRatio, "self_collision.damping_ratio", "1", 0.0, 2.0, 0.7,               \
    "self-collision damping ratio per pair")                                                      \
  X(kSelfCollisionWeight, "self_collision.weight", "1", 0.0, 1.0, 1.0,                            \
    "self-collision avoidance on / off, ramped")                                                  \
  X(kObstaclesMaxForce, "obstacles.max_force", "N", 0.0, 1000.0, 100.0,                           \
    "obstacle repulsion F_max at contact")                                                        \
  X(kObstaclesBarrierForce, "obstacles.barrier_force", "N", 0.0, 20000.0, 1500.0,                 \
    "safety barrier F_b at contact (F_b (1 - d/d_b)^2 on top); >= 2 x the saturated springs")     \
  X(kObstaclesBarrierDistance, "obstacles.barrier_distance", "m", 0.005, 0.2, 0.05,               \
    "safety barrier layer d_b")                                                                   \
  X(kObstaclesActivationDistance, "obstacles.activation_distance", "m", 0.01, 1.0, 0.2,           \
    "obstacle activation distance d0")                                                            \
  X(kObstaclesDampingRatio, "obstacles.damping_ratio", "1", 0.0, 2.0, 0.7,                        \
    "obstacle repulsion damping ratio")                                                           \
  X(kObstaclesArms, "obstacles.arms", "1", 0.0, 1.0, 1.0,                                         \
    "also repel the arm hulls from obstacles (> 0.5), else the base hulls only")                  \
  X(kObstaclesTorso, "obstacles.torso", "1", 0.0, 1.0, 1.0,                                       \
    "also repel the torso hulls from obstacles (> 0.5)")                                          \
  X(kObstaclesWeight, "obstacles.weight", "1", 0.0, 1.0, 1.0,                                     \
    "obstacle avoidance on / off, ramped")                                                        \
  X(kSaturationEffortFraction, "saturation.effort_fraction", "1", 0.05, 1.0, 1.0,                 \
    "torques are clipped at this fraction of the URDF effort limits")                             \
  X(kControlPeriod, "control.period", "s", 1e-4, 0.02, 1e-3,                                      \
    "nominal control period (used when the state time does not advance)")                         \
  X(kIcrWeight, "icr.weight", "1", 0.0, 1.0, 1.0,                                                 \
    "ICR singularity avoidance on / off (control law §7)")                                        \
  X(kIcrGain, "icr.gain", "Ns/m", 0.0, 20000.0, 600.0,                                            \
    "kappa: f_ICR = -kappa |nu|_L^2 grad_nu W (workless)")                                        \
  X(kIcrLengthScale, "icr.length_scale", "m", 0.05, 5.0, 0.4,                                     \
    "L of the ICR sphere h = (-v_y, v_x, L w)/|.|")                                               \
  X(kIcrExtentFraction, "icr.extent_fraction", "1", 0.0, 1.0, 0.9,                                \
    "field radius / half the angular gap to the nearest wheel (<= 1: no overlap)")                \
  X(kIcrMaxExtent, "icr.max_extent", "rad", 0.01, 0.785, 0.5,                                     \
    "cap on the ICR field radius on the sphere")                                                  \
  X(kIcrMaxSteeringRate, "icr.max_steering_rate", "rad/s", 0.0, 50.0, 4.0,                        \
    "workless limiter: steering rate the ICR motion may demand (0 = off)")                        \
  X(kLegsWeight, "legs.weight", "1", 0.0, 1.0, 1.0, "leg repulsion on (1) / legs held (0)")       \
  X(kLegsGain, "legs.gain", "N", 0.0, 2000.0, 150.0,                                              \
    "leg repulsion force at the ICR (along the leg)")                                             \
  X(kLegsMass, "legs.mass", "kg", 0.1, 500.0, 5.0, "leg admittance virtual mass")                 \
  X(kLegsDamping, "legs.damping", "Ns/m", 1.0, 10000.0, 300.0, "leg admittance damping")          \
  X(kLegsStiffness, "legs.stiffness", "N/m", 0.0, 100000.0, 1000.0,                               \
    "leg admittance spring towards leg length 0")                                                 \
  X(kLegsMaxVelocity, "legs.max_velocity", "m/s", 0.0, 1.0, 0.2,                                  \
    "leg velocity command limit (URDF 0.2 m/s)")                                                  \
  X(kLegsTrackingGain, "legs.tracking_gain", "1/s", 0.0, 100.0, 10.0,                             \
    "leg command correction towards the desired length")                                          \
  X(kLegsLimitMargin, "legs.limit_margin", "m", 0.0, 0.05, 0.005,                                 \
    "desired leg lengths stay this far inside the URDF limits")

/// Identifies one controller parameter; the index into ParameterSet::values.
enum class ParamId : int {
#define RWBC_PARAM_ENUM(id, name, unit, lo, hi, def, desc) id,
  RWBC_CONTROLLER_PARAMETERS(RWBC_PARAM_ENUM)
#undef RWBC_PARAM_ENUM
};

/// Number of controller parameters.
inline constexpr std::size_t kNumParams = 0
#define RWBC_PARAM_COUNT(id, name, unit, lo, hi, def, desc) +1
    RWBC_CONTROLLER_PARAMETERS(RWBC_PARAM_COUNT)
#undef RWBC_PARAM_COUNT
    ;

/// Static description of a parameter.
struct ParamInfo {
  ParamId id{};
  std::string_view name;         ///< dotted name, e.g. "cartesian.right.stiffness_translational"
  std::string_view unit;         ///< SI unit, "1" for dimensionless
  double min{0.0};               ///< inclusive lower bound
  double max{0.0};               ///< inclusive upper bound
  double default_value{0.0};     ///< default in code (also listed in controller.yaml)
  std::string_view description;  ///< one line
};

/// All parameters' descriptions, indexed by ParamId.
[[nodiscard]] const std::array<ParamInfo, kNumParams>& ParameterTable() noexcept;
/// Description of one parameter.
[[nodiscard]] const ParamInfo& Info(ParamId id) noexcept;
/// Resolves a dotted name (configure time). \return nullopt if unknown.
[[nodiscard]] std::optional<ParamId> FindParameter(std::string_view name) noexcept;

/// A complete set of parameter values (a flat array; copying it allocates nothing).
struct ParameterSet {
  std::array<double, kNumParams> values{};

  /// The defaults in code.
  [[nodiscard]] static ParameterSet Defaults() noexcept;
  [[nodiscard]] double operator[](ParamId id) const noexcept {
    return values[static_cast<std::size_t>(id)];
  }
  double& operator[](ParamId id) noexcept { return values[static_cast<std::size_t>(id)]; }
};

/// Why a parameter set or update was rejected.
struct ParamError {
  std::string field;   ///< dotted parameter name (or "" for the set as a whole)
  std::string reason;  ///< with the offending value and the expected range
};

/// Checks every value: finite and inside its range. The rules across parameters, which need the
/// task table, are core::Validate's (task_table.hpp).
/// \return the first error, or nullopt.
[[nodiscard]] std::optional<ParamError> CheckRanges(const ParameterSet& set);

/// Sets a parameter by name on `set` after checking name and range (configure / update time, not
/// the cyclic path). \return an error naming the field, or nullopt (then `set` is changed).
[[nodiscard]] std::optional<ParamError> SetByName(ParameterSet& set, std::string_view name,
                                                  double value);

/// Parameters switched atomically (a request is validated and taken as a whole) with a linear
/// ramp per parameter: parameter i in force at time t is
/// from_i + clamp((t − t0_i)/T_i, 0, 1) (to_i − from_i), so a gain change never makes the torque
/// jump. A request restarts the ramps of the parameters whose target it changes, and only those:
/// asking again for the target a parameter is already ramping to (even with ramp time 0) leaves
/// that ramp as it is.
class RampedParameters {
 public:
  RampedParameters() noexcept : RampedParameters(ParameterSet::Defaults()) {}
  explicit RampedParameters(const ParameterSet& set) noexcept : from_(set), to_(set) {}

  /// Ramps to `target` over `ramp_time` seconds (0 = switch now): every parameter whose target
  /// changes starts from its value in force at `t_now`; a parameter whose target stays goes on
  /// with the ramp it is on, so requests for different parameters do not shorten or lengthen
  /// each other's ramps. The target's ranges are checked first (CheckRanges; the caller checks
  /// the rules across parameters with core::Validate); on error nothing changes.
  /// \return the validation error, or nullopt.
  [[nodiscard]] std::optional<ParamError> Request(const ParameterSet& target, double t_now,
                                                  double ramp_time);

  /// The values in force at time t, written into `out`. Allocation-free.
  void Evaluate(double t, ParameterSet& out) const noexcept;

  /// The set the ramp ends at (what a status report calls "now in force").
  [[nodiscard]] const ParameterSet& target() const noexcept { return to_; }
  /// True while a ramp of any parameter is in progress at time t.
  [[nodiscard]] bool Ramping(double t) const noexcept;

 private:
  ParameterSet from_;
  ParameterSet to_;
  std::array<double, kNumParams> t0_{};        ///< each parameter's ramp start
  std::array<double, kNumParams> duration_{};  ///< and its length (0: none)
};

}  // namespace rwbc::core
