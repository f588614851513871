#include "rwbc/clients/common.hpp"

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <ctime>
#include <stdexcept>

#include "rwbc/dds/enum_names.hpp"
#include "rwbc/dds/topic_name.hpp"

namespace rwbc::clients {

namespace {

std::atomic<bool> g_stop{false};
static_assert(std::atomic<bool>::is_always_lock_free);

extern "C" void OnStopSignal(int /*signal*/) { g_stop.store(true); }

template <class Seq>
nlohmann::json Array(const Seq& seq) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& v : seq) a.push_back(v);
  return a;
}

template <class Seq>
nlohmann::json Names(const Seq& seq) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& v : seq) a.push_back(v.to_string());
  return a;
}

nlohmann::json HeaderJson(const rwbc::Header& h) {
  return {{"stamp_ns", h.stamp_ns()}, {"seq", h.seq()}};
}

nlohmann::json ParametersJson(const std::vector<rwbc::Parameter>& parameters) {
  nlohmann::json a = nlohmann::json::array();
  for (const rwbc::Parameter& p : parameters) {
    a.push_back({{"name", p.name().to_string()}, {"values", Array(p.values())}});
  }
  return a;
}

}  // namespace

nlohmann::json ToJson(const rwbc::Vector3& v) { return {{"x", v.x()}, {"y", v.y()}, {"z", v.z()}}; }

nlohmann::json ToJson(const rwbc::Quaternion& q) {
  return {{"x", q.x()}, {"y", q.y()}, {"z", q.z()}, {"w", q.w()}};
}

nlohmann::json ToJson(const rwbc::Pose2D& p) {
  return {{"x_m", p.x_m()}, {"y_m", p.y_m()}, {"theta_rad", p.theta_rad()}};
}

nlohmann::json ToJson(const rwbc::Twist2D& t) {
  return {{"vx_m_per_s", t.vx_m_per_s()},
          {"vy_m_per_s", t.vy_m_per_s()},
          {"vtheta_rad_per_s", t.vtheta_rad_per_s()}};
}

nlohmann::json ToJson(const rwbc::Wrench& w) {
  return {{"force_n", ToJson(w.force_n())}, {"torque_nm", ToJson(w.torque_nm())}};
}

namespace {

CLI::Validator AtLeast(double min, bool exclusive) {
  const std::string bound = std::string(exclusive ? "> " : ">= ") + Num(min);
  return CLI::Validator(
      [=](std::string& text) -> std::string {
        double v = 0.0;
        if (!CLI::detail::lexical_cast(text, v) || !std::isfinite(v)) {
          return text + ": expected a finite number " + bound;
        }
        if (v < min || (exclusive && v == min)) return text + ": expected a number " + bound;
        return "";
      },
      "NUMBER " + bound, "AtLeast");
}

}  // namespace

CLI::Validator NonNegative() { return AtLeast(0.0, false); }
CLI::Validator Positive() { return AtLeast(0.0, true); }

std::string Num(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", v);
  return text;
}

void AddConnectionOptions(CLI::App& app, ConnectionOptions& options) {
  app.add_option("--domain", options.domain_id, "DDS domain id (0..232)")
      ->check(CLI::Range(0, 232))
      ->capture_default_str();
  app.add_option("--namespace", options.robot_namespace,
                 "robot namespace (topic prefix, as in the service's config); default none");
  app.add_option("--timeout", options.timeout_s,
                 "seconds to wait for peers and for the answer before giving up")
      ->check(Positive())
      ->capture_default_str();
}

std::optional<int> ParseCommandLine(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? kExitOk : kExitError;  // --help: 0; CLI11's own codes: 1
  }
  return std::nullopt;
}

std::optional<int> ParseCommandLine(CLI::App& app, ConnectionOptions& connection, int argc,
                                    char** argv) {
  AddConnectionOptions(app, connection);
  app.footer(HelpFooter());
  return ParseCommandLine(app, argc, argv);
}

std::string HelpFooter() {
  return "DDS profile: $FASTRTPS_DEFAULT_PROFILES_FILE, else config/dds/loopback.xml (loopback "
         "only).\nExit codes: 0 ok, 1 error (arguments, DDS, I/O), 2 rejected by the service, 3 "
         "failed (aborted/preempted goal, gaps), 4 timeout.";
}

