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
      const bool constraint = id == TaskId::kJointLimits || config_.manipulability_constraint;
      return constraint && config_.limits_above_tcp ? 0 : 2;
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
  c.config_ = config;
  c.nv_ = model.nv();
  const Eigen::VectorXd hand_mask = c.ConfigureCoordinates(model);
  std::vector<LimitRow> rows = LimitRows(model, config, c.torque_mask_, hand_mask);
  const int num_rows = static_cast<int>(rows.size());
  c.limits_ = JointLimitTask(c.nv_, std::move(rows));
  c.ConfigureTasks(model, hand_mask);
  c.AllocateScratch(model, num_rows);
  return c;
}

Eigen::VectorXd Controller::ConfigureCoordinates(const Model& model) {
  const ControllerConfig& config = config_;
  const int n = nv_;
  for (int s = 0; s < kNumSides; ++s) {
    if (config.tcp_frames[s].empty()) continue;
    tcp_frame_[s] = model.FrameIndex(config.tcp_frames[s]);
    has_tcp_[s] = true;
    tcp_support_[s] = JacobianSupport(model, tcp_frame_[s]);
  }
  if (!config.torso_frame.empty()) torso_frame_ = model.FrameIndex(config.torso_frame);

  const int named_base =
      static_cast<int>(std::count_if(config.base_joints.begin(), config.base_joints.end(),
                                     [](const std::string& name) { return !name.empty(); }));
  if (named_base != 0 && named_base != 3) {
    throw std::invalid_argument(
        "controller config: base_joints must name all three virtual "
        "base joints (x, y, theta) or none, got " +
        std::to_string(named_base));
  }
  has_base_ = named_base == 3;
  if (has_base_) {
    for (int a = 0; a < 3; ++a) base_[a] = model.CoordinateIndex(config.base_joints[a]);
  }
  for (const std::string& name : config.position_controlled_joints) {
    pc_.push_back(model.CoordinateIndex(name));
  }

  torque_mask_ = Eigen::VectorXd::Ones(n);
  if (has_base_) {
    for (int b : base_) torque_mask_(b) = 0.0;
  }
  for (int k : pc_) torque_mask_(k) = 0.0;
  Eigen::VectorXd hand_mask = Eigen::VectorXd::Zero(n);
  for (int k = 0; k < n; ++k) {
    for (const std::string& prefix : config.hand_joint_prefixes) {
      if (!prefix.empty() && model.coordinate_names()[k].starts_with(prefix)) hand_mask(k) = 1.0;
    }
  }
  damping_mask_ = torque_mask_ - hand_mask.cwiseProduct(torque_mask_);
  return hand_mask;
}

void Controller::ConfigureTasks(const Model& model, const Eigen::VectorXd& hand_mask) {
  const ControllerConfig& config = config_;
  const int n = nv_;
  for (int s = 0; s < kNumSides; ++s) {
    const std::vector<std::string>& names = config.arm_joints[s];
    if (names.empty()) continue;
    if (names.size() != ManipulabilityTask::kArmJoints || !has_tcp_[s]) {
      throw std::invalid_argument("controller config: arm_joints[" + std::to_string(s) +
                                  "] must list 7 joints (got " + std::to_string(names.size()) +
                                  ") and the side needs a TCP frame");
    }
    std::array<int, ManipulabilityTask::kArmJoints> arm{};
    for (int i = 0; i < ManipulabilityTask::kArmJoints; ++i) {
      arm[i] = model.CoordinateIndex(names[i]);
    }
    manipulability_[s] = ManipulabilityTask(n, arm);
    has_arm_[s] = true;
  }
  cartesian_[0] = SpatialImpedanceTask(n, tcp_frame_[0], kRightGains);
  cartesian_[1] = SpatialImpedanceTask(n, tcp_frame_[1], kLeftGains);
  torso_ = SpatialImpedanceTask(n, torso_frame_, kTorsoGains);
  gravity_ = GravityTask(torque_mask_);
  if (has_base_) base_pose_ = BasePoseTask(n, base_);
  if (has_base_) mobile_base_ = MobileBase::Configure(config.wheels);
  posture_ = JointPostureTask(torque_mask_, hand_mask);
  const NullSpaceTaskSetup setup{model, has_base_ ? base_ : std::array<int, 3>{-1, -1, -1},
                                 torque_mask_};
  for (const TaskInfo& task : TaskTable()) {
    if (task.make != nullptr) plugins_.emplace_back(task.id, task.make(setup));
  }
  if (!config.collision.hulls.empty()) {
    hulls_ = HullSet(model, config.collision);
    self_collision_ = SelfCollisionTask(model, config.collision);
    obstacles_ = ObstacleTask(model, hulls_, config.collision.obstacle_base_hulls,
                              config.collision.obstacle_arm_hulls);
    has_collision_ = true;
  }
}

