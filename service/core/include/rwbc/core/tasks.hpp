#pragma once
/// \file
/// The controller's tasks (control law §2, §9, §10, §11). Each fills a preallocated torque vector
/// (size nv) and reports its torque norm and whether it is active. None allocates in Compute.

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <array>
#include <utility>
#include <vector>

#include "rwbc/core/algorithms.hpp"
#include "rwbc/core/damping.hpp"
#include "rwbc/core/model.hpp"
#include "rwbc/core/params.hpp"
#include "rwbc/core/trajectory.hpp"

namespace rwbc::core {

/// Activity of one task in one step, for diagnostics.
struct TaskReport {
  double torque_norm{0.0};  ///< ‖τ_task‖₂ (before projection), Nm
  bool active{false};
};

/// What every task fills in each step, preallocated (size nv): its torque, its report, and for a
/// task with a spring the spring's potential energy and power. The controller's potential energy
/// and passivity observer sum these over the task table (control law §13).
class TaskOutput {
 public:
  [[nodiscard]] const Eigen::VectorXd& torque() const noexcept { return tau_; }
  [[nodiscard]] const TaskReport& report() const noexcept { return report_; }
  /// The spring's potential energy at the last Compute, J (0 for a task without a spring).
  [[nodiscard]] double Energy() const noexcept { return energy_; }
  /// Power of the task's spring alone on the last step's velocity, −∂V/∂q q̇ (references
  /// frozen), W: Controller::excess_power()'s account.
  [[nodiscard]] double SpringPower() const noexcept { return spring_power_; }

 protected:
  TaskOutput() = default;
  explicit TaskOutput(Eigen::VectorXd tau) : tau_(std::move(tau)) {}

  Eigen::VectorXd tau_;
  TaskReport report_;
  double energy_{0.0};
  double spring_power_{0.0};
};

/// Factorisation of M̃ = blkdiag(M_b, M_ub) (control law §3). M̃ keeps the kinematic tree's
/// sparsity pattern, so it is factorised with the tree LᵀDL of FactorizeMassMatrix on a
/// workspace of its own whose M holds M̃. Solves allocate nothing.
class MassMatrixFactor {
 public:
  MassMatrixFactor() = default;
  /// Binds the model and the workspace whose factor_d and factor_l (or M_llt) hold the factor of M̃.
  void Bind(const Model& model, const Workspace& ws) noexcept {
    model_ = &model;
    ws_ = &ws;
  }
  /// B ← M̃⁻¹ B, B nv × k (a vector, a matrix or a column block of one).
  /// \warning the bound workspace must hold the factor of the current M̃.
  void solveInPlace(Eigen::Ref<Eigen::MatrixXd> B) const noexcept {
    SolveMassMatrix(*model_, *ws_, B);
  }
  /// jᵀ M̃⁻¹ j (half a solve). \param scratch nv, overwritten
  [[nodiscard]] double InverseQuadraticForm(const Eigen::Ref<const Eigen::VectorXd>& j,
                                            Eigen::Ref<Eigen::VectorXd> scratch) const noexcept {
    return core::InverseQuadraticForm(*model_, *ws_, j, scratch);
  }

 private:
  const Model* model_{nullptr};
  const Workspace* ws_{nullptr};
};

/// What every task reads in one step. The rigid-body workspace must hold ForwardKinematics,
/// M(q) and g(q) of the current q; Mt_llt is the factor of M̃ = blkdiag(M_b, M_ub) (the name
/// is kept from the dense-Cholesky version: `ctx.Mt_llt.solveInPlace(x)` gives M̃⁻¹ x).
struct TaskContext {
  const Model& model;
  const Workspace& ws;
  const Eigen::MatrixXd& Mt;                  ///< M̃, nv × nv
  const MassMatrixFactor& Mt_llt;             ///< factor of M̃
  const Eigen::Ref<const Eigen::VectorXd> q;  ///< nv
  const Eigen::Ref<const Eigen::VectorXd> v;  ///< nv
  const ParameterSet& p;                      ///< parameters in force this step
  double dt{1e-3};                            ///< s
  /// The measured q̇ when v is another velocity (the null-space velocity Nᵀ q̇ the level-2
  /// damping may act on), for SpringPower(); nullptr: v is q̇.
  const Eigen::VectorXd* q_dot{nullptr};
  [[nodiscard]] Eigen::Ref<const Eigen::VectorXd> measured_v() const noexcept {
    return q_dot != nullptr ? Eigen::Ref<const Eigen::VectorXd>(*q_dot) : v;
  }
};

/// Gravity compensation τ = g(q) on the torque-controlled joints.
class GravityTask : public TaskOutput {
 public:
  GravityTask() = default;
  /// \param torque_mask nv, 1 for torque-controlled coordinates, 0 otherwise
  explicit GravityTask(const Eigen::VectorXd& torque_mask)
      : TaskOutput(torque_mask), mask_(torque_mask) {}
  void Compute(const TaskContext& ctx) noexcept;

