#include "rwbc/core/controller/controller.hpp"

#include <time.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

namespace rwbc::core {

int Controller::PriorityLevel(TaskId id) const noexcept {
  switch (Info(id).placement) {
    case TaskPlacement::kSuperposed:
    case TaskPlacement::kTcp:
      return 1;
    case TaskPlacement::kNullSpace:
      return 2;
    case TaskPlacement::kConstraint: {
      const bool constraint =
          id == TaskId::kJointLimits || structure_.config.manipulability_constraint;
      return constraint && structure_.config.limits_above_tcp ? 0 : 2;
    }
  }
  return 2;
}

const char* StageName(Stage stage) noexcept {
  switch (stage) {
    case Stage::kDynamics:
      return "dynamics";
    case Stage::kFactorisation:
      return "factorisation";
    case Stage::kProjector:
      return "projector";
    case Stage::kCartesian:
      return "cartesian";
    case Stage::kTorso:
      return "torso";
    case Stage::kBasePose:
      return "base_pose";
    case Stage::kPosture:
      return "posture";
    case Stage::kManipulability:
      return "manipulability";
    case Stage::kJointLimits:
      return "joint_limits";
    case Stage::kProjection:
      return "projection";
    case Stage::kCollision:
      return "collision";
    case Stage::kAdmittance:
      return "admittance";
    case Stage::kCount:
      break;
  }
  return "unknown";
}

const char* ToString(Status status) noexcept {
  switch (status) {
    case Status::kOk:
      return "ok";
    case Status::kNotActive:
      return "not active";
    case Status::kInvalidState:
      return "invalid state (size or non-finite value)";
    case Status::kNumericalFailure:
      return "numerical failure (inertia not positive definite)";
    case Status::kNonFiniteCommand:
      return "non-finite command (a task's output overflowed; are the references in range?)";
  }
  return "unknown";
}

namespace {

Pose PoseOf(const Eigen::Isometry3d& X) {
  Pose pose;
  pose.p_W = X.translation();
  pose.q_WF = Eigen::Quaterniond(X.linear()).normalized();
  return pose;
}

std::size_t Slot(TaskId id) { return static_cast<std::size_t>(id); }

double ThreadCpuNs() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return 1e9 * static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec);
}

// X ← Y M̃⁻¹ for the rows Y (R × nv) with M̃ = Lᵀ D L factorised on the tree pattern
// (ws.factor_d, ws.factor_l; FactorizeMassMatrix). Since M̃ is symmetric, Xᵀ = M̃⁻¹ Yᵀ: the
// recurrences of SolveMassMatrix run on whole columns of Y (R contiguous doubles per coordinate),
// so the parent chain is walked once for all right-hand sides instead of once per column.
template <int R>
void SolveRowsOnTree(const Model& model, const Workspace& ws,
                     Eigen::Matrix<double, R, Eigen::Dynamic>& Y) noexcept {
  const int n = model.nv();
  const int* const chain = ws.factor_ancestors.data();
  const int* const begin = ws.factor_begin.data();
  const double* const d = ws.factor_d.data();
  const double* const l = ws.factor_l.data();
  for (int k = n - 1; k >= 0; --k) {
    if ((Y.col(k).array() == 0.0).all()) continue;  // past every row's body: changes nothing
    for (int p = begin[k]; p < begin[k + 1]; ++p) Y.col(chain[p]) -= l[p] * Y.col(k);
  }
  for (int k = 0; k < n; ++k) Y.col(k) /= d[k];
  for (int k = 0; k < n; ++k) {
    for (int p = begin[k]; p < begin[k + 1]; ++p) Y.col(k) -= l[p] * Y.col(chain[p]);
  }
}

// The coordinates in which a frame's Jacobian can have nonzero columns: those of the tree joints
// between the frame's body and the root (ComputePointJacobian).
std::vector<int> JacobianSupport(const Model& model, int frame) {
  std::vector<int> support;
  for (int j = model.frame(frame).body; j > 0; j = model.parent(j)) {
    for (const Model::TreeTerm& t : model.tree_terms(j)) {
      if (std::find(support.begin(), support.end(), t.coordinate) == support.end()) {
        support.push_back(t.coordinate);
      }
    }
  }
  return support;
}

// Y M̃⁻¹ Yᵀ (R × R) for rows Y with half of SolveRowsOnTree: W D⁻¹ Wᵀ for Lᵀ Wᵀ = Yᵀ, the
// leaves-to-root pass (on a Jacobian's support only). Y is overwritten with W.
template <int R>
Eigen::Matrix<double, R, R> RowsInverseQuadraticForm(
    const Model& model, const Workspace& ws, Eigen::Matrix<double, R, Eigen::Dynamic>& Y) noexcept {
  const int* const chain = ws.factor_ancestors.data();
  const int* const begin = ws.factor_begin.data();
  const double* const d = ws.factor_d.data();
  const double* const l = ws.factor_l.data();
  Eigen::Matrix<double, R, R> G = Eigen::Matrix<double, R, R>::Zero();
  for (int k = model.nv() - 1; k >= 0; --k) {
    if ((Y.col(k).array() == 0.0).all()) continue;
    G.noalias() += (Y.col(k) / d[k]) * Y.col(k).transpose();
    for (int p = begin[k]; p < begin[k + 1]; ++p) Y.col(chain[p]) -= l[p] * Y.col(k);
  }
  return G;
}

}  // namespace

// Attributes the thread-CPU time since the last mark to a stage; does nothing without a timer.
class StageClock {
 public:
  explicit StageClock(StageTimer* timer) noexcept : timer_(timer) {
    if (timer_ != nullptr) {
      timer_->ns.fill(0.0);
      last_ = ThreadCpuNs();
    }
  }
  void Mark(Stage stage) noexcept {
    if (timer_ == nullptr) return;
    const double now = ThreadCpuNs();
    timer_->ns[static_cast<std::size_t>(stage)] += now - last_;
    last_ = now;
  }

 private:
  StageTimer* timer_{nullptr};
  double last_{0.0};
};

