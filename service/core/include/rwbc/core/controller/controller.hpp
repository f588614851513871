#pragma once
/// \file
/// The whole-body controller (part 1): gravity compensation, Cartesian impedance of both TCPs,
/// the task hierarchy with (continuous) null-space projection, posture tasks, end stops,
/// manipulability avoidance, null-space damping, base and neck admittances, torque saturation.
///
/// Lifecycle: `Controller::Configure` (throws, allocates) → `Activate` (latches the measured
/// state into the references and resets the admittances) → `Step` each cycle (noexcept,
/// allocation-free). Before the first Activate, Step returns kNotActive and leaves the command
/// untouched.

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "rwbc/core/base/mobile_base.hpp"
#include "rwbc/core/collision/collision.hpp"
#include "rwbc/core/common/params.hpp"
#include "rwbc/core/common/projection.hpp"
#include "rwbc/core/common/trajectory.hpp"
#include "rwbc/core/controller/task_table.hpp"
#include "rwbc/core/model/algorithms.hpp"
#include "rwbc/core/model/model.hpp"
#include "rwbc/core/tasks/tasks.hpp"

namespace rwbc::core {

/// The two TCPs.
enum class Side : int { kRight = 0, kLeft = 1 };
inline constexpr int kNumSides = 2;

/// A linear joint limit sum(coefficient · q[joint]) ∈ [lower, upper] beyond the per-joint ones.
struct LinearLimitConfig {
  std::vector<std::pair<std::string, double>> terms;  ///< (joint name, coefficient), ≤ 3
  double lower{0.0};                                  ///< rad or m
  double upper{0.0};                                  ///< rad or m
};

/// Configure-time structure of the controller (names are resolved once in Configure). The
/// defaults describe no robot: a fixed base without TCPs, torso task, arms or wheels.
/// config::ControllerStructure fills the robot's part from its model.yaml.
struct ControllerConfig {
  std::array<std::string, kNumSides> tcp_frames{};  ///< "" = no TCP
  std::string torso_frame;                          ///< "" = no torso task
  /// Virtual base joints x, y (prismatic, world) and θ (about z); all "" = fixed base.
  std::array<std::string, 3> base_joints{};
  /// Joints without torque control (torques → admittance → position command).
  std::vector<std::string> position_controlled_joints;
  /// Arm joints from shoulder to wrist, per side (7 each, or empty: no manipulability task).
  std::array<std::vector<std::string>, kNumSides> arm_joints{};
  /// Joint-name prefixes of finger joints (own posture stiffness).
  std::vector<std::string> hand_joint_prefixes;
  /// Extra row limits (e.g. a coupled joint's range as a limit on the sum of its sources).
  std::vector<LinearLimitConfig> linear_limits;
  ProjectorType projector{ProjectorType::kDynamicallyConsistent};
  /// Level 2 split: end stops above the other level-2 tasks through the continuous projector.
  bool continuous_limit_projection{true};
  /// End stops above the TCP impedances too: τ = g + τ_limits + N_c (τ_tcp + N τ_rest) + τ_damping
  /// (the continuous projector N_c fades an end stop into the hierarchy, control law §4); false:
  /// τ = g + τ_tcp + N (τ_limits + N_c τ_rest) + τ_damping.
  bool limits_above_tcp{true};
  /// Manipulability as a unilateral constraint (control law §4, §10): each arm's row ∇m enters the
  /// continuous projector N_c with its activation a(m) (ManipulabilityTask), and its potential
  /// joins the end stops outside N_c, so below m₀ the TCP impedances cannot pull along ∇m and
  /// the potential pushes back (goals outside the workspace). false: the manipulability
  /// potential is an ordinary level-2 task in N τ_rest and has no projector row.
  bool manipulability_constraint{true};
  /// The torso impedance on the upper-body joints only, as the paper's H_t(q_ub) (Sec. IV): its
  /// Jacobian has no base columns, and its reference rides on the base, X_WB(q) X_WB(r)⁻¹ X_WT,d
  /// with r = References::base_pose_W, so the torso holds its pose relative to the base and
  /// never anchors the base. false: a world-pose spring on the whole chain (it held the base to
  /// where it was at Activate, 5× stiffer than the base pose spring).
  bool torso_on_upper_body{true};
  /// The joint posture spring (§11, not among the paper's tasks) on every torque-controlled
  /// joint from Activate, holding the pose it latched (default). false, the paper's free null
  /// space: only on the finger joints, on the joints a posture goal has named
  /// (References::posture_active) and, as a TCP's weight w falls, on its arm (activation 1 − w);
  /// Fig. 16 then keeps its new configuration, but the figures' tracking loses (control law
  /// §11).
  bool hold_posture{true};
  /// Damping of the projected level-2 impedances (torso, posture) on the null-space
  /// velocity Nᵀ q̇ (control law §11): on the upper body their torque N τ_rest then carries
  /// −N D Nᵀ q̇, dissipative for any N, instead of −N D q̇, which is not sign-definite and fed
  /// the energy rise of the passivity tests (core model, paper gains: 1.22 mJ → 7 µJ over
  /// 10 s). The base rows keep −N D q̇ (they drive the admittance). false (default, with
  /// posture.joint_damping_fraction γ = 0): the paper's law, D q̇ everywhere.
  /// The passive option: true with γ = 0.2 (a passive −γ D q̇ of the posture, unprojected):
  /// plant energy rise from offset goals 19 µJ (1.9e-6 E(0); paper's law 1.34 mJ; from rest at
  /// the minimum of the potentials both rise by 0.1 J, see README), Fig. 14 settles (7.1 mm after
  /// 0.5 s; with γ = 0 it overshoots 12.9 mm, 16 mm after 0.5 s), Fig. 16's max error 0.146 →
  /// 0.116 m, Fig. 17, far goals and Fig. 18 pass. Not the default: with the left TCP, torso
  /// frame and base pose held in the world while the right TCP goes 1 m forward
  /// (test_fig16_service.cpp) the base cycles 0.59..0.86 m at the far point (settles with the
  /// paper's law).
  bool nullspace_velocity_damping{false};
  /// Energy tank (a passivity layer over the hierarchy, control law §3): excess power Π > 0
  /// (what the projections inject, dE/dt of E = ½ q̇ᵀ M q̇ + PotentialEnergy() on the model,
  /// references frozen) is paid from a tank T, which a share σ (energy_tank.fill_fraction) of
  /// the dissipation −Π fills, up to energy_tank.max_energy; it holds
  /// energy_tank.initial_energy at Activate. While T can pay, the torque is the paper's law
  /// unchanged. When it cannot, the level-1/2 task torque is blended towards the unprojected
  /// one (whose Π is the tasks' damping power, ≤ 0), τ = (1 − β) τ_proj + β τ_u, with the
  /// smallest β that keeps T ≥ 0: the hierarchy yields for that step. E + T then never
  /// increases on the model, up to Π being sampled once per step (4 mJ of a 0.1 J rise at
  /// 1 kHz); with σ = 0 and an empty tank, E itself. That holds for fixed
  /// goals: while a TCP or torso trajectory runs (or a streamed set-point carries a twist),
  /// Π also carries the power with which the moving set-point drives the robot, a planner's
  /// input, not the projection's; the tank then neither pays nor fills and the law is the
  /// paper's (a 1 m trajectory drained it and the blend doubled Fig. 16's error). Not with
  /// nullspace_velocity_damping (its damping on Nᵀ q̇ has no unprojected form that dissipates).
  bool energy_tank{false};
  /// Sphere-swept hulls (validated by ValidateCollisionModel, e.g. from LoadCollisionModel);
  /// no hulls = no self-collision and no obstacle avoidance.
  CollisionModel collision;
  /// Wheel modules of the base, in the plant's order (ICR and leg repulsion, §7); empty or no
  /// base joints = neither.
  std::vector<WheelConfig> wheels;
};

/// Measured robot state in the model's coordinate order.
struct RobotState {
  RobotState() = default;
  explicit RobotState(int nv) : q(Eigen::VectorXd::Zero(nv)), v(Eigen::VectorXd::Zero(nv)) {}
  double time{0.0};   ///< s (the plant's clock)
  Eigen::VectorXd q;  ///< nv; base joints from odometry (world x, y, θ)
  Eigen::VectorXd v;  ///< nv
  /// Measured leg lengths, m, in ControllerConfig::wheels order; empty = not measured (the leg
  /// admittance then runs open loop on its own desired lengths).
  Eigen::VectorXd leg_length;
};

/// What the controller tracks. Sized by Controller::MakeReferences; filled by Activate.
struct References {
  std::array<SE3Trajectory, kNumSides> tcp;              ///< desired TCP frames (world)
  SE3Trajectory torso;                                   ///< desired torso frame (world)
  Eigen::Vector3d base_pose_W{Eigen::Vector3d::Zero()};  ///< desired (x, y, θ), m and rad
  /// Rate of base_pose_W (ẋ, ẏ, θ̇) while a goal moves it: commanded to the base as a
  /// feed-forward velocity beside the admittance's (control law §7), so that the base follows
  /// its own trajectory without the stiction meant for interaction forces holding it back.
  Eigen::Vector3d base_rate_W{Eigen::Vector3d::Zero()};
  Eigen::VectorXd q_posture;  ///< nv: joint posture; for position-controlled joints q_r (§8)
  /// nv: 1 where the joint posture spring acts on q_posture (§11; Activate sets it per
  /// ControllerConfig::hold_posture, a posture goal sets its joints), 0 where it does not.
  Eigen::VectorXd posture_active;
  Obstacles obstacles;  ///< world obstacles to avoid (§6); count = 0: none
};

/// Per-step diagnostics.
struct Diagnostics {
  std::array<TaskReport, kNumTasks> tasks{};
  std::array<double, kNumSides> tcp_position_error{};      ///< m
  std::array<double, kNumSides> tcp_rotation_error{};      ///< rad
  std::array<double, kNumSides> manipulability{};          ///< √det(J_s J_sᵀ)
  Eigen::Vector3d base_wrench_P{Eigen::Vector3d::Zero()};  ///< τ_b in the platform frame
  bool base_at_rest{true};                                 ///< virtual stiction holds the base
  int saturated_joints{0};         ///< joints clipped at their effort limit this step
  double max_effort_ratio{0.0};    ///< max |τ_i| / limit_i before clipping
  int limit_rows_in_projector{0};  ///< end-stop rows of the continuous projector
  /// Activation of each arm's ∇m row in the continuous projector (0 = not in it).
  std::array<double, kNumSides> manipulability_activation{};
  double excess_power{0.0};  ///< Π of this step (Controller::excess_power()), W
  double tank_energy{0.0};   ///< energy tank T after this step, J (ControllerConfig::energy_tank)
  double tank_blend{0.0};    ///< β of this step: 0 = the projected law, 1 = unprojected
  double potential_energy{0.0};  ///< Controller::PotentialEnergy() of this step, J
  /// Controller::CollisionPotentialEnergy() of this step, J (0 without a collision model)
  double collision_potential_energy{0.0};
  CollisionDiagnostics self_collision;  ///< hull pairs (HullSet indices), min distance (§5)
  CollisionDiagnostics obstacles;       ///< (hull, obstacle index) pairs (§6)
  MobileBaseDiagnostics base;           ///< ICR, implied steering rates, leg lengths (§7)
};

/// Output of one step.
struct Command {
  Command() = default;
  Command(int nv, int num_position_controlled, int num_wheels = 0)
      : tau(Eigen::VectorXd::Zero(nv)),
        position(Eigen::VectorXd::Zero(num_position_controlled)),
        velocity(Eigen::VectorXd::Zero(num_position_controlled)),
        leg_velocity(Eigen::VectorXd::Zero(num_wheels)) {}
  /// nv torques, Nm or N; zero on the base joints and the position-controlled joints.
  Eigen::VectorXd tau;
  /// Base velocity (v_x, v_y, ω) in the platform frame, m/s and rad/s.
  Eigen::Vector3d base_velocity_P{Eigen::Vector3d::Zero()};
  /// Position commands of the position-controlled joints (config order), rad.
  Eigen::VectorXd position;
  /// Their velocities, rad/s.
  Eigen::VectorXd velocity;
  /// Leg velocity commands (ControllerConfig::wheels order, + = outward), m/s; zero without
  /// wheels or with legs.weight = 0.
  Eigen::VectorXd leg_velocity;
  Diagnostics diagnostics;
};

/// Stages of Step that the optional stage timer separates (for the benchmark).
enum class Stage : int {
  kDynamics,        ///< FK, M, g, TCP and torso Jacobians
  kFactorisation,   ///< M̃ and its tree LᵀDL, M̃⁻¹ Jᵀ, J M̃⁻¹ Jᵀ
  kProjector,       ///< level-1 projector (12 × 12 factorisation)
  kCartesian,       ///< both TCP impedances incl. damping design
  kTorso,           ///< torso-frame impedance incl. damping design
  kBasePose,        ///< base pose impedance
  kPosture,         ///< joint posture
  kManipulability,  ///< both arms
  kJointLimits,     ///< end stops and their continuous projector
  kProjection,      ///< N applied to level 2 and the null-space damping
  kCollision,       ///< self-collision and obstacle avoidance (when configured)
  kAdmittance,      ///< base and neck admittances (incl. ICR and legs), saturation
  kCount
};
inline constexpr int kNumStages = static_cast<int>(Stage::kCount);
/// Stable lower-case name of a stage.
[[nodiscard]] const char* StageName(Stage stage) noexcept;

/// Per-stage thread-CPU time of the last Step, filled only when a timer is attached
/// (Controller::SetStageTimer); with none attached the hooks cost one null test per stage.
struct StageTimer {
  std::array<double, kNumStages> ns{};  ///< thread-CPU time of each stage in the last Step, ns
};

/// Result of a step.
enum class Status : std::uint8_t {
  kOk,
  kNotActive,         ///< Activate was not called; command untouched
  kInvalidState,      ///< wrong size or non-finite q, q̇ or time
  kNumericalFailure,  ///< M̃ not positive definite
  kNonFiniteCommand,  ///< a torque, position or velocity command came out non-finite
};
// On kInvalidState, kNumericalFailure and kNonFiniteCommand the command keeps its previous
// torques and position commands and its base velocity is set to zero (kNonFiniteCommand: the leg
// velocities too); the caller is expected to go to FAULT.
[[nodiscard]] const char* ToString(Status status) noexcept;

class StageClock;  // controller.cpp: fills a StageTimer

/// A plug-in task in the controller, with its task table id; copying clones the task.
struct PluginTask {
  PluginTask(TaskId task_id, std::unique_ptr<NullSpaceTask> t) : id(task_id), task(std::move(t)) {}
  PluginTask(const PluginTask& other) : id(other.id), task(other.task->Clone()) {}
  PluginTask& operator=(const PluginTask& other) {
    if (this != &other) {
      id = other.id;
      task = other.task->Clone();
    }
    return *this;
  }
  PluginTask(PluginTask&&) noexcept = default;
  PluginTask& operator=(PluginTask&&) noexcept = default;
  ~PluginTask() = default;