 private:
  Eigen::VectorXd mask_;
};

/// Parameter ids of one spatial impedance.
struct SpatialGainIds {
  ParamId stiffness_translational{};
  ParamId stiffness_rotational{};
  ParamId damping_ratio{};
  ParamId weight{};
  ParamId max_force{};
  bool has_max_force{false};
};

/// Spatial impedance of a frame on SE(3) (control law §2): translational spring with stiffness
/// fixed in the desired frame, f = −R_d K_t R_dᵀ (p − p_d) (isotropic gains here, so no extra
/// moment); rotational quaternion spring with R_e = Rᵀ R_d = (η, ε),
/// m_E = 2 (η I − [ε]×)ᵀ K_o ε in the TCP frame, m = R m_E in world; damping
/// −Jᵀ D (J q̇ − ẋ_d) with D from §1 on Λ = (J M̃⁻¹ Jᵀ + ε² I)⁻¹ and
/// K = blkdiag(R_d K_t R_dᵀ, R K_o Rᵀ). Used for both TCPs (level 1) and the torso frame (§11).
class SpatialImpedanceTask : public TaskOutput {
 public:
  SpatialImpedanceTask() = default;
  SpatialImpedanceTask(int nv, int frame, SpatialGainIds ids)
      : TaskOutput(Eigen::VectorXd::Zero(nv)), frame_(frame), ids_(ids) {}

  /// \param J_WF frame Jacobian, 6 × nv, world-aligned at the frame origin
  /// \param Lambda_inv J M̃⁻¹ Jᵀ, 6 × 6
  /// \param desired desired frame and twist (world)
  void Compute(const TaskContext& ctx, const Eigen::Ref<const Matrix6Xd>& J_WF,
               const Matrix6d& Lambda_inv, const PoseSample& desired) noexcept;

  [[nodiscard]] int frame() const noexcept { return frame_; }
  /// Spring wrench [f; m] in world of the last step (before damping), N and Nm.
  [[nodiscard]] const Vector6d& spring_wrench_W() const noexcept { return wrench_; }
  /// ‖p − p_d‖ of the last step, m.
  [[nodiscard]] double position_error() const noexcept { return position_error_; }
  /// Rotation angle of Rᵀ R_d of the last step, rad.
  [[nodiscard]] double rotation_error() const noexcept { return rotation_error_; }
  // Energy(): Spring potential of the last step, J: w (V_t + 2 k_r ‖ε‖²), V_t = ½ k_t ‖Δp‖²,
  // continued linearly beyond the force saturation (so that −∂V/∂p is the saturated force).

 private:
  int frame_{-1};
  SpatialGainIds ids_{};
  Vector6d wrench_{Vector6d::Zero()};
  DampingDesign6 damping_;
  double position_error_{0.0};
  double rotation_error_{0.0};
};

/// Rotational quaternion spring moment in the frame F (control law §2):
/// m_E = 2 (η I − [ε]×)ᵀ K_o ε with (η, ε) the unit quaternion of R_e = R_WFᵀ R_WD.
[[nodiscard]] Eigen::Vector3d QuaternionSpringMoment(const Eigen::Matrix3d& R_WF,
                                                     const Eigen::Matrix3d& R_WD,
                                                     const Eigen::Matrix3d& K_o) noexcept;

/// Base pose impedance on the virtual base joints (x, y, θ in world; control law §11):
/// f = −k_t (p_xy − p_d), m = k_θ sin(wrap(θ_d − θ)) (the planar quaternion spring),
/// damping 2ζ√(k m_b) per axis (Λ = M_b on the base block of M̃).
class BasePoseTask : public TaskOutput {
 public:
  BasePoseTask() = default;
  BasePoseTask(int nv, std::array<int, 3> base)
      : TaskOutput(Eigen::VectorXd::Zero(nv)), base_(base) {}
  /// \param desired (x, y, θ) desired base pose in world, m and rad
  void Compute(const TaskContext& ctx, const Eigen::Vector3d& desired) noexcept;
  // Energy(): w (½ k_t ‖Δp_xy‖² + k_θ (1 − cos Δθ)) of the last step, J.