namespace {

/// End-stop rows: every torque-controlled coordinate with finite limits (fingers left to the
/// posture spring: their inertia, ~1e-5 kg m², makes an end-stop stiffness of 2τ_max/q_a
/// unstable at 1 kHz), then the configured linear rows.
std::vector<LimitRow> LimitRows(const Model& model, const ControllerConfig& config,
                                const Eigen::VectorXd& torque_mask,
                                const Eigen::VectorXd& hand_mask) {
  std::vector<LimitRow> rows;
  for (int k = 0; k < model.nv(); ++k) {
    if (torque_mask(k) == 0.0 || hand_mask(k) != 0.0) continue;
    const double lo = model.lower_limits()(k);
    const double hi = model.upper_limits()(k);
    if (!std::isfinite(lo) || !std::isfinite(hi) || !(hi > lo)) continue;
    LimitRow row;
    row.coordinate[0] = k;
    row.coefficient[0] = 1.0;
    row.terms = 1;
    row.lower = lo;
    row.upper = hi;
    rows.push_back(row);
  }
  for (std::size_t i = 0; i < config.linear_limits.size(); ++i) {
    const LinearLimitConfig& limit = config.linear_limits[i];
    if (limit.terms.empty() || limit.terms.size() > 3 || !(limit.upper > limit.lower)) {
      throw std::invalid_argument("controller config: linear_limits[" + std::to_string(i) +
                                  "] needs 1 to 3 terms and upper > lower");
    }
    LimitRow row;
    for (const auto& [joint, coefficient] : limit.terms) {
      row.coordinate[row.terms] = model.CoordinateIndex(joint);
      row.coefficient[row.terms] = coefficient;
      ++row.terms;
    }
    row.lower = limit.lower;
    row.upper = limit.upper;
    rows.push_back(row);
  }
  return rows;
}

constexpr SpatialGainIds kRightGains{ParamId::kCartesianRightStiffnessTranslational,
                                     ParamId::kCartesianRightStiffnessRotational,
                                     ParamId::kCartesianRightDampingRatio,
                                     ParamId::kCartesianRightWeight,
                                     ParamId::kCartesianRightMaxForce,
                                     true};
constexpr SpatialGainIds kLeftGains{ParamId::kCartesianLeftStiffnessTranslational,
                                    ParamId::kCartesianLeftStiffnessRotational,
                                    ParamId::kCartesianLeftDampingRatio,
                                    ParamId::kCartesianLeftWeight,
                                    ParamId::kCartesianLeftMaxForce,
                                    true};
constexpr SpatialGainIds kTorsoGains{ParamId::kTorsoStiffnessTranslational,
                                     ParamId::kTorsoStiffnessRotational,
                                     ParamId::kTorsoDampingRatio,
                                     ParamId::kTorsoWeight,
                                     ParamId::kTorsoMaxForce,
                                     true};

}  // namespace

Controller Controller::Configure(const Model& model, const ControllerConfig& config) {
  if (config.energy_tank && config.nullspace_velocity_damping) {
    throw std::invalid_argument(
        "controller config: energy_tank and nullspace_velocity_damping exclude each other (the "
        "tank needs each task's damping on q_dot)");
  }
  Controller c;
  c.structure_.config = config;
  c.structure_.nv = model.nv();
  const Eigen::VectorXd hand_mask = c.ConfigureCoordinates(model);
  std::vector<LimitRow> rows = LimitRows(model, config, c.structure_.torque_mask, hand_mask);
  const int num_rows = static_cast<int>(rows.size());
  c.limits_ = JointLimitTask(c.structure_.nv, std::move(rows));
  c.ConfigureTasks(model, hand_mask);
  c.AllocateScratch(model, num_rows);
  return c;
}

Eigen::VectorXd Controller::ConfigureCoordinates(const Model& model) {
  const ControllerConfig& config = structure_.config;
  const int n = structure_.nv;
  for (int s = 0; s < kNumSides; ++s) {
    if (config.tcp_frames[s].empty()) continue;
    structure_.tcp_frame[s] = model.FrameIndex(config.tcp_frames[s]);
    structure_.has_tcp[s] = true;
    structure_.tcp_support[s] = JacobianSupport(model, structure_.tcp_frame[s]);
  }
  if (!config.torso_frame.empty()) structure_.torso_frame = model.FrameIndex(config.torso_frame);

  const int named_base =
      static_cast<int>(std::count_if(config.base_joints.begin(), config.base_joints.end(),
                                     [](const std::string& name) { return !name.empty(); }));
  if (named_base != 0 && named_base != 3) {
    throw std::invalid_argument(
        "controller config: base_joints must name all three virtual "
        "base joints (x, y, theta) or none, got " +
        std::to_string(named_base));
  }
  structure_.has_base = named_base == 3;
  if (structure_.has_base) {
    for (int a = 0; a < 3; ++a) structure_.base[a] = model.CoordinateIndex(config.base_joints[a]);
  }
  for (const std::string& name : config.position_controlled_joints) {
    structure_.pc.push_back(model.CoordinateIndex(name));
  }

  structure_.torque_mask = Eigen::VectorXd::Ones(n);
  if (structure_.has_base) {
    for (int b : structure_.base) structure_.torque_mask(b) = 0.0;
  }
  for (int k : structure_.pc) structure_.torque_mask(k) = 0.0;
  Eigen::VectorXd hand_mask = Eigen::VectorXd::Zero(n);
  for (int k = 0; k < n; ++k) {
    for (const std::string& prefix : config.hand_joint_prefixes) {
      if (!prefix.empty() && model.coordinate_names()[k].starts_with(prefix)) hand_mask(k) = 1.0;
    }
  }
  structure_.damping_mask = structure_.torque_mask - hand_mask.cwiseProduct(structure_.torque_mask);
  return hand_mask;
}

void Controller::ConfigureTasks(const Model& model, const Eigen::VectorXd& hand_mask) {
  const ControllerConfig& config = structure_.config;
  const int n = structure_.nv;
  for (int s = 0; s < kNumSides; ++s) {
    const std::vector<std::string>& names = config.arm_joints[s];
    if (names.empty()) continue;
    if (!structure_.has_tcp[s]) {
      throw std::invalid_argument("controller config: arm_joints[" + std::to_string(s) +
                                  "] is given but the side has no TCP frame");
    }
    for (const std::string& name : names) {
      structure_.arm_coordinates[s].push_back(model.CoordinateIndex(name));
    }
    // An arm of fewer than six joints is singular everywhere: no manipulability task.
    if (names.size() < static_cast<std::size_t>(ManipulabilityTask::kMinArmJoints)) continue;
    if (names.size() > static_cast<std::size_t>(ManipulabilityTask::kMaxArmJoints)) {
      throw std::invalid_argument("controller config: arm_joints[" + std::to_string(s) +
                                  "] lists " + std::to_string(names.size()) + " joints, at most " +
                                  std::to_string(ManipulabilityTask::kMaxArmJoints));
    }
    manipulability_[s] = ManipulabilityTask(n, structure_.arm_coordinates[s]);
    structure_.has_arm[s] = true;
  }
  cartesian_[0] = SpatialImpedanceTask(n, structure_.tcp_frame[0], kRightGains);
  cartesian_[1] = SpatialImpedanceTask(n, structure_.tcp_frame[1], kLeftGains);
  torso_ = SpatialImpedanceTask(n, structure_.torso_frame, kTorsoGains);
  gravity_ = GravityTask(structure_.torque_mask);
  if (structure_.has_base) base_pose_ = BasePoseTask(n, structure_.base);
  if (structure_.has_base) mobile_base_ = MobileBase::Configure(config.wheels);
  posture_ = JointPostureTask(structure_.torque_mask, hand_mask);
  const NullSpaceTaskSetup setup{
      model, structure_.has_base ? structure_.base : std::array<int, 3>{-1, -1, -1},
      structure_.torque_mask};
  for (const TaskInfo& task : TaskTable()) {
    if (task.make != nullptr) plugins_.emplace_back(task.id, task.make(setup));
  }
  if (!config.collision.hulls.empty()) {
    hulls_ = HullSet(model, config.collision);
    self_collision_ = SelfCollisionTask(model, config.collision);
    obstacles_ =
        ObstacleTask(model, hulls_, config.collision.obstacle_base_hulls,
                     config.collision.obstacle_arm_hulls, config.collision.obstacle_torso_hulls);
    structure_.has_collision = true;
  }
}

