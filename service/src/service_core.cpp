#include "rwbc/service/service_core.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <ctime>
#include <optional>
#include <string>
#include <vector>

#include "rwbc/config/yaml_node.hpp"
#include "rwbc/core/algorithms.hpp"
#include "rwbc/dds/enum_names.hpp"

namespace rwbc::service {
namespace {

using dds::GoalStateName;
using dds::ModeName;

constexpr std::array<const char*, 2> kObstacleSourceName{"planner", "plant"};

double ThreadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

std::uint64_t RealtimeNs() {
  return static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                        std::chrono::system_clock::now().time_since_epoch())
                                        .count());
}

std::string Truncate(std::string s, std::size_t n) {
  if (s.size() > n) s.resize(n);
  return s;
}

/// The controller's configure-time structure from model.yaml and service.yaml's hierarchy
/// section.
core::ControllerConfig MakeControllerConfig(const config::RobotDescriptionConfig& description,
                                            const HierarchyConfig& hierarchy,
                                            const std::string& source, const core::Model& model) {
  core::ControllerConfig c = config::ControllerStructure(description, model, source);
  c.projector = hierarchy.projector;
  c.limits_above_tcp = hierarchy.limits_above_tcp;
  c.manipulability_constraint = hierarchy.manipulability_constraint;
  c.nullspace_velocity_damping = hierarchy.nullspace_velocity_damping;
  c.energy_tank = hierarchy.energy_tank;
  return c;
}

core::ControllerConfig WithCollision(core::ControllerConfig c,
                                     const core::CollisionModel& collision) {
  c.collision = collision;
  return c;
}

/// A lifecycle rule's reason with its placeholders filled in.
std::string Fill(std::string_view text, const std::string& fault, std::string_view mode,
                 const std::string& ramp) {
  std::string out(text);
  const auto replace = [&](std::string_view key, std::string_view value) {
    if (const auto at = out.find(key); at != std::string::npos) out.replace(at, key.size(), value);
  };
  replace("{fault}", fault);
  replace("{mode}", mode);
  replace("{ramp}", ramp);
  return out;
}

/// The base's ICR (control law §7): h on the unit sphere, its angle to the nearest wheel
/// (ρᵢ = sin² of the ICR–wheel angle) and the steering rate each wheel's motion needs.
void FillBase(const core::MobileBaseDiagnostics& base, std::size_t num_wheels,
              rwbc::Diagnostics& m) {
  const double h = base.icr_direction_P.norm();
  const Eigen::Vector3d icr =
      h > 0.0 ? Eigen::Vector3d(base.icr_direction_P / h) : Eigen::Vector3d::Zero();
  m.icr_sphere().x(icr.x());
  m.icr_sphere().y(icr.y());
  m.icr_sphere().z(icr.z());
  const std::size_t wheels = std::min(num_wheels, base.steering_rate.size());
  double nearest = wheels > 0 && h > 0.0 ? M_PI_2 : 0.0;
  m.steering_rates_rad_per_s().resize(wheels);  // in place after the first sample
  for (std::size_t i = 0; i < wheels; ++i) {
    m.steering_rates_rad_per_s()[i] = base.steering_rate[i];
    if (h > 0.0)
      nearest = std::min(nearest, std::asin(std::sqrt(std::clamp(base.rho[i], 0.0, 1.0))));
  }
  m.icr_singularity_distance(nearest);
}

double Wrap(double angle) { return std::remainder(angle, 2.0 * M_PI); }

/// A duration for a message: "0.2 s", not std::to_string's "0.200000 s".
std::string Seconds(double s) {
  char text[32];
  std::snprintf(text, sizeof text, "%g s", s);
  return text;
}

}  // namespace

ServiceCore::ServiceCore(const ServiceConfig& config, Outbox& out)
    : config_(config),
      out_(out),
      model_options_(config::LoadModelOptions(config.model_path, true)),
      description_config_(config::LoadRobotDescriptionConfig(config.model_path)),
      urdf_text_(config::yaml::ReadFile(config.urdf_path)),
      model_(core::Model::FromUrdfString(urdf_text_, model_options_)),
      collision_(config::LoadCollisionModel(config.collision_path, model_)),
      controller_config_(WithCollision(
          MakeControllerConfig(description_config_, config.hierarchy, config.model_path, model_),
          collision_)),
      controller_(Configure()),
      ws_(model_),
      state_(controller_.MakeState()),
      refs_(controller_.MakeReferences()),
      command_(controller_.MakeCommand()),
      user_params_(LoadControllerParameters(config.controller_path)),
      params_(user_params_) {
  for (const std::string& w : model_.warnings()) spdlog::warn("{}: {}", config_.urdf_path, w);
  config::ValidateRobotDescription(description_config_, model_, config_.model_path);
  for (int s = 0; s < core::kNumSides; ++s) {
    const auto i = static_cast<std::size_t>(s);
    tcp_frame_[i] = controller_config_.tcp_frames[i].empty()
                        ? -1
                        : model_.FrameIndex(controller_config_.tcp_frames[i]);
    goal_context_.tcp_frames[i] = controller_config_.tcp_frames[i];
    goal_context_.tcp_names[i] =
        controller_config_.tcp_frames[i].empty() ? "" : (s == 0 ? "right" : "left");
  }
  torso_frame_ = controller_config_.torso_frame.empty()
                     ? -1
                     : model_.FrameIndex(controller_config_.torso_frame);
  const auto reach = config_.goals.reach_frame.empty()
                         ? std::optional<int>(0)
                         : model_.FindFrame(config_.goals.reach_frame);
  if (!reach) {
    throw ServiceConfigError(config_.source + ": goals.reach_frame = " + config_.goals.reach_frame +
                             ": not a frame of " + config_.urdf_path);
  }
  goal_context_.model = &model_;
  goal_context_.X_WF = &ws_.X_WF;
  goal_context_.reach_frame = *reach;
  goal_context_.limits = config_.goals;
  goal_context_.limits.reach_frame = model_.frame(*reach).name;  // the name errors quote
  for (const core::TaskInfo& task : core::TaskTable()) {
    for (const auto& spring : task.springs) {
      if (spring) gravity_compensation_zero_.push_back(*spring);
    }
  }
  const double period = user_params_[core::ParamId::kControlPeriod];
  state_every_ = std::max<std::uint64_t>(
      1, static_cast<std::uint64_t>(std::llround(1.0 / (period * config_.state_rate_hz))));
  diagnostics_every_ = std::max<std::uint64_t>(
      1, static_cast<std::uint64_t>(std::llround(1.0 / (period * config_.diagnostics_rate_hz))));
  try {
    if (!config_.gaze.joints[0].empty() || !config_.gaze.joints[1].empty()) {
      gaze_ = GazeSolver(model_, config_.gaze);
    }
  } catch (const std::invalid_argument& e) {
    throw ServiceConfigError(config_.source + ": " + e.what());
  }
  mapping_ = JointMapping::FromModel(model_, controller_, controller_config_,
                                     description_config_.base_wheels.size());
  posture_.q_from.reserve(static_cast<std::size_t>(model_.nv()));
  status_period_ = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(1.0 / config_.status_rate_hz));
  watchdog_ = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(config_.watchdog_timeout_s));
  spdlog::info("model '{}': {} coordinates, {} collision hulls; domain {}, namespace '{}'",
               model_.robot_name(), model_.nv(), collision_.hulls.size(), config_.domain_id,
               config_.robot_namespace);
}

