#include "plant_node.hpp"

#include <spdlog/spdlog.h>
#include <time.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

#include "bridge.hpp"
#include "disturbance_schedule.hpp"
#include "rwbc/dds/latest_value.hpp"
#include "rwbc/dds/participant.hpp"
#include "rwbc/dds/reader.hpp"
#include "rwbc/dds/topic_name.hpp"
#include "rwbc/dds/writer.hpp"

namespace rwbc::plant {
namespace {

using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

/// Topic suffix of the plant's own latched description (the service republishes its own on
/// rwbc/robot_description).
constexpr std::size_t kMaxStatSamples = std::size_t{1} << 20;
/// Longest a blocking wait lasts before the stop flag is looked at again.
constexpr auto kStopPollPeriod = 50ms;

/// Commands from the DDS thread to the plant thread. The DDS side copies into a latest-value
/// buffer and bumps a condition variable; the real-time loop only ever calls TryTake (lock-free),
/// the lock-step loop waits on the condition.
class CommandInbox {
 public:
  /// DDS thread: hand over, nothing else.
  void OnSample(const rwbc::ActuatorCommand& command) {
    latest_.Publish(command);
    { std::lock_guard<std::mutex> lock(mutex_); }
    arrived_.notify_one();
  }
  bool TryTake(rwbc::ActuatorCommand& out) { return latest_.TryTake(out); }
  /// Plant thread: blocks until a command newer than the last taken arrives or \p deadline.
  void WaitForNew(Clock::time_point deadline) {
    std::unique_lock<std::mutex> lock(mutex_);
    arrived_.wait_until(lock, deadline,
                        [&] { return latest_.published_count() > latest_.taken_sequence(); });
  }
  /// Number of the command last taken (1, 2, ...); consumer thread only.
  [[nodiscard]] std::uint64_t taken_sequence() const { return latest_.taken_sequence(); }

 private:
  dds::LatestValue<rwbc::ActuatorCommand> latest_;
  std::mutex mutex_;
  std::condition_variable arrived_;
};

/// A warning at most once per period; the rest are counted and mentioned in the next one.
class RateLimitedLog {
 public:
  explicit RateLimitedLog(double period_s) : period_(std::chrono::duration<double>(period_s)) {}
  void Warn(const std::string& message) {
    const auto now = Clock::now();
    if (logged_ && now - last_ < period_) {
      ++suppressed_;
      return;
    }
    if (suppressed_ > 0) {
      spdlog::warn("{} ({} more suppressed)", message, suppressed_);
    } else {
      spdlog::warn("{}", message);
    }
    logged_ = true;
    last_ = now;
    suppressed_ = 0;
  }