  TaskId id;
  std::unique_ptr<NullSpaceTask> task;
};

/// The whole-body controller. One instance per robot; not thread-safe (one control thread).
class Controller {
 public:
  /// What Configure fixes and no step changes: the configuration, sizes, coordinate indices,
  /// masks, which tasks this robot has (Pinocchio's Model to the step's Data).
  struct Structure {
    ControllerConfig config;
    int nv{0};
    std::array<int, kNumSides> tcp_frame{-1, -1};
    int torso_frame{-1};
    /// The coordinates where each TCP Jacobian can be nonzero (its frame's ancestors).
    std::array<std::vector<int>, kNumSides> tcp_support;
    std::array<bool, kNumSides> has_tcp{false, false};
    std::array<bool, kNumSides> has_arm{false, false};        ///< manipulability of that arm
    std::array<std::vector<int>, kNumSides> arm_coordinates;  ///< ControllerConfig::arm_joints
    bool has_collision{false};
    bool has_base{false};
    std::array<int, 3> base{-1, -1, -1};  ///< coordinates of base x, y, θ
    std::vector<int> pc;                  ///< position-controlled coordinates (config order)
    Eigen::VectorXd torque_mask;          ///< 1 on torque-controlled coordinates
    Eigen::VectorXd damping_mask;         ///< null-space damping: torque joints without fingers
  };