void ServiceCore::OnDescription(const rwbc::RobotDescription& d) {
  std::vector<std::string> names;
  for (const auto& n : d.joint_names()) names.push_back(n.to_string());
  try {
    JointMapping map = JointMapping::Resolve(model_, controller_, controller_config_, names,
                                             d.joint_modes(), d.wheel_module_names().size());
    const bool changed = !(map == mapping_);
    if (changed && Commanding()) {
      EnterFault(FaultKind::kOther, "the plant's joint order changed while commanding");
    }
    mapping_ = std::move(map);
    if (changed || !plant_mapping_) {
      plant_mapping_ = true;
      PublishDescription();
      spdlog::info("plant description: {} joints, {} wheel modules", mapping_.size(),
                   mapping_.num_wheels);
    }
    plant_mapping_ = true;
  } catch (const std::exception& e) {
    // Bad input loses nothing: the joint order in force (if any) stays, and so does the mode.
    spdlog::error("plant description rejected ({}): {}",
                  plant_mapping_ ? "the joint order in force stays" : "still no joint order",
                  e.what());
  }
}

// ----------------------------------------------------------------------------------- loop

void ServiceCore::Start(Clock::time_point now) {
  now_ = now;
  last_sensor_wall_ = now;
  link_lost_wall_ = now;
  next_status_ = now + status_period_;
  PublishDescription();
  PublishGainStatus(0, true, "start-up values from " + config_.controller_path);
  PublishStatus();
}

void ServiceCore::Tick(Clock::time_point now) {
  now_ = now;
  CheckWatchdog(now);
  if (now < next_status_) return;
  next_status_ += status_period_;
  if (now > next_status_) next_status_ = now + status_period_;
  PublishStatus();
  if (now - last_gain_status_wall_ > std::chrono::seconds(1)) {
    last_gain_status_.header().seq(seq_gains_++);
    out_.GainStatus(last_gain_status_);
    last_gain_status_wall_ = now;
  }
}

void ServiceCore::Finish() {
  if (plant_mapping_ && have_last_step_) {
    BrakeActuator(mapping_, last_step_, actuator_msg_);
    out_.Actuator(actuator_msg_);
  }
  spdlog::info("control thread stopped after {} steps", steps_);
}

// ----------------------------------------------------------------------------------- sensor link

void ServiceCore::CheckWatchdog(Clock::time_point now) {
  // Only a sample that was used moves last_sensor_wall_, so rejected samples (or samples before
  // the joint order is known) count as missing and a stream of them trips the watchdog as
  // silence does.
  if (!link_ok_ || now - last_sensor_wall_ <= watchdog_) return;
  link_ok_ = false;
  link_lost_wall_ = now;
  const double ms = std::chrono::duration<double, std::milli>(now - last_sensor_wall_).count();
  const std::uint64_t rejected = bad_samples_ - bad_samples_at_last_good_;
  char text[200];
  if (rejected > 0) {
    std::snprintf(text, sizeof text,
                  "watchdog: no valid sensor sample for %.1f ms (limit %.1f ms; %llu rejected "
                  "meanwhile)",
                  ms, config_.watchdog_timeout_s * 1e3, static_cast<unsigned long long>(rejected));
  } else {
    std::snprintf(text, sizeof text, "watchdog: no sensor sample for %.1f ms (limit %.1f ms)", ms,
                  config_.watchdog_timeout_s * 1e3);
  }
  if (Commanding()) {
    EnterFault(FaultKind::kWatchdog, text);
  } else {
    spdlog::warn("{}", text);
    PublishStatus();
  }
}

void ServiceCore::OnSensors(const rwbc::SensorState& sensors, Clock::time_point now) {
  now_ = now;
  if (!plant_mapping_) return;  // the joint order is not known yet
  if (const std::string why = SensorsToState(sensors, mapping_, state_); !why.empty()) {
    ++bad_samples_;
    if (bad_samples_ < 10 || bad_samples_ % 1000 == 0) {
      spdlog::warn("sensor sample {} rejected: {}", sensors.step(), why);
    }
    return;  // counts as missing: the watchdog decides
  }
  AcceptSample(sensors, now);
  const bool commanded = Commanding() && StepController();
  if (commanded) {
    CommandToActuator(command_, mapping_, sensors.step(), actuator_msg_);
  } else {
    BrakeActuator(mapping_, sensors.step(), actuator_msg_);
  }
  actuator_msg_.header().seq(seq_actuator_++);
  actuator_msg_.header().stamp_ns(sensors.header().stamp_ns());
  out_.Actuator(actuator_msg_);

  if (commanded) TrackGoals(state_.time);
  if (sensors.step() % state_every_ == 0) PublishState(sensors);
  if (commanded && sensors.step() % diagnostics_every_ == 0) PublishDiagnostics(sensors.step());
}

void ServiceCore::AcceptSample(const rwbc::SensorState& sensors, Clock::time_point now) {
  last_sensor_wall_ = now;
  bad_samples_at_last_good_ = bad_samples_;
  if (have_last_step_ && sensors.step() > last_step_ + 1) {
    missed_ += sensors.step() - last_step_ - 1;
  }
  if (have_last_step_ && sensors.step() < last_step_) {
    char text[160];
    std::snprintf(text, sizeof text, "plant step went back from %llu to %llu (plant restarted)",
                  static_cast<unsigned long long>(last_step_),
                  static_cast<unsigned long long>(sensors.step()));
    if (Commanding() && link_ok_) {
      // A plant restarted inside the watchdog's time: its clock, pose and joint state start over,
      // so the goals, ramps and references of the old one must not carry over. Handled as a
      // link that broke and came back with this sample: FAULT, then re-latched below.
      EnterFault(FaultKind::kWatchdog, text);
      std::snprintf(restart_text_, sizeof restart_text_, "%s", text);
      link_ok_ = false;
      link_lost_wall_ = now;
    } else {
      spdlog::info("{}", text);
    }
  }
  last_step_ = sensors.step();
  have_last_step_ = true;
  have_state_ = true;
  if (!link_ok_) LinkBack(sensors, now);
}

