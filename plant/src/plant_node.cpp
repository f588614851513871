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

/// The published joint order of \p sim, after checking that plant.yaml's ground-truth links
/// exist (before any DDS entity is created).
JointMap CheckedJointMap(const plant_sim::Plant& sim, const PlantProcessConfig& config) {
  JointMap map = JointMap::FromPlant(sim);
  for (const std::string& link : config.ground_truth_links) {
    try {
      (void)sim.LinkPose(link);
    } catch (const plant_sim::PlantError&) {
      throw std::runtime_error("plant.yaml: ground_truth_links: unknown link '" + link + "'");
    }
  }
  return map;
}

/// The plant process loop: the DDS endpoints, the per-step buffers and the statistics, with
/// one method per stage of a cycle (publish, take the command, apply it and the due
/// disturbances, step, wait for the next tick).
class PlantLoop {
 public:
  PlantLoop(plant_sim::Plant& sim, const PlantProcessConfig& config, const NodeOptions& options,
            const std::atomic<bool>& stop);
  RunStats Run();

 private:
  void ReserveStats();
  void WaitForCommander();
  /// Publishes the debug topics due at step \p k, then the sensors. \return when the sensors
  /// were handed to DDS
  Clock::time_point Publish(std::uint64_t k, std::uint64_t stamp);
  /// Lock-step: waits for the answer to step \p k (bounded by the timeout). \return got it
  bool TakeLockstepCommand(std::uint64_t k, Clock::time_point t_published);
  /// Real-time: the newest command, if it is fresh enough for step \p k. \return apply it
  bool TakeRealtimeCommand(std::uint64_t k);
  /// Converts the command into the plant input, or brakes.
  void PrepareInput(bool apply);
  void ApplyDueDisturbances(std::uint64_t k);
  void StepPlant(Clock::time_point t_apply);
  void WaitForTick();

  plant_sim::Plant& sim_;
  const PlantProcessConfig& config_;
  const NodeOptions& options_;
  const std::atomic<bool>& stop_;
  const JointMap map_;
  const bool lockstep_;
  const double dt_;

  // Declaration order is destruction order in reverse: endpoints go before the participant,
  // the inboxes after the readers that fill them.
  CommandInbox commands_;
  DisturbanceSchedule disturbances_;
  dds::Participant participant_;
  dds::Writer<rwbc::SensorState> sensor_writer_;
  dds::Writer<rwbc::RobotDescription> description_writer_;
  dds::Writer<rwbc::ObstacleArray> obstacle_writer_;
  dds::Writer<rwbc::PlantGroundTruth> truth_writer_;
  dds::Writer<rwbc::ContactArray> contact_writer_;
  dds::Reader<rwbc::ActuatorCommand> command_reader_;
  dds::Reader<rwbc::Disturbance> disturbance_reader_;

  RunStats stats_;
  std::uint64_t round_trips_{0};
  rwbc::SensorState sensors_;
  rwbc::ActuatorCommand command_;
  rwbc::PlantGroundTruth truth_;
  rwbc::ContactArray contacts_;
  rwbc::ObstacleArray obstacles_;
  std::vector<DisturbanceSchedule::Entry> due_disturbances_;
  std::uint64_t disturbances_dropped_{0};
  plant_sim::ActuatorInput input_;
  std::uint64_t seq_sensors_{0};
  std::uint64_t seq_truth_{0};
  std::uint64_t seq_contacts_{0};
  std::uint64_t seq_obstacles_{0};
  std::uint64_t last_counted_command_{0};  // inbox sequence of the last command judged
  bool have_command_{false};
  bool stale_logged_{false};
  RateLimitedLog reject_log_;
  RateLimitedLog timeout_log_;
  Clock::duration period_;
  Clock::time_point next_tick_;
  std::uint64_t publish_count_{0};
  std::uint64_t apply_count_{0};
  std::uint64_t step_count_{0};
};