void Controller::AllocateScratch(const Model& model, int num_limit_rows) {
  const int n = structure_.nv;
  projector_ = TaskSpaceProjector(n);
  continuous_ = ContinuousProjector(n, std::max(1, num_limit_rows + kNumSides));
  scratch_.p = ParameterSet::Defaults();
  scratch_.mt_ws.emplace(model);
  // M̃ has the base rows and columns zero but for the admittance's masses (Kinematics): its
  // factorisation and solves skip them.
  if (structure_.has_base)
    DecoupleCoordinates(model, *scratch_.mt_ws, {structure_.base.begin(), structure_.base.end()});
  scratch_.J_tcp = Matrix12Xd::Zero(kMaxTaskRows, n);
  scratch_.Minv_JtcpT = MatrixX12d::Zero(n, kMaxTaskRows);
  scratch_.J_torso = Matrix6Xd::Zero(6, n);
  scratch_.Minv_JtorsoT = Eigen::Matrix<double, Eigen::Dynamic, 6>::Zero(n, 6);
  scratch_.rows = Matrix12Xd::Zero(kMaxTaskRows, n);
  scratch_.torso_rows = Matrix6Xd::Zero(6, n);
  for (Eigen::VectorXd* v :
       {&scratch_.tau_level1, &scratch_.tau_level2, &scratch_.tau_rest, &scratch_.tau_rest_raw,
        &scratch_.v_null, &scratch_.tau_base_drive, &scratch_.tau_constraint, &scratch_.tau_damping,
        &scratch_.tau_task, &scratch_.tau_unprojected, &scratch_.tau_cmd,
        &scratch_.posture_activation}) {
    *v = Eigen::VectorXd::Zero(n);
  }
  memory_.neck_q = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(structure_.pc.size()));
  memory_.neck_qd = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(structure_.pc.size()));
  scratch_.neck_q_before = memory_.neck_q;
  scratch_.neck_qd_before = memory_.neck_qd;
}

References Controller::MakeReferences() const {
  References refs;
  refs.q_posture = Eigen::VectorXd::Zero(structure_.nv);
  refs.posture_active = Eigen::VectorXd::Zero(structure_.nv);
  return refs;
}

Command Controller::MakeCommand() const {
  return Command(structure_.nv, static_cast<int>(structure_.pc.size()), mobile_base_.num_wheels());
}

bool Controller::StateValid(const RobotState& state) const noexcept {
  return state.q.size() == structure_.nv && state.v.size() == structure_.nv &&
         std::isfinite(state.time) && state.q.allFinite() && state.v.allFinite();
}

// The TCP and torso Jacobians of the current kinematics (the torso's without its base columns
// when it acts on the upper body, §11).
void Controller::TaskJacobians(const Model& model, const Workspace& ws) noexcept {
  for (int s = 0; s < kNumSides; ++s) {
    auto J = scratch_.J_tcp.middleRows<6>(6 * s);
    if (structure_.has_tcp[s]) {
      ComputeFrameJacobian(model, ws, structure_.tcp_frame[s], J);
    } else {
      J.setZero();
    }
  }
  if (structure_.torso_frame >= 0) {
    ComputeFrameJacobian(model, ws, structure_.torso_frame, scratch_.J_torso);
    if (structure_.config.torso_on_upper_body && structure_.has_base) {
      for (int b : structure_.base) scratch_.J_torso.col(b).setZero();
    }
  }
}

bool Controller::Kinematics(const Model& model, const RobotState& state, const ParameterSet& p,
                            Workspace& ws, StageClock* clock) noexcept {
  ForwardKinematics(model, ws, state.q);
  ComputeMassMatrix(model, ws);
  ComputeGravity(model, ws);
  TaskJacobians(model, ws);
  if (clock != nullptr) clock->Mark(Stage::kDynamics);

  // M̃ = blkdiag(M_b, M_ub) (control law §3): the base moves through its admittance. Its base rows
  // are zero but for the admittance's masses (the base joints are the roots), so the tree LᵀDL
  // applies, on scratch_.mt_ws's pattern without them (Configure): only that pattern is copied, and
  // the base couplings stay zero from the constructor.
  Eigen::MatrixXd& Mt = scratch_.mt_ws->M;
  const bool tree = model.has_tree_sparse_mass_matrix();
  if (tree) {
    const int* const chain = scratch_.mt_ws->factor_ancestors.data();
    const int* const begin = scratch_.mt_ws->factor_begin.data();
    for (int k = 0; k < structure_.nv; ++k) {
      Mt(k, k) = ws.M(k, k);
      for (int q = begin[k]; q < begin[k + 1]; ++q) {
        Mt(k, chain[q]) = ws.M(k, chain[q]);
        Mt(chain[q], k) = ws.M(chain[q], k);
      }
    }
  } else {
    Mt = ws.M;
    if (structure_.has_base) {
      for (int b : structure_.base) {
        Mt.row(b).setZero();
        Mt.col(b).setZero();
      }
    }
  }
  if (structure_.has_base) {
    Mt(structure_.base[0], structure_.base[0]) = p[ParamId::kBaseMassTranslational];
    Mt(structure_.base[1], structure_.base[1]) = p[ParamId::kBaseMassTranslational];
    Mt(structure_.base[2], structure_.base[2]) = p[ParamId::kBaseInertiaRotational];
  }
  scratch_.Mt_factor.Bind(model, *scratch_.mt_ws);
  if (!FactorizeMassMatrix(model, *scratch_.mt_ws)) return false;
  if (tree) {
    scratch_.rows = scratch_.J_tcp;
    SolveRowsOnTree(model, *scratch_.mt_ws, scratch_.rows);
    scratch_.Minv_JtcpT = scratch_.rows.transpose();
    // The torso task needs only its inverse inertia J M̃⁻¹ Jᵀ: half a solve.
    if (structure_.torso_frame >= 0) {
      scratch_.torso_rows = scratch_.J_torso;
      scratch_.Lambda_inv_torso =
          RowsInverseQuadraticForm(model, *scratch_.mt_ws, scratch_.torso_rows);
    }
  } else {
    scratch_.Minv_JtcpT = scratch_.J_tcp.transpose();
    scratch_.Mt_factor.solveInPlace(scratch_.Minv_JtcpT);
    if (structure_.torso_frame >= 0) {
      scratch_.Minv_JtorsoT = scratch_.J_torso.transpose();
      scratch_.Mt_factor.solveInPlace(scratch_.Minv_JtorsoT);
      scratch_.Lambda_inv_torso.noalias() = scratch_.J_torso * scratch_.Minv_JtorsoT;
    }
  }
  // G = J M̃⁻¹ Jᵀ over the Jacobians' nonzero columns.
  scratch_.G_tcp.setZero();
  for (int s = 0; s < kNumSides; ++s) {
    const auto J = scratch_.J_tcp.middleRows<6>(6 * s);
    for (int c : structure_.tcp_support[s]) {
      scratch_.G_tcp.middleRows<6>(6 * s).noalias() += J.col(c) * scratch_.Minv_JtcpT.row(c);
    }
  }
  if (clock != nullptr) clock->Mark(Stage::kFactorisation);
  return true;
}