void Controller::AllocateScratch(const Model& model, int num_limit_rows) {
  const int n = nv_;
  projector_ = TaskSpaceProjector(n);
  continuous_ = ContinuousProjector(n, std::max(1, num_limit_rows + kNumSides));
  p_ = ParameterSet::Defaults();
  mt_ws_.emplace(model);
  // M̃ has the base rows and columns zero but for the admittance's masses (Kinematics): its
  // factorisation and solves skip them.
  if (has_base_) DecoupleCoordinates(model, *mt_ws_, {base_.begin(), base_.end()});
  J_tcp_ = Matrix12Xd::Zero(kMaxTaskRows, n);
  Minv_JtcpT_ = MatrixX12d::Zero(n, kMaxTaskRows);
  J_torso_ = Matrix6Xd::Zero(6, n);
  Minv_JtorsoT_ = Eigen::Matrix<double, Eigen::Dynamic, 6>::Zero(n, 6);
  rows_ = Matrix12Xd::Zero(kMaxTaskRows, n);
  torso_rows_ = Matrix6Xd::Zero(6, n);
  for (Eigen::VectorXd* v :
       {&tau_level1_, &tau_level2_, &tau_rest_, &tau_rest_raw_, &v_null_, &tau_base_drive_,
        &tau_constraint_, &tau_damping_, &tau_task_, &tau_unprojected_, &tau_cmd_}) {
    *v = Eigen::VectorXd::Zero(n);
  }
  neck_q_ = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(pc_.size()));
  neck_qd_ = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(pc_.size()));
  neck_q_before_ = neck_q_;
  neck_qd_before_ = neck_qd_;
}

References Controller::MakeReferences() const {
  References refs;
  refs.q_posture = Eigen::VectorXd::Zero(nv_);
  return refs;
}

Command Controller::MakeCommand() const {
  return Command(nv_, static_cast<int>(pc_.size()), mobile_base_.num_wheels());
}

bool Controller::StateValid(const RobotState& state) const noexcept {
  return state.q.size() == nv_ && state.v.size() == nv_ && std::isfinite(state.time) &&
         state.q.allFinite() && state.v.allFinite();
}