std::unique_ptr<rwbc::dds::Participant> MakeParticipant(const ConnectionOptions& options,
                                                        const std::string& client_name) {
  const std::string ns_error = rwbc::dds::ValidateNamespace(options.robot_namespace);
  if (!ns_error.empty()) throw std::runtime_error("--namespace: " + ns_error);
  return std::make_unique<rwbc::dds::Participant>(
      options.domain_id, rwbc::dds::ParticipantOptions{"", "", client_name});
}

std::string Topic(const ConnectionOptions& options, std::string_view suffix) {
  return rwbc::dds::TopicName(options.robot_namespace, suffix);
}

void InstallStopHandlers() {
  struct sigaction action {};
  action.sa_handler = OnStopSignal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = 0;
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

bool StopRequested() { return g_stop.load(); }

Deadline::Deadline(double seconds)
    : end_(std::chrono::steady_clock::now() +
           std::chrono::duration_cast<std::chrono::steady_clock::duration>(
               std::chrono::duration<double>(seconds))) {}

bool Deadline::expired() const { return std::chrono::steady_clock::now() >= end_; }

std::chrono::milliseconds Deadline::Remaining(std::chrono::milliseconds cap) const {
  const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
      end_ - std::chrono::steady_clock::now());
  if (left.count() < 0) return std::chrono::milliseconds(0);
  return std::min(left, cap);
}

std::uint64_t RealtimeNs() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::uint64_t>(ts.tv_sec) * 1000000000ULL +
         static_cast<std::uint64_t>(ts.tv_nsec);
}

std::uint64_t NewRequestId() {
  // Microseconds since the epoch times 64 plus the low pid bits: two clients started in the same
  // microsecond still differ, and ids grow over time.
  return (RealtimeNs() / 1000ULL) * 64ULL + (static_cast<std::uint64_t>(::getpid()) % 64ULL) + 1ULL;
}

int Fail(std::string_view tool, std::string_view reason, int code) {
  std::fprintf(stderr, "%.*s: error: %.*s\n", static_cast<int>(tool.size()), tool.data(),
               static_cast<int>(reason.size()), reason.data());
  return code;
}

std::string_view ModeName(rwbc::ServiceMode mode) { return dds::ModeName(mode); }

std::string_view GoalStateName(rwbc::GoalState state) { return dds::GoalStateName(state); }

std::string_view GoalKindName(rwbc::GoalKind kind) {
  switch (kind) {
    case rwbc::GOAL_KIND_TCP:
      return "TCP";
    case rwbc::GOAL_KIND_POSTURE:
      return "POSTURE";
  }
  return "UNKNOWN";
}

std::string_view InterpolationName(rwbc::Interpolation interpolation) {
  switch (interpolation) {
    case rwbc::INTERPOLATION_CUBIC:
      return "cubic";
    case rwbc::INTERPOLATION_QUINTIC:
      return "quintic";
    case rwbc::INTERPOLATION_STREAMED:
      return "streamed";
  }
  return "unknown";
}

std::string_view CommandKindName(rwbc::CommandKind kind) {
  // dds::CommandName spelt as the command line and JSON spell it: lower case, '-' for '_'.
  static const std::array<std::string, dds::kCommandKinds.size()> names = [] {
    std::array<std::string, dds::kCommandKinds.size()> out;
    for (std::size_t i = 0; i < dds::kCommandKinds.size(); ++i) {
      for (const char c : std::string_view(dds::CommandName(dds::kCommandKinds[i]))) {
        out[i] += c == '_' ? '-' : static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
      }
    }
    return out;
  }();
  for (std::size_t i = 0; i < dds::kCommandKinds.size(); ++i) {
    if (dds::kCommandKinds[i] == kind) return names[i];
  }
  return "unknown";
}

std::string_view CommandResultName(rwbc::CommandResult result) {
  switch (result) {
    case rwbc::COMMAND_RESULT_NONE:
      return "NONE";
    case rwbc::COMMAND_RESULT_ACCEPTED:
      return "ACCEPTED";
    case rwbc::COMMAND_RESULT_REJECTED:
      return "REJECTED";
  }
  return "UNKNOWN";
}