// The excess power Π = q̇ᵀ τ_task − Σ q̇ᵀ τ_spring of the last step (τ_task without gravity and
// the collision tasks; the springs of PotentialEnergy(), references frozen). On the rigid-body
// model it is dE/dt of E = ½ q̇ᵀ M q̇ + PotentialEnergy(): every task's damping alone makes it
// ≤ 0, what the projection (N, N_c, the TCP weights) and −N D q̇ add has no sign.
void Controller::UpdateExcessPower(const RobotState& state) noexcept {
  double springs = 0.0;
  for (const TaskInfo& task : TaskTable()) {
    if (task.placement == TaskPlacement::kSuperposed) continue;  // not in scratch_.tau_task
    if (const TaskOutput* out = Output(task.id)) springs += out->SpringPower();
  }
  scratch_.spring_power = springs;
  scratch_.excess_power = state.v.dot(scratch_.tau_task) - springs;
}

// Energy tank (ControllerConfig::energy_tank), on the excess power Π = dE/dt (model). Π < 0:
// a share σ of the dissipation −Π fills the tank. Π > 0: the tank pays it, T' = T − dt Π; what
// it cannot pay is blended away: τ_u, the same task torques without N and N_c, has
// Π_u = q̇ᵀ τ_u − Σ q̇ᵀ τ_spring = the tasks' damping power ≤ 0, and Π is affine in τ, so
// τ = (1 − β) τ_proj + β τ_u with β = (Π − T/dt) / (Π − Π_u) leaves Π(β) = T/dt. Either way
// E' + T' ≤ E + T on the model.
double Controller::UpdateEnergyTank(const RobotState& state, const References& references,
                                    double dt) noexcept {
  bool at_rest = structure_.torso_frame < 0 || references.torso.AtRest(state.time);
  for (int s = 0; s < kNumSides; ++s) {
    at_rest = at_rest && (!structure_.has_tcp[s] || references.tcp[s].AtRest(state.time));
  }
  if (!at_rest) return 0.0;  // a moving set-point's drive power is in Π: not the tank's
  double beta = 0.0;
  if (scratch_.excess_power > 0.0 && dt * scratch_.excess_power > memory_.tank_energy) {
    scratch_.tau_unprojected = scratch_.tau_level1 + scratch_.tau_constraint +
                               scratch_.tau_rest_raw + scratch_.tau_damping;
    scratch_.tau_unprojected += posture_.joint_damping();
    const double unprojected_power =
        std::min(state.v.dot(scratch_.tau_unprojected) - scratch_.spring_power, 0.0);
    const double payable = memory_.tank_energy / dt;
    beta = std::clamp(
        (scratch_.excess_power - payable) / (scratch_.excess_power - unprojected_power), 0.0, 1.0);
    scratch_.tau_task += beta * (scratch_.tau_unprojected - scratch_.tau_task);
    scratch_.excess_power = state.v.dot(scratch_.tau_task) - scratch_.spring_power;
  }
  const double fill =
      scratch_.excess_power < 0.0 ? scratch_.p[ParamId::kEnergyTankFillFraction] : 1.0;
  memory_.tank_energy = std::clamp(memory_.tank_energy - dt * fill * scratch_.excess_power, 0.0,
                                   scratch_.p[ParamId::kEnergyTankMaxEnergy]);
  return beta;
}

double Controller::PotentialEnergy() const noexcept {
  double energy = 0.0;
  for (const TaskInfo& task : TaskTable()) {
    if (task.placement == TaskPlacement::kSuperposed) continue;  // collision: its own account
    if (const TaskOutput* out = Output(task.id)) energy += out->Energy();
  }
  return energy;
}

// The one place that names each task's object: nullptr for a task this robot does not have
// (or that has no object of its own, like the null-space damping and the base admittance's).
const TaskOutput* Controller::Output(TaskId id) const noexcept {
  const auto side = [](TaskId right, TaskId t) { return t == right ? 0 : 1; };
  switch (id) {
    case TaskId::kGravity:
      return &gravity_;
    case TaskId::kCartesianRight:
    case TaskId::kCartesianLeft: {
      const int s = side(TaskId::kCartesianRight, id);
      return structure_.has_tcp[s] ? &cartesian_[s] : nullptr;
    }
    case TaskId::kTorso:
      return structure_.torso_frame >= 0 ? &torso_ : nullptr;
    case TaskId::kBasePose:
      return structure_.has_base ? &base_pose_ : nullptr;
    case TaskId::kPosture:
      return &posture_;
    case TaskId::kJointLimits:
      return &limits_;
    case TaskId::kManipulabilityRight:
    case TaskId::kManipulabilityLeft: {
      const int s = side(TaskId::kManipulabilityRight, id);
      return structure_.has_arm[s] ? &manipulability_[s] : nullptr;
    }
    case TaskId::kSelfCollision:
      return structure_.has_collision ? &self_collision_ : nullptr;
    case TaskId::kObstacles:
      return structure_.has_collision ? &obstacles_ : nullptr;
    case TaskId::kNullspaceDamping:
    case TaskId::kIcr:
    case TaskId::kLegs:
    case TaskId::kCount:
      return nullptr;
    default:
      for (const PluginTask& plugin : plugins_) {
        if (plugin.id == id) return plugin.task.get();
      }
      return nullptr;
  }
}

Status Controller::Activate(const Model& model, const RobotState& state,
                            const RampedParameters& params, Workspace& ws,
                            References& references) noexcept {
  if (!StateValid(state) || references.posture_active.size() != structure_.nv) {
    return Status::kInvalidState;
  }
  params.Evaluate(state.time, scratch_.p);
  if (!Kinematics(model, state, scratch_.p, ws)) return Status::kNumericalFailure;
  for (int s = 0; s < kNumSides; ++s) {
    if (structure_.has_tcp[s]) references.tcp[s].SetPoint(PoseOf(ws.X_WF[structure_.tcp_frame[s]]));
  }
  if (structure_.torso_frame >= 0)
    references.torso.SetPoint(PoseOf(ws.X_WF[structure_.torso_frame]));
  if (structure_.has_base) {
    for (int a = 0; a < 3; ++a) references.base_pose_W(a) = state.q(structure_.base[a]);
  }
  references.base_rate_W.setZero();
  references.q_posture = state.q;
  references.posture_active.setConstant(structure_.config.hold_posture ? 1.0 : 0.0);
  memory_.base_velocity_W.setZero();
  mobile_base_.Reset(state.leg_length);
  for (std::size_t i = 0; i < structure_.pc.size(); ++i) {
    memory_.neck_q(static_cast<Eigen::Index>(i)) = state.q(structure_.pc[i]);
    memory_.neck_qd(static_cast<Eigen::Index>(i)) = 0.0;
  }
  const TaskContext ctx{model,   ws,      scratch_.mt_ws->M, scratch_.Mt_factor,
                        state.q, state.v, scratch_.p,        scratch_.p[ParamId::kControlPeriod]};
  limits_.ResetActivations(ctx);
  for (PluginTask& plugin : plugins_) plugin.task->Activate(ctx);
  for (int s = 0; s < kNumSides; ++s) {
    if (structure_.has_arm[s])
      manipulability_[s].ResetActivation(ctx, scratch_.J_tcp.middleRows<6>(6 * s));
  }
  memory_.tank_energy =
      structure_.config.energy_tank ? scratch_.p[ParamId::kEnergyTankInitialEnergy] : 0.0;
  memory_.active = true;
  memory_.last_time = state.time;
  memory_.have_last_time = true;
  return Status::kOk;
}

