#pragma once
// Test-side DDS endpoints of one robot namespace and the processes behind it (rwbc-plant in
// lock-step and rwbc-service), for the service's multi-process integration tests.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <fstream>
#include <functional>
#include <limits>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "../child_process.hpp"
#include "rwbc/dds/participant.hpp"
#include "rwbc/dds/reader.hpp"
#include "rwbc/dds/topic_name.hpp"
#include "rwbc/dds/writer.hpp"

namespace rwbc::test {

using namespace std::chrono_literals;
namespace topics = rwbc::dds::topics;

/// Everything the test sees of one robot, updated from DDS threads under one mutex.
struct Observed {
  rwbc::ServiceStatus status;
  bool have_status{false};
  std::vector<rwbc::ServiceStatus> statuses;
  std::vector<rwbc::GoalStatus> goal_statuses;
  std::vector<rwbc::GainStatus> gain_statuses;
  rwbc::RobotState state;
  std::uint64_t states{0};
  rwbc::RobotDescription description;
  bool have_description{false};
  // rwbc/plant/command as the plant sees it.
  std::uint64_t commands{0};
  std::uint64_t torque_commands{0};  // not braking
  rwbc::ActuatorCommand last_command;
  bool have_last_command{false};
  double max_dtau{0.0};  // max |Δτ| between commands answering consecutive steps
  std::uint64_t max_dtau_step{0};
  std::size_t max_dtau_joint{0};
  std::uint64_t first_torque_step{0};
  double handover_dtau{0.0};  // max |Δτ| between the 1st and 2nd torque command after a reset
  std::size_t handover_joint{0};
  double max_dtau_after_handover{0.0};
  std::vector<double> first_torques;  // the first non-braking command after ResetDtau()
  rwbc::Diagnostics diagnostics;      // the newest rwbc/diagnostics sample
  std::uint64_t diagnostics_count{0};
  // The passivity observer summed over the samples received (best effort: a lower bound).
  double injected_energy{0.0};
  double excess_power_max{0.0};
  // The controller's potentials over the samples received: largest values, and whether every
  // sample had both finite and non-negative.
  double potential_energy_max{0.0};
  double collision_potential_energy_max{0.0};
  bool potentials_valid{true};
  // Smallest distances over the diagnostics samples received since ResetDistances(), m.
  double min_self_collision_distance{std::numeric_limits<double>::infinity()};
  double min_obstacle_distance{std::numeric_limits<double>::infinity()};
};

class RobotClient {
 public:
  RobotClient(rwbc::dds::Participant& p, const std::string& ns)
      : ns_(ns),
        command_(p, Name(topics::kCommand), rwbc::dds::ReliableQos(16)),
        tcp_(p, Name(topics::kGoalTcp), rwbc::dds::ReliableQos(32)),
        posture_(p, Name(topics::kGoalPosture), rwbc::dds::ReliableQos(16)),
        gains_(p, Name(topics::kGainsUpdate), rwbc::dds::ReliableQos(16)),
        disturbance_(p, Name(topics::kPlantDisturbance), rwbc::dds::LatchedQos()),
        obstacles_(p, Name(topics::kObstacles), rwbc::dds::ReliableQos(1)),
        status_(p, Name(topics::kStatus), rwbc::dds::LatchedQos(),
                [this](const rwbc::ServiceStatus& s) {
                  Update([&](Observed& o) {
                    o.status = s;
                    o.have_status = true;
                    o.statuses.push_back(s);
                  });
                }),
        goal_status_(p, Name(topics::kGoalStatus), rwbc::dds::ReliableQos(64),
                     [this](const rwbc::GoalStatus& s) {
                       Update([&](Observed& o) { o.goal_statuses.push_back(s); });
                     }),
        gain_status_(p, Name(topics::kGainsStatus), rwbc::dds::LatchedQos(),
                     [this](const rwbc::GainStatus& s) {
                       Update([&](Observed& o) { o.gain_statuses.push_back(s); });
                     }),
        state_(p, Name(topics::kState), rwbc::dds::BestEffortQos(),
               [this](const rwbc::RobotState& s) {
                 Update([&](Observed& o) {
                   o.state = s;
                   ++o.states;
                 });
               }),
        description_(p, Name(topics::kRobotDescription), rwbc::dds::LatchedQos(),
                     [this](const rwbc::RobotDescription& d) {
                       Update([&](Observed& o) {
                         o.description = d;
                         o.have_description = true;
                       });
                     }),
        diagnostics_(p, Name(topics::kDiagnostics), rwbc::dds::BestEffortQos(),
                     [this](const rwbc::Diagnostics& d) {
                       Update([&](Observed& o) {
                         o.diagnostics = d;
                         ++o.diagnostics_count;
                         o.injected_energy += d.injected_energy_j();
                         o.excess_power_max = std::max(o.excess_power_max, d.excess_power_max_w());
                         const double v = d.potential_energy_j();
                         const double vc = d.collision_potential_energy_j();
                         o.potentials_valid = o.potentials_valid && std::isfinite(v) &&
                                              std::isfinite(vc) && v >= 0.0 && vc >= 0.0;
                         o.potential_energy_max = std::max(o.potential_energy_max, v);
                         o.collision_potential_energy_max =
                             std::max(o.collision_potential_energy_max, vc);
                         o.min_self_collision_distance = std::min(
                             o.min_self_collision_distance, d.min_self_collision_distance_m());
                         o.min_obstacle_distance =
                             std::min(o.min_obstacle_distance, d.min_obstacle_distance_m());
                       });
                     }),
        plant_command_(p, Name(topics::kPlantCommand), rwbc::dds::SensorQos(true),
                       [this](const rwbc::ActuatorCommand& c) {
                         Update([&](Observed& o) { OnCommand(o, c); });
                       }) {}

