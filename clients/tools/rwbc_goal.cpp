// rwbc-goal: sends a TCP or posture goal to rwbc-service and follows its GoalStatus.
#include <CLI/CLI.hpp>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <iostream>
#include <map>
#include <optional>

#include "rwbc/clients/common.hpp"
#include "rwbc/dds/reader.hpp"
#include "rwbc/dds/writer.hpp"

namespace {

constexpr const char* kTool = "rwbc-goal";
/// An unanswered goal is written again after this long (the same sample: same id and stamp).
constexpr std::chrono::milliseconds kResendPeriod{500};
using namespace rwbc::clients;

enum class WaitFor : std::uint8_t { kNone, kAccepted, kSucceeded };

struct Options {
  ConnectionOptions connection;
  std::uint64_t goal_id{0};
  double duration_s{2.0};
  std::string interpolation{"cubic"};
  std::string wait{"succeeded"};
  bool json{false};
  // tcp
  std::string tcp{"right"};
  std::vector<double> position;
  std::vector<double> quaternion;
  std::vector<double> rpy;
  std::string frame{"world"};
  bool relative{false};
  // posture
  std::vector<std::string> joints;  // NAME=VALUE
  std::vector<double> base;         // x y theta
  std::vector<double> torso_position;
  std::vector<double> torso_quaternion;
  std::vector<double> gaze;
};

rwbc::Interpolation ParseInterpolation(const std::string& s) {
  if (s == "cubic") return rwbc::INTERPOLATION_CUBIC;
  if (s == "quintic") return rwbc::INTERPOLATION_QUINTIC;
  return rwbc::INTERPOLATION_STREAMED;
}

// Reads one RobotState (the current TCP pose for --relative or a missing orientation).
std::optional<rwbc::RobotState> ReadState(rwbc::dds::Participant& participant,
                                          const ConnectionOptions& c, std::string& error) {
  rwbc::dds::Reader<rwbc::RobotState> reader(participant, Topic(c, rwbc::dds::topics::kState),
                                             rwbc::dds::BestEffortQos());
  rwbc::RobotState state;
  const Deadline deadline(c.timeout_s);
  while (!StopRequested() && !deadline.expired()) {
    if (reader.Take(state)) return state;
    reader.WaitForData(deadline.Remaining());
  }
  error = "no RobotState on " + Topic(c, rwbc::dds::topics::kState) + " within " +
          Num(c.timeout_s) + " s (is rwbc-service running on domain " +
          std::to_string(c.domain_id) + "?)";
  return std::nullopt;
}

// Follows the goal's statuses; until the first one arrives, \p resend writes the goal again
// every kResendPeriod. Matching is seen per side: our writer can match the service's reader
// before that reader has matched our writer, and a reliable volatile reader then drops the goal
// for good (3 in 20 gain updates were lost so before rwbc-gains re-sent them). The service
// answers a repeat (same id, stamp and content) with the goal's current status instead of
// running it again, which would preempt the goal by itself and restart its trajectory.
int Follow(rwbc::dds::Reader<rwbc::GoalStatus>& status_reader, std::uint64_t goal_id,
           WaitFor wait_for, const Options& o, double timeout_s,
           const std::function<bool()>& resend) {
  rwbc::GoalStatus status;
  const Deadline deadline(timeout_s);
  bool answered = false;
  bool accepted = false;
  int sends = 1;
  auto next_send = std::chrono::steady_clock::now() + kResendPeriod;
  while (!StopRequested() && !deadline.expired()) {
    if (!answered && std::chrono::steady_clock::now() >= next_send) {
      if (!resend()) return Fail(kTool, "Fast DDS refused the goal sample");
      ++sends;
      next_send = std::chrono::steady_clock::now() + kResendPeriod;
    }
    if (!status_reader.Take(status)) {
      status_reader.WaitForData(deadline.Remaining(kResendPeriod / 5));
      continue;
    }
    if (status.goal_id() != goal_id) continue;
    answered = true;
    if (o.json) {
      std::cout << ToJson(status).dump() << std::endl;
    } else {
      std::cout << Describe(status) << std::endl;
    }
    if (wait_for == WaitFor::kNone) return kExitOk;  // delivered: the service has answered
    switch (status.status()) {
      case rwbc::GOAL_STATE_REJECTED:
        return Fail(kTool,
                    "goal " + std::to_string(goal_id) + " rejected: " + status.reason().to_string(),
                    kExitRejected);
      case rwbc::GOAL_STATE_ABORTED:
        return Fail(kTool,
                    "goal " + std::to_string(goal_id) + " aborted: " + status.reason().to_string(),
                    kExitFailed);
      case rwbc::GOAL_STATE_PREEMPTED:
        return Fail(kTool,
                    "goal " + std::to_string(goal_id) + " preempted by goal " +
                        std::to_string(status.preempted_by()),
                    kExitFailed);
      case rwbc::GOAL_STATE_SUCCEEDED:
        return kExitOk;
      case rwbc::GOAL_STATE_ACCEPTED:
      case rwbc::GOAL_STATE_ACTIVE:
        accepted = true;
        if (wait_for == WaitFor::kAccepted) return kExitOk;
        break;
    }
  }
  if (StopRequested()) return Fail(kTool, "interrupted");
  return Fail(kTool,
              std::string(accepted ? "goal accepted but not succeeded" : "no answer to goal") +
                  " " + std::to_string(goal_id) + " within " + Num(timeout_s) + " s (sent " +
                  std::to_string(sends) + " times; " +
                  std::to_string(status_reader.matched_count()) + " goal status writer(s) matched)",
              kExitTimeout);
}

template <class Goal>
int SendAndFollow(rwbc::dds::Participant& participant, const Options& o, std::string_view suffix,
                  const Goal& goal) {
  const ConnectionOptions& c = o.connection;
  rwbc::dds::Reader<rwbc::GoalStatus> status_reader(
      participant, Topic(c, rwbc::dds::topics::kGoalStatus), rwbc::dds::ReliableQos(64));
  rwbc::dds::Writer<Goal> writer(participant, Topic(c, suffix), rwbc::dds::ReliableQos(16));
  const WaitFor wait_for = o.wait == "none"       ? WaitFor::kNone
                           : o.wait == "accepted" ? WaitFor::kAccepted
                                                  : WaitFor::kSucceeded;
  // Reliable + volatile: write only once both directions are matched (as this side sees it; the
  // re-sending in Follow covers the other side).
  if (auto code = WaitForService(writer, status_reader, c, kTool)) return *code;
  if (o.json) {
    std::cout << nlohmann::json{{"sent", ToJson(goal)}}.dump() << std::endl;
  } else {
    std::cout << "sent goal " << goal.goal_id() << " on " << Topic(c, suffix) << std::endl;
  }
  if (!writer.Write(goal)) return Fail(kTool, "Fast DDS refused the goal sample");
  // The goal's own duration plus the time to settle; delivery alone: the timeout.
  const double timeout_s =
      wait_for == WaitFor::kSucceeded ? o.duration_s + c.timeout_s : c.timeout_s;
  return Follow(status_reader, goal.goal_id(), wait_for, o, timeout_s,
                [&writer, &goal] { return writer.Write(goal); });
}

int RunTcp(const Options& o) {
  if (o.position.size() != 3) return Fail(kTool, "tcp: --position x y z is required");
  if (!o.quaternion.empty() && !o.rpy.empty()) {
    return Fail(kTool, "tcp: give --quaternion or --rpy, not both");
  }
  if (!AllFinite(o.position) || !AllFinite(o.quaternion) || !AllFinite(o.rpy)) {
    return Fail(kTool, "tcp: --position, --quaternion and --rpy must be finite numbers");
  }
  if (o.relative && o.frame != "world") {
    return Fail(kTool, "tcp: --relative offsets are in the world frame; drop --frame " + o.frame);
  }
  const std::string& tcp = o.tcp;  // sent as given: a TCP name (e.g. right) or its frame
  if (tcp.size() > 64 || o.frame.size() > 64) {
    return Fail(kTool, "tcp: --tcp and --frame take at most 64 characters");
  }
  std::optional<rwbc::Quaternion> orientation;
  if (!o.quaternion.empty()) {
    // Sent as given: the service, not the client, judges a non-unit quaternion (and says why).
    orientation = ToQuaternion(o.quaternion);
  } else if (!o.rpy.empty()) {
    orientation = QuaternionFromRpy(o.rpy[0], o.rpy[1], o.rpy[2]);
  }

  auto participant = MakeParticipant(o.connection, kTool);
  rwbc::TcpGoal goal;
  goal.header().stamp_ns(RealtimeNs());
  goal.header().seq(0);
  goal.goal_id(o.goal_id != 0 ? o.goal_id : NewRequestId());
  goal.tcp_name(tcp.c_str());
  goal.reference_frame(o.frame.c_str());
  goal.duration_s(o.duration_s);
  goal.interpolation(ParseInterpolation(o.interpolation));
  goal.target_pose().position_m(ToVector3(o.position));

  if (o.relative || !orientation) {
    std::string error;
    const std::optional<rwbc::RobotState> state = ReadState(*participant, o.connection, error);
    if (!state) return Fail(kTool, error, kExitTimeout);
    const int index = FindTcp(*state, tcp);
    if (index < 0) {
      std::string names;
      for (const auto& t : state->tcps()) names += " " + t.name().to_string();
      return Fail(kTool, "tcp: '" + tcp + "' is not in rwbc/state (TCPs:" + names + ")");
    }
    const rwbc::Pose& actual = state->tcps()[static_cast<std::size_t>(index)].actual_pose();
    if (o.relative) {
      rwbc::Vector3 p = actual.position_m();
      p.x(p.x() + o.position[0]);
      p.y(p.y() + o.position[1]);
      p.z(p.z() + o.position[2]);
      goal.target_pose().position_m(p);
      goal.target_pose().orientation(orientation ? Multiply(*orientation, actual.orientation())
                                                 : actual.orientation());
    } else {
      goal.target_pose().orientation(actual.orientation());
    }
  } else {
    goal.target_pose().orientation(*orientation);
  }
  return SendAndFollow(*participant, o, rwbc::dds::topics::kGoalTcp, goal);
}

int RunPosture(const Options& o) {
  rwbc::PostureGoal goal;
  goal.header().stamp_ns(RealtimeNs());
  goal.header().seq(0);
  goal.goal_id(o.goal_id != 0 ? o.goal_id : NewRequestId());
  goal.duration_s(o.duration_s);
  goal.interpolation(ParseInterpolation(o.interpolation));
  for (const std::string& j : o.joints) {
    const auto eq = j.find('=');
    if (eq == std::string::npos || eq == 0 || eq > 64) {
      return Fail(kTool, "posture: --joint takes NAME=VALUE, got '" + j + "'");
    }
    double value = 0.0;
    try {
      std::size_t used = 0;
      value = std::stod(j.substr(eq + 1), &used);
      if (used != j.size() - eq - 1) throw std::invalid_argument("trailing characters");
    } catch (const std::exception&) {
      return Fail(kTool, "posture: --joint " + j + ": the value is not a number");
    }
    goal.joint_names().emplace_back(j.substr(0, eq).c_str());
    goal.joint_positions_rad().push_back(value);
  }
  if (!AllFinite(o.base) || !AllFinite(o.torso_position) || !AllFinite(o.torso_quaternion) ||
      !AllFinite(o.gaze)) {
    return Fail(kTool, "posture: every number must be finite");
  }
  if (!o.base.empty()) {
    goal.use_base_pose(true);
    goal.base_pose().x_m(o.base[0]);
    goal.base_pose().y_m(o.base[1]);
    goal.base_pose().theta_rad(o.base[2]);
  }
  if (!o.torso_quaternion.empty() && o.torso_position.empty()) {
    return Fail(kTool,
                "posture: --torso-quaternion needs --torso-position (a torso goal is a whole "
                "pose, world frame; rwbc-echo state shows where the torso frame is now)");
  }
  if (!o.torso_position.empty()) {
    if (o.torso_quaternion.empty()) {
      return Fail(kTool, "posture: --torso-position needs --torso-quaternion");
    }
    goal.use_torso_pose(true);
    goal.torso_pose().position_m(ToVector3(o.torso_position));
    goal.torso_pose().orientation(ToQuaternion(o.torso_quaternion));
  }
  if (!o.gaze.empty()) {
    goal.use_gaze_point(true);
    goal.gaze_point_m(ToVector3(o.gaze));
  }
  if (goal.joint_names().empty() && !goal.use_base_pose() && !goal.use_torso_pose() &&
      !goal.use_gaze_point()) {
    return Fail(kTool, "posture: give at least one of --joint, --base, --torso-position, --gaze");
  }
  auto participant = MakeParticipant(o.connection, kTool);
  return SendAndFollow(*participant, o, rwbc::dds::topics::kGoalPosture, goal);
}

void AddGoalOptions(CLI::App& app, Options& o) {
  app.add_option("--duration", o.duration_s, "trajectory duration, s (ignored when streamed)")
      ->capture_default_str();
  app.add_option("--interp", o.interpolation, "interpolation")
      ->check(CLI::IsMember({"cubic", "quintic", "streamed"}))
      ->capture_default_str();
  app.add_option("--wait", o.wait,
                 "wait for: none (delivery only: the service's first answer, whatever it is, "
                 "exit 0), accepted (exit 2 if rejected), succeeded (default)")
      ->check(CLI::IsMember({"none", "accepted", "succeeded"}))
      ->capture_default_str();
  app.add_option("--id", o.goal_id,
                 "goal id (> 0; default: time based). Another run with the same id is a new goal "
                 "(its header stamp differs)")
      ->check(Positive());
  app.add_flag("--json", o.json, "print the goal and every GoalStatus as JSON lines");
  AddConnectionOptions(app, o.connection);
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app{
      "rwbc-goal: send a goal to rwbc-service and follow its rwbc/goal/status until it succeeds\n"
      "(or is accepted, --wait accepted). The timeout counts from sending: --duration + --timeout\n"
      "(--timeout alone with --wait none or accepted).\n"
      "Until the service's first answer the same goal (same id and stamp) is written again every\n"
      "0.5 s: a goal written right after discovery can be dropped by a service reader that has\n"
      "not matched this writer yet. The service answers a repeat with the goal's current status\n"
      "and does not run it again.",
      kTool};
  app.require_subcommand(1);
  app.footer(HelpFooter());

  CLI::App* tcp = app.add_subcommand("tcp", "a TCP pose goal (rwbc/goal/tcp)");
  tcp->add_option("--tcp", o.tcp, "TCP: right, left or a TCP name")->capture_default_str();
  tcp->add_option("--position", o.position, "target position x y z, m (offset if --relative)")
      ->expected(3)
      ->required();
  tcp->add_option("--quaternion", o.quaternion,
                  "target orientation x y z w (rotation applied to the current one if "
                  "--relative); default: keep the current orientation")
      ->expected(4);
  tcp->add_option("--rpy", o.rpy, "target orientation as roll pitch yaw, rad")->expected(3);
  tcp->add_option("--frame", o.frame, "reference frame: world or a robot frame")
      ->capture_default_str();
  tcp->add_flag("--relative", o.relative,
                "position (and orientation) relative to the TCP's current pose from rwbc/state");
  AddGoalOptions(*tcp, o);

  CLI::App* posture = app.add_subcommand("posture", "a posture goal (rwbc/goal/posture)");
  posture->add_option("--joint", o.joints, "NAME=VALUE joint position, rad (repeatable)");
  posture->add_option("--base", o.base, "base pose x y theta (odometry frame)")->expected(3);
  posture->add_option("--torso-position", o.torso_position, "torso frame position x y z, m")
      ->expected(3);
  posture->add_option("--torso-quaternion", o.torso_quaternion, "torso frame orientation x y z w")
      ->expected(4);
  posture->add_option("--gaze", o.gaze, "gaze point x y z, m, world frame")->expected(3);
  AddGoalOptions(*posture, o);

  if (auto code = ParseCommandLine(app, argc, argv)) return *code;
  InstallStopHandlers();
  try {
    return tcp->parsed() ? RunTcp(o) : RunPosture(o);
  } catch (const std::exception& e) {
    return Fail(kTool, e.what());
  }
}