// Level 1 (§2, §3): the TCP projector, gravity and both Cartesian impedances.
void Controller::ComputeLevel1(const TaskContext& ctx, const References& references, double time,
                               Diagnostics& diag, StageClock& clock) noexcept {
  // Level-1 projector of the stacked TCP Jacobian (§3), each TCP's rows activated by its
  // weight: a TCP switched off (cartesian.*.weight 0) hands its arm to level 2 (posture)
  // instead of leaving it free in its task space.
  Eigen::Matrix<double, kMaxTaskRows, 1> tcp_activation;
  tcp_activation.head<6>().setConstant(scratch_.p[ParamId::kCartesianRightWeight]);
  tcp_activation.tail<6>().setConstant(scratch_.p[ParamId::kCartesianLeftWeight]);
  projector_.UpdateWithProducts(scratch_.J_tcp, scratch_.Minv_JtcpT, scratch_.G_tcp,
                                structure_.config.projector,
                                scratch_.p[ParamId::kHierarchyRegularisation], tcp_activation);
  clock.Mark(Stage::kProjector);

  // Level 1: gravity and both Cartesian impedances (§2), superposed.
  gravity_.Compute(ctx);
  diag.tasks[Slot(TaskId::kGravity)] = gravity_.report();
  scratch_.tau_level1.setZero();
  for (int s = 0; s < kNumSides; ++s) {
    const std::size_t slot = Slot(s == 0 ? TaskId::kCartesianRight : TaskId::kCartesianLeft);
    diag.tasks[slot] = TaskReport{};
    if (!structure_.has_tcp[s]) continue;
    const PoseSample desired = references.tcp[s].Sample(time);
    const Matrix6d Lambda_inv = scratch_.G_tcp.block<6, 6>(6 * s, 6 * s);
    cartesian_[s].Compute(ctx, scratch_.J_tcp.middleRows<6>(6 * s), Lambda_inv, desired);
    scratch_.tau_level1 += cartesian_[s].torque();
    diag.tasks[slot] = cartesian_[s].report();
    diag.tcp_position_error[s] = cartesian_[s].position_error();
    diag.tcp_rotation_error[s] = cartesian_[s].rotation_error();
  }

  clock.Mark(Stage::kCartesian);
}

// The level-2 tasks and the constraints (end stops, manipulability) into scratch_.tau_rest,
// scratch_.tau_constraint and scratch_.tau_base_drive.
void Controller::ComputeLevel2(const TaskContext& ctx, const RobotState& state,
                               const References& references, double dt, Diagnostics& diag,
                               StageClock& clock) noexcept {
  // Level 2 (§9, §10, §11): end stops above the rest through the continuous projector (§4).
  // The torso and posture impedances damp the null-space velocity v_N = Nᵀ q̇, so that their
  // damping reaches the upper body as −N D Nᵀ q̇ (§11, dissipative for any N); with D q̇ it
  // would be −N D q̇, whose power −q̇ᵀ N D q̇ has no sign while the TCPs move. Their springs
  // keep q. The base rows keep −N D q̇ (scratch_.tau_base_drive): they only feed the admittance
  // (§7), and through them the damping of the arms' task-driven motion pulls the base after the TCP
  // (without them the base travelled 0.27 instead of 0.44 m in Fig. 16).
  const bool null_damping = structure_.config.nullspace_velocity_damping;
  scratch_.v_null = state.v;
  projector_.ApplyTranspose(scratch_.v_null);
  const TaskContext ctx_null{ctx.model,          ctx.ws,  scratch_.mt_ws->M,
                             scratch_.Mt_factor, state.q, null_damping ? scratch_.v_null : state.v,
                             scratch_.p,         dt,      null_damping ? &state.v : nullptr};
  const bool base_drive = null_damping && structure_.has_base;
  scratch_.tau_rest.setZero();
  scratch_.tau_base_drive.setZero();
  diag.tasks[Slot(TaskId::kTorso)] = TaskReport{};
  if (structure_.torso_frame >= 0) {
    const Matrix6d& Lambda_inv = scratch_.Lambda_inv_torso;
    const PoseSample desired = TorsoReference(state, references);
    if (base_drive) {
      torso_.Compute(ctx, scratch_.J_torso, Lambda_inv, desired);
      scratch_.tau_base_drive += torso_.torque();
    }
    torso_.Compute(ctx_null, scratch_.J_torso, Lambda_inv, desired);
    scratch_.tau_rest += torso_.torque();
    if (base_drive) scratch_.tau_base_drive -= torso_.torque();
    diag.tasks[Slot(TaskId::kTorso)] = torso_.report();
  }
  clock.Mark(Stage::kTorso);
  diag.tasks[Slot(TaskId::kBasePose)] = TaskReport{};
  if (structure_.has_base) {
    // On the odometry's q̇ (Nᵀ q̇ here changed neither Fig. 16 nor the passivity tests).
    base_pose_.Compute(ctx, references.base_pose_W, references.base_rate_W);
    scratch_.tau_rest += base_pose_.torque();
    diag.tasks[Slot(TaskId::kBasePose)] = base_pose_.report();
  }
  AddIcrForce(state, references, diag);
  clock.Mark(Stage::kBasePose);
  ComputePosture(ctx, ctx_null, references, base_drive);
  diag.tasks[Slot(TaskId::kPosture)] = posture_.report();
  for (PluginTask& plugin : plugins_) {  // timed with the posture
    plugin.task->Compute(ctx_null);
    scratch_.tau_rest += plugin.task->torque();
    diag.tasks[Slot(plugin.id)] = plugin.task->report();
  }
  clock.Mark(Stage::kPosture);
  limits_.Compute(ctx);
  diag.tasks[Slot(TaskId::kJointLimits)] = limits_.report();
  scratch_.tau_constraint = limits_.torque();
  clock.Mark(Stage::kJointLimits);
  const bool manipulability_constraint = structure_.config.manipulability_constraint;
  for (int s = 0; s < kNumSides; ++s) {
    const std::size_t slot =
        Slot(s == 0 ? TaskId::kManipulabilityRight : TaskId::kManipulabilityLeft);
    diag.tasks[slot] = TaskReport{};
    diag.manipulability_activation[s] = 0.0;
    if (!structure_.has_arm[s]) continue;
    manipulability_[s].Compute(ctx, scratch_.J_tcp.middleRows<6>(6 * s), manipulability_constraint);
    (manipulability_constraint ? scratch_.tau_constraint : scratch_.tau_rest) +=
        manipulability_[s].torque();
    diag.tasks[slot] = manipulability_[s].report();
    diag.manipulability[s] = manipulability_[s].manipulability();
  }
  clock.Mark(Stage::kManipulability);
}