  std::string Name(std::string_view suffix) const { return rwbc::dds::TopicName(ns_, suffix); }

  /// Reads the observations under the lock.
  template <class F>
  auto With(F&& f) {
    std::lock_guard<std::mutex> lock(mutex_);
    return f(observed_);
  }

  /// Waits until \p pred(observed) holds or \p timeout passes.
  bool WaitFor(const std::function<bool(const Observed&)>& pred,
               std::chrono::milliseconds timeout) {
    std::unique_lock<std::mutex> lock(mutex_);
    return changed_.wait_for(lock, timeout, [&] { return pred(observed_); });
  }

  bool WaitForMode(rwbc::ServiceMode mode, std::chrono::milliseconds timeout) {
    return WaitFor([mode](const Observed& o) { return o.have_status && o.status.mode() == mode; },
                   timeout);
  }

  /// Waits for the plant link, sends ACTIVATE and waits for ACTIVE.
  bool Activate(std::chrono::milliseconds timeout = 60s) {
    if (!WaitFor([](const Observed& o) { return o.have_status && o.status.plant_link_ok(); },
                 timeout)) {
      ADD_FAILURE() << "no plant link on '" << ns_ << "'";
      return false;
    }
    if (!command_.WaitForMatch(10s)) return false;
    SendCommand(rwbc::COMMAND_KIND_ACTIVATE);
    return WaitForMode(rwbc::SERVICE_MODE_ACTIVE, timeout);
  }

  void SendCommand(rwbc::CommandKind kind, const std::string& task = "") {
    rwbc::ServiceCommand c;
    c.request_id(++request_id_);
    c.command(kind);
    c.task_name(task);
    command_.Write(c);
  }

  bool SendTcpGoal(const rwbc::TcpGoal& g) {
    if (!tcp_.WaitForMatch(10s)) return false;
    return tcp_.Write(g);
  }
  bool SendPostureGoal(const rwbc::PostureGoal& g) {
    if (!posture_.WaitForMatch(10s)) return false;
    return posture_.Write(g);
  }
  bool SendGains(const rwbc::GainUpdate& g) {
    if (!gains_.WaitForMatch(10s)) return false;
    return gains_.Write(g);
  }
  bool SendObstacles(const rwbc::ObstacleArray& a) {
    if (!obstacles_.WaitForMatch(10s)) return false;
    return obstacles_.Write(a);
  }
  /// Waits for a diagnostics sample newer than the one seen now that satisfies \p pred.
  bool WaitForDiagnostics(const std::function<bool(const rwbc::Diagnostics&)>& pred,
                          std::chrono::milliseconds timeout) {
    const std::uint64_t seen = With([](Observed& o) { return o.diagnostics_count; });
    return WaitFor(
        [&](const Observed& o) { return o.diagnostics_count > seen && pred(o.diagnostics); },
        timeout);
  }
  bool Push(const rwbc::Disturbance& d) {
    if (!disturbance_.WaitForMatch(10s)) return false;
    return disturbance_.Write(d);
  }