  /// Overwritten by every step before it is read: sized at Configure, never resized (the step
  /// allocates nothing), and holding the last step's results for the accessors.
  struct Scratch {
    ParameterSet p;  ///< the parameters in force at this step
    /// M̃ lives in mt_ws->M and is factorised there by the tree LᵀDL (only M, the factor's
    /// pattern and values, and M_llt of that workspace are used).
    std::optional<Workspace> mt_ws;
    MassMatrixFactor Mt_factor;
    Matrix12Xd J_tcp;
    MatrixX12d Minv_JtcpT;
    Matrix12d G_tcp{Matrix12d::Zero()};
    Matrix6Xd J_torso;
    Eigen::Matrix<double, Eigen::Dynamic, 6> Minv_JtorsoT;
    Matrix12Xd rows;                              ///< J_tcp M̃⁻¹ (tree solve scratch)
    Matrix6Xd torso_rows;                         ///< scratch of the torso's inverse inertia
    Matrix6d Lambda_inv_torso{Matrix6d::Zero()};  ///< J_torso M̃⁻¹ J_torsoᵀ
    Eigen::VectorXd tau_level1;
    Eigen::VectorXd tau_level2;
    Eigen::VectorXd tau_rest;
    Eigen::VectorXd tau_rest_raw;    ///< tau_rest before projection (rest_torque())
    Eigen::VectorXd v_null;          ///< Nᵀ q̇, the null-space velocity of level 1
    Eigen::VectorXd tau_base_drive;  ///< level-2 damping on q̇ minus on Nᵀ q̇ (base rows used)
    Eigen::VectorXd tau_constraint;  ///< end stops (+ manipulability), outside N_c
    Eigen::VectorXd tau_damping;
    Eigen::VectorXd tau_unprojected;  ///< the level-1/2 task torques without N, N_c (tank)
    Eigen::VectorXd tau_task;
    Eigen::VectorXd tau_cmd;
    Eigen::VectorXd posture_activation;  ///< the joint posture's a_i of this step (nv)
    double excess_power{0.0};
    double spring_power{0.0};        ///< Σ q̇ᵀ τ_spring of the last step
    Eigen::VectorXd neck_q_before;   ///< memory's neck_q at the start of the step (for a failure)
    Eigen::VectorXd neck_qd_before;  ///< and its neck_qd
  };