void ServiceCore::LinkBack(const rwbc::SensorState& sensors, Clock::time_point now) {
  link_ok_ = true;
  if (mode_ != rwbc::SERVICE_MODE_FAULT || fault_kind_ != FaultKind::kWatchdog) {
    spdlog::info("sensor link up (step {})", sensors.step());
    PublishStatus();
    return;
  }
  // What came back: the sensors after a gap, or a restarted plant (its cause in the text: the
  // FAULT before it and this status can be one latched sample apart).
  const double ms = std::chrono::duration<double, std::milli>(now - link_lost_wall_).count();
  char cause[200];
  if (restart_text_[0] != '\0') {
    std::snprintf(cause, sizeof cause, "%s", restart_text_);
  } else {
    std::snprintf(cause, sizeof cause, "sensors back after %.0f ms", ms);
  }
  restart_text_[0] = '\0';
  // Re-latch: references = measured, ramps restarted in the plant's (possibly new) clock. A
  // failed latch has gone to FAULT with its own reason (not a watchdog one, so the next sample
  // does not come here again): that FAULT stands, and this sample is answered with a brake like
  // any other in FAULT.
  params_ = core::RampedParameters(Effective(rwbc::SERVICE_MODE_ACTIVE));
  if (!Latch()) return;
  fault_kind_ = FaultKind::kNone;
  fault_reason_.clear();
  char text[320];
  if (config_.resume_on_recovery) {
    std::snprintf(text, sizeof text,
                  "%s: desired poses re-latched to the measured ones, resumed "
                  "(resume_on_recovery)",
                  cause);
    SetMode(rwbc::SERVICE_MODE_ACTIVE, text);
  } else {
    std::snprintf(text, sizeof text, "%s: desired poses re-latched; send ACTIVATE", cause);
    SetMode(rwbc::SERVICE_MODE_INACTIVE, text);
  }
}

bool ServiceCore::StepController() {
  const double t = state_.time;
  UpdatePostureReferences(t);
  const double cpu0 = ThreadCpuSeconds();
  const core::Status status = controller_.Step(model_, state_, refs_, params_, ws_, command_);
  compute_time_s_ = ThreadCpuSeconds() - cpu0;
  compute_ring_[compute_count_ % kStatWindow] = compute_time_s_;
  ++compute_count_;
  compute_max_since_diag_ = std::max(compute_max_since_diag_, compute_time_s_);
  ++steps_;
  if (status != core::Status::kOk) {
    EnterFault(FaultKind::kOther, std::string("controller step failed: ") + core::ToString(status));
    return false;
  }
  // Π acts over the step that follows; a gap (fault, missed samples) is not integrated.
  const double power = command_.diagnostics.excess_power;
  excess_power_max_since_diag_ =
      steps_since_diag_++ == 0 ? power : std::max(excess_power_max_since_diag_, power);
  tank_blend_max_since_diag_ =
      std::max(tank_blend_max_since_diag_, command_.diagnostics.tank_blend);
  const double dt = t - last_step_time_;
  if (last_power_ > 0.0 && dt > 0.0 && dt <= kMaxObserverStep)
    injected_since_diag_ += last_power_ * dt;
  last_power_ = power;
  last_step_time_ = t;
  return true;
}

// ----------------------------------------------------------------------------------- lifecycle

bool ServiceCore::Latch() {
  if (!have_state_) return false;
  const core::Status s = controller_.Activate(model_, state_, params_, ws_, refs_);
  if (s != core::Status::kOk) {
    EnterFault(FaultKind::kOther, std::string("latching failed: ") + core::ToString(s));
    return false;
  }
  return true;
}

core::ParameterSet ServiceCore::Effective(rwbc::ServiceMode mode) const {
  core::ParameterSet p = user_params_;
  for (int t = 0; t < core::kNumTasks; ++t) {
    const auto i = static_cast<std::size_t>(t);
    const auto& weight = core::TaskTable()[i].weight;
    if (task_disabled_[i] && weight) p[*weight] = 0.0;
  }
  if (mode == rwbc::SERVICE_MODE_GRAVITY_COMPENSATION) {
    for (core::ParamId id : gravity_compensation_zero_) p[id] = 0.0;
  }
  return p;
}

void ServiceCore::RequestEffective(double ramp_s) {
  if (const auto error = params_.Request(Effective(mode_), state_.time, ramp_s)) {
    spdlog::error("internal: effective parameter set rejected: {}: {}", error->field,
                  error->reason);
  }
}

void ServiceCore::SetMode(rwbc::ServiceMode mode, const std::string& reason) {
  if (mode != mode_) spdlog::info("{} -> {}: {}", ModeName(mode_), ModeName(mode), reason);
  mode_ = mode;
  transition_reason_ = reason;
  PublishStatus();
}

void ServiceCore::EnterFault(FaultKind kind, const std::string& reason) {
  spdlog::error("FAULT: {}", reason);
  fault_kind_ = kind;
  fault_reason_ = reason;
  AbortGoals("service FAULT: " + reason);
  SetMode(rwbc::SERVICE_MODE_FAULT, reason);
}

void ServiceCore::OnCommand(const rwbc::ServiceCommand& c, Clock::time_point now) {
  now_ = now;
  // A repeat (rwbc-cmd writes an unanswered command again) gets the first answer and is not run
  // again: most commands are idempotent (ACTIVATE when ACTIVE is "already ACTIVE"), but a
  // repeated HOLD would abort a goal sent since, DEACTIVATE would stop a re-activated service
  // and CLEAR_FAULT would clear a newer fault.
  const std::uint64_t key = RepeatKey(c);
  if (c.request_id() != 0) {
    if (const CommandAnswer* a = command_answers_.Find(c.request_id(), key)) {
      last_request_id_ = c.request_id();
      last_command_result_ = a->result;
      transition_reason_ = a->reason.to_string();
      spdlog::info(
          "command {} repeated (same id, stamp and content): not run again, first "
          "answer re-sent",
          c.request_id());
      PublishStatus();
      return;
    }
  }
  last_request_id_ = c.request_id();
  const rwbc::ServiceMode before = mode_;
  bool accepted = false;
  std::string reason;
  if (const LifecycleRule* rule =
          FindLifecycleRule(c.command(), mode_, link_ok_ && plant_mapping_)) {
    accepted = rule->accepted && ApplyRule(*rule, c, reason);
    if (!rule->accepted) reason = Fill(rule->reason, fault_reason_, ModeName(mode_), "");
  } else {
    reason = "command = " + std::to_string(static_cast<int>(c.command())) + ": unknown command";
  }
  last_command_result_ = accepted ? rwbc::COMMAND_RESULT_ACCEPTED : rwbc::COMMAND_RESULT_REJECTED;
  if (c.request_id() != 0) {
    CommandAnswer answer;
    answer.result = last_command_result_;
    answer.reason = Truncate(reason, static_cast<std::size_t>(rwbc::MAX_MESSAGE_LENGTH));
    command_answers_.Remember(c.request_id(), key, answer);
  }
  if (before != mode_) {
    spdlog::info("{} -> {}: {}", ModeName(before), ModeName(mode_), reason);
  } else {
    spdlog::info("command {}: {}", c.request_id(), reason);
  }
  transition_reason_ = reason;
  PublishStatus();
}