std::string_view JointModeName(rwbc::JointMode mode) {
  return mode == rwbc::JOINT_MODE_POSITION ? "position" : "torque";
}

nlohmann::json ToJson(const rwbc::Pose& pose) {
  return {{"position_m", ToJson(pose.position_m())}, {"orientation", ToJson(pose.orientation())}};
}

nlohmann::json ToJson(const rwbc::SensorState& m) {
  return {{"header", HeaderJson(m.header())},
          {"step", m.step()},
          {"sim_time_s", m.sim_time_s()},
          {"positions_rad", Array(m.positions_rad())},
          {"velocities_rad_per_s", Array(m.velocities_rad_per_s())},
          {"torques_nm", Array(m.torques_nm())},
          {"base_odometry", ToJson(m.base_odometry())},
          {"base_twist", ToJson(m.base_twist())},
          {"steering_angles_rad", Array(m.steering_angles_rad())},
          {"steering_rates_rad_per_s", Array(m.steering_rates_rad_per_s())},
          {"wheel_speeds_rad_per_s", Array(m.wheel_speeds_rad_per_s())},
          {"leg_lengths_m", Array(m.leg_lengths_m())},
          {"leg_velocities_m_per_s", Array(m.leg_velocities_m_per_s())},
          {"braking", m.braking()}};
}

nlohmann::json ToJson(const rwbc::ActuatorCommand& m) {
  nlohmann::json modes = nlohmann::json::array();
  for (rwbc::JointMode mode : m.modes()) modes.push_back(JointModeName(mode));
  return {{"header", HeaderJson(m.header())},
          {"step", m.step()},
          {"modes", modes},
          {"torques_nm", Array(m.torques_nm())},
          {"positions_rad", Array(m.positions_rad())},
          {"base_velocity", ToJson(m.base_velocity())},
          {"leg_velocities_m_per_s", Array(m.leg_velocities_m_per_s())},
          {"brake", m.brake()}};
}

nlohmann::json ToJson(const rwbc::Disturbance& m) {
  return {{"header", HeaderJson(m.header())},
          {"link_name", m.link_name().to_string()},
          {"wrench_world", ToJson(m.wrench_world())},
          {"point_on_link_m", ToJson(m.point_on_link_m())},
          {"duration_s", m.duration_s()}};
}

nlohmann::json ToJson(const rwbc::ObstacleArray& m) {
  static constexpr std::array<std::string_view, 3> kKinds{"sphere", "box", "capsule"};
  nlohmann::json obstacles = nlohmann::json::array();
  for (const rwbc::Obstacle& o : m.obstacles()) {
    const auto kind = static_cast<std::size_t>(o.kind());
    obstacles.push_back({{"id", o.id()},
                         {"kind", kind < kKinds.size() ? kKinds[kind] : "unknown"},
                         {"pose", ToJson(o.pose())},
                         {"dimensions_m", ToJson(o.dimensions_m())}});
  }
  return {{"header", HeaderJson(m.header())},
          {"frame_name", m.frame_name().to_string()},
          {"obstacles", obstacles}};
}

nlohmann::json ToJson(const rwbc::RobotState& m) {
  nlohmann::json tcps = nlohmann::json::array();
  for (const rwbc::TcpState& t : m.tcps()) {
    tcps.push_back({{"name", t.name().to_string()},
                    {"actual_pose", ToJson(t.actual_pose())},
                    {"desired_pose", ToJson(t.desired_pose())},
                    {"position_error_m", ToJson(t.position_error_m())},
                    {"orientation_error_rad", ToJson(t.orientation_error_rad())},
                    {"goal_id", t.goal_id()}});
  }
  return {{"header", HeaderJson(m.header())},
          {"step", m.step()},
          {"mode", ModeName(m.mode())},
          {"positions_rad", Array(m.positions_rad())},
          {"velocities_rad_per_s", Array(m.velocities_rad_per_s())},
          {"measured_torques_nm", Array(m.measured_torques_nm())},
          {"commanded_torques_nm", Array(m.commanded_torques_nm())},
          {"base_pose", ToJson(m.base_pose())},
          {"base_twist", ToJson(m.base_twist())},
          {"tcps", tcps}};
}