 private:
  std::chrono::duration<double> period_;
  Clock::time_point last_{};
  std::uint64_t suppressed_{0};
  bool logged_{false};
};

/// Keeps the newest kMaxStatSamples values.
void Record(std::vector<double>& samples, std::uint64_t& count, double value) {
  if (samples.size() < kMaxStatSamples) {
    samples.push_back(value);
  } else {
    samples[count % kMaxStatSamples] = value;
  }
  ++count;
}

double ThreadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

/// Sleeps until \p t on CLOCK_MONOTONIC (steady_clock's clock on Linux), an absolute deadline so
/// the period does not drift. Returns early on a signal.
void SleepUntil(Clock::time_point t) {
  const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(t.time_since_epoch());
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(ns.count() / 1'000'000'000);
  ts.tv_nsec = static_cast<long>(ns.count() % 1'000'000'000);
  clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
}

std::uint64_t SimTimeNs(double t_s) { return static_cast<std::uint64_t>(std::llround(t_s * 1e9)); }

rwbc::RobotDescription MakeDescription(const PlantProcessConfig& config, const JointMap& map,
                                       const NodeOptions& options) {
  rwbc::RobotDescription d;
  d.robot_name(config.robot_name);
  d.robot_namespace(options.robot_namespace);
  if (options.urdf_text.size() > static_cast<std::size_t>(rwbc::MAX_URDF_BYTES)) {
    throw std::runtime_error(
        "URDF has " + std::to_string(options.urdf_text.size()) +
        " bytes, more than MAX_URDF_BYTES = " + std::to_string(rwbc::MAX_URDF_BYTES));
  }
  d.urdf_utf8(std::vector<std::uint8_t>(options.urdf_text.begin(), options.urdf_text.end()));
  for (const std::string& n : map.names) d.joint_names().push_back(n);
  d.joint_modes(map.modes);
  for (const std::string& n : config.wheel_module_names) d.wheel_module_names().push_back(n);
  return d;
}

}  // namespace

RunStats RunPlant(plant_sim::Plant& sim, const PlantProcessConfig& config,
                  const NodeOptions& options, const std::atomic<bool>& stop) {
  const JointMap map = JointMap::FromPlant(sim);
  for (const std::string& link : config.ground_truth_links) {
    try {
      (void)sim.LinkPose(link);
    } catch (const plant_sim::PlantError&) {
      throw std::runtime_error("plant.yaml: ground_truth_links: unknown link '" + link + "'");
    }
  }
  const std::string& ns = options.robot_namespace;
  const bool lockstep = options.lockstep;

  // Declaration order is destruction order in reverse: endpoints go before the participant, the
  // inboxes after the readers that fill them.
  CommandInbox commands;
  DisturbanceSchedule disturbances;
  dds::Participant participant(options.domain_id, {"", "", "rwbc-plant"});
  // Reliable in both clocks: a reliable writer serves best-effort and reliable readers alike (the
  // service reads reliable, so a best-effort writer in real time never matched it); keep-last 1
  // never makes the loop wait.
  dds::Writer<rwbc::SensorState> sensor_writer(
      participant, dds::TopicName(ns, dds::topics::kPlantSensors), dds::SensorQos(true));
  dds::Writer<rwbc::RobotDescription> description_writer(
      participant, dds::TopicName(ns, dds::topics::kPlantDescription), dds::LatchedQos());
  dds::Writer<rwbc::ObstacleArray> obstacle_writer(
      participant, dds::TopicName(ns, dds::topics::kPlantObstacles), dds::ReliableQos(1));
  dds::Writer<rwbc::PlantGroundTruth> truth_writer(
      participant, dds::TopicName(ns, dds::topics::kPlantGroundTruth), dds::BestEffortQos());
  dds::Writer<rwbc::ContactArray> contact_writer(
      participant, dds::TopicName(ns, dds::topics::kPlantContacts), dds::BestEffortQos());
  dds::Reader<rwbc::ActuatorCommand> command_reader(
      participant, dds::TopicName(ns, dds::topics::kPlantCommand), dds::SensorQos(lockstep),
      [&commands](const rwbc::ActuatorCommand& c) { commands.OnSample(c); });
  // Transient-local (writers too): a volatile reader that matched the writer only after the
  // writer had matched it and written treated the push as history, acknowledged and dropped it
  // (rwbc-push acknowledged, plant never applied it: 1-2 runs in 5). Depth 1: a plant started
  // while a pushing client lives gets at most that client's last push. Every sample is converted
  // on arrival and waits in the schedule for its start time.
  dds::Reader<rwbc::Disturbance> disturbance_reader(
      participant, dds::TopicName(ns, dds::topics::kPlantDisturbance), dds::LatchedQos(),
      std::function<void(const rwbc::Disturbance&)>([&disturbances](const rwbc::Disturbance& msg) {
        plant_sim::Disturbance d;
        const std::string reason = ToSimDisturbance(msg, d);
        if (!reason.empty()) {
          spdlog::warn("disturbance rejected: {}", reason);
        } else if (disturbances.Add(d, msg.start_time_s()) && msg.start_time_s() > 0.0) {
          spdlog::info("disturbance on '{}' for {} s scheduled at sim time {:.3f} s", d.link,
                       d.duration_s, msg.start_time_s());
        }
      }));

  description_writer.Write(MakeDescription(config, map, options));
  spdlog::info("{} mode, {} joints, {} wheel modules, domain {}, namespace '{}'",
               lockstep ? "lock-step" : "real-time", map.size(), map.leg_plant_index.size(),
               options.domain_id, ns);

  RunStats stats;
  const std::size_t reserve =
      options.max_steps > 0 ? std::min<std::size_t>(options.max_steps, kMaxStatSamples) : 65536;
  stats.step_cpu_s.reserve(reserve);
  stats.publish_wall_s.reserve(reserve);
  stats.apply_wall_s.reserve(reserve);
  stats.step_wall_s.reserve(reserve);
  if (lockstep) stats.round_trip_s.reserve(reserve);
  std::uint64_t round_trips = 0;

  if (lockstep) {
    // Deterministic start: no step before a commander listens and answers (bounded by stop).
    spdlog::info("waiting for a commander on {}", dds::TopicName(ns, dds::topics::kPlantCommand));
    while (!stop.load() &&
           !(sensor_writer.WaitForMatch(kStopPollPeriod) && command_reader.WaitForMatch(0ms))) {
    }
  }

  rwbc::SensorState sensors;
  rwbc::ActuatorCommand command;
  rwbc::PlantGroundTruth truth;
  rwbc::ContactArray contacts;
  rwbc::ObstacleArray obstacles;
  std::vector<DisturbanceSchedule::Entry> due_disturbances;
  due_disturbances.reserve(disturbances.capacity());
  std::uint64_t disturbances_dropped = 0;
  plant_sim::ActuatorInput input = sim.ZeroInput();
  std::uint64_t seq_sensors = 0;
  std::uint64_t seq_truth = 0;
  std::uint64_t seq_contacts = 0;
  std::uint64_t seq_obstacles = 0;
  std::uint64_t last_counted_command = 0;  // inbox sequence of the last command judged
  bool have_command = false;
  bool stale_logged = false;
  RateLimitedLog reject_log(config.invalid_command_log_period_s);
  RateLimitedLog timeout_log(config.invalid_command_log_period_s);
  const double dt = sim.time_step();
  const auto period =
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(dt));
  const auto lockstep_timeout = std::chrono::milliseconds(options.lockstep_timeout_ms);
  const auto lockstep_spin = std::chrono::microseconds(config.lockstep_spin_us);

  const auto t_start = Clock::now();
  auto next_tick = t_start;
  std::uint64_t publish_count = 0;
  std::uint64_t apply_count = 0;
  std::uint64_t step_count = 0;
  for (;;) {
    const auto t_cycle = Clock::now();
    const std::uint64_t k = sim.sensors().step;
    const std::uint64_t stamp = SimTimeNs(sim.sensors().time_s);

    // Debug topics first: the lock-step round trip starts when the sensors are written.
    if (k % static_cast<std::uint64_t>(config.ground_truth_every_steps) == 0) {
      FillGroundTruth(sim, config.ground_truth_links, truth);
      truth.header().seq(seq_truth++);
      truth.header().stamp_ns(stamp);
      truth_writer.Write(truth);
    }
    if (k % static_cast<std::uint64_t>(config.contacts_every_steps) == 0) {
      FillContacts(sim, contacts);
      contacts.header().seq(seq_contacts++);
      contacts.header().stamp_ns(stamp);
      contact_writer.Write(contacts);
    }
    if (k % static_cast<std::uint64_t>(config.obstacles_every_steps) == 0) {
      FillObstacles(sim, config.tof_range_m, obstacles);
      obstacles.header().seq(seq_obstacles++);
      obstacles.header().stamp_ns(stamp);
      obstacle_writer.Write(obstacles);
    }
    FillSensorState(sim, map, sensors);
    sensors.header().seq(seq_sensors++);
    sensors.header().stamp_ns(stamp);
    const auto t_published = Clock::now();
    sensor_writer.Write(sensors);
    Record(stats.publish_wall_s, publish_count,
           std::chrono::duration<double>(Clock::now() - t_cycle).count());
    if (stop.load() || (options.max_steps > 0 && k >= options.max_steps)) break;

    // The command for this step.
    bool apply = false;
    if (lockstep) {
      const auto deadline = t_published + lockstep_timeout;
      const auto spin_until = t_published + lockstep_spin;
      for (;;) {
        if (commands.TryTake(command)) {
          if (command.step() == k) {
            apply = true;
            Record(stats.round_trip_s, round_trips,
                   std::chrono::duration<double>(Clock::now() - t_published).count());
            break;
          }
          if (command.step() > k) {
            ++stats.rejected_commands;
            reject_log.Warn("command rejected: it answers step " + std::to_string(command.step()) +
                            ", but the newest published step is " + std::to_string(k));
          }
          continue;  // an answer to an earlier step arriving late: skip it
        }
        const auto now = Clock::now();
        if (now >= deadline || stop.load()) break;
        if (now < spin_until) {
          std::this_thread::yield();
          continue;
        }
        commands.WaitForNew(std::min(deadline, now + kStopPollPeriod));
      }
      if (!apply && !stop.load()) {
        ++stats.lockstep_timeouts;
        timeout_log.Warn("lock-step: no command for step " + std::to_string(k) + " within " +
                         std::to_string(options.lockstep_timeout_ms) + " ms: braking");
      }
    } else {
      have_command = commands.TryTake(command) || have_command;
      if (have_command && k > 0) {
        ++stats.realtime_judged_steps;
        if (command.step() + 1 == k || command.step() == k) ++stats.realtime_in_time_steps;
      }
      if (have_command) {
        const bool is_new = commands.taken_sequence() != last_counted_command;
        if (command.step() > k) {
          if (is_new) {
            ++stats.rejected_commands;
            reject_log.Warn("command rejected: it answers step " + std::to_string(command.step()) +
                            ", but the newest published step is " + std::to_string(k));
          }
          last_counted_command = commands.taken_sequence();
        } else {
          const double age_s = static_cast<double>(k - command.step()) * dt;
          apply = age_s <= config.command_max_age_s;
          if (!apply && !stale_logged) {
            spdlog::warn(
                "real-time: newest command answers step {} ({:.3f} s old, limit {:.3f} s): "
                "braking",
                command.step(), age_s, config.command_max_age_s);
          } else if (apply && stale_logged) {
            spdlog::info("real-time: commands fresh again at step {}", k);
          }
          stale_logged = !apply;
        }
      }
    }
    const auto t_apply = Clock::now();
    if (apply) {
      const std::string reason = CommandToInput(command, map, input);
      if (!reason.empty()) {
        apply = false;
        if (lockstep || commands.taken_sequence() != last_counted_command) {
          ++stats.rejected_commands;
          reject_log.Warn("command for step " + std::to_string(command.step()) +
                          " rejected: " + reason + "; braking");
        }
      }
      last_counted_command = commands.taken_sequence();
    }
    input.brake = input.brake || !apply;

    disturbances.TakeDue(sim.sensors().time_s, 0.5 * dt, due_disturbances);
    if (const std::uint64_t dropped = disturbances.dropped(); dropped > disturbances_dropped) {
      spdlog::warn("{} disturbance(s) dropped ({} so far): at most {} wait at once",
                   dropped - disturbances_dropped, dropped, disturbances.capacity());
      disturbances_dropped = dropped;
    }
    for (const DisturbanceSchedule::Entry& e : due_disturbances) {
      try {
        sim.ApplyDisturbance(e.disturbance);
        spdlog::info("disturbance on '{}' for {} s from step {} (sim time {:.3f} s)",
                     e.disturbance.link, e.disturbance.duration_s, k, sim.sensors().time_s);
      } catch (const plant_sim::PlantError& err) {
        spdlog::warn("disturbance rejected: {}", err.what());
      }
    }

    const auto t_step = Clock::now();
    Record(stats.apply_wall_s, apply_count,
           std::chrono::duration<double>(t_step - t_apply).count());
    const double cpu0 = ThreadCpuSeconds();
    const plant_sim::StepStatus status = sim.Step(input);
    Record(stats.step_cpu_s, stats.steps, ThreadCpuSeconds() - cpu0);
    Record(stats.step_wall_s, step_count,
           std::chrono::duration<double>(Clock::now() - t_step).count());
    if (!status.ok) reject_log.Warn("plant rejected the input: " + status.reason);
    if (sim.sensors().braking) ++stats.braked_steps;
    input.brake = false;

    if (!lockstep) {
      next_tick += period;
      const auto now = Clock::now();
      if (now > next_tick + 20 * period) {
        // Descheduled for a while: resume from now rather than stepping a burst to catch up.
        ++stats.realtime_overruns;
        next_tick = now;
      } else {
        SleepUntil(next_tick);
      }
    }
  }
  stats.wall_time_s = std::chrono::duration<double>(Clock::now() - t_start).count();
  stats.undecodable_samples = participant.undecodable_samples();
  stats.sim_time_s = sim.sensors().time_s;
  return stats;
}

}  // namespace rwbc::plant