bool Controller::Kinematics(const Model& model, const RobotState& state, const ParameterSet& p,
                            Workspace& ws, StageClock* clock) noexcept {
  ForwardKinematics(model, ws, state.q);
  ComputeMassMatrix(model, ws);
  ComputeGravity(model, ws);
  for (int s = 0; s < kNumSides; ++s) {
    auto J = J_tcp_.middleRows<6>(6 * s);
    if (has_tcp_[s]) {
      ComputeFrameJacobian(model, ws, tcp_frame_[s], J);
    } else {
      J.setZero();
    }
  }
  if (torso_frame_ >= 0) ComputeFrameJacobian(model, ws, torso_frame_, J_torso_);

  if (clock != nullptr) clock->Mark(Stage::kDynamics);

  // M̃ = blkdiag(M_b, M_ub) (control law §3): the base moves through its admittance. Its base rows
  // are zero but for the admittance's masses (the base joints are the roots), so the tree LᵀDL
  // applies, on mt_ws_'s pattern without them (Configure): only that pattern is copied, and the
  // base couplings stay zero from the constructor.
  Eigen::MatrixXd& Mt = mt_ws_->M;
  const bool tree = model.has_tree_sparse_mass_matrix();
  if (tree) {
    const int* const chain = mt_ws_->factor_ancestors.data();
    const int* const begin = mt_ws_->factor_begin.data();
    for (int k = 0; k < nv_; ++k) {
      Mt(k, k) = ws.M(k, k);
      for (int q = begin[k]; q < begin[k + 1]; ++q) {
        Mt(k, chain[q]) = ws.M(k, chain[q]);
        Mt(chain[q], k) = ws.M(chain[q], k);
      }
    }
  } else {
    Mt = ws.M;
    if (has_base_) {
      for (int b : base_) {
        Mt.row(b).setZero();
        Mt.col(b).setZero();
      }
    }
  }
  if (has_base_) {
    Mt(base_[0], base_[0]) = p[ParamId::kBaseMassTranslational];
    Mt(base_[1], base_[1]) = p[ParamId::kBaseMassTranslational];
    Mt(base_[2], base_[2]) = p[ParamId::kBaseInertiaRotational];
  }
  Mt_factor_.Bind(model, *mt_ws_);
  if (!FactorizeMassMatrix(model, *mt_ws_)) return false;
  if (tree) {
    rows_ = J_tcp_;
    SolveRowsOnTree(model, *mt_ws_, rows_);
    Minv_JtcpT_ = rows_.transpose();
    // The torso task needs only its inverse inertia J M̃⁻¹ Jᵀ: half a solve.
    if (torso_frame_ >= 0) {
      torso_rows_ = J_torso_;
      Lambda_inv_torso_ = RowsInverseQuadraticForm(model, *mt_ws_, torso_rows_);
    }
  } else {
    Minv_JtcpT_ = J_tcp_.transpose();
    Mt_factor_.solveInPlace(Minv_JtcpT_);
    if (torso_frame_ >= 0) {
      Minv_JtorsoT_ = J_torso_.transpose();
      Mt_factor_.solveInPlace(Minv_JtorsoT_);
      Lambda_inv_torso_.noalias() = J_torso_ * Minv_JtorsoT_;
    }
  }
  // G = J M̃⁻¹ Jᵀ over the Jacobians' nonzero columns.
  G_tcp_.setZero();
  for (int s = 0; s < kNumSides; ++s) {
    const auto J = J_tcp_.middleRows<6>(6 * s);
    for (int c : tcp_support_[s]) {
      G_tcp_.middleRows<6>(6 * s).noalias() += J.col(c) * Minv_JtcpT_.row(c);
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
    if (task.placement == TaskPlacement::kSuperposed) continue;  // not in tau_task_
    if (const TaskOutput* out = Output(task.id)) springs += out->SpringPower();
  }
  spring_power_ = springs;
  excess_power_ = state.v.dot(tau_task_) - springs;
}

// Energy tank (ControllerConfig::energy_tank), on the excess power Π = dE/dt (model). Π < 0:
// a share σ of the dissipation −Π fills the tank. Π > 0: the tank pays it, T' = T − dt Π; what
// it cannot pay is blended away: τ_u, the same task torques without N and N_c, has
// Π_u = q̇ᵀ τ_u − Σ q̇ᵀ τ_spring = the tasks' damping power ≤ 0, and Π is affine in τ, so
// τ = (1 − β) τ_proj + β τ_u with β = (Π − T/dt) / (Π − Π_u) leaves Π(β) = T/dt. Either way
// E' + T' ≤ E + T on the model.
double Controller::UpdateEnergyTank(const RobotState& state, const References& references,
                                    double dt) noexcept {
  bool at_rest = torso_frame_ < 0 || references.torso.AtRest(state.time);
  for (int s = 0; s < kNumSides; ++s) {
    at_rest = at_rest && (!has_tcp_[s] || references.tcp[s].AtRest(state.time));
  }
  if (!at_rest) return 0.0;  // a moving set-point's drive power is in Π: not the tank's
  double beta = 0.0;
  if (excess_power_ > 0.0 && dt * excess_power_ > tank_energy_) {
    tau_unprojected_ = tau_level1_ + tau_constraint_ + tau_rest_raw_ + tau_damping_;
    tau_unprojected_ += posture_.joint_damping();
    const double unprojected_power = std::min(state.v.dot(tau_unprojected_) - spring_power_, 0.0);
    const double payable = tank_energy_ / dt;
    beta = std::clamp((excess_power_ - payable) / (excess_power_ - unprojected_power), 0.0, 1.0);
    tau_task_ += beta * (tau_unprojected_ - tau_task_);
    excess_power_ = state.v.dot(tau_task_) - spring_power_;
  }
  const double fill = excess_power_ < 0.0 ? p_[ParamId::kEnergyTankFillFraction] : 1.0;
  tank_energy_ =
      std::clamp(tank_energy_ - dt * fill * excess_power_, 0.0, p_[ParamId::kEnergyTankMaxEnergy]);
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
      return has_tcp_[s] ? &cartesian_[s] : nullptr;
    }
    case TaskId::kTorso:
      return torso_frame_ >= 0 ? &torso_ : nullptr;
    case TaskId::kBasePose:
      return has_base_ ? &base_pose_ : nullptr;
    case TaskId::kPosture:
      return &posture_;
    case TaskId::kJointLimits:
      return &limits_;
    case TaskId::kManipulabilityRight:
    case TaskId::kManipulabilityLeft: {
      const int s = side(TaskId::kManipulabilityRight, id);
      return has_arm_[s] ? &manipulability_[s] : nullptr;
    }
    case TaskId::kSelfCollision:
      return has_collision_ ? &self_collision_ : nullptr;
    case TaskId::kObstacles:
      return has_collision_ ? &obstacles_ : nullptr;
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
  if (!StateValid(state)) return Status::kInvalidState;
  params.Evaluate(state.time, p_);
  if (!Kinematics(model, state, p_, ws)) return Status::kNumericalFailure;
  for (int s = 0; s < kNumSides; ++s) {
    if (has_tcp_[s]) references.tcp[s].SetPoint(PoseOf(ws.X_WF[tcp_frame_[s]]));
  }
  if (torso_frame_ >= 0) references.torso.SetPoint(PoseOf(ws.X_WF[torso_frame_]));
  if (has_base_) {
    for (int a = 0; a < 3; ++a) references.base_pose_W(a) = state.q(base_[a]);
  }
  references.q_posture = state.q;
  base_velocity_W_.setZero();
  mobile_base_.Reset(state.leg_length);
  for (std::size_t i = 0; i < pc_.size(); ++i) {
    neck_q_(static_cast<Eigen::Index>(i)) = state.q(pc_[i]);
    neck_qd_(static_cast<Eigen::Index>(i)) = 0.0;
  }
  const TaskContext ctx{model,   ws,      mt_ws_->M, Mt_factor_,
                        state.q, state.v, p_,        p_[ParamId::kControlPeriod]};
  limits_.ResetActivations(ctx);
  for (PluginTask& plugin : plugins_) plugin.task->Activate(ctx);
  for (int s = 0; s < kNumSides; ++s) {
    if (has_arm_[s]) manipulability_[s].ResetActivation(ctx, J_tcp_.middleRows<6>(6 * s));
  }
  tank_energy_ = config_.energy_tank ? p_[ParamId::kEnergyTankInitialEnergy] : 0.0;
  active_ = true;
  last_time_ = state.time;
  have_last_time_ = true;
  return Status::kOk;
}