bool ServiceCore::ApplyRule(const LifecycleRule& rule, const rwbc::ServiceCommand& c,
                            std::string& reason) {
  const std::string_view command = dds::CommandName(c.command());
  reason = Fill(rule.reason, fault_reason_, ModeName(mode_), Seconds(config_.mode_ramp_s));
  const auto failed = [&] {  // a latch went to FAULT with its reason
    reason = std::string(command) + " failed: " + fault_reason_;
    return false;
  };
  switch (rule.effect) {
    case LifecycleEffect::kNone:
      break;
    case LifecycleEffect::kActivate:
      mode_ = rule.next;
      params_ = core::RampedParameters(Effective(mode_));
      if (!Latch()) return failed();
      break;
    case LifecycleEffect::kResume:
      mode_ = rule.next;
      RequestEffective(config_.mode_ramp_s);  // stiffness back up from 0: no jump
      if (!Latch()) return failed();
      break;
    case LifecycleEffect::kDeactivate:
      AbortGoals("service deactivated");
      break;
    case LifecycleEffect::kGravityFromRest:
      AbortGoals("mode changed to GRAVITY_COMPENSATION");
      params_ = core::RampedParameters(Effective(rwbc::SERVICE_MODE_ACTIVE));
      if (!Latch()) return failed();
      mode_ = rule.next;
      RequestEffective(config_.mode_ramp_s);
      break;
    case LifecycleEffect::kGravity:
      AbortGoals("mode changed to GRAVITY_COMPENSATION");
      mode_ = rule.next;
      RequestEffective(config_.mode_ramp_s);
      break;
    case LifecycleEffect::kHold:
      AbortGoals("HOLD: desired poses re-latched");
      if (!Latch()) return failed();
      break;
    case LifecycleEffect::kSwitchTask: {
      bool accepted = false;
      reason = SwitchTask(c, accepted);
      return accepted;
    }
    case LifecycleEffect::kClearFault:
      fault_kind_ = FaultKind::kNone;
      fault_reason_.clear();
      break;
  }
  if (!rule.keep_mode) mode_ = rule.next;
  return true;
}

std::string ServiceCore::SwitchTask(const rwbc::ServiceCommand& c, bool& accepted) {
  const bool enable = c.command() == rwbc::COMMAND_KIND_ENABLE_TASK;
  const std::string task_name = c.task_name().to_string();
  const std::optional<core::TaskId> found = core::FindTask(task_name);
  if (!found || !core::Info(*found).weight) {
    std::string known;
    for (const core::TaskInfo& task : core::TaskTable()) {
      if (task.weight) known += (known.empty() ? "" : ", ") + std::string(task.name);
    }
    accepted = false;
    return "task_name = '" + task_name +
           "': " + (!found ? "unknown task" : "this task cannot be switched") +
           " (switchable: " + known + ")";
  }
  // Tasks that share one weight parameter (manipulability.right and .left share
  // manipulability.weight) are switched together, and the answer and rwbc/status say so.
  const core::ParamId weight = *core::Info(*found).weight;
  std::string also;
  for (const core::TaskInfo& task : core::TaskTable()) {
    if (task.weight != weight) continue;
    task_disabled_[static_cast<std::size_t>(task.id)] = !enable;
    if (task.id != *found) also += (also.empty() ? "" : ", ") + std::string(task.name);
  }
  RequestEffective(config_.task_ramp_s);
  accepted = true;
  std::string reason = std::string(enable ? "ENABLE_TASK " : "DISABLE_TASK ") + task_name +
                       ": weight ramped over " + Seconds(config_.task_ramp_s);
  if (!also.empty()) {
    reason += std::string("; ") + (enable ? "enabled" : "disabled") + " with it: " + also +
              " (they share " + std::string(core::Info(weight).name) + ")";
  }
  return reason;
}

// ----------------------------------------------------------------------------------- goals

void ServiceCore::SendGoalStatus(const GoalRef& goal, rwbc::GoalKind kind, rwbc::GoalState state,
                                 const std::string& reason, double progress, double position_error,
                                 double orientation_error, std::uint64_t preempted_by) {
  rwbc::GoalStatus s;
  s.header().seq(seq_goal_status_++);
  s.header().stamp_ns(RealtimeNs());
  s.goal_id(goal.id);
  s.kind(kind);
  s.status(state);
  s.reason(Truncate(reason, static_cast<std::size_t>(rwbc::MAX_MESSAGE_LENGTH)));
  s.progress(progress);
  s.position_error_m(position_error);
  s.orientation_error_rad(orientation_error);
  s.preempted_by(preempted_by);
  out_.GoalStatus(s);
  // goal_id 0 is rejected and never runs: nothing to remember.
  if (goal.id != 0) {
    RecentRequests<rwbc::GoalStatus, kRememberedGoals>& seen = Seen(kind);
    if (rwbc::GoalStatus* last = seen.Find(goal.id, goal.key)) {
      *last = s;
    } else {
      seen.Remember(goal.id, goal.key, s);
    }
  }
}

bool ServiceCore::AnswerRepeatedGoal(const GoalRef& goal, rwbc::GoalKind kind) {
  if (goal.id == 0) return false;
  rwbc::GoalStatus* last = Seen(kind).Find(goal.id, goal.key);
  if (last == nullptr) return false;
  // Not executed again: a repeat would preempt the goal by itself and restart its trajectory.
  // A goal still running is answered ACTIVE with its progress and errors now, any other with
  // the last status it was given (ACCEPTED is always followed by ACTIVE).
  rwbc::GoalStatus& s = *last;
  const double t = state_.time;
  const core::Diagnostics& d = command_.diagnostics;
  bool running = false;
  if (kind == rwbc::GOAL_KIND_TCP) {
    for (std::size_t side = 0; side < tcp_goal_.size(); ++side) {
      const TcpGoalSlot& slot = tcp_goal_[side];
      if (!slot.active || slot.goal.id != goal.id || slot.goal.key != goal.key) continue;
      running = true;
      const double span = slot.t_end - slot.t0;
      s.progress(span > 0.0 ? std::clamp((t - slot.t0) / span, 0.0, 1.0) : 1.0);
      s.position_error_m(d.tcp_position_error[side]);
      s.orientation_error_rad(d.tcp_rotation_error[side]);
    }
  } else if (posture_.active && posture_.goal.id == goal.id && posture_.goal.key == goal.key) {
    running = true;
    s.progress(posture_.duration > 0.0 ? std::clamp((t - posture_.t0) / posture_.duration, 0.0, 1.0)
                                       : 1.0);
  }
  if (running) {
    s.status(rwbc::GOAL_STATE_ACTIVE);
    s.reason("");
    s.preempted_by(0);
  }
  s.header().seq(seq_goal_status_++);
  s.header().stamp_ns(RealtimeNs());
  out_.GoalStatus(s);
  spdlog::info(
      "{} goal {} repeated (same id, stamp and content): not run again, answered {} "
      "(progress {:.2f})",
      kind == rwbc::GOAL_KIND_TCP ? "TCP" : "posture", goal.id, GoalStateName(s.status()),
      s.progress());
  return true;
}