nlohmann::json ToJson(const rwbc::Diagnostics& m) {
  nlohmann::json tasks = nlohmann::json::array();
  for (const rwbc::TaskDiagnostics& t : m.tasks()) {
    tasks.push_back({{"name", t.name().to_string()},
                     {"priority_level", t.priority_level()},
                     {"torque_norm_nm", t.torque_norm_nm()},
                     {"active", t.active()},
                     {"enabled", t.enabled()}});
  }
  nlohmann::json pairs = nlohmann::json::array();
  for (const rwbc::CollisionPair& p : m.active_collision_pairs()) {
    pairs.push_back({{"link_a", p.link_a().to_string()},
                     {"link_b", p.link_b().to_string()},
                     {"distance_m", p.distance_m()}});
  }
  return {{"header", HeaderJson(m.header())},
          {"step", m.step()},
          {"tasks", tasks},
          {"min_self_collision_distance_m", m.min_self_collision_distance_m()},
          {"active_collision_pairs", pairs},
          {"min_obstacle_distance_m", m.min_obstacle_distance_m()},
          {"icr_sphere", ToJson(m.icr_sphere())},
          {"icr_singularity_distance", m.icr_singularity_distance()},
          {"steering_rates_rad_per_s", Array(m.steering_rates_rad_per_s())},
          {"manipulability", Array(m.manipulability())},
          {"compute_time_s", m.compute_time_s()},
          {"compute_time_max_s", m.compute_time_max_s()},
          {"excess_power_max_w", m.excess_power_max_w()},
          {"injected_energy_j", m.injected_energy_j()},
          {"tank_energy_j", m.tank_energy_j()},
          {"tank_blend_max", m.tank_blend_max()},
          {"potential_energy_j", m.potential_energy_j()},
          {"collision_potential_energy_j", m.collision_potential_energy_j()}};
}

nlohmann::json ToJson(const rwbc::RobotDescription& m, bool with_urdf) {
  nlohmann::json modes = nlohmann::json::array();
  for (rwbc::JointMode mode : m.joint_modes()) modes.push_back(JointModeName(mode));
  nlohmann::json j = {{"header", HeaderJson(m.header())},
                      {"robot_name", m.robot_name().to_string()},
                      {"robot_namespace", m.robot_namespace().to_string()},
                      {"urdf_bytes", m.urdf_utf8().size()},
                      {"joint_names", Names(m.joint_names())},
                      {"joint_modes", modes},
                      {"wheel_module_names", Names(m.wheel_module_names())},
                      {"tcp_names", Names(m.tcp_names())},
                      {"task_names", Names(m.task_names())},
                      {"frame_names", Names(m.frame_names())}};
  if (with_urdf) j["urdf"] = std::string(m.urdf_utf8().begin(), m.urdf_utf8().end());
  return j;
}

nlohmann::json ToJson(const rwbc::TcpGoal& m) {
  return {{"header", HeaderJson(m.header())},
          {"goal_id", m.goal_id()},
          {"tcp_name", m.tcp_name().to_string()},
          {"target_pose", ToJson(m.target_pose())},
          {"reference_frame", m.reference_frame().to_string()},
          {"duration_s", m.duration_s()},
          {"interpolation", InterpolationName(m.interpolation())}};
}

nlohmann::json ToJson(const rwbc::PostureGoal& m) {
  return {{"header", HeaderJson(m.header())},
          {"goal_id", m.goal_id()},
          {"use_torso_pose", m.use_torso_pose()},
          {"torso_pose", ToJson(m.torso_pose())},
          {"use_base_pose", m.use_base_pose()},
          {"base_pose", ToJson(m.base_pose())},
          {"joint_names", Names(m.joint_names())},
          {"joint_positions_rad", Array(m.joint_positions_rad())},
          {"use_gaze_point", m.use_gaze_point()},
          {"gaze_point_m", ToJson(m.gaze_point_m())},
          {"duration_s", m.duration_s()},
          {"interpolation", InterpolationName(m.interpolation())}};
}