 private:
  std::array<int, 3> base_{-1, -1, -1};
};

/// Joint posture spring τ_i = −k_i (q_i − q_d,i) − D_i q̇_i with D_i = 2ζ√(k_i M̃_ii)
/// ([chosen]: the diagonal of M̃ as effective inertia), on a mask of joints (control law §11).
class JointPostureTask : public TaskOutput {
 public:
  JointPostureTask() = default;
  /// \param mask nv, 1 where the posture acts
  /// \param hand_mask nv, 1 for finger joints (their own stiffness)
  JointPostureTask(const Eigen::VectorXd& mask, const Eigen::VectorXd& hand_mask)
      : TaskOutput(Eigen::VectorXd::Zero(mask.size())),
        mask_(mask),
        hand_mask_(hand_mask),
        tau_joint_(Eigen::VectorXd::Zero(mask.size())) {}
  void Compute(const TaskContext& ctx, const Eigen::Ref<const Eigen::VectorXd>& q_desired) noexcept;
  /// The joint damping −γ w D q̇ (γ = posture.joint_damping_fraction, D the posture damping) on
  /// ctx.v, into joint_damping(): dissipative for any q̇, applied unprojected (control law §11).
  void ComputeJointDamping(const TaskContext& ctx) noexcept;
  [[nodiscard]] const Eigen::VectorXd& joint_damping() const noexcept { return tau_joint_; }
  // Energy(): w Σ ½ k_i (q_i − q_d,i)² of the last step, J.

 private:
  Eigen::VectorXd mask_;
  Eigen::VectorXd hand_mask_;
  Eigen::VectorXd tau_joint_;
};

/// A joint-limit row r·q ∈ [lower, upper] (a single joint: r = e_i; Justin's torso:
/// q1 + q2 ∈ [0, 135°]).
struct LimitRow {
  std::array<int, 3> coordinate{-1, -1, -1};  ///< up to three terms
  std::array<double, 3> coefficient{0.0, 0.0, 0.0};
  int terms{0};
  double lower{0.0};  ///< rad or m
  double upper{0.0};  ///< rad or m
};

/// Joint end stops (control law §9): in the band q_a inside a limit, s = (q_min + q_a − r·q)/q_a,
/// τ = +τ_max s² rᵀ (mirrored at the upper limit), s clipped to [0, 1]; damping from §1 with
/// k = (2τ_max/q_a) s and λ = 1/(r M̃⁻¹ rᵀ). Also provides the rows and activations for the
/// continuous projector (§4): activation s_a = clip((q_a − d)/(q_a/2), 0, 1) with d the distance
/// to the limit, a = 6s⁵ − 15s⁴ + 10s³, rate-limited to |ȧ| ≤ 1/T.
class JointLimitTask : public TaskOutput {
 public:
  JointLimitTask() = default;
  JointLimitTask(int nv, std::vector<LimitRow> rows);

  void Compute(const TaskContext& ctx) noexcept;
  /// Sets the projector activations to their targets without rate limit (on activation).
  void ResetActivations(const TaskContext& ctx) noexcept;

  /// Rows with a > 0 for the continuous projector: transposes (nv × k), M̃⁻¹ rᵀ (nv × k) and
  /// activations (k), k = active_rows().
  [[nodiscard]] Eigen::Ref<const Eigen::MatrixXd> active_JT() const noexcept {
    return JT_.leftCols(k_);
  }
  [[nodiscard]] Eigen::Ref<const Eigen::MatrixXd> active_Minv_JT() const noexcept {
    return Minv_JT_.leftCols(k_);
  }
  [[nodiscard]] Eigen::Ref<const Eigen::VectorXd> active_activation() const noexcept {
    return a_active_.head(k_);
  }
  [[nodiscard]] int active_rows() const noexcept { return k_; }
  [[nodiscard]] int num_rows() const noexcept { return static_cast<int>(rows_.size()); }
  // Energy(): w Σ τ_max q_a s³/3 of the last step (continued linearly for s > 1), J.

 private:
  double RowValue(const LimitRow& row, const Eigen::Ref<const Eigen::VectorXd>& x) const noexcept;
  double TargetActivation(const LimitRow& row, double value, double band) const noexcept;

