#pragma once
/// \file
/// Plain configuration of the plant. Defaults live here; YAML loading lives elsewhere (the plant
/// process), never inside the simulation library.
///
/// Three parts: RobotConfig (the hardware as its driver knows it: joints' roles, servo, wheel
/// and brake settings), WorldConfig (what the simulated robot meets: gravity, floor, objects,
/// contacts) and OdeConfig (settings of the ODE backend only). PlantConfig holds all three, so
/// fields are written `config.solver`, `config.wheel_modules` whatever part they belong to.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace rwbc::plant_sim {

/// Which ODE stepper integrates the world.
///
/// Measured on Justin (tests/bench/bench_plant.cpp, thread CPU time per step, loaded 2-core
/// machine, median): QuickStep(50) ~0.26 ms; dWorldStep ~1.2 ms, ~0.18 ms with the fingers in
/// PlantConfig::decoupled_joints. Both spend >95 % in the solver (callgrind; collision
/// detection, sensor read-out and the rest of Step are ~3 %). dWorldStep's cost is ODE's dense
/// LDLᵀ of each island's constraint matrix (O(rows³)); ODE joins islands through kinematic
/// bodies, so the kinematic platform alone does not split them: the plant gives every joint
/// from the platform its own kinematic copy of the platform (exact), and decoupled joints a
/// copy of their parent (approximate, see there). QuickStep's cost is O(rows · iterations)
/// whatever the islands, and it is not accurate enough for the plant's tests (Justin's gravity
/// hold drifts 0.43 rad in 10 s at 50 iterations, torques at rest off by up to 400 %):
/// kWorldStep stays the default.
enum class Solver {
  kWorldStep,  ///< dWorldStep: exact (Dantzig LCP) solve, O(n³), accurate static torques.
  kQuickStep,  ///< dWorldQuickStep: iterative (SOR), O(n), approximate.
};

/// Shapes of static world objects.
enum class ShapeKind { kBox, kSphere, kCapsule };

/// A static object of the world (a table, a wall, a ball on a stand).
struct WorldObject {
  std::string name;
  ShapeKind shape{ShapeKind::kBox};
  Eigen::Vector3d box_size_m{0.1, 0.1, 0.1};  ///< full edge lengths (box only)
  double radius_m{0.05};                      ///< sphere and capsule radius
  double length_m{0.1};  ///< capsule: length of the cylindrical part along the object's z axis
  Eigen::Isometry3d X_WO{Eigen::Isometry3d::Identity()};  ///< pose of the object in the world
};

/// A joint whose position is a linear function of others:
/// q_joint = offset + Σ multiplier_k q_k. The plant realises it physically (an ODE angular motor
/// acting as a rigid mechanical coupling); see PlantSim for the supported form.
struct Coupling {
  std::string joint;
  std::vector<std::pair<std::string, double>> terms;  ///< (source joint, multiplier)
  double offset{0.0};                                 ///< rad
};

/// A joint behind a position interface (Justin's neck), servoed by an ODE joint motor.
struct PositionJoint {
  std::string joint;
  double servo_gain_per_s{40.0};  ///< motor velocity = gain · (q_cmd − q), 1/s
};

/// One steered, driven wheel on an extendable leg.
struct WheelModule {
  std::string leg_joint;    ///< prismatic
  std::string steer_joint;  ///< revolute or continuous, about the platform's vertical
  std::string wheel_joint;  ///< continuous, the drive
  Eigen::Vector2d nominal_contact_xy_m{0.0, 0.0};  ///< in the platform frame, for a sanity check
  double wheel_radius_m{0.06};
  double steering_rate_limit_rad_per_s{5.0};
  double wheel_speed_limit_m_per_s{2.0};
  double steering_gain_per_s{30.0};     ///< steering motor velocity = gain · angle error (clipped)
  double steering_hysteresis_rad{0.2};  ///< margin before switching to the other drive branch
};