void ServiceCore::OnTcpGoal(const rwbc::TcpGoal& goal) {
  const GoalRef ref{goal.goal_id(), RepeatKey(goal)};
  if (AnswerRepeatedGoal(ref, rwbc::GOAL_KIND_TCP)) return;
  if (mode_ != rwbc::SERVICE_MODE_ACTIVE) {
    SendGoalStatus(
        ref, rwbc::GOAL_KIND_TCP, rwbc::GOAL_STATE_REJECTED,
        std::string("mode: the service is ") + ModeName(mode_) + ", TCP goals need ACTIVE");
    return;
  }
  TcpTarget target;
  if (const auto why = ToTcpTarget(goal, goal_context_, target)) {
    spdlog::warn("TCP goal {} rejected: {}", goal.goal_id(), *why);
    SendGoalStatus(ref, rwbc::GOAL_KIND_TCP, rwbc::GOAL_STATE_REJECTED, *why);
    return;
  }
  const auto side = static_cast<std::size_t>(target.side);
  const double t = state_.time;
  TcpGoalSlot& slot = tcp_goal_[side];
  if (slot.active) {
    SendGoalStatus(slot.goal, rwbc::GOAL_KIND_TCP, rwbc::GOAL_STATE_PREEMPTED,
                   "preempted by goal " + std::to_string(goal.goal_id()), 0.0, 0.0, 0.0,
                   goal.goal_id());
  }
  // Start from the desired pose and twist in force now: neither the set-point nor its velocity
  // jumps when a moving goal is preempted.
  const core::PoseSample now = refs_.tcp[side].Sample(t);
  if (target.streamed) {
    refs_.tcp[side].SetPoint(target.X_W);
  } else {
    refs_.tcp[side].Start(now.pose, target.X_W, t, target.duration_s, target.law, now.twist_W);
  }
  slot = {true, ref, t, t + target.duration_s};
  SendGoalStatus(ref, rwbc::GOAL_KIND_TCP, rwbc::GOAL_STATE_ACCEPTED, "");
  SendGoalStatus(ref, rwbc::GOAL_KIND_TCP, rwbc::GOAL_STATE_ACTIVE, "");
  spdlog::info("TCP goal {} for {} accepted: {:.3f} s", goal.goal_id(),
               goal_context_.tcp_names[side], target.duration_s);
}

void ServiceCore::OnPostureGoal(const rwbc::PostureGoal& goal) {
  const GoalRef ref{goal.goal_id(), RepeatKey(goal)};
  if (AnswerRepeatedGoal(ref, rwbc::GOAL_KIND_POSTURE)) return;
  if (mode_ != rwbc::SERVICE_MODE_ACTIVE) {
    SendGoalStatus(
        ref, rwbc::GOAL_KIND_POSTURE, rwbc::GOAL_STATE_REJECTED,
        std::string("mode: the service is ") + ModeName(mode_) + ", posture goals need ACTIVE");
    return;
  }
  PostureTarget target;
  PostureReach reach;
  reach.reach_origin_W =
      ws_.X_WF[static_cast<std::size_t>(goal_context_.reach_frame)].translation();
  const auto& base = mapping_.base_coordinates;
  if (base[0] >= 0 && base[1] >= 0) reach.base_xy_W = {state_.q(base[0]), state_.q(base[1])};
  if (const auto why =
          ToPostureTarget(goal, model_, base, torso_frame_ >= 0, config_.goals, target,
                          gaze_.configured() ? &gaze_.coordinates() : nullptr, &reach)) {
    spdlog::warn("posture goal {} rejected: {}", goal.goal_id(), *why);
    SendGoalStatus(ref, rwbc::GOAL_KIND_POSTURE, rwbc::GOAL_STATE_REJECTED, *why);
    return;
  }
  const double t = state_.time;
  if (posture_.active) {
    SendGoalStatus(posture_.goal, rwbc::GOAL_KIND_POSTURE, rwbc::GOAL_STATE_PREEMPTED,
                   "preempted by goal " + std::to_string(goal.goal_id()), 0.0, 0.0, 0.0,
                   goal.goal_id());
  }
  posture_.active = true;
  posture_.goal = ref;
  posture_.t0 = t;
  posture_.duration = target.duration_s;
  posture_.law = target.law;
  posture_.base_from = refs_.base_pose_W;
  posture_.q_from.clear();
  for (int k : target.coordinates) posture_.q_from.push_back(refs_.q_posture(k));
  std::string accepted_reason;
  if (target.use_gaze) {
    const auto& c = gaze_.coordinates();
    posture_.gaze_from = {refs_.q_posture(c[0]), refs_.q_posture(c[1])};
    // ws_ holds the kinematics of the last step: the head's base as it is now.
    posture_.gaze = gaze_.Solve(ws_, target.gaze_W, posture_.gaze_from);
    const GazeSolution& g = posture_.gaze;
    spdlog::info(
        "posture goal {}: gaze point ({:.3f}, {:.3f}, {:.3f}) -> pan {:.3f}, tilt {:.3f} rad "
        "(now {:.3f}, {:.3f}; pointing error left {:.4f} rad)",
        goal.goal_id(), target.gaze_W.x(), target.gaze_W.y(), target.gaze_W.z(), g.q[0], g.q[1],
        state_.q(c[0]), state_.q(c[1]), g.error_rad);
    if (g.error_rad > config_.gaze.tolerance_rad) {
      char text[240];
      std::snprintf(text, sizeof text,
                    "gaze_point_m outside the neck's range: pan %.3f, tilt %.3f rad%s%s%s%s, "
                    "pointing error %.3f rad left (tolerance %.3f)",
                    g.q[0], g.q[1], g.clamped[0] || g.clamped[1] ? ", at the limit of " : "",
                    g.clamped[0] ? config_.gaze.joints[0].c_str() : "",
                    g.clamped[0] && g.clamped[1] ? " and " : "",
                    g.clamped[1] ? config_.gaze.joints[1].c_str() : "", g.error_rad,
                    config_.gaze.tolerance_rad);
      accepted_reason = text;
      spdlog::warn("posture goal {}: {}", goal.goal_id(), accepted_reason);
    }
  }
  if (target.use_torso) {
    const core::PoseSample now = refs_.torso.Sample(t);
    if (target.streamed) {
      refs_.torso.SetPoint(target.torso_W);
    } else {
      refs_.torso.Start(now.pose, target.torso_W, t, target.duration_s, target.law, now.twist_W);
    }
  }
  posture_.target = std::move(target);
  SendGoalStatus(ref, rwbc::GOAL_KIND_POSTURE, rwbc::GOAL_STATE_ACCEPTED, accepted_reason);
  SendGoalStatus(ref, rwbc::GOAL_KIND_POSTURE, rwbc::GOAL_STATE_ACTIVE, "");
}