nlohmann::json ToJson(const rwbc::GoalStatus& m) {
  return {{"header", HeaderJson(m.header())},
          {"goal_id", m.goal_id()},
          {"kind", GoalKindName(m.kind())},
          {"status", GoalStateName(m.status())},
          {"reason", m.reason().to_string()},
          {"progress", m.progress()},
          {"position_error_m", m.position_error_m()},
          {"orientation_error_rad", m.orientation_error_rad()},
          {"preempted_by", m.preempted_by()}};
}

nlohmann::json ToJson(const rwbc::GainUpdate& m) {
  return {{"header", HeaderJson(m.header())},
          {"request_id", m.request_id()},
          {"parameters", ParametersJson(m.parameters())},
          {"ramp_time_s", m.ramp_time_s()}};
}

nlohmann::json ToJson(const rwbc::GainStatus& m) {
  return {{"header", HeaderJson(m.header())},
          {"request_id", m.request_id()},
          {"accepted", m.accepted()},
          {"reason", m.reason().to_string()},
          {"parameters", ParametersJson(m.parameters())}};
}

nlohmann::json ToJson(const rwbc::ServiceCommand& m) {
  return {{"header", HeaderJson(m.header())},
          {"request_id", m.request_id()},
          {"command", CommandKindName(m.command())},
          {"task_name", m.task_name().to_string()}};
}

nlohmann::json ToJson(const rwbc::ServiceStatus& m) {
  const rwbc::LoopStatistics& l = m.loop();
  return {{"header", HeaderJson(m.header())},
          {"mode", ModeName(m.mode())},
          {"fault_reason", m.fault_reason().to_string()},
          {"last_request_id", m.last_request_id()},
          {"last_command_result", CommandResultName(m.last_command_result())},
          {"last_command_reason", m.last_command_reason().to_string()},
          {"plant_link_ok", m.plant_link_ok()},
          {"loop",
           {{"steps", l.steps()},
            {"sensor_samples_missed", l.sensor_samples_missed()},
            {"compute_time_median_s", l.compute_time_median_s()},
            {"compute_time_p99_s", l.compute_time_p99_s()},
            {"compute_time_max_s", l.compute_time_max_s()},
            {"sensor_age_s", l.sensor_age_s()}}},
          {"disabled_tasks", Names(m.disabled_tasks())}};
}

nlohmann::json ToJson(const rwbc::PlantGroundTruth& m) {
  nlohmann::json links = nlohmann::json::array();
  for (const rwbc::NamedPose& l : m.links()) {
    links.push_back({{"name", l.name().to_string()}, {"pose", ToJson(l.pose())}});
  }
  return {{"header", HeaderJson(m.header())},
          {"step", m.step()},
          {"sim_time_s", m.sim_time_s()},
          {"base_pose", ToJson(m.base_pose())},
          {"base_twist",
           {{"linear_m_per_s", ToJson(m.base_twist().linear_m_per_s())},
            {"angular_rad_per_s", ToJson(m.base_twist().angular_rad_per_s())}}},
          {"links", links}};
}

nlohmann::json ToJson(const rwbc::ContactArray& m) {
  nlohmann::json contacts = nlohmann::json::array();
  for (const rwbc::Contact& c : m.contacts()) {
    contacts.push_back({{"link_a", c.link_a().to_string()},
                        {"link_b", c.link_b().to_string()},
                        {"position_m", ToJson(c.position_m())},
                        {"normal", ToJson(c.normal())},
                        {"depth_m", c.depth_m()},
                        {"wrench_on_a", ToJson(c.wrench_on_a())}});
  }
  return {{"header", HeaderJson(m.header())}, {"step", m.step()}, {"contacts", contacts}};
}

std::string Describe(const rwbc::GoalStatus& m) {
  char line[512];
  std::snprintf(line, sizeof line,
                "goal %llu %s %s progress %.2f position_error %.4f m orientation_error %.4f rad",
                static_cast<unsigned long long>(m.goal_id()), GoalKindName(m.kind()).data(),
                GoalStateName(m.status()).data(), m.progress(), m.position_error_m(),
                m.orientation_error_rad());
  std::string s = line;
  if (m.preempted_by() != 0) s += " preempted_by " + std::to_string(m.preempted_by());
  if (!m.reason().to_string().empty()) s += " reason: " + m.reason().to_string();
  return s;
}