// Level 1 (§2, §3): the TCP projector, gravity and both Cartesian impedances.
void Controller::ComputeLevel1(const TaskContext& ctx, const References& references, double time,
                               Diagnostics& diag, StageClock& clock) noexcept {
  // Level-1 projector of the stacked TCP Jacobian (§3), each TCP's rows activated by its
  // weight: a TCP switched off (cartesian.*.weight 0) hands its arm to level 2 (posture)
  // instead of leaving it free in its task space.
  Eigen::Matrix<double, kMaxTaskRows, 1> tcp_activation;
  tcp_activation.head<6>().setConstant(p_[ParamId::kCartesianRightWeight]);
  tcp_activation.tail<6>().setConstant(p_[ParamId::kCartesianLeftWeight]);
  projector_.UpdateWithProducts(J_tcp_, Minv_JtcpT_, G_tcp_, config_.projector,
                                p_[ParamId::kHierarchyRegularisation], tcp_activation);
  clock.Mark(Stage::kProjector);

  // Level 1: gravity and both Cartesian impedances (§2), superposed.
  gravity_.Compute(ctx);
  diag.tasks[Slot(TaskId::kGravity)] = gravity_.report();
  tau_level1_.setZero();
  for (int s = 0; s < kNumSides; ++s) {
    const std::size_t slot = Slot(s == 0 ? TaskId::kCartesianRight : TaskId::kCartesianLeft);
    diag.tasks[slot] = TaskReport{};
    if (!has_tcp_[s]) continue;
    const PoseSample desired = references.tcp[s].Sample(time);
    const Matrix6d Lambda_inv = G_tcp_.block<6, 6>(6 * s, 6 * s);
    cartesian_[s].Compute(ctx, J_tcp_.middleRows<6>(6 * s), Lambda_inv, desired);
    tau_level1_ += cartesian_[s].torque();
    diag.tasks[slot] = cartesian_[s].report();
    diag.tcp_position_error[s] = cartesian_[s].position_error();
    diag.tcp_rotation_error[s] = cartesian_[s].rotation_error();
  }

  clock.Mark(Stage::kCartesian);
}