  /// What one step leaves for the next: set by Activate, carried by Step (restored where a step
  /// fails). The tasks that integrate something keep theirs (the note on the tasks in the private
  /// members).
  struct Memory {
    bool active{false};
    double last_time{0.0};
    bool have_last_time{false};
    Eigen::Vector3d base_velocity_W{Eigen::Vector3d::Zero()};  ///< admittance state (world)
    Eigen::VectorXd neck_q;                                    ///< position-controlled joints' q_d
    Eigen::VectorXd neck_qd;                                   ///< their q̇_d
    double tank_energy{0.0};  ///< J (ControllerConfig::energy_tank)
  };

  /// Resolves names, sizes every buffer. Throws ModelError naming any unknown joint or frame,
  /// std::invalid_argument for inconsistent configuration (std::logic_error only if a
  /// factorisation pattern breaks CheckFactorPattern, which a Model's cannot).
  static Controller Configure(const Model& model, const ControllerConfig& config);

  [[nodiscard]] References MakeReferences() const;
  [[nodiscard]] Command MakeCommand() const;
  /// A state sized for this controller; leg_length holds one NaN per wheel module ("not
  /// measured") until a sensor sample fills it.
  [[nodiscard]] RobotState MakeState() const {
    RobotState state(structure_.nv);
    state.leg_length.setConstant(mobile_base_.num_wheels(),
                                 std::numeric_limits<double>::quiet_NaN());
    return state;
  }