  /// Waits for a goal status of \p id in one of \p states. \return it, or a status with
  /// goal_id 0 on timeout.
  rwbc::GoalStatus WaitForGoal(std::uint64_t id, std::vector<rwbc::GoalState> states,
                               std::chrono::milliseconds timeout) {
    rwbc::GoalStatus found;
    WaitFor(
        [&](const Observed& o) {
          for (const auto& s : o.goal_statuses) {
            if (s.goal_id() == id &&
                std::find(states.begin(), states.end(), s.status()) != states.end()) {
              found = s;
              return true;
            }
          }
          return false;
        },
        timeout);
    return found;
  }

  /// Restarts the |Δτ| bookkeeping.
  void ResetDtau() {
    With([](Observed& o) {
      o.max_dtau = 0.0;
      o.max_dtau_step = 0;
      o.handover_dtau = 0.0;
      o.max_dtau_after_handover = 0.0;
      o.have_last_command = false;
      o.first_torques.clear();
      return 0;
    });
  }

  /// Current step of the newest state, or 0.
  std::uint64_t StateStep() {
    return With([](Observed& o) { return o.states > 0 ? o.state.step() : 0ULL; });
  }

  /// Waits until the state has advanced by \p steps plant steps.
  bool WaitSteps(std::uint64_t steps, std::chrono::milliseconds timeout) {
    const std::uint64_t start = StateStep();
    return WaitFor(
        [&](const Observed& o) { return o.states > 0 && o.state.step() >= start + steps; },
        timeout);
  }

 private:
  template <class F>
  void Update(F&& f) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      f(observed_);
    }
    changed_.notify_all();
  }

  static void OnCommand(Observed& o, const rwbc::ActuatorCommand& c) {
    ++o.commands;
    if (c.brake()) {
      o.have_last_command = false;
      return;
    }
    ++o.torque_commands;
    if (o.first_torques.empty()) {
      o.first_torques = c.torques_nm();
      o.first_torque_step = c.step();
    }
    if (o.have_last_command && c.step() == o.last_command.step() + 1 &&
        c.torques_nm().size() == o.last_command.torques_nm().size()) {
      const bool handover = c.step() == o.first_torque_step + 1;
      for (std::size_t i = 0; i < c.torques_nm().size(); ++i) {
        const double d = std::abs(c.torques_nm()[i] - o.last_command.torques_nm()[i]);
        if (handover && d > o.handover_dtau) {
          o.handover_dtau = d;
          o.handover_joint = i;
        }
        if (!handover) o.max_dtau_after_handover = std::max(o.max_dtau_after_handover, d);
        if (d > o.max_dtau) {
          o.max_dtau = d;
          o.max_dtau_joint = i;
          o.max_dtau_step = c.step();
        }
      }
    }
    o.last_command = c;
    o.have_last_command = true;
  }

  std::string ns_;
  std::mutex mutex_;
  std::condition_variable changed_;
  Observed observed_;
  std::uint64_t request_id_{0};

 public:
  rwbc::dds::Writer<rwbc::ServiceCommand> command_;
  rwbc::dds::Writer<rwbc::TcpGoal> tcp_;
  rwbc::dds::Writer<rwbc::PostureGoal> posture_;
  rwbc::dds::Writer<rwbc::GainUpdate> gains_;
  rwbc::dds::Writer<rwbc::Disturbance> disturbance_;
  rwbc::dds::Writer<rwbc::ObstacleArray> obstacles_;

 private:
  rwbc::dds::Reader<rwbc::ServiceStatus> status_;
  rwbc::dds::Reader<rwbc::GoalStatus> goal_status_;
  rwbc::dds::Reader<rwbc::GainStatus> gain_status_;
  rwbc::dds::Reader<rwbc::RobotState> state_;
  rwbc::dds::Reader<rwbc::RobotDescription> description_;
  rwbc::dds::Reader<rwbc::Diagnostics> diagnostics_;
  rwbc::dds::Reader<rwbc::ActuatorCommand> plant_command_;
};

/// Starts processes for the tests; all of them are killed and reaped at the end.
class Processes {
 public:
  explicit Processes(std::uint32_t domain) : domain_(domain) {}

  /// The plant in lock-step (every step waits for the command answering it), or with
  /// \p lockstep false in real time at 1 kHz of wall clock, as it runs out of the box.
  ChildProcess& StartPlant(const std::string& ns, const std::string& tag, bool lockstep = true,
                           const std::vector<std::string>& extra_args = {}) {
    std::vector<std::string> args{"--domain", std::to_string(domain_)};
    if (lockstep) args.insert(args.begin(), "--lockstep");
    if (!ns.empty()) args.insert(args.end(), {"--namespace", ns});
    args.insert(args.end(), extra_args.begin(), extra_args.end());
    children_.push_back(std::make_unique<ChildProcess>(
        RWBC_PLANT_EXE, args, dir_.File(tag + ".out"), dir_.File(tag + ".err")));
    return *children_.back();
  }