// The level-2 tasks and the constraints (end stops, manipulability) into tau_rest_,
// tau_constraint_ and tau_base_drive_.
void Controller::ComputeLevel2(const TaskContext& ctx, const RobotState& state,
                               const References& references, double dt, Diagnostics& diag,
                               StageClock& clock) noexcept {
  // Level 2 (§9, §10, §11): end stops above the rest through the continuous projector (§4).
  // The torso and posture impedances damp the null-space velocity v_N = Nᵀ q̇, so that their
  // damping reaches the upper body as −N D Nᵀ q̇ (§11, dissipative for any N); with D q̇ it
  // would be −N D q̇, whose power −q̇ᵀ N D q̇ has no sign while the TCPs move. Their springs
  // keep q. The base rows keep −N D q̇ (tau_base_drive_): they only feed the admittance (§7),
  // and through them the damping of the arms' task-driven motion pulls the base after the TCP
  // (without them the base travelled 0.27 instead of 0.44 m in Fig. 16).
  const bool null_damping = config_.nullspace_velocity_damping;
  v_null_ = state.v;
  projector_.ApplyTranspose(v_null_);
  const TaskContext ctx_null{ctx.model,  ctx.ws,  mt_ws_->M,
                             Mt_factor_, state.q, null_damping ? v_null_ : state.v,
                             p_,         dt,      null_damping ? &state.v : nullptr};
  const bool base_drive = null_damping && has_base_;
  tau_rest_.setZero();
  tau_base_drive_.setZero();
  diag.tasks[Slot(TaskId::kTorso)] = TaskReport{};
  if (torso_frame_ >= 0) {
    const Matrix6d& Lambda_inv = Lambda_inv_torso_;
    const PoseSample desired = references.torso.Sample(state.time);
    if (base_drive) {
      torso_.Compute(ctx, J_torso_, Lambda_inv, desired);
      tau_base_drive_ += torso_.torque();
    }
    torso_.Compute(ctx_null, J_torso_, Lambda_inv, desired);
    tau_rest_ += torso_.torque();
    if (base_drive) tau_base_drive_ -= torso_.torque();
    diag.tasks[Slot(TaskId::kTorso)] = torso_.report();
  }
  clock.Mark(Stage::kTorso);
  diag.tasks[Slot(TaskId::kBasePose)] = TaskReport{};
  if (has_base_) {
    // On the odometry's q̇ (Nᵀ q̇ here changed neither Fig. 16 nor the passivity tests).
    base_pose_.Compute(ctx, references.base_pose_W);
    tau_rest_ += base_pose_.torque();
    diag.tasks[Slot(TaskId::kBasePose)] = base_pose_.report();
  }
  clock.Mark(Stage::kBasePose);
  if (base_drive) {
    posture_.Compute(ctx, references.q_posture);
    tau_base_drive_ += posture_.torque();
  }
  posture_.Compute(ctx_null, references.q_posture);
  tau_rest_ += posture_.torque();
  // A share of the posture damping also acts unprojected, −γ D q̇ (dissipative for any q̇):
  // with the damping on Nᵀ q̇ alone nothing of level 2 damps the task-driven motion, and the
  // Fig. 14 step overshot 12.9 mm (16 mm at 0.5 s); γ = 0.2 gives 5.8 mm (7.1 mm after 0.5 s).
  posture_.ComputeJointDamping(ctx);
  if (base_drive) tau_base_drive_ -= posture_.torque();
  diag.tasks[Slot(TaskId::kPosture)] = posture_.report();
  for (PluginTask& plugin : plugins_) {  // timed with the posture
    plugin.task->Compute(ctx_null);
    tau_rest_ += plugin.task->torque();
    diag.tasks[Slot(plugin.id)] = plugin.task->report();
  }
  clock.Mark(Stage::kPosture);
  limits_.Compute(ctx);
  diag.tasks[Slot(TaskId::kJointLimits)] = limits_.report();
  tau_constraint_ = limits_.torque();
  clock.Mark(Stage::kJointLimits);
  const bool manipulability_constraint = config_.manipulability_constraint;
  for (int s = 0; s < kNumSides; ++s) {
    const std::size_t slot =
        Slot(s == 0 ? TaskId::kManipulabilityRight : TaskId::kManipulabilityLeft);
    diag.tasks[slot] = TaskReport{};
    diag.manipulability_activation[s] = 0.0;
    if (!has_arm_[s]) continue;
    manipulability_[s].Compute(ctx, J_tcp_.middleRows<6>(6 * s), manipulability_constraint);
    (manipulability_constraint ? tau_constraint_ : tau_rest_) += manipulability_[s].torque();
    diag.tasks[slot] = manipulability_[s].report();
    diag.manipulability[s] = manipulability_[s].manipulability();
  }
  clock.Mark(Stage::kManipulability);
}