// The joint posture (§11) into scratch_.tau_rest (and its share of scratch_.tau_base_drive).
void Controller::ComputePosture(const TaskContext& ctx, const TaskContext& ctx_null,
                                const References& references, bool base_drive) noexcept {
  // The posture's activation: where it is on (References::posture_active) and, as a TCP's weight
  // w falls, 1 − w on that TCP's arm, which the TCP then hands to level 2.
  scratch_.posture_activation = references.posture_active;
  for (int s = 0; s < kNumSides; ++s) {
    const double free =
        1.0 - scratch_.p[s == 0 ? ParamId::kCartesianRightWeight : ParamId::kCartesianLeftWeight];
    for (int k : structure_.arm_coordinates[s]) {
      scratch_.posture_activation(k) = std::max(scratch_.posture_activation(k), free);
    }
  }
  if (base_drive) {
    posture_.Compute(ctx, references.q_posture, scratch_.posture_activation);
    scratch_.tau_base_drive += posture_.torque();
  }
  posture_.Compute(ctx_null, references.q_posture, scratch_.posture_activation);
  scratch_.tau_rest += posture_.torque();
  // A share of the posture damping also acts unprojected, −γ D q̇ (dissipative for any q̇):
  // with the damping on Nᵀ q̇ alone nothing of level 2 damps the task-driven motion, and the
  // Fig. 14 step overshot 12.9 mm (16 mm at 0.5 s); γ = 0.2 gives 5.8 mm (7.1 mm after 0.5 s).
  posture_.ComputeJointDamping(ctx);
  if (base_drive) scratch_.tau_base_drive -= posture_.torque();
}

// The hierarchy (§3, §4): projects the level-2 torques and the null-space damping, sums
// scratch_.tau_task, the excess power and the tank. \return false if a task torque is not finite.
bool Controller::ComposeHierarchy(const RobotState& state, const References& references, double dt,
                                  Diagnostics& diag, StageClock& clock) noexcept {
  const bool base_drive = structure_.config.nullspace_velocity_damping && structure_.has_base;
  // The continuous projector (§4) over the end-stop rows and the arms' ∇m rows.
  const bool is_static = structure_.config.projector == ProjectorType::kStatic;
  continuous_.Clear();
  diag.limit_rows_in_projector = 0;
  if (structure_.config.continuous_limit_projection) {
    const auto JT = limits_.active_JT();
    const auto Minv_JT = is_static ? limits_.active_JT() : limits_.active_Minv_JT();
    const auto a = limits_.active_activation();
    for (int i = 0; i < limits_.active_rows(); ++i) {
      if (continuous_.AddRow(JT.col(i), Minv_JT.col(i), a(i))) ++diag.limit_rows_in_projector;
    }
  }
  if (structure_.config.manipulability_constraint) {
    for (int s = 0; s < kNumSides; ++s) {
      if (!structure_.has_arm[s]) continue;
      const ManipulabilityTask& task = manipulability_[s];
      const double a = task.activation();
      if (a > 0.0 &&
          continuous_.AddRow(task.row_T(), is_static ? task.row_T() : task.Minv_row_T(), a)) {
        diag.manipulability_activation[s] = a;
      }
    }
  }
  if (!continuous_.Factorize()) {
    diag.limit_rows_in_projector = 0;
    diag.manipulability_activation.fill(0.0);
  }
  const bool use_continuous = continuous_.rows() > 0;
  clock.Mark(Stage::kJointLimits);
  scratch_.tau_rest_raw = scratch_.tau_rest;
  if (structure_.config.limits_above_tcp) {
    // τ_c + N_c (τ_level1 + N τ_rest): an active end stop or manipulability row is not pushed
    // through by the TCP impedances (goals outside the workspace). scratch_.tau_level2 carries
    // everything but level 1 so that the sum below is unchanged.
    projector_.Apply(scratch_.tau_rest);
    scratch_.tau_level2 = scratch_.tau_level1 + scratch_.tau_rest;
    if (use_continuous) continuous_.Apply(scratch_.tau_level2);
    scratch_.tau_level2 += scratch_.tau_constraint - scratch_.tau_level1;
  } else {
    // N (τ_c + N_c τ_rest): end stops and manipulability above the other level-2 tasks only.
    if (use_continuous) continuous_.Apply(scratch_.tau_rest);
    scratch_.tau_level2 = scratch_.tau_constraint + scratch_.tau_rest;
    projector_.Apply(scratch_.tau_level2);
  }

  if (base_drive) {
    // N_c has no base columns (end-stop and ∇m rows are upper-body rows), so the base rows of
    // N τ_rest are those of the total; only they take the D q̇ part (see level 2 above).
    projector_.Apply(scratch_.tau_base_drive);
    for (int b : structure_.base) scratch_.tau_level2(b) += scratch_.tau_base_drive(b);
  }

  // Null-space damping −N D_n Nᵀ q̇ (§11), dissipative for any N.
  scratch_.tau_damping = (-scratch_.p[ParamId::kNullspaceDampingGain]) *
                         structure_.damping_mask.cwiseProduct(scratch_.v_null);
  projector_.Apply(scratch_.tau_damping);
  diag.tasks[Slot(TaskId::kNullspaceDamping)] =
      TaskReport{scratch_.tau_damping.norm(), scratch_.p[ParamId::kNullspaceDampingGain] > 0.0};

  scratch_.tau_task =
      scratch_.tau_level1 + scratch_.tau_level2 + scratch_.tau_damping + posture_.joint_damping();
  // A task output that overflowed (a reference so far away that an unsaturated spring's force is
  // infinite, say) stops the step here, before the tank, the admittances and the effort clamp
  // see it (the clamp would turn ±inf into full effort). Nothing but the tasks' own filtered
  // states has moved; the command keeps its previous torques and positions, the base stops.
  if (!scratch_.tau_task.allFinite()) {
    return false;
  }
  UpdateExcessPower(state);
  diag.tank_blend = structure_.config.energy_tank ? UpdateEnergyTank(state, references, dt) : 0.0;
  diag.tank_energy = memory_.tank_energy;
  diag.excess_power = scratch_.excess_power;
  diag.potential_energy = PotentialEnergy();
  clock.Mark(Stage::kProjection);
  return true;
}

