#include "rwbc/service/service_core.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <ctime>
#include <optional>
#include <string>
#include <vector>

#include "messages.hpp"
#include "rwbc/config/yaml_node.hpp"
#include "rwbc/core/model/algorithms.hpp"
#include "rwbc/dds/enum_names.hpp"

namespace rwbc::service {
namespace {

using dds::GoalStateName;
using dds::ModeName;
using internal::RealtimeNs;
using internal::Seconds;
using internal::Truncate;

constexpr std::array<const char*, 2> kObstacleSourceName{"planner", "plant"};

double ThreadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

/// The controller's configure-time structure from model.yaml and service.yaml's hierarchy
/// section. model.yaml's frames and joints are checked first, so that a bad one is named with
/// the file and its key (the controller would name only the frame).
core::ControllerConfig MakeControllerConfig(const config::RobotDescriptionConfig& description,
                                            const HierarchyConfig& hierarchy,
                                            const std::string& source, const core::Model& model) {
  config::ValidateRobotDescription(description, model, source);
  core::ControllerConfig c = config::ControllerStructure(description, model, source);
  c.projector = hierarchy.projector;
  c.limits_above_tcp = hierarchy.limits_above_tcp;
  c.manipulability_constraint = hierarchy.manipulability_constraint;
  c.torso_on_upper_body = hierarchy.torso_on_upper_body;
  c.hold_posture = hierarchy.hold_posture;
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

/// What TCP and posture goals are checked against: the TCP names and frames, the reach frame.
TcpGoalContext MakeGoalContext(const ServiceConfig& config, const core::ControllerConfig& c,
                               const core::Model& model, const core::Workspace& ws) {
  TcpGoalContext context;
  for (int s = 0; s < core::kNumSides; ++s) {
    const auto i = static_cast<std::size_t>(s);
    context.tcp_frames[i] = c.tcp_frames[i];
    context.tcp_names[i] = c.tcp_frames[i].empty() ? "" : (s == 0 ? "right" : "left");
  }
  const auto reach = config.goals.reach_frame.empty() ? std::optional<int>(0)
                                                      : model.FindFrame(config.goals.reach_frame);
  if (!reach) {
    throw ServiceConfigError(config.source + ": goals.reach_frame = " + config.goals.reach_frame +
                             ": not a frame of " + config.urdf_path);
  }
  context.model = &model;
  context.X_WF = &ws.X_WF;
  context.reach_frame = *reach;
  context.limits = config.goals;
  context.limits.reach_frame = model.frame(*reach).name;  // the name errors quote
  return context;
}

int TorsoFrame(const core::ControllerConfig& c, const core::Model& model) {
  return c.torso_frame.empty() ? -1 : model.FrameIndex(c.torso_frame);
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
      gains_(LoadControllerParameters(config.controller_path)),
      params_(gains_.user()),
      goal_context_(MakeGoalContext(config_, controller_config_, model_, ws_)),
      goals_(model_, goal_context_, config_, TorsoFrame(controller_config_, model_), out_) {
  for (const std::string& w : model_.warnings()) spdlog::warn("{}: {}", config_.urdf_path, w);
  for (int s = 0; s < core::kNumSides; ++s) {
    const auto i = static_cast<std::size_t>(s);
    tcp_frame_[i] = controller_config_.tcp_frames[i].empty()
                        ? -1
                        : model_.FrameIndex(controller_config_.tcp_frames[i]);
  }
  const double period = gains_.user()[core::ParamId::kControlPeriod];
  state_every_ = std::max<std::uint64_t>(
      1, static_cast<std::uint64_t>(std::llround(1.0 / (period * config_.state_rate_hz))));
  diagnostics_every_ = std::max<std::uint64_t>(
      1, static_cast<std::uint64_t>(std::llround(1.0 / (period * config_.diagnostics_rate_hz))));
  mapping_ = JointMapping::FromModel(model_, controller_, controller_config_,
                                     description_config_.base_wheels.size());
  // The pair list grows on the control thread when pairs become active: its storage is taken
  // here (the names are fixed strings, so filling it allocates nothing).
  diagnostics_msg_.active_collision_pairs().reserve(
      static_cast<std::size_t>(rwbc::MAX_COLLISION_PAIRS));
  status_period_ = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(1.0 / config_.status_rate_hz));
  link_ = SensorLink(std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(config_.watchdog_timeout_s)));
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
  link_.Start(now);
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
  if (plant_mapping_ && link_.have_state()) {
    BrakeActuator(mapping_, link_.last_step(), actuator_msg_);
    out_.Actuator(actuator_msg_);
  }
  spdlog::info("control thread stopped after {} steps", stats_.steps());
}

// ----------------------------------------------------------------------------------- sensor link

void ServiceCore::CheckWatchdog(Clock::time_point now) {
  const std::optional<std::string> lost = link_.Check(now, config_.watchdog_timeout_s);
  if (!lost) return;
  if (Commanding()) {
    EnterFault(FaultKind::kWatchdog, *lost);
  } else {
    spdlog::warn("{}", *lost);
    PublishStatus();
  }
}

void ServiceCore::OnSensors(const rwbc::SensorState& sensors, Clock::time_point now) {
  now_ = now;
  if (!plant_mapping_) {
    // The joint order is not known yet: a brake (which names no joint) answers the sample, so
    // that a lock-step plant steps on instead of waiting out its timeout.
    BrakeActuator(JointMapping{}, sensors.step(), actuator_msg_);
    SendActuator(sensors);
    return;
  }
  if (const std::string why = SensorsToState(sensors, mapping_, state_); !why.empty()) {
    const std::uint64_t rejected = link_.Reject();
    if (rejected < 10 || rejected % 1000 == 0) {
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
  SendActuator(sensors);

  if (commanded) goals_.Track(state_.time, World());
  if (sensors.step() % state_every_ == 0) PublishState(sensors);
  if (commanded && sensors.step() % diagnostics_every_ == 0) PublishDiagnostics(sensors.step());
}

void ServiceCore::SendActuator(const rwbc::SensorState& sensors) {
  actuator_msg_.header().seq(seq_actuator_++);
  actuator_msg_.header().stamp_ns(sensors.header().stamp_ns());
  out_.Actuator(actuator_msg_);
}

void ServiceCore::AcceptSample(const rwbc::SensorState& sensors, Clock::time_point now) {
  const SensorLink::Sample sample = link_.Use(sensors.step(), now);
  if (sample.restarted) {
    char text[160];
    std::snprintf(text, sizeof text, "plant step went back from %llu to %llu (plant restarted)",
                  static_cast<unsigned long long>(sample.previous_step),
                  static_cast<unsigned long long>(sensors.step()));
    if (Commanding() && link_.ok()) {
      // A plant restarted inside the watchdog's time: its clock, pose and joint state start over,
      // so the goals, ramps and references of the old one must not carry over. Handled as a
      // link that broke and came back with this sample: FAULT, then re-latched below.
      EnterFault(FaultKind::kWatchdog, text);
      std::snprintf(restart_text_, sizeof restart_text_, "%s", text);
      link_.Down(now);
    } else {
      spdlog::info("{}", text);
    }
  }
  if (!link_.ok()) LinkBack(sensors, now);
}

void ServiceCore::LinkBack(const rwbc::SensorState& sensors, Clock::time_point now) {
  link_.Up();
  if (mode_ != rwbc::SERVICE_MODE_FAULT || fault_kind_ != FaultKind::kWatchdog) {
    spdlog::info("sensor link up (step {})", sensors.step());
    PublishStatus();
    return;
  }
  // What came back: the sensors after a gap, or a restarted plant (its cause in the text: the
  // FAULT before it and this status can be one latched sample apart).
  const double ms = link_.down_ms(now);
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
  params_ = core::RampedParameters(gains_.Effective(rwbc::SERVICE_MODE_ACTIVE));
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
  goals_.UpdateReferences(t, World());
  const double cpu0 = ThreadCpuSeconds();
  const core::Status status = controller_.Step(model_, state_, refs_, params_, ws_, command_);
  stats_.RecordCompute(ThreadCpuSeconds() - cpu0);
  if (status != core::Status::kOk) {
    EnterFault(FaultKind::kOther, std::string("controller step failed: ") + core::ToString(status));
    return false;
  }
  stats_.RecordPower(t, command_.diagnostics.excess_power, command_.diagnostics.tank_blend);
  return true;
}

// ----------------------------------------------------------------------------------- lifecycle

bool ServiceCore::Latch() {
  if (!link_.have_state()) return false;
  const core::Status s = controller_.Activate(model_, state_, params_, ws_, refs_);
  if (s != core::Status::kOk) {
    EnterFault(FaultKind::kOther, std::string("latching failed: ") + core::ToString(s));
    return false;
  }
  return true;
}

void ServiceCore::RequestEffective(double ramp_s) {
  if (const auto error = params_.Request(gains_.Effective(mode_), state_.time, ramp_s)) {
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
  goals_.AbortAll("service FAULT: " + reason);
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
          FindLifecycleRule(c.command(), mode_, link_.ok() && plant_mapping_)) {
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
      params_ = core::RampedParameters(gains_.Effective(mode_));
      if (!Latch()) return failed();
      break;
    case LifecycleEffect::kResume:
      mode_ = rule.next;
      RequestEffective(config_.mode_ramp_s);  // stiffness back up from 0: no jump
      if (!Latch()) return failed();
      break;
    case LifecycleEffect::kDeactivate:
      goals_.AbortAll("service deactivated");
      break;
    case LifecycleEffect::kGravityFromRest:
      goals_.AbortAll("mode changed to GRAVITY_COMPENSATION");
      params_ = core::RampedParameters(gains_.Effective(rwbc::SERVICE_MODE_ACTIVE));
      if (!Latch()) return failed();
      mode_ = rule.next;
      RequestEffective(config_.mode_ramp_s);
      break;
    case LifecycleEffect::kGravity:
      goals_.AbortAll("mode changed to GRAVITY_COMPENSATION");
      mode_ = rule.next;
      RequestEffective(config_.mode_ramp_s);
      break;
    case LifecycleEffect::kHold:
      goals_.AbortAll("HOLD: desired poses re-latched");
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
  const GainBook::SwitchAnswer answer =
      gains_.Switch(c.task_name().to_string(), c.command() == rwbc::COMMAND_KIND_ENABLE_TASK,
                    config_.task_ramp_s);
  if (answer.accepted) RequestEffective(config_.task_ramp_s);
  accepted = answer.accepted;
  return answer.reason;
}

// ----------------------------------------------------------------------------------- goals

void ServiceCore::OnTcpGoal(const rwbc::TcpGoal& goal) { goals_.OnTcpGoal(goal, mode_, World()); }

void ServiceCore::OnPostureGoal(const rwbc::PostureGoal& goal) {
  goals_.OnPostureGoal(goal, mode_, World());
}

// ----------------------------------------------------------------------------------- gains

void ServiceCore::OnGains(const rwbc::GainUpdate& update) {
  // Clients write an unanswered update again (same request id) because a reliable volatile
  // reader can drop a sample written right after matching: answer a repeat with the first
  // answer rather than applying it (and restarting its ramp) twice.
  // A repeat is the same id and the same content (RepeatKey): another client, or a restarted
  // one, that uses the same id for other parameters is a new request.
  const std::uint64_t key = RepeatKey(update);
  if (const GainBook::Answer* a = gains_.FindAnswer(update.request_id(), key)) {
    spdlog::info("gain update {} repeated: answer re-sent", update.request_id());
    PublishGainStatus(a->request_id, a->accepted, a->reason);
    return;
  }
  core::ParameterSet next;
  if (const auto why = ToParameterSet(update, gains_.user(), config_.max_gain_ramp_s, next)) {
    spdlog::warn("gain update {} rejected: {}", update.request_id(), *why);
    AnswerGains(update.request_id(), key, false, *why);
    return;
  }
  const core::ParameterSet previous = gains_.user();
  gains_.set_user(next);
  if (const auto error =
          params_.Request(gains_.Effective(mode_), state_.time, update.ramp_time_s())) {
    gains_.set_user(previous);
    AnswerGains(update.request_id(), key, false, error->field + ": " + error->reason);
    return;
  }
  spdlog::info("gain update {} accepted: {} parameters, ramp {} s", update.request_id(),
               update.parameters().size(), update.ramp_time_s());
  AnswerGains(update.request_id(), key, true, "");
}

void ServiceCore::AnswerGains(std::uint64_t request_id, std::uint64_t key, bool accepted,
                              const std::string& reason) {
  gains_.Remember(request_id, key, accepted, reason);
  PublishGainStatus(request_id, accepted, reason);
}

// ----------------------------------------------------------------------------------- obstacles

void ServiceCore::OnObstacles(ObstacleSource from, const rwbc::ObstacleArray& msg) {
  const auto source = static_cast<std::size_t>(from);
  const char* topic = from == ObstacleSource::kPlanner ? "rwbc/obstacles" : "rwbc/plant/obstacles";
  const bool robot_frame = std::string_view(msg.frame_name().c_str()) != "world";
  if (robot_frame && link_.have_state()) ForwardKinematics(model_, ws_, state_.q);
  ObstacleSet& set = obstacle_sets_[source];
  const int before = set.count;
  if (const auto why = ToObstacleSet(
          msg, model_, robot_frame && link_.have_state() ? &ws_.X_WF : nullptr, set)) {
    const std::uint64_t n = ++obstacle_rejected_[source];
    if (n <= 10 || n % 100 == 0) {
      spdlog::warn("{} sample {} rejected ({} so far): {}; keeping the previous {} obstacles",
                   topic, msg.header().seq(), n, *why, set.count);
    }
    return;
  }
  if (set.count != before) spdlog::info("{}: {} obstacles", topic, set.count);
  const Eigen::Vector3d p_W =
      link_.have_state()
          ? Eigen::Vector3d(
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
  s.parameters(ToMsgParameters(gains_.user()));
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
  for (const std::string& n : goals_.context().tcp_names) {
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
    tcp.name(goals_.context().tcp_names[i]);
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
    tcp.goal_id(goals_.tcp_goal_id(i));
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
    task.enabled(!gains_.disabled(static_cast<core::TaskId>(i)));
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
  const LoopStats::SinceDiagnostics since = stats_.TakeSinceDiagnostics();
  m.compute_time_s(stats_.last_compute_s());
  m.compute_time_max_s(since.compute_max_s);
  m.excess_power_max_w(since.excess_power_max_w);
  m.injected_energy_j(since.injected_j);
  m.tank_energy_j(d.tank_energy);
  m.tank_blend_max(since.tank_blend_max);
  m.potential_energy_j(d.potential_energy);
  m.collision_potential_energy_j(d.collision_potential_energy);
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
  s.plant_link_ok(link_.ok());
  rwbc::LoopStatistics loop;
  stats_.Fill(loop);
  loop.sensor_age_s(link_.sensor_age_s(now_));
  s.loop(loop);
  for (int t = 0; t < core::kNumTasks; ++t) {
    if (gains_.disabled(static_cast<core::TaskId>(t))) {
      s.disabled_tasks().push_back(core::TaskName(static_cast<core::TaskId>(t)));
    }
  }
  out_.Status(s);
}

// ----------------------------------------------------------------------------------- Service

}  // namespace rwbc::service