// The hierarchy (§3, §4): projects the level-2 torques and the null-space damping, sums
// tau_task_, the excess power and the tank. \return false if a task torque is not finite.
bool Controller::ComposeHierarchy(const RobotState& state, const References& references, double dt,
                                  Diagnostics& diag, StageClock& clock) noexcept {
  const bool base_drive = config_.nullspace_velocity_damping && has_base_;
  // The continuous projector (§4) over the end-stop rows and the arms' ∇m rows.
  const bool is_static = config_.projector == ProjectorType::kStatic;
  continuous_.Clear();
  diag.limit_rows_in_projector = 0;
  if (config_.continuous_limit_projection) {
    const auto JT = limits_.active_JT();
    const auto Minv_JT = is_static ? limits_.active_JT() : limits_.active_Minv_JT();
    const auto a = limits_.active_activation();
    for (int i = 0; i < limits_.active_rows(); ++i) {
      if (continuous_.AddRow(JT.col(i), Minv_JT.col(i), a(i))) ++diag.limit_rows_in_projector;
    }
  }
  if (config_.manipulability_constraint) {
    for (int s = 0; s < kNumSides; ++s) {
      if (!has_arm_[s]) continue;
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
  tau_rest_raw_ = tau_rest_;
  if (config_.limits_above_tcp) {
    // τ_c + N_c (τ_level1 + N τ_rest): an active end stop or manipulability row is not pushed
    // through by the TCP impedances (goals outside the workspace). tau_level2_ carries
    // everything but level 1 so that the sum below is unchanged.
    projector_.Apply(tau_rest_);
    tau_level2_ = tau_level1_ + tau_rest_;
    if (use_continuous) continuous_.Apply(tau_level2_);
    tau_level2_ += tau_constraint_ - tau_level1_;
  } else {
    // N (τ_c + N_c τ_rest): end stops and manipulability above the other level-2 tasks only.
    if (use_continuous) continuous_.Apply(tau_rest_);
    tau_level2_ = tau_constraint_ + tau_rest_;
    projector_.Apply(tau_level2_);
  }

  if (base_drive) {
    // N_c has no base columns (end-stop and ∇m rows are upper-body rows), so the base rows of
    // N τ_rest are those of the total; only they take the D q̇ part (see level 2 above).
    projector_.Apply(tau_base_drive_);
    for (int b : base_) tau_level2_(b) += tau_base_drive_(b);
  }

  // Null-space damping −N D_n Nᵀ q̇ (§11), dissipative for any N.
  tau_damping_ = (-p_[ParamId::kNullspaceDampingGain]) * damping_mask_.cwiseProduct(v_null_);
  projector_.Apply(tau_damping_);
  diag.tasks[Slot(TaskId::kNullspaceDamping)] =
      TaskReport{tau_damping_.norm(), p_[ParamId::kNullspaceDampingGain] > 0.0};

  tau_task_ = tau_level1_ + tau_level2_ + tau_damping_ + posture_.joint_damping();
  // A task output that overflowed (a reference so far away that an unsaturated spring's force is
  // infinite, say) stops the step here, before the tank, the admittances and the effort clamp
  // see it (the clamp would turn ±inf into full effort). Nothing but the tasks' own filtered
  // states has moved; the command keeps its previous torques and positions, the base stops.
  if (!tau_task_.allFinite()) {
    return false;
  }
  UpdateExcessPower(state);
  diag.tank_blend = config_.energy_tank ? UpdateEnergyTank(state, references, dt) : 0.0;
  diag.tank_energy = tank_energy_;
  diag.excess_power = excess_power_;
  diag.potential_energy = PotentialEnergy();
  clock.Mark(Stage::kProjection);
  return true;
}

// The safety tasks (§5, §6), added to tau_task_. \return false if the sum is not finite.
bool Controller::ComputeSafety(const TaskContext& ctx, const References& references,
                               Diagnostics& diag, StageClock& clock) noexcept {
  // Safety tasks (§5, §6) above the hierarchy, superposed unprojected; their base and neck
  // components reach the admittances below with the rest of tau_task_.
  diag.tasks[Slot(TaskId::kSelfCollision)] = TaskReport{};
  diag.tasks[Slot(TaskId::kObstacles)] = TaskReport{};
  if (has_collision_) {
    hulls_.Update(ctx.ws);
    const CollisionGains self{
        p_[ParamId::kSelfCollisionMaxForce],     p_[ParamId::kSelfCollisionActivationDistance],
        p_[ParamId::kSelfCollisionDampingRatio], p_[ParamId::kSelfCollisionWeight],
        p_[ParamId::kSelfCollisionBarrierForce], p_[ParamId::kSelfCollisionBarrierDistance]};
    self_collision_.Compute(ctx, hulls_, self);
    const CollisionGains external{
        p_[ParamId::kObstaclesMaxForce],     p_[ParamId::kObstaclesActivationDistance],
        p_[ParamId::kObstaclesDampingRatio], p_[ParamId::kObstaclesWeight],
        p_[ParamId::kObstaclesBarrierForce], p_[ParamId::kObstaclesBarrierDistance]};
    obstacles_.Compute(ctx, hulls_, references.obstacles, external,
                       p_[ParamId::kObstaclesArms] > 0.5);
    tau_task_ += self_collision_.torque();
    tau_task_ += obstacles_.torque();
    if (!tau_task_.allFinite()) {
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

void Controller::UpdateBaseAdmittance(const RobotState& state, double dt, Command& command,
                                      Diagnostics& diag) noexcept {
  // Base admittance (§7, StepBaseAdmittance in mobile_base.cpp) on the base rows of the task
  // torque plus the ICR force, then the leg admittance.
  diag.base_at_rest = true;
  diag.base_wrench_P.setZero();
  command.base_velocity_P.setZero();
  command.leg_velocity.setZero();
  diag.tasks[Slot(TaskId::kIcr)] = TaskReport{};
  diag.tasks[Slot(TaskId::kLegs)] = TaskReport{};
  if (has_base_) {
    const double theta = state.q(base_[2]);
    const Eigen::Rotation2Dd R_WP(theta);
    // ICR repulsion (§7) on the admittance's own velocity: it turns ν without doing work.
    const Eigen::Vector2d v_P = R_WP.inverse() * base_velocity_W_.head<2>();
    const Eigen::Vector3d nu_P(v_P.x(), v_P.y(), base_velocity_W_(2));
    const Eigen::Vector3d& f_icr_P = mobile_base_.ComputeIcrForce(nu_P, p_);
    diag.tasks[Slot(TaskId::kIcr)] = TaskReport{f_icr_P.norm(), f_icr_P.squaredNorm() > 0.0};
    const Eigen::Vector2d f_W =
        Eigen::Vector2d(tau_task_(base_[0]), tau_task_(base_[1])) + R_WP * f_icr_P.head<2>();
    const double m_z = tau_task_(base_[2]) + f_icr_P.z();
    diag.base_wrench_P << R_WP.inverse() *
                              Eigen::Vector2d(tau_task_(base_[0]), tau_task_(base_[1])),
        tau_task_(base_[2]);

    diag.base_at_rest = StepBaseAdmittance(f_W, m_z, dt, p_, base_velocity_W_);
    command.base_velocity_P << R_WP.inverse() * base_velocity_W_.head<2>(), base_velocity_W_(2);

    // Leg repulsion (§7): the leg admittance moves each wheel away from the new ICR.
    mobile_base_.UpdateLegs(command.base_velocity_P, state.leg_length, p_, dt, command.leg_velocity,
                            diag.base);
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
  neck_q_before_ = neck_q_;
  neck_qd_before_ = neck_qd_;
  const double m_n = p_[ParamId::kNeckInertia];
  const double d_n = p_[ParamId::kNeckDamping];
  const double k_n = p_[ParamId::kNeckStiffness];
  for (std::size_t i = 0; i < pc_.size(); ++i) {
    const auto ii = static_cast<Eigen::Index>(i);
    const int k = pc_[i];
    double q_d = neck_q_(ii);
    double qd_d = neck_qd_(ii);
    qd_d = (m_n * qd_d + dt * (tau_task_(k) - k_n * (q_d - references.q_posture(k)))) /
           (m_n + dt * d_n + dt * dt * k_n);
    q_d += dt * qd_d;
    const double lo = model.lower_limits()(k);
    const double hi = model.upper_limits()(k);
    if (q_d < lo || q_d > hi) {
      q_d = std::clamp(q_d, lo, hi);
      qd_d = 0.0;
    }
    neck_q_(ii) = q_d;
    neck_qd_(ii) = qd_d;
    command.position(ii) = q_d;
    command.velocity(ii) = qd_d;
  }
}

// The command: gravity plus the tasks on the torque-controlled joints, clipped at the effort
// limits; nothing non-finite is handed out.
Status Controller::Saturate(const Model& model, Command& command, Diagnostics& diag,
                            StageClock& clock) noexcept {
  // Torques on the torque-controlled joints, clipped at the effort limits.
  tau_cmd_ = torque_mask_.cwiseProduct(gravity_.torque() + tau_task_);
  const double fraction = p_[ParamId::kSaturationEffortFraction];
  int saturated = 0;
  double max_ratio = 0.0;
  for (int k = 0; k < nv_; ++k) {
    if (torque_mask_(k) == 0.0) continue;
    const double limit = fraction * model.effort_limits()(k);
    if (!(limit > 0.0) || !std::isfinite(limit)) continue;
    const double ratio = std::abs(tau_cmd_(k)) / limit;
    max_ratio = std::max(max_ratio, ratio);
    if (ratio > 1.0) {
      tau_cmd_(k) = std::clamp(tau_cmd_(k), -limit, limit);
      ++saturated;
    }
  }
  // The tasks' torques were finite (checked above); a non-finite output here would come from
  // the admittances or the gravity torque. It is never handed out either: the command keeps its
  // previous torques and position commands, the neck admittance goes back to where it was, the
  // base stops. The caller goes to FAULT and activates again, which resets the rest.
  if (!tau_cmd_.allFinite() || !command.position.allFinite() || !command.velocity.allFinite() ||
      !command.base_velocity_P.allFinite() || !command.leg_velocity.allFinite()) {
    neck_q_ = neck_q_before_;
    neck_qd_ = neck_qd_before_;
    command.position = neck_q_before_;
    command.velocity = neck_qd_before_;
    base_velocity_W_.setZero();
    command.base_velocity_P.setZero();
    command.leg_velocity.setZero();
    return Status::kNonFiniteCommand;
  }
  command.tau = tau_cmd_;
  diag.saturated_joints = saturated;
  diag.max_effort_ratio = max_ratio;
  clock.Mark(Stage::kAdmittance);
  return Status::kOk;
}

Status Controller::Step(const Model& model, const RobotState& state, const References& references,
                        const RampedParameters& params, Workspace& ws, Command& command) noexcept {
  if (!active_) return Status::kNotActive;
  if (!StateValid(state) || references.q_posture.size() != nv_ || command.tau.size() != nv_ ||
      command.position.size() != static_cast<Eigen::Index>(pc_.size())) {
    command.base_velocity_P.setZero();
    return Status::kInvalidState;
  }
  params.Evaluate(state.time, p_);
  const double nominal_dt = p_[ParamId::kControlPeriod];
  double dt = have_last_time_ ? state.time - last_time_ : nominal_dt;
  if (!(dt > 0.0 && dt <= 0.1)) dt = nominal_dt;
  last_time_ = state.time;
  have_last_time_ = true;

  StageClock clock(timer_);
  if (!Kinematics(model, state, p_, ws, &clock)) {
    command.base_velocity_P.setZero();
    return Status::kNumericalFailure;
  }
  const TaskContext ctx{model, ws, mt_ws_->M, Mt_factor_, state.q, state.v, p_, dt};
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
  UpdateBaseAdmittance(state, dt, command, diag);
  UpdateNeckAdmittance(model, references, dt, command);
  return Saturate(model, command, diag, clock);
}

}  // namespace rwbc::core