/// The virtual joints world → base_x (slider) → base_y (slider) → base_theta (hinge) → platform,
/// by name (model.yaml's `base_joints`). Unnamed or not in the URDF: the root link is welded to
/// the world.
struct BaseJoints {
  std::string x_joint;
  std::string y_joint;
  std::string theta_joint;
};

/// The robot's hardware: what a real robot's driver exposes and is configured with.
struct RobotConfig {
  double time_step_s{0.001};
  std::vector<std::pair<std::string, double>> initial_positions;  ///< joint name → rad or m
  std::vector<Coupling> couplings;
  double coupling_gain_per_s{20.0};  ///< position-error correction of couplings, 1/s
  double coupling_max_torque_nm{1.0e5};
  std::vector<PositionJoint> position_joints;
  std::vector<WheelModule> wheel_modules;
  BaseJoints base;
  /// Brake: every joint is held by a velocity motor with target 0 and this fraction of its URDF
  /// effort limit as maximum torque (an implicit, unconditionally stable brake).
  double brake_torque_fraction{1.0};
  /// Joints without a URDF effort limit (effort 0) get this limit, Nm or N.
  double default_effort_limit{100.0};
};

/// The simulated world around the robot (engine-independent).
struct WorldConfig {
  Eigen::Vector3d gravity_W{0.0, 0.0, -9.81};  ///< m/s²
  bool floor{true};                            ///< plane z = 0
  std::vector<WorldObject> world_objects;
  bool self_collision{true};
  double contact_mu{0.8};
};

/// Settings of the ODE backend.
struct OdeConfig {
  Solver solver{Solver::kWorldStep};
  int quickstep_iterations{50};
  double quickstep_sor_w{1.3};  ///< QuickStep over-relaxation (ODE's default 1.3)
  double erp{0.2};              ///< global error reduction parameter
  double cfm{1e-10};            ///< global constraint force mixing
  std::uint32_t seed{1};        ///< ODE's random generator (used by its solver's row ordering)
  /// Bodies whose merged mass is below this get this mass (ODE needs positive mass), kg.
  double min_body_mass_kg{0.01};
  int max_contacts_per_pair{4};
  /// true (default): the platform and the two virtual base links are ODE *kinematic* bodies
  /// whose velocity the plant sets every step (the base velocity logic is exact and rigid), so
  /// the three virtual joints produce no constraint rows, and the upper body and each wheel
  /// module form their own ODE islands (ODE treats a joint to a kinematic body like one to the
  /// world, with that body's velocity, but joins islands through it: each joint from the
  /// platform hangs on its own kinematic copy of the platform). The upper body still feels the
  /// base's accelerations through its joint to the moving platform. false: the virtual joints
  /// as ODE slider/slider/hinge velocity motors with base_max_force_n, everything one island
  /// (slow).
  bool kinematic_platform{true};
  double base_max_force_n{1.0e6};  ///< fmax of the virtual velocity motors (N, Nm): "rigid"
  /// Joints whose child subtree is simulated on a kinematic copy of its parent body (pose and
  /// velocity copied every step) so that it forms an ODE island of its own: dWorldStep's cost
  /// grows with the cube of an island's constraint rows, and Justin's 24 finger bodies are more
  /// than half of the upper body's rows. The parent carries the subtree's mass and inertia as
  /// if rigid at the initial pose, with the gravity moment of the actual pose; what the parent
  /// does not feel is the subtree's motion relative to it (its joint torques and relative
  /// accelerations), and the subtree feels the parent's motion one step late. Meant for light
  /// end effectors (the fingers: 0.1 kg links on a 0.8 kg hand). Joints from a kinematic
  /// platform get such a copy always (exact there: the platform's motion is prescribed).
  std::vector<std::string> decoupled_joints;
  /// Links without URDF box/sphere/cylinder collisions get a capsule of this radius from the
  /// link origin to its child joint (if it has exactly one child at a distance > radius).
  double fallback_capsule_radius_m{0.04};
};

/// Everything the plant needs besides the URDF.
struct PlantConfig : RobotConfig, WorldConfig, OdeConfig {};

}  // namespace rwbc::plant_sim