  /// Latches the measured state: desired TCP and torso frames, base pose and posture become the
  /// measured ones; base admittance at rest; neck position commands = measured; end-stop
  /// activations set without rate limit. Allocation-free.
  /// \return kInvalidState for a bad state (nothing changes), else kOk
  Status Activate(const Model& model, const RobotState& state, const RampedParameters& params,
                  Workspace& ws, References& references) noexcept;

  /// One control cycle: τ = g + τ_c + N_c (τ_tcp + N τ_rest) − N D_n Nᵀ q̇ with τ_c the end
  /// stops and manipulability potentials and N_c their continuous projector (limits_above_tcp;
  /// else τ = g + τ_tcp + N (τ_c + N_c τ_rest) − N D_n Nᵀ q̇), control law §3, §4, §9–§11; then
  /// the admittances (§7, §8) and saturation.
  /// \param ws rigid-body workspace of `model` (overwritten)
  /// \param command output (sized by MakeCommand)
  Status Step(const Model& model, const RobotState& state, const References& references,
              const RampedParameters& params, Workspace& ws, Command& command) noexcept;

  /// Current M̃ (after a Step), nv × nv; for tests and diagnostics.
  [[nodiscard]] const Eigen::MatrixXd& Mt() const noexcept { return scratch_.mt_ws->M; }
  /// Sum of the potentials of the hierarchy's tasks in the last Step (Cartesian, torso, base
  /// pose, posture, end stops, manipulability), J. With ½ q̇ᵀ M q̇ it is the storage function of
  /// the closed loop under gravity compensation (passivity test), and the E of excess_power().
  /// Without the collision tasks (CollisionPotentialEnergy) and the admittances' storage.
  [[nodiscard]] double PotentialEnergy() const noexcept;
  /// The potentials of self-collision and obstacle avoidance in the last Step that reached the
  /// collision tasks (§5, §6), J; 0 without a collision model. The tasks sit above the
  /// hierarchy, unprojected, and their torque is −∂/∂q of this plus the pairs' damping (while
  /// the hulls' cores are apart). So on the torque-controlled joints, with the gains constant
  /// and the obstacles still, adding it to the E of excess_power() adds only that damping's
  /// power (≤ 0) to dE/dt. Its base and neck components go to the admittances, whose storage
  /// neither function counts.
  [[nodiscard]] double CollisionPotentialEnergy() const noexcept {
    return structure_.has_collision ? self_collision_.Energy() + obstacles_.Energy() : 0.0;
  }
  /// Attaches a stage timer (nullptr detaches; the default). Not owned; must outlive its use.
  void SetStageTimer(StageTimer* timer) noexcept { timer_ = timer; }
  /// The level-1 projector of the last Step.
  [[nodiscard]] const TaskSpaceProjector& projector() const noexcept { return projector_; }
  /// Stacked TCP Jacobian of the last Step (12 × nv, right rows 0–5, left 6–11).
  [[nodiscard]] const Matrix12Xd& tcp_jacobian() const noexcept { return scratch_.J_tcp; }
  /// The Cartesian impedance of one TCP (its spring wrench and energy of the last Step).
  [[nodiscard]] const SpatialImpedanceTask& cartesian(Side side) const noexcept {
    return cartesian_[static_cast<std::size_t>(side)];
  }
  /// Coordinate indices of the position-controlled joints (config order).
  [[nodiscard]] const std::vector<int>& position_controlled() const noexcept {
    return structure_.pc;
  }
  /// True for a configured base.
  [[nodiscard]] bool has_base() const noexcept { return structure_.has_base; }
  /// Mask (nv) of torque-controlled coordinates.
  [[nodiscard]] const Eigen::VectorXd& torque_mask() const noexcept {
    return structure_.torque_mask;
  }
  [[nodiscard]] int nv() const noexcept { return structure_.nv; }
  /// The robot's hulls as placed in the last Step (empty without a collision model).
  [[nodiscard]] const HullSet& hulls() const noexcept { return hulls_; }
  /// Priority level of a task in this configuration, as rwbc/diagnostics reports it: 0 = above
  /// level 1 (the TCP impedances act in its null space: end stops and the manipulability
  /// constraint with limits_above_tcp), 1 = superposed unprojected (gravity, the TCPs, collision
  /// avoidance, the base and leg admittances' own terms), 2 = in the null space of level 1.
  [[nodiscard]] int PriorityLevel(TaskId id) const noexcept;