// The safety tasks (§5, §6), added to scratch_.tau_task. \return false if the sum is not finite.
bool Controller::ComputeSafety(const TaskContext& ctx, const References& references,
                               Diagnostics& diag, StageClock& clock) noexcept {
  // Safety tasks (§5, §6) above the hierarchy, superposed unprojected; their base and neck
  // components reach the admittances below with the rest of scratch_.tau_task.
  diag.tasks[Slot(TaskId::kSelfCollision)] = TaskReport{};
  diag.tasks[Slot(TaskId::kObstacles)] = TaskReport{};
  if (structure_.has_collision) {
    hulls_.Update(ctx.ws);
    const CollisionGains self{scratch_.p[ParamId::kSelfCollisionMaxForce],
                              scratch_.p[ParamId::kSelfCollisionActivationDistance],
                              scratch_.p[ParamId::kSelfCollisionDampingRatio],
                              scratch_.p[ParamId::kSelfCollisionWeight],
                              scratch_.p[ParamId::kSelfCollisionBarrierForce],
                              scratch_.p[ParamId::kSelfCollisionBarrierDistance]};
    self_collision_.Compute(ctx, hulls_, self);
    const CollisionGains external{scratch_.p[ParamId::kObstaclesMaxForce],
                                  scratch_.p[ParamId::kObstaclesActivationDistance],
                                  scratch_.p[ParamId::kObstaclesDampingRatio],
                                  scratch_.p[ParamId::kObstaclesWeight],
                                  scratch_.p[ParamId::kObstaclesBarrierForce],
                                  scratch_.p[ParamId::kObstaclesBarrierDistance]};
    obstacles_.Compute(ctx, hulls_, references.obstacles, external,
                       scratch_.p[ParamId::kObstaclesArms] > 0.5,
                       scratch_.p[ParamId::kObstaclesTorso] > 0.5);
    scratch_.tau_task += self_collision_.torque();
    scratch_.tau_task += obstacles_.torque();
    if (!scratch_.tau_task.allFinite()) {
      return false;
    }
    diag.tasks[Slot(TaskId::kSelfCollision)] = self_collision_.report();
    diag.tasks[Slot(TaskId::kObstacles)] = obstacles_.report();
    diag.self_collision = self_collision_.diagnostics();
    diag.obstacles = obstacles_.diagnostics();
  }
  diag.collision_potential_energy = CollisionPotentialEnergy();
  clock.Mark(Stage::kCollision);
  return true;
}

// The torso reference as its spring holds it (§11). With torso_on_upper_body the world
// reference rides on the base: the base's offset from its reference (a turn Δθ about the vertical
// through the reference point, and a shift) is applied to it, and its twist is taken relative to
// the base reference's rate, so that it equals the velocity J_torso q̇ can have without the base
// columns. The potential then depends on the upper body only (the base joints cancel in
// X_WB(q)⁻¹ X_WT(q)).
PoseSample Controller::TorsoReference(const RobotState& state,
                                      const References& references) const noexcept {
  PoseSample d = references.torso.Sample(state.time);
  if (!structure_.config.torso_on_upper_body || !structure_.has_base) return d;
  const Eigen::Vector3d& r = references.base_pose_W;
  const Eigen::Vector3d& rate = references.base_rate_W;
  const Eigen::Vector3d p_r(r.x(), r.y(), 0.0);
  const Eigen::Vector3d p_b(state.q(structure_.base[0]), state.q(structure_.base[1]), 0.0);
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(state.q(structure_.base[2]) - r.z(), Eigen::Vector3d::UnitZ())
          .toRotationMatrix();
  const Eigen::Vector3d arm = d.pose.p_W - p_r;
  const Eigen::Vector3d w_r(0.0, 0.0, rate.z());
  const Eigen::Vector3d v_rel =
      d.twist_W.head<3>() - Eigen::Vector3d(rate.x(), rate.y(), 0.0) - w_r.cross(arm);
  const Eigen::Vector3d w_rel = d.twist_W.tail<3>() - w_r;
  d.pose.p_W = p_b + R * arm;
  d.pose.q_WF = (Eigen::Quaterniond(R) * d.pose.q_WF).normalized();
  d.twist_W << R * v_rel, R * w_rel;
  d.accel_W << R * d.accel_W.head<3>(), R * d.accel_W.tail<3>();
  return d;
}

// ICR repulsion (§7), a level-2 task as in the paper's Sec. IV: its wrench on the base rows of
// scratch_.tau_rest passes through the TCPs' null space, so turning the ICR away from a wheel moves
// the arms with the base and leaves the TCPs where they are. It acts on the velocity the base was
// commanded last step (the admittance's state plus the base reference's rate).
void Controller::AddIcrForce(const RobotState& state, const References& references,
                             Diagnostics& diag) noexcept {
  diag.tasks[Slot(TaskId::kIcr)] = TaskReport{};
  if (!structure_.has_base) return;
  const Eigen::Rotation2Dd R_WP(state.q(structure_.base[2]));
  const Eigen::Vector3d nu_W = memory_.base_velocity_W + references.base_rate_W;
  const Eigen::Vector2d v_P = R_WP.inverse() * nu_W.head<2>();
  const Eigen::Vector3d nu_P(v_P.x(), v_P.y(), nu_W(2));
  const Eigen::Vector3d& f_icr_P = mobile_base_.ComputeIcrForce(nu_P, scratch_.p);
  diag.tasks[Slot(TaskId::kIcr)] = TaskReport{f_icr_P.norm(), f_icr_P.squaredNorm() > 0.0};
  const Eigen::Vector2d f_W = R_WP * f_icr_P.head<2>();
  scratch_.tau_rest(structure_.base[0]) += f_W.x();
  scratch_.tau_rest(structure_.base[1]) += f_W.y();
  scratch_.tau_rest(structure_.base[2]) += f_icr_P.z();
}

void Controller::UpdateBaseAdmittance(const RobotState& state, const References& references,
                                      double dt, Command& command, Diagnostics& diag) noexcept {
  // Base admittance (§7, StepBaseAdmittance in mobile_base.cpp) on the base rows of the task
  // torque (the ICR force among them, AddIcrForce), then the leg admittance.
  diag.base_at_rest = true;
  diag.base_wrench_P.setZero();
  command.base_velocity_P.setZero();
  command.leg_velocity.setZero();
  diag.tasks[Slot(TaskId::kLegs)] = TaskReport{};
  if (structure_.has_base) {
    const double theta = state.q(structure_.base[2]);
    const Eigen::Rotation2Dd R_WP(theta);
    const Eigen::Vector2d f_W(scratch_.tau_task(structure_.base[0]),
                              scratch_.tau_task(structure_.base[1]));
    const double m_z = scratch_.tau_task(structure_.base[2]);
    diag.base_wrench_P << R_WP.inverse() * f_W, m_z;

    diag.base_at_rest = StepBaseAdmittance(f_W, m_z, dt, scratch_.p, memory_.base_velocity_W);
    // The base pose reference's own rate beside the admittance (§7), within the same limits;
    // it yields to the collision tasks' force on the base.
    Eigen::Vector3d f_safety = Eigen::Vector3d::Zero();
    if (structure_.has_collision) {
      for (int a = 0; a < 3; ++a) {
        const int b = structure_.base[a];
        f_safety(a) = self_collision_.torque()(b) + obstacles_.torque()(b);
      }
    }
    // The goal's drive is the base pose task's: it goes with that task's weight (DISABLE_TASK).
    Eigen::Vector3d v_W =
        memory_.base_velocity_W +
        scratch_.p[ParamId::kBasePoseWeight] * YieldToSafety(references.base_rate_W, f_safety);
    const double v_max = scratch_.p[ParamId::kBaseMaxVelocityTranslational];
    if (v_W.head<2>().norm() > v_max) v_W.head<2>() *= v_max / v_W.head<2>().norm();
    const double w_max = scratch_.p[ParamId::kBaseMaxVelocityRotational];
    v_W(2) = std::clamp(v_W(2), -w_max, w_max);
    command.base_velocity_P << R_WP.inverse() * v_W.head<2>(), v_W(2);

    // Leg repulsion (§7): the leg admittance moves each wheel away from the new ICR.
    mobile_base_.UpdateLegs(command.base_velocity_P, state.leg_length, scratch_.p, dt,
                            command.leg_velocity, diag.base);
    double leg_force = 0.0;
    for (int i = 0; i < mobile_base_.num_wheels(); ++i) {
      leg_force += diag.base.leg_force[i] * diag.base.leg_force[i];
    }
    diag.tasks[Slot(TaskId::kLegs)] = TaskReport{std::sqrt(leg_force), leg_force > 0.0};
  }
}