std::string Describe(const rwbc::ServiceStatus& m) {
  std::string s = "mode " + std::string(ModeName(m.mode()));
  s += " plant_link " + std::string(m.plant_link_ok() ? "ok" : "DOWN");
  s += " last_request " + std::to_string(m.last_request_id()) + " " +
       std::string(CommandResultName(m.last_command_result()));
  if (!m.last_command_reason().to_string().empty()) {
    s += " (" + m.last_command_reason().to_string() + ")";
  }
  if (!m.fault_reason().to_string().empty()) s += " fault: " + m.fault_reason().to_string();
  if (!m.disabled_tasks().empty()) {
    s += " disabled:";
    for (const auto& t : m.disabled_tasks()) s += " " + t.to_string();
  }
  return s;
}

rwbc::Quaternion QuaternionFromRpy(double roll, double pitch, double yaw) {
  const double cr = std::cos(roll / 2), sr = std::sin(roll / 2);
  const double cp = std::cos(pitch / 2), sp = std::sin(pitch / 2);
  const double cy = std::cos(yaw / 2), sy = std::sin(yaw / 2);
  rwbc::Quaternion q;
  q.w(cr * cp * cy + sr * sp * sy);
  q.x(sr * cp * cy - cr * sp * sy);
  q.y(cr * sp * cy + sr * cp * sy);
  q.z(cr * cp * sy - sr * sp * cy);
  return q;
}

bool AllFinite(const std::vector<double>& v) {
  for (double x : v) {
    if (!std::isfinite(x)) return false;
  }
  return true;
}

rwbc::Vector3 ToVector3(const std::vector<double>& v) {
  rwbc::Vector3 r;
  r.x(v.at(0));
  r.y(v.at(1));
  r.z(v.at(2));
  return r;
}

rwbc::Quaternion ToQuaternion(const std::vector<double>& v) {
  rwbc::Quaternion q;
  q.x(v.at(0));
  q.y(v.at(1));
  q.z(v.at(2));
  q.w(v.at(3));
  return q;
}

rwbc::Quaternion Multiply(const rwbc::Quaternion& a, const rwbc::Quaternion& b) {
  rwbc::Quaternion q;
  q.w(a.w() * b.w() - a.x() * b.x() - a.y() * b.y() - a.z() * b.z());
  q.x(a.w() * b.x() + a.x() * b.w() + a.y() * b.z() - a.z() * b.y());
  q.y(a.w() * b.y() - a.x() * b.z() + a.y() * b.w() + a.z() * b.x());
  q.z(a.w() * b.z() + a.x() * b.y() - a.y() * b.x() + a.z() * b.w());
  return q;
}

double Norm(const rwbc::Quaternion& q) {
  return std::sqrt(q.x() * q.x() + q.y() * q.y() + q.z() * q.z() + q.w() * q.w());
}

rwbc::Quaternion Normalized(const rwbc::Quaternion& q) {
  const double n = Norm(q);
  if (!std::isfinite(n) || n == 0.0) {
    throw std::invalid_argument("quaternion has norm " + std::to_string(n));
  }
  rwbc::Quaternion r;
  r.x(q.x() / n);
  r.y(q.y() / n);
  r.z(q.z() / n);
  r.w(q.w() / n);
  return r;
}

double AngleBetween(const rwbc::Quaternion& a, const rwbc::Quaternion& b) {
  const double dot = a.x() * b.x() + a.y() * b.y() + a.z() * b.z() + a.w() * b.w();
  return 2.0 * std::acos(std::min(1.0, std::abs(dot) / (Norm(a) * Norm(b))));
}

int FindTcp(const rwbc::RobotState& state, const std::string& name) {
  const auto& tcps = state.tcps();
  for (std::size_t i = 0; i < tcps.size(); ++i) {
    if (tcps[i].name().to_string() == name) return static_cast<int>(i);
  }
  return -1;
}

}  // namespace rwbc::clients