  /// Torque terms of the last Step (nv each), for energy accounting: the applied task torque
  /// is level1_torque() + level2_torque() + damping_torque() + joint_damping_torque() (+ collision,
  /// gravity, clipping).
  /// \return level 1: Σ TCP impedances, before N_c
  [[nodiscard]] const Eigen::VectorXd& level1_torque() const noexcept {
    return scratch_.tau_level1;
  }
  /// \return torso, base pose and posture before any projection (damping per
  /// ControllerConfig::nullspace_velocity_damping)
  [[nodiscard]] const Eigen::VectorXd& rest_torque() const noexcept {
    return scratch_.tau_rest_raw;
  }
  /// \return end stops (and manipulability as a constraint), unprojected
  [[nodiscard]] const Eigen::VectorXd& constraint_torque() const noexcept {
    return scratch_.tau_constraint;
  }
  /// \return everything of levels 1 and 2 but level1_torque(): total − level 1, after N and N_c
  [[nodiscard]] const Eigen::VectorXd& level2_torque() const noexcept {
    return scratch_.tau_level2;
  }
  /// \return the null-space damping −N D_n Nᵀ q̇
  [[nodiscard]] const Eigen::VectorXd& damping_torque() const noexcept {
    return scratch_.tau_damping;
  }
  /// −γ D q̇ of the posture (posture.joint_damping_fraction), superposed unprojected.
  [[nodiscard]] const Eigen::VectorXd& joint_damping_torque() const noexcept {
    return posture_.joint_damping();
  }
  /// Excess power of the last Step, Π = q̇ᵀ τ − Σ q̇ᵀ τ_spring (τ without gravity and collision
  /// tasks; the springs of PotentialEnergy(), references frozen), W: on the rigid-body model the
  /// rate dE/dt of E = ½ q̇ᵀ M q̇ + PotentialEnergy(). Unprojected, the tasks' damping keeps it
  /// ≤ 0; Π > 0 is power the projection injects (a passivity observer).
  [[nodiscard]] double excess_power() const noexcept { return scratch_.excess_power; }
  /// Energy in the tank after the last Step, J (0 without ControllerConfig::energy_tank).
  /// The output (torque, report, energy, spring power) of task \p id at the last step, nullptr
  /// if this robot has no such task.
  [[nodiscard]] const TaskOutput* Output(TaskId id) const noexcept;
  [[nodiscard]] double tank_energy() const noexcept { return memory_.tank_energy; }