void Controller::UpdateNeckAdmittance(const Model& model, const References& references, double dt,
                                      Command& command) noexcept {
  // Neck admittance (§8): M_n q̈_d + D_n q̇_d + K_n (q_d − q_r) = τ_pc, implicit in D_n and K_n;
  // the torque on these joints excludes gravity (the position servo carries it).
  scratch_.neck_q_before = memory_.neck_q;
  scratch_.neck_qd_before = memory_.neck_qd;
  const double m_n = scratch_.p[ParamId::kNeckInertia];
  const double d_n = scratch_.p[ParamId::kNeckDamping];
  const double k_n = scratch_.p[ParamId::kNeckStiffness];
  for (std::size_t i = 0; i < structure_.pc.size(); ++i) {
    const auto ii = static_cast<Eigen::Index>(i);
    const int k = structure_.pc[i];
    double q_d = memory_.neck_q(ii);
    double qd_d = memory_.neck_qd(ii);
    qd_d = (m_n * qd_d + dt * (scratch_.tau_task(k) - k_n * (q_d - references.q_posture(k)))) /
           (m_n + dt * d_n + dt * dt * k_n);
    q_d += dt * qd_d;
    const double lo = model.lower_limits()(k);
    const double hi = model.upper_limits()(k);
    if (q_d < lo || q_d > hi) {
      q_d = std::clamp(q_d, lo, hi);
      qd_d = 0.0;
    }
    memory_.neck_q(ii) = q_d;
    memory_.neck_qd(ii) = qd_d;
    command.position(ii) = q_d;
    command.velocity(ii) = qd_d;
  }
}

// The command: gravity plus the tasks on the torque-controlled joints, clipped at the effort
// limits; nothing non-finite is handed out.
Status Controller::Saturate(const Model& model, Command& command, Diagnostics& diag,
                            StageClock& clock) noexcept {
  // Torques on the torque-controlled joints, clipped at the effort limits.
  scratch_.tau_cmd = structure_.torque_mask.cwiseProduct(gravity_.torque() + scratch_.tau_task);
  const double fraction = scratch_.p[ParamId::kSaturationEffortFraction];
  int saturated = 0;
  double max_ratio = 0.0;
  for (int k = 0; k < structure_.nv; ++k) {
    if (structure_.torque_mask(k) == 0.0) continue;
    const double limit = fraction * model.effort_limits()(k);
    if (!(limit > 0.0) || !std::isfinite(limit)) continue;
    const double ratio = std::abs(scratch_.tau_cmd(k)) / limit;
    max_ratio = std::max(max_ratio, ratio);
    if (ratio > 1.0) {
      scratch_.tau_cmd(k) = std::clamp(scratch_.tau_cmd(k), -limit, limit);
      ++saturated;
    }
  }
  // The tasks' torques were finite (checked above); a non-finite output here would come from
  // the admittances or the gravity torque. It is never handed out either: the command keeps its
  // previous torques and position commands, the neck admittance goes back to where it was, the
  // base stops. The caller goes to FAULT and activates again, which resets the rest.
  if (!scratch_.tau_cmd.allFinite() || !command.position.allFinite() ||
      !command.velocity.allFinite() || !command.base_velocity_P.allFinite() ||
      !command.leg_velocity.allFinite()) {
    memory_.neck_q = scratch_.neck_q_before;
    memory_.neck_qd = scratch_.neck_qd_before;
    command.position = scratch_.neck_q_before;
    command.velocity = scratch_.neck_qd_before;
    memory_.base_velocity_W.setZero();
    command.base_velocity_P.setZero();
    command.leg_velocity.setZero();
    return Status::kNonFiniteCommand;
  }
  command.tau = scratch_.tau_cmd;
  diag.saturated_joints = saturated;
  diag.max_effort_ratio = max_ratio;
  clock.Mark(Stage::kAdmittance);
  return Status::kOk;
}

Status Controller::Step(const Model& model, const RobotState& state, const References& references,
                        const RampedParameters& params, Workspace& ws, Command& command) noexcept {
  if (!memory_.active) return Status::kNotActive;
  if (!StateValid(state) || references.q_posture.size() != structure_.nv ||
      references.posture_active.size() != structure_.nv || command.tau.size() != structure_.nv ||
      command.position.size() != static_cast<Eigen::Index>(structure_.pc.size())) {
    command.base_velocity_P.setZero();
    return Status::kInvalidState;
  }
  params.Evaluate(state.time, scratch_.p);
  const double nominal_dt = scratch_.p[ParamId::kControlPeriod];
  double dt = memory_.have_last_time ? state.time - memory_.last_time : nominal_dt;
  if (!(dt > 0.0 && dt <= 0.1)) dt = nominal_dt;
  memory_.last_time = state.time;
  memory_.have_last_time = true;

  StageClock clock(timer_);
  if (!Kinematics(model, state, scratch_.p, ws, &clock)) {
    command.base_velocity_P.setZero();
    return Status::kNumericalFailure;
  }
  const TaskContext ctx{model,   ws,      scratch_.mt_ws->M, scratch_.Mt_factor,
                        state.q, state.v, scratch_.p,        dt};
  Diagnostics& diag = command.diagnostics;

  ComputeLevel1(ctx, references, state.time, diag, clock);
  ComputeLevel2(ctx, state, references, dt, diag, clock);
  if (!ComposeHierarchy(state, references, dt, diag, clock) ||
      !ComputeSafety(ctx, references, diag, clock)) {
    // A task output that overflowed stops the step here, before the admittances and the effort
    // clamp see it: the command keeps its previous torques and positions, the base stops.
    command.base_velocity_P.setZero();
    command.leg_velocity.setZero();
    return Status::kNonFiniteCommand;
  }
  UpdateBaseAdmittance(state, references, dt, command, diag);
  UpdateNeckAdmittance(model, references, dt, command);
  return Saturate(model, command, diag, clock);
}

}  // namespace rwbc::core