  std::vector<LimitRow> rows_;
  std::vector<double> activation_;  // per row, rate-limited
  Eigen::MatrixXd JT_;              // nv × rows
  Eigen::MatrixXd Minv_JT_;         // nv × rows
  Eigen::VectorXd a_active_;
  Eigen::VectorXd col_;  // nv scratch
  int k_{0};
};

/// Arm manipulability avoidance (control law §10): m = √det(J_s J_sᵀ) of the arm's TCP Jacobian
/// columns with the angular rows scaled by a length ℓ; analytic ∂m/∂q_k = m tr(∂J_s/∂q_k J_s⁺)
/// from ∂J_i/∂q_k = [z_k × J_v,i; z_k × z_i] (k ≤ i), [z_i × J_v,k; 0] (k > i); potential
/// V = (k_m/3)(1 − μ)³, μ = m/m_on < 1 ([chosen], normalised), τ = k_m (1 − μ)² ∇μ, damped
/// along j = ∇μ with the 1-D design of §1 (k = 2 k_m (1 − μ)).
///
/// Also provides j = ∇μ as a unilateral row of the continuous projector (§4) with activation
/// a = smoothstep((m_on − m)/(m_on − m₀)), rate-limited to |ȧ| ≤ 1/T
/// (manipulability.activation_time): with the row fully active, the torques passed through the
/// projector (the TCP impedances) cannot accelerate along ∇μ, only the potential above it can.
///
/// m₀ (manipulability.threshold, the 15 % quantile of §10) is where the row is fully active;
/// the potential and the row start a little above it, at m_on = onset_factor · m₀ [chosen], so
/// that an arm pulled towards a goal outside the workspace stays above m₀. A step goal about
/// 2 m away flings the arm: m fell by 0.7 m₀ in 10 ms in the far-goal tests. So [chosen]:
///   - the row's activation is evaluated at m + T_p min(0, ṁ) (manipulability.anticipation_time):
///     a fast-falling m activates the row early, a slow reach sees the band only at m_on;
///   - the activation rate limit is 0.01 s (manipulability.activation_time), shorter than the
///     0.1–0.3 s of control law §4: at 0.05 s the row was at 0.6 when m turned;
///   - while the row is active, a one-sided damper −a λ r min(0, ∇μ q̇) ∇μ (λ = 1/(∇μ M̃⁻¹ ∇μᵀ),
///     r = manipulability.brake_rate) decelerates a falling m at the rate a r. Its power is
///     −a λ r (∇μ q̇)² ≤ 0: dissipative. The row itself removes the TCP damping along ∇m, which
///     was braking; without the damper, anticipation and a faster activation went deeper.
///     The controller adds it unprojected with the row (limits_above_tcp, the default); with
///     limits_above_tcp false it passes through N with the rest of level 2, and its power then
///     has no sign.
class ManipulabilityTask : public TaskOutput {
 public:
  static constexpr int kArmJoints = 7;
  ManipulabilityTask() = default;
  /// \param arm coordinates of the arm joints from shoulder to wrist
  ManipulabilityTask(int nv, std::array<int, kArmJoints> arm)
      : TaskOutput(Eigen::VectorXd::Zero(nv)),
        arm_(arm),
        grad_(Eigen::VectorXd::Zero(nv)),
        Minv_j_(Eigen::VectorXd::Zero(nv)) {}

  /// \param J_WF TCP Jacobian of this arm, 6 × nv, world-aligned
  /// \param row_in_projector the ∇μ row goes into the continuous projector
  ///        (ControllerConfig::manipulability_constraint); the damper acts only then
  void Compute(const TaskContext& ctx, const Eigen::Ref<const Matrix6Xd>& J_WF,
               bool row_in_projector) noexcept;
  /// Sets the projector activation to its target without rate limit (on activation).
  void ResetActivation(const TaskContext& ctx, const Eigen::Ref<const Matrix6Xd>& J_WF) noexcept;

  /// m and ∂m/∂q (nv) of a Jacobian (exposed for tests). \param grad output, nv
  static double Manipulability(const Eigen::Ref<const Matrix6Xd>& J_WF,
                               const std::array<int, kArmJoints>& arm, double length_scale,
                               Eigen::Ref<Eigen::VectorXd> grad) noexcept;

  [[nodiscard]] double manipulability() const noexcept { return m_; }
  // Energy(): w (k_m/3)(1 − μ)³ for μ < 1 of the last step, J.
  /// Rate-limited activation a ∈ [0, 1] of the projector row after the last step.
  [[nodiscard]] double activation() const noexcept { return activation_; }
  /// The projector row j = ∇μ as a column (nv, 1/rad); valid while activation() > 0.
  [[nodiscard]] const Eigen::VectorXd& row_T() const noexcept { return grad_; }
  /// M̃⁻¹ jᵀ (nv); valid while activation() > 0.
  [[nodiscard]] const Eigen::VectorXd& Minv_row_T() const noexcept { return Minv_j_; }

 private:
  double TargetActivation(const ParameterSet& p) const noexcept;

  std::array<int, kArmJoints> arm_{};
  Eigen::VectorXd grad_;    // ∇μ = ∇m / m_on
  Eigen::VectorXd Minv_j_;  // M̃⁻¹ ∇μ
  double m_{0.0};
  double m_dot_{0.0};  // ṁ = ∇m q̇
  double activation_{0.0};
};

}  // namespace rwbc::core