// Reliable in both clocks: a reliable writer serves best-effort and reliable readers alike (the
// service reads reliable, so a best-effort writer in real time never matched it); keep-last 1
// never makes the loop wait.
//
// Disturbances are transient-local (writers too): a volatile reader that matched the writer
// only after the writer had matched it and written treated the push as history, acknowledged
// and dropped it (rwbc-push acknowledged, plant never applied it: 1-2 runs in 5). Depth 1: a
// plant started while a pushing client lives gets at most that client's last push. Every
// sample is converted on arrival and waits in the schedule for its start time.
PlantLoop::PlantLoop(plant_sim::Plant& sim, const PlantProcessConfig& config,
                     const NodeOptions& options, const std::atomic<bool>& stop)
    : sim_(sim),
      config_(config),
      options_(options),
      stop_(stop),
      map_(CheckedJointMap(sim, config)),
      lockstep_(options.lockstep),
      dt_(sim.time_step()),
      participant_(options.domain_id, {"", "", "rwbc-plant"}),
      sensor_writer_(participant_,
                     dds::TopicName(options.robot_namespace, dds::topics::kPlantSensors),
                     dds::SensorQos(true)),
      description_writer_(participant_,
                          dds::TopicName(options.robot_namespace, dds::topics::kPlantDescription),
                          dds::LatchedQos()),
      obstacle_writer_(participant_,
                       dds::TopicName(options.robot_namespace, dds::topics::kPlantObstacles),
                       dds::ReliableQos(1)),
      truth_writer_(participant_,
                    dds::TopicName(options.robot_namespace, dds::topics::kPlantGroundTruth),
                    dds::BestEffortQos()),
      contact_writer_(participant_,
                      dds::TopicName(options.robot_namespace, dds::topics::kPlantContacts),
                      dds::BestEffortQos()),
      command_reader_(participant_,
                      dds::TopicName(options.robot_namespace, dds::topics::kPlantCommand),
                      dds::SensorQos(options.lockstep),
                      [this](const rwbc::ActuatorCommand& c) { commands_.OnSample(c); }),
      disturbance_reader_(
          participant_, dds::TopicName(options.robot_namespace, dds::topics::kPlantDisturbance),
          dds::LatchedQos(),
          std::function<void(const rwbc::Disturbance&)>([this](const rwbc::Disturbance& msg) {
            plant_sim::Disturbance d;
            const std::string reason = ToSimDisturbance(msg, d);
            if (!reason.empty()) {
              spdlog::warn("disturbance rejected: {}", reason);
            } else if (disturbances_.Add(d, msg.start_time_s()) && msg.start_time_s() > 0.0) {
              spdlog::info("disturbance on '{}' for {} s scheduled at sim time {:.3f} s", d.link,
                           d.duration_s, msg.start_time_s());
            }
          })),
      reject_log_(config.invalid_command_log_period_s),
      timeout_log_(config.invalid_command_log_period_s),
      period_(std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(dt_))) {
  description_writer_.Write(MakeDescription(config_, map_, options_));
  spdlog::info("{} mode, {} joints, {} wheel modules, domain {}, namespace '{}'",
               lockstep_ ? "lock-step" : "real-time", map_.size(), map_.leg_plant_index.size(),
               options_.domain_id, options_.robot_namespace);
  ReserveStats();
}

void PlantLoop::ReserveStats() {
  const std::size_t reserve =
      options_.max_steps > 0 ? std::min<std::size_t>(options_.max_steps, kMaxStatSamples) : 65536;
  stats_.step_cpu_s.reserve(reserve);
  stats_.publish_wall_s.reserve(reserve);
  stats_.apply_wall_s.reserve(reserve);
  stats_.step_wall_s.reserve(reserve);
  if (lockstep_) stats_.round_trip_s.reserve(reserve);
}

// Deterministic start: no step before a commander listens and answers (bounded by stop).
void PlantLoop::WaitForCommander() {
  spdlog::info("waiting for a commander on {}",
               dds::TopicName(options_.robot_namespace, dds::topics::kPlantCommand));
  while (!stop_.load() &&
         !(sensor_writer_.WaitForMatch(kStopPollPeriod) && command_reader_.WaitForMatch(0ms))) {
  }
}