void ServiceCore::UpdatePostureReferences(double t) {
  if (!posture_.active) return;
  const double tau = posture_.duration > 0.0 ? (t - posture_.t0) / posture_.duration : 1.0;
  const double s = core::EvaluateTimeLaw(posture_.law, tau).s;
  const PostureTarget& target = posture_.target;
  for (std::size_t i = 0; i < target.coordinates.size(); ++i) {
    refs_.q_posture(target.coordinates[i]) =
        posture_.q_from[i] + s * (target.positions[i] - posture_.q_from[i]);
  }
  if (target.use_gaze) {
    // Re-aimed every step from the head's current base (torso and base move): a fixation of
    // a world point. ws_ holds the previous step's kinematics; allocation-free.
    posture_.gaze = gaze_.Solve(ws_, target.gaze_W, posture_.gaze.q);
    const auto& c = gaze_.coordinates();
    for (std::size_t i = 0; i < 2; ++i) {
      refs_.q_posture(c[i]) =
          posture_.gaze_from[i] + s * (posture_.gaze.q[i] - posture_.gaze_from[i]);
    }
  }
  if (target.use_base) {
    Eigen::Vector3d delta = target.base_W - posture_.base_from;
    delta.z() = Wrap(delta.z());
    refs_.base_pose_W = posture_.base_from + s * delta;
  }
}

void ServiceCore::TrackGoals(double t) {
  TrackTcpGoals(t);
  if (posture_.active && t >= posture_.t0 + posture_.duration) TrackPostureGoal(t);
}

void ServiceCore::TrackTcpGoals(double t) {
  const core::Diagnostics& d = command_.diagnostics;
  const GoalLimits& limits = config_.goals;
  for (int s = 0; s < core::kNumSides; ++s) {
    TcpGoalSlot& slot = tcp_goal_[static_cast<std::size_t>(s)];
    if (!slot.active || t < slot.t_end) continue;
    const double pe = d.tcp_position_error[static_cast<std::size_t>(s)];
    const double oe = d.tcp_rotation_error[static_cast<std::size_t>(s)];
    if (pe <= limits.position_tolerance_m && oe <= limits.orientation_tolerance_rad) {
      slot.active = false;
      SendGoalStatus(slot.goal, rwbc::GOAL_KIND_TCP, rwbc::GOAL_STATE_SUCCEEDED, "", 1.0, pe, oe);
    } else if (t > slot.t_end + limits.settle_timeout_s) {
      slot.active = false;
      char text[200];
      std::snprintf(text, sizeof text,
                    "not within tolerance %.3f s after the trajectory ended: position error "
                    "%.4f m (tolerance %.4f), orientation error %.4f rad (tolerance %.4f)",
                    limits.settle_timeout_s, pe, limits.position_tolerance_m, oe,
                    limits.orientation_tolerance_rad);
      SendGoalStatus(slot.goal, rwbc::GOAL_KIND_TCP, rwbc::GOAL_STATE_ABORTED, text, 1.0, pe, oe);
    }
  }
}

void ServiceCore::TrackPostureGoal(double t) {
  const GoalLimits& limits = config_.goals;
  const PostureTarget& target = posture_.target;
  double joint_error = 0.0;
  int worst = -1;  // the coordinate with the largest error (a name is looked up only to abort)
  for (std::size_t i = 0; i < target.coordinates.size(); ++i) {
    const double e = std::abs(state_.q(target.coordinates[i]) - target.positions[i]);
    if (worst < 0 || e > joint_error) {
      joint_error = e;
      worst = target.coordinates[i];
    }
  }
  double torso_error = 0.0;
  double torso_angle = 0.0;
  if (target.use_torso && torso_frame_ >= 0) {
    const auto& X = ws_.X_WF[static_cast<std::size_t>(torso_frame_)];
    torso_error = (X.translation() - target.torso_W.p_W).norm();
    torso_angle = Eigen::Quaterniond(X.linear()).angularDistance(target.torso_W.q_WF);
  }
  double base_error = 0.0;
  double base_angle = 0.0;
  if (target.use_base) {
    const auto& b = mapping_.base_coordinates;
    base_error = std::hypot(state_.q(b[0]) - target.base_W.x(), state_.q(b[1]) - target.base_W.y());
    if (b[2] >= 0) base_angle = std::abs(Wrap(state_.q(b[2]) - target.base_W.z()));
  }
  double gaze_error = 0.0;
  if (target.use_gaze) {
    const auto& c = gaze_.coordinates();
    gaze_error = gaze_.PointingError(ws_, target.gaze_W, {state_.q(c[0]), state_.q(c[1])});
  }
  const bool ok =
      joint_error <= limits.joint_tolerance_rad && torso_error <= limits.position_tolerance_m &&
      torso_angle <= limits.orientation_tolerance_rad &&
      base_error <= limits.position_tolerance_m && base_angle <= limits.orientation_tolerance_rad &&
      gaze_error <= config_.gaze.tolerance_rad;
  // GoalStatus: position_error_m the torso's and the base's, orientation_error_rad the largest
  // angle (joints, torso, base heading, gaze).
  const double position_error = std::max(torso_error, base_error);
  const double angle_error = std::max({joint_error, torso_angle, base_angle, gaze_error});
  if (ok) {
    posture_.active = false;
    SendGoalStatus(posture_.goal, rwbc::GOAL_KIND_POSTURE, rwbc::GOAL_STATE_SUCCEEDED, "", 1.0,
                   position_error, angle_error);
  } else if (t > posture_.t0 + posture_.duration + limits.settle_timeout_s) {
    posture_.active = false;
    char text[400];
    std::snprintf(
        text, sizeof text,
        "not within tolerance %.1f s after the trajectory ended:%s%s%s joint error %.4f "
        "(tolerance %.4f), torso %.4f m / %.4f rad, base %.4f m / %.4f rad (tolerances "
        "%.4f m, %.4f rad), gaze pointing error %.4f rad (tolerance %.4f)%s",
        limits.settle_timeout_s, worst >= 0 ? " worst joint " : "",
        worst >= 0 ? model_.coordinate_names()[static_cast<std::size_t>(worst)].c_str() : "",
        worst >= 0 ? "," : "", joint_error, limits.joint_tolerance_rad, torso_error, torso_angle,
        base_error, base_angle, limits.position_tolerance_m, limits.orientation_tolerance_rad,
        gaze_error, config_.gaze.tolerance_rad,
        posture_.gaze.clamped[0] || posture_.gaze.clamped[1] ? ", neck at a limit" : "");
    SendGoalStatus(posture_.goal, rwbc::GOAL_KIND_POSTURE, rwbc::GOAL_STATE_ABORTED, text, 1.0,
                   position_error, angle_error);
  }
}