 private:
  Controller() = default;
  // The stages of Configure, in order. ConfigureCoordinates returns the hand-joint mask.
  Eigen::VectorXd ConfigureCoordinates(const Model& model);
  void ConfigureTasks(const Model& model, const Eigen::VectorXd& hand_mask);
  void AllocateScratch(const Model& model, int num_limit_rows);
  void UpdateExcessPower(const RobotState& state) noexcept;
  /// The energy tank's step (ControllerConfig::energy_tank): blends tau_task_ and returns β.
  double UpdateEnergyTank(const RobotState& state, const References& references,
                          double dt) noexcept;
  void TaskJacobians(const Model& model, const Workspace& ws) noexcept;
  bool Kinematics(const Model& model, const RobotState& state, const ParameterSet& p, Workspace& ws,
                  StageClock* clock = nullptr) noexcept;
  // The stages of Step, in order.
  void ComputeLevel1(const TaskContext& ctx, const References& references, double time,
                     Diagnostics& diag, StageClock& clock) noexcept;
  void ComputeLevel2(const TaskContext& ctx, const RobotState& state, const References& references,
                     double dt, Diagnostics& diag, StageClock& clock) noexcept;
  void ComputePosture(const TaskContext& ctx, const TaskContext& ctx_null,
                      const References& references, bool base_drive) noexcept;
  bool ComposeHierarchy(const RobotState& state, const References& references, double dt,
                        Diagnostics& diag, StageClock& clock) noexcept;
  bool ComputeSafety(const TaskContext& ctx, const References& references, Diagnostics& diag,
                     StageClock& clock) noexcept;
  [[nodiscard]] PoseSample TorsoReference(const RobotState& state,
                                          const References& references) const noexcept;
  void AddIcrForce(const RobotState& state, const References& references,
                   Diagnostics& diag) noexcept;
  void UpdateBaseAdmittance(const RobotState& state, const References& references, double dt,
                            Command& command, Diagnostics& diag) noexcept;
  void UpdateNeckAdmittance(const Model& model, const References& references, double dt,
                            Command& command) noexcept;
  Status Saturate(const Model& model, Command& command, Diagnostics& diag,
                  StageClock& clock) noexcept;
  bool StateValid(const RobotState& state) const noexcept;

  Structure structure_;
  Scratch scratch_;
  Memory memory_;

  // The tasks: each holds its own configuration, its output of the last step and, where it has
  // one, its state (the end stops' activations, the base admittance's ICR and legs).
  GravityTask gravity_;
  std::array<SpatialImpedanceTask, kNumSides> cartesian_;
  SpatialImpedanceTask torso_;
  BasePoseTask base_pose_;
  JointPostureTask posture_;
  JointLimitTask limits_;
  std::array<ManipulabilityTask, kNumSides> manipulability_;
  HullSet hulls_;
  SelfCollisionTask self_collision_;
  ObstacleTask obstacles_;
  MobileBase mobile_base_;  ///< ICR and leg repulsion (no wheels = inactive)
  /// The plug-in level-2 tasks of the task table (those with a factory), in table order.
  std::vector<PluginTask> plugins_;

  // Projection.
  TaskSpaceProjector projector_;
  ContinuousProjector continuous_;

  StageTimer* timer_{nullptr};  ///< not owned; null: no timing
};

}  // namespace rwbc::core