RunStats PlantLoop::Run() {
  if (lockstep_) WaitForCommander();
  due_disturbances_.reserve(disturbances_.capacity());
  input_ = sim_.ZeroInput();
  const auto t_start = Clock::now();
  next_tick_ = t_start;
  for (;;) {
    const auto t_cycle = Clock::now();
    const std::uint64_t k = sim_.sensors().step;
    const std::uint64_t stamp = SimTimeNs(sim_.sensors().time_s);
    const Clock::time_point t_published = Publish(k, stamp);
    Record(stats_.publish_wall_s, publish_count_,
           std::chrono::duration<double>(Clock::now() - t_cycle).count());
    if (stop_.load() || (options_.max_steps > 0 && k >= options_.max_steps)) break;
    const bool apply = lockstep_ ? TakeLockstepCommand(k, t_published) : TakeRealtimeCommand(k);
    const auto t_apply = Clock::now();
    PrepareInput(apply);
    ApplyDueDisturbances(k);
    StepPlant(t_apply);
    if (!lockstep_) WaitForTick();
  }
  stats_.wall_time_s = std::chrono::duration<double>(Clock::now() - t_start).count();
  stats_.undecodable_samples = participant_.undecodable_samples();
  stats_.sim_time_s = sim_.sensors().time_s;
  return stats_;
}

// Debug topics first: the lock-step round trip starts when the sensors are written.
Clock::time_point PlantLoop::Publish(std::uint64_t k, std::uint64_t stamp) {
  if (k % static_cast<std::uint64_t>(config_.ground_truth_every_steps) == 0) {
    FillGroundTruth(sim_, config_.ground_truth_links, truth_);
    truth_.header().seq(seq_truth_++);
    truth_.header().stamp_ns(stamp);
    truth_writer_.Write(truth_);
  }
  if (k % static_cast<std::uint64_t>(config_.contacts_every_steps) == 0) {
    FillContacts(sim_, contacts_);
    contacts_.header().seq(seq_contacts_++);
    contacts_.header().stamp_ns(stamp);
    contact_writer_.Write(contacts_);
  }
  if (k % static_cast<std::uint64_t>(config_.obstacles_every_steps) == 0) {
    FillObstacles(sim_, config_.tof_range_m, obstacles_);
    obstacles_.header().seq(seq_obstacles_++);
    obstacles_.header().stamp_ns(stamp);
    obstacle_writer_.Write(obstacles_);
  }
  FillSensorState(sim_, map_, sensors_);
  sensors_.header().seq(seq_sensors_++);
  sensors_.header().stamp_ns(stamp);
  const auto t_published = Clock::now();
  sensor_writer_.Write(sensors_);
  return t_published;
}

bool PlantLoop::TakeLockstepCommand(std::uint64_t k, Clock::time_point t_published) {
  const auto deadline = t_published + std::chrono::milliseconds(options_.lockstep_timeout_ms);
  const auto spin_until = t_published + std::chrono::microseconds(config_.lockstep_spin_us);
  bool apply = false;
  for (;;) {
    if (commands_.TryTake(command_)) {
      if (command_.step() == k) {
        apply = true;
        Record(stats_.round_trip_s, round_trips_,
               std::chrono::duration<double>(Clock::now() - t_published).count());
        break;
      }
      if (command_.step() > k) {
        ++stats_.rejected_commands;
        reject_log_.Warn("command rejected: it answers step " + std::to_string(command_.step()) +
                         ", but the newest published step is " + std::to_string(k));
      }
      continue;  // an answer to an earlier step arriving late: skip it
    }
    const auto now = Clock::now();
    if (now >= deadline || stop_.load()) break;
    if (now < spin_until) {
      std::this_thread::yield();
      continue;
    }
    commands_.WaitForNew(std::min(deadline, now + kStopPollPeriod));
  }
  if (!apply && !stop_.load()) {
    ++stats_.lockstep_timeouts;
    timeout_log_.Warn("lock-step: no command for step " + std::to_string(k) + " within " +
                      std::to_string(options_.lockstep_timeout_ms) + " ms: braking");
  }
  return apply;
}