void ServiceCore::AbortGoals(const std::string& reason) {
  for (TcpGoalSlot& slot : tcp_goal_) {
    if (slot.active) {
      slot.active = false;
      SendGoalStatus(slot.goal, rwbc::GOAL_KIND_TCP, rwbc::GOAL_STATE_ABORTED, reason);
    }
  }
  if (posture_.active) {
    posture_.active = false;
    SendGoalStatus(posture_.goal, rwbc::GOAL_KIND_POSTURE, rwbc::GOAL_STATE_ABORTED, reason);
  }
}

// ----------------------------------------------------------------------------------- gains

void ServiceCore::OnGains(const rwbc::GainUpdate& update) {
  // Clients write an unanswered update again (same request id) because a reliable volatile
  // reader can drop a sample written right after matching: answer a repeat with the first
  // answer rather than applying it (and restarting its ramp) twice.
  // A repeat is the same id and the same content (RepeatKey): another client, or a restarted
  // one, that uses the same id for other parameters is a new request.
  const std::uint64_t key = RepeatKey(update);
  if (update.request_id() != 0) {
    for (const GainAnswer& a : gain_answers_) {
      if (a.request_id == update.request_id() && a.key == key) {
        spdlog::info("gain update {} repeated: answer re-sent", update.request_id());
        PublishGainStatus(a.request_id, a.accepted, a.reason);
        return;
      }
    }
  }
  core::ParameterSet next;
  if (const auto why = ToParameterSet(update, user_params_, config_.max_gain_ramp_s, next)) {
    spdlog::warn("gain update {} rejected: {}", update.request_id(), *why);
    AnswerGains(update.request_id(), key, false, *why);
    return;
  }
  const core::ParameterSet previous = user_params_;
  user_params_ = next;
  if (const auto error = params_.Request(Effective(mode_), state_.time, update.ramp_time_s())) {
    user_params_ = previous;
    AnswerGains(update.request_id(), key, false, error->field + ": " + error->reason);
    return;
  }
  spdlog::info("gain update {} accepted: {} parameters, ramp {} s", update.request_id(),
               update.parameters().size(), update.ramp_time_s());
  AnswerGains(update.request_id(), key, true, "");
}

void ServiceCore::AnswerGains(std::uint64_t request_id, std::uint64_t key, bool accepted,
                              const std::string& reason) {
  if (request_id != 0) {
    gain_answers_[gain_answer_next_] = {request_id, key, accepted, reason};
    gain_answer_next_ = (gain_answer_next_ + 1) % kGainAnswers;
  }
  PublishGainStatus(request_id, accepted, reason);
}

// ----------------------------------------------------------------------------------- obstacles

void ServiceCore::OnObstacles(ObstacleSource from, const rwbc::ObstacleArray& msg) {
  const auto source = static_cast<std::size_t>(from);
  const char* topic = from == ObstacleSource::kPlanner ? "rwbc/obstacles" : "rwbc/plant/obstacles";
  const bool robot_frame = std::string_view(msg.frame_name().c_str()) != "world";
  if (robot_frame && have_state_) ForwardKinematics(model_, ws_, state_.q);
  ObstacleSet& set = obstacle_sets_[source];
  const int before = set.count;
  if (const auto why =
          ToObstacleSet(msg, model_, robot_frame && have_state_ ? &ws_.X_WF : nullptr, set)) {
    const std::uint64_t n = ++obstacle_rejected_[source];
    if (n <= 10 || n % 100 == 0) {
      spdlog::warn("{} sample {} rejected ({} so far): {}; keeping the previous {} obstacles",
                   topic, msg.header().seq(), n, *why, set.count);
    }
    return;
  }
  if (set.count != before) spdlog::info("{}: {} obstacles", topic, set.count);
  const Eigen::Vector3d p_W =
      have_state_ ? Eigen::Vector3d(
                        ws_.X_WF[static_cast<std::size_t>(goal_context_.reach_frame)].translation())
                  : Eigen::Vector3d::Zero();
  const int left_out = MergeObstacles({&obstacle_sets_[0], &obstacle_sets_[1]}, p_W,
                                      refs_.obstacles, obstacle_origin_);
  if (left_out > 0 && obstacles_left_out_ == 0) {
    spdlog::warn("obstacles: {} more than the controller's {}; the farthest are left out", left_out,
                 core::Obstacles::kCapacity);
  }
  obstacles_left_out_ = left_out;
}

void ServiceCore::PublishGainStatus(std::uint64_t request_id, bool accepted,
                                    const std::string& reason) {
  rwbc::GainStatus s;
  s.header().seq(seq_gains_++);
  s.header().stamp_ns(RealtimeNs());
  s.request_id(request_id);
  s.accepted(accepted);
  s.reason(Truncate(reason, static_cast<std::size_t>(rwbc::MAX_MESSAGE_LENGTH)));
  s.parameters(ToMsgParameters(user_params_));
  out_.GainStatus(s);
  last_gain_status_ = std::move(s);
  last_gain_status_wall_ = now_;
}

// ----------------------------------------------------------------------------------- outputs

void ServiceCore::PublishDescription() {
  rwbc::RobotDescription d;
  d.header().stamp_ns(RealtimeNs());
  d.robot_name(Truncate(model_.robot_name(), static_cast<std::size_t>(rwbc::MAX_NAME_LENGTH)));
  d.robot_namespace(config_.robot_namespace);
  d.urdf_utf8(std::vector<std::uint8_t>(urdf_text_.begin(), urdf_text_.end()));
  for (const std::string& n : mapping_.plant_names) d.joint_names().push_back(n);
  d.joint_modes(mapping_.plant_modes);
  for (const auto& w : description_config_.base_wheels) d.wheel_module_names().push_back(w.name);
  for (const std::string& n : goal_context_.tcp_names) {
    if (!n.empty()) d.tcp_names().push_back(n);
  }
  for (int t = 0; t < core::kNumTasks; ++t) {
    d.task_names().push_back(core::TaskName(static_cast<core::TaskId>(t)));
  }
  for (const auto& f : model_.frames()) {
    if (d.frame_names().size() >= static_cast<std::size_t>(rwbc::MAX_FRAMES)) break;
    d.frame_names().push_back(Truncate(f.name, static_cast<std::size_t>(rwbc::MAX_NAME_LENGTH)));
  }
  out_.Description(d);
}