  ChildProcess& StartService(const std::string& ns, const std::string& tag,
                             double watchdog_ms = 500.0,
                             const std::vector<std::string>& extra_args = {}) {
    std::vector<std::string> args{"--domain", std::to_string(domain_), "--watchdog-ms",
                                  std::to_string(watchdog_ms)};
    if (!ns.empty()) args.insert(args.end(), {"--namespace", ns});
    args.insert(args.end(), extra_args.begin(), extra_args.end());
    children_.push_back(std::make_unique<ChildProcess>(
        RWBC_SERVICE_EXE, args, dir_.File(tag + ".out"), dir_.File(tag + ".err")));
    return *children_.back();
  }

  /// A process of ours other than the plant and the service (a client), by its executable.
  ChildProcess& Start(const std::string& exe, const std::vector<std::string>& args,
                      const std::string& tag) {
    children_.push_back(std::make_unique<ChildProcess>(exe, args, dir_.File(tag + ".out"),
                                                       dir_.File(tag + ".err")));
    return *children_.back();
  }

  /// The path of a file of this run's folder.
  std::string File(const std::string& name) const { return dir_.File(name); }

  /// Writes \p text to a file of this run's folder. \return its path
  std::string WriteFile(const std::string& name, const std::string& text) const {
    const std::string path = dir_.File(name);
    std::ofstream(path) << text;
    return path;
  }

  /// The stderr log of a process (for failure messages).
  std::string Log(const std::string& tag) const { return ReadFile(dir_.File(tag + ".err")); }

 private:
  std::uint32_t domain_;
  TempDir dir_;
  std::vector<std::unique_ptr<ChildProcess>> children_;
};

/// The pairs of links the plant reports in contact (rwbc/plant/contacts), but for a link whose name
/// starts with \p on_floor against the world (a wheel on the floor; "" ignores none).
class ContactWatch {
 public:
  explicit ContactWatch(rwbc::dds::Participant& p, std::string on_floor = "")
      : on_floor_(std::move(on_floor)),
        reader_(p, rwbc::dds::TopicName("", topics::kPlantContacts), rwbc::dds::BestEffortQos(),
                [this](const rwbc::ContactArray& a) {
                  std::lock_guard<std::mutex> lock(mutex_);
                  for (const auto& c : a.contacts()) {
                    const std::string la = c.link_a().to_string();
                    const std::string lb = c.link_b().to_string();
                    if (!on_floor_.empty() && lb == "world" && la.rfind(on_floor_, 0) == 0)
                      continue;
                    pairs_.insert(la + " / " + lb);
                  }
                }) {}
  std::set<std::string> Pairs() {
    std::lock_guard<std::mutex> lock(mutex_);
    return pairs_;
  }
  void Clear() {
    std::lock_guard<std::mutex> lock(mutex_);
    pairs_.clear();
  }

 private:
  std::string on_floor_;
  std::mutex mutex_;
  std::set<std::string> pairs_;
  rwbc::dds::Reader<rwbc::ContactArray> reader_;
};

/// A cubic TCP goal to \p target (world) over \p duration for TCP \p tcp.
inline rwbc::TcpGoal CubicTcpGoal(std::uint64_t id, const rwbc::Pose& target, double duration,
                                  const std::string& tcp = "right") {
  rwbc::TcpGoal g;
  g.goal_id(id);
  g.tcp_name(tcp);
  g.target_pose(target);
  g.reference_frame("world");
  g.duration_s(duration);
  g.interpolation(rwbc::INTERPOLATION_CUBIC);
  return g;
}

/// Unit quaternion as a message.
inline rwbc::Pose Offset(const rwbc::Pose& p, double dx, double dy, double dz) {
  rwbc::Pose out = p;
  out.position_m().x(p.position_m().x() + dx);
  out.position_m().y(p.position_m().y() + dy);
  out.position_m().z(p.position_m().z() + dz);
  return out;
}

inline double Norm(const rwbc::Vector3& v) {
  return std::sqrt(v.x() * v.x() + v.y() * v.y() + v.z() * v.z());
}

}  // namespace rwbc::test