bool PlantLoop::TakeRealtimeCommand(std::uint64_t k) {
  have_command_ = commands_.TryTake(command_) || have_command_;
  if (!have_command_) return false;
  if (k > 0) {
    ++stats_.realtime_judged_steps;
    if (command_.step() + 1 == k || command_.step() == k) ++stats_.realtime_in_time_steps;
  }
  if (command_.step() > k) {
    if (commands_.taken_sequence() != last_counted_command_) {
      ++stats_.rejected_commands;
      reject_log_.Warn("command rejected: it answers step " + std::to_string(command_.step()) +
                       ", but the newest published step is " + std::to_string(k));
    }
    last_counted_command_ = commands_.taken_sequence();
    return false;
  }
  const double age_s = static_cast<double>(k - command_.step()) * dt_;
  const bool apply = age_s <= config_.command_max_age_s;
  if (!apply && !stale_logged_) {
    spdlog::warn(
        "real-time: newest command answers step {} ({:.3f} s old, limit {:.3f} s): "
        "braking",
        command_.step(), age_s, config_.command_max_age_s);
  } else if (apply && stale_logged_) {
    spdlog::info("real-time: commands fresh again at step {}", k);
  }
  stale_logged_ = !apply;
  return apply;
}

void PlantLoop::PrepareInput(bool apply) {
  if (apply) {
    const std::string reason = CommandToInput(command_, map_, input_);
    if (!reason.empty()) {
      apply = false;
      if (lockstep_ || commands_.taken_sequence() != last_counted_command_) {
        ++stats_.rejected_commands;
        reject_log_.Warn("command for step " + std::to_string(command_.step()) +
                         " rejected: " + reason + "; braking");
      }
    }
    last_counted_command_ = commands_.taken_sequence();
  }
  input_.brake = input_.brake || !apply;
}

void PlantLoop::ApplyDueDisturbances(std::uint64_t k) {
  disturbances_.TakeDue(sim_.sensors().time_s, 0.5 * dt_, due_disturbances_);
  if (const std::uint64_t dropped = disturbances_.dropped(); dropped > disturbances_dropped_) {
    spdlog::warn("{} disturbance(s) dropped ({} so far): at most {} wait at once",
                 dropped - disturbances_dropped_, dropped, disturbances_.capacity());
    disturbances_dropped_ = dropped;
  }
  for (const DisturbanceSchedule::Entry& e : due_disturbances_) {
    try {
      sim_.ApplyDisturbance(e.disturbance);
      spdlog::info("disturbance on '{}' for {} s from step {} (sim time {:.3f} s)",
                   e.disturbance.link, e.disturbance.duration_s, k, sim_.sensors().time_s);
    } catch (const plant_sim::PlantError& err) {
      spdlog::warn("disturbance rejected: {}", err.what());
    }
  }
}

void PlantLoop::StepPlant(Clock::time_point t_apply) {
  const auto t_step = Clock::now();
  Record(stats_.apply_wall_s, apply_count_,
         std::chrono::duration<double>(t_step - t_apply).count());
  const double cpu0 = ThreadCpuSeconds();
  const plant_sim::StepStatus status = sim_.Step(input_);
  Record(stats_.step_cpu_s, stats_.steps, ThreadCpuSeconds() - cpu0);
  Record(stats_.step_wall_s, step_count_,
         std::chrono::duration<double>(Clock::now() - t_step).count());
  if (!status.ok) reject_log_.Warn("plant rejected the input: " + status.reason);
  if (sim_.sensors().braking) ++stats_.braked_steps;
  input_.brake = false;
}

void PlantLoop::WaitForTick() {
  next_tick_ += period_;
  const auto now = Clock::now();
  if (now > next_tick_ + 20 * period_) {
    // Descheduled for a while: resume from now rather than stepping a burst to catch up.
    ++stats_.realtime_overruns;
    next_tick_ = now;
  } else {
    SleepUntil(next_tick_);
  }
}

}  // namespace

RunStats RunPlant(plant_sim::Plant& sim, const PlantProcessConfig& config,
                  const NodeOptions& options, const std::atomic<bool>& stop) {
  PlantLoop loop(sim, config, options, stop);
  return loop.Run();
}

}  // namespace rwbc::plant