void ServiceCore::PublishState(const rwbc::SensorState& sensors) {
  rwbc::RobotState& m = state_msg_;
  m.header().seq(seq_state_++);
  m.header().stamp_ns(sensors.header().stamp_ns());
  m.step(sensors.step());
  m.mode(mode_);
  m.positions_rad(sensors.positions_rad());
  m.velocities_rad_per_s(sensors.velocities_rad_per_s());
  m.measured_torques_nm(sensors.torques_nm());
  m.commanded_torques_nm(actuator_msg_.torques_nm());
  m.base_pose(sensors.base_odometry());
  m.base_twist(sensors.base_twist());
  const bool commanding = Commanding();
  m.tcps().resize(0);
  for (int s = 0; s < core::kNumSides; ++s) {
    const auto i = static_cast<std::size_t>(s);
    if (tcp_frame_[i] < 0) continue;
    rwbc::TcpState tcp;
    tcp.name(goal_context_.tcp_names[i]);
    if (!commanding) ForwardKinematics(model_, ws_, state_.q);
    const Eigen::Isometry3d& X = ws_.X_WF[static_cast<std::size_t>(tcp_frame_[i])];
    core::Pose actual;
    actual.p_W = X.translation();
    actual.q_WF = Eigen::Quaterniond(X.linear()).normalized();
    const core::Pose desired = commanding ? refs_.tcp[i].Sample(state_.time).pose : actual;
    tcp.actual_pose(ToMsgPose(actual));
    tcp.desired_pose(ToMsgPose(desired));
    const Eigen::Vector3d e = desired.p_W - actual.p_W;
    tcp.position_error_m().x(e.x());
    tcp.position_error_m().y(e.y());
    tcp.position_error_m().z(e.z());
    const Eigen::AngleAxisd r(desired.q_WF * actual.q_WF.conjugate());
    const Eigen::Vector3d w = r.angle() * r.axis();
    tcp.orientation_error_rad().x(w.x());
    tcp.orientation_error_rad().y(w.y());
    tcp.orientation_error_rad().z(w.z());
    tcp.goal_id(tcp_goal_[i].active ? tcp_goal_[i].goal.id : 0);
    m.tcps().push_back(tcp);
  }
  out_.State(m);
}

void ServiceCore::PublishDiagnostics(std::uint64_t step) {
  rwbc::Diagnostics& m = diagnostics_msg_;
  const core::Diagnostics& d = command_.diagnostics;
  m.header().seq(seq_diagnostics_++);
  m.header().stamp_ns(RealtimeNs());
  m.step(step);
  m.tasks().resize(static_cast<std::size_t>(core::kNumTasks));
  for (int t = 0; t < core::kNumTasks; ++t) {
    const auto i = static_cast<std::size_t>(t);
    rwbc::TaskDiagnostics& task = m.tasks()[i];
    task.name(core::TaskName(static_cast<core::TaskId>(t)));
    task.priority_level(
        static_cast<std::uint16_t>(controller_.PriorityLevel(static_cast<core::TaskId>(t))));
    task.torque_norm_nm(d.tasks[i].torque_norm);
    task.active(d.tasks[i].active);
    task.enabled(!task_disabled_[i]);
  }
  m.min_self_collision_distance_m(d.self_collision.min_distance);
  // Active pairs: self-collision pairs (hull names), then obstacle pairs (robot hull,
  // "obstacle:<source>:<id>" with source planner or plant).
  m.active_collision_pairs().clear();
  const core::HullSet& hulls = controller_.hulls();
  const auto add_pairs = [&](const core::CollisionDiagnostics& c, bool obstacle) {
    const int n = std::min(c.active_pairs, core::kMaxReportedPairs);
    for (int i = 0; i < n; ++i) {
      if (m.active_collision_pairs().size() >= static_cast<std::size_t>(rwbc::MAX_COLLISION_PAIRS))
        return;
      const core::ActivePair& p = c.pairs[static_cast<std::size_t>(i)];
      rwbc::CollisionPair pair;
      if (p.hull_a >= 0 && p.hull_a < hulls.size()) pair.link_a(hulls.name(p.hull_a));
      if (!obstacle) {
        if (p.hull_b >= 0 && p.hull_b < hulls.size()) pair.link_b(hulls.name(p.hull_b));
      } else if (p.hull_b >= 0 && p.hull_b < refs_.obstacles.count) {
        const ObstacleOrigin& o = obstacle_origin_[static_cast<std::size_t>(p.hull_b)];
        char name[64];
        std::snprintf(name, sizeof name, "obstacle:%s:%u",
                      kObstacleSourceName[static_cast<std::size_t>(o.source)], o.id);
        pair.link_b(name);
      }
      pair.distance_m(p.distance);
      m.active_collision_pairs().push_back(pair);
    }
  };
  add_pairs(d.self_collision, false);
  add_pairs(d.obstacles, true);
  m.min_obstacle_distance_m(d.obstacles.min_distance);
  FillBase(d.base, mapping_.num_wheels, m);
  m.manipulability().resize(2);  // in place: no allocation after the first sample
  m.manipulability()[0] = d.manipulability[0];
  m.manipulability()[1] = d.manipulability[1];
  m.compute_time_s(compute_time_s_);
  m.compute_time_max_s(compute_max_since_diag_);
  compute_max_since_diag_ = 0.0;
  m.excess_power_max_w(excess_power_max_since_diag_);
  m.injected_energy_j(injected_since_diag_);
  m.tank_energy_j(d.tank_energy);
  m.tank_blend_max(tank_blend_max_since_diag_);
  m.potential_energy_j(d.potential_energy);
  m.collision_potential_energy_j(d.collision_potential_energy);
  tank_blend_max_since_diag_ = 0.0;
  excess_power_max_since_diag_ = 0.0;
  steps_since_diag_ = 0;
  injected_since_diag_ = 0.0;
  out_.Diagnostics(m);
}

void ServiceCore::PublishStatus() {
  rwbc::ServiceStatus s;
  s.header().seq(seq_status_++);
  s.header().stamp_ns(RealtimeNs());
  s.mode(mode_);
  s.fault_reason(Truncate(mode_ == rwbc::SERVICE_MODE_FAULT ? fault_reason_ : "",
                          static_cast<std::size_t>(rwbc::MAX_MESSAGE_LENGTH)));
  s.last_request_id(last_request_id_);
  s.last_command_result(last_command_result_);
  // The reason of the last transition or command (the IDL has one field for both).
  s.last_command_reason(
      Truncate(transition_reason_, static_cast<std::size_t>(rwbc::MAX_MESSAGE_LENGTH)));
  s.plant_link_ok(link_ok_);
  rwbc::LoopStatistics loop;
  loop.steps(steps_);
  loop.sensor_samples_missed(missed_);
  const std::size_t n = std::min(compute_count_, kStatWindow);
  if (n > 0) {
    std::copy_n(compute_ring_.begin(), n, compute_scratch_.begin());
    auto* b = compute_scratch_.data();
    std::nth_element(b, b + n / 2, b + n);
    loop.compute_time_median_s(b[n / 2]);
    const std::size_t p99 = std::min(n - 1, (n * 99) / 100);
    std::nth_element(b, b + p99, b + n);
    loop.compute_time_p99_s(b[p99]);
    loop.compute_time_max_s(*std::max_element(b, b + n));
  }
  loop.sensor_age_s(std::chrono::duration<double>(now_ - last_sensor_wall_).count());
  s.loop(loop);
  for (int t = 0; t < core::kNumTasks; ++t) {
    if (task_disabled_[static_cast<std::size_t>(t)]) {
      s.disabled_tasks().push_back(core::TaskName(static_cast<core::TaskId>(t)));
    }
  }
  out_.Status(s);
}

// ----------------------------------------------------------------------------------- Service

}  // namespace rwbc::service
