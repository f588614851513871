// bench_e2e: the whole loop with the real processes (issue 6): rwbc-plant publishes sensors k,
// rwbc-service computes, rwbc-plant receives the command answering k.
//
//  1. Lock-step (--steps N): rwbc-plant --lockstep and rwbc-service as children, the service
//     ACTIVE. The loop is the plant's own figure (its --stats-file: sensors k written until
//     command k is in the plant thread's hand, every step; the few braking answers before
//     ACTIVATE are counted and printed), beside a bare Fast DDS echo (bare_echo.hpp: this process
//     <-> a child) of samples of the same types and sizes, measured the same way, before and after
//     (back to back) and once more with the loop's work around the same DDS path (the pinger busy
//     between pings for the plant's median apply + step + publish, the echo busy for the
//     service's median compute before it answers), and with the plant's work alone (the echo
//     answering at once: the part of the ratio no change in the service can remove); ratios to
//     each, target <= 1.2. The headline run has no third reader, so each writer has one reader,
//     as in the echo; a second run with the tap follows (a tap makes each writer send every
//     sample twice). Where the time goes comes from that tap in this process (best-effort
//     readers of rwbc/plant/sensors and rwbc/plant/command, so no writer waits for it): the
//     writers' DDS source timestamps (CLOCK_REALTIME, one host) give sensors written -> command
//     written per ACTIVE step; rwbc/diagnostics names the CPU time of every 100th step (paired
//     per step) and rwbc/status the median and p99 of the last 1024.
//  2. Real time (--realtime S): rwbc-plant at 1 kHz wall clock + rwbc-service, S seconds after
//     ACTIVE, twice: first without the tap, judged by the plant's own count (its --stats-file:
//     steps whose newest command, taken right after sensors k were written, answers k - 1), then
//     with it. Per plant step k: in time if command k was there before the plant wrote sensors k+1
//     (right after that write it takes the newest command), bounded below by the tap's arrival
//     (a third process) and above by the service's write; missed if no command answers k (the
//     service answers the newest sample only). Plant braking steps (SensorState.braking), compute
//     time, the plant's overruns.
// Median, p99 (p99.9 for information). DDS on loopback (config/dds/loopback.xml) on one domain
// (--domain, default 8, used by no test); a guard participant reports foreign participants on it.
// Children get SIGTERM then SIGKILL on every exit path (and PR_SET_PDEATHSIG if this process
// dies); shared memory of killed children is cleaned with `fastdds shm clean`.
// --check makes behaviour (never timing) a pass/fail exit code, for the ctest smoke run.
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "bare_echo.hpp"
#include "rwbc/dds/participant.hpp"
#include "rwbc/dds/qos.hpp"
#include "rwbc/dds/reader.hpp"
#include "rwbc/dds/topic_name.hpp"
#include "rwbc/dds/writer.hpp"
#include "test_domain_block.hpp"

namespace {

using namespace rwbc::bench;
namespace fdds = eprosima::fastdds::dds;
namespace topics = rwbc::dds::topics;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

constexpr const char* kEchoTopics = "bench_e2e";

void Row(const char* name, const Figures& f) {
  std::printf("  %-50s %9.1f us %9.1f us %9.1f us  (n = %zu)\n", name, 1e6 * f.median, 1e6 * f.p99,
              1e6 * f.p999, f.n);
}

void Header() { std::printf("  %-50s %12s %12s %12s\n", "", "median", "p99", "p99.9"); }

double Ratio(double a, double b) { return b > 0.0 ? a / b : 0.0; }

/// Polls \p done every 5 ms until it holds, \p timeout passes or a stop signal came.
bool WaitUntil(const std::function<bool()>& done, std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  while (!done()) {
    if (StopFlag().load() || Clock::now() > deadline) return false;
    std::this_thread::sleep_for(5ms);
  }
  return true;
}

// --------------------------------------------------------------------------- plant statistics

std::map<std::string, double> ReadStats(const std::string& path) {
  std::map<std::string, double> stats;
  std::ifstream in(path);
  std::string key;
  double value = 0.0;
  while (in >> key >> value) stats[key] = value;
  return stats;
}

double Stat(const std::map<std::string, double>& s, const std::string& key) {
  const auto it = s.find(key);
  return it == s.end() ? -1.0 : it->second;
}

Figures StepCpu(const std::map<std::string, double>& s) {
  return {static_cast<std::size_t>(std::max(0.0, Stat(s, "steps"))), Stat(s, "step_cpu_median_s"),
          Stat(s, "step_cpu_p99_s"), Stat(s, "step_cpu_p999_s")};
}

// --------------------------------------------------------------------------- guard participant

/// A participant that only listens to discovery: names every other participant on the domain,
/// so a foreign one (another run on the same domain id) is reported instead of skewing figures.
class DomainGuard : public fdds::DomainParticipantListener {
 public:
  explicit DomainGuard(std::uint32_t domain) {
    auto* factory = fdds::DomainParticipantFactory::get_instance();
    factory->load_XML_profiles_file(Profile());
    fdds::DomainParticipantQos qos;
    factory->get_participant_qos_from_profile(ProfileName(), qos);
    qos.name("bench_e2e_guard");
    participant_ = factory->create_participant(domain, qos, this);
    if (participant_ == nullptr) throw std::runtime_error("guard participant");
  }
  ~DomainGuard() override {
    fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
  }
  DomainGuard(const DomainGuard&) = delete;
  DomainGuard& operator=(const DomainGuard&) = delete;
  DomainGuard(DomainGuard&&) = delete;
  DomainGuard& operator=(DomainGuard&&) = delete;

  void on_participant_discovery(
      fdds::DomainParticipant* /*participant*/,
      eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override {
    if (info.status != eprosima::fastrtps::rtps::ParticipantDiscoveryInfo::DISCOVERED_PARTICIPANT) {
      return;
    }
    const std::string name = info.info.m_participantName.to_string();
    std::lock_guard<std::mutex> lock(mutex_);
    if (name.rfind("rwbc-", 0) == 0 || name.rfind("bench_e2e", 0) == 0) {
      if (!expected_) foreign_.insert(name + " (before this run started it)");
    } else {
      foreign_.insert(name.empty() ? "<unnamed>" : name);
    }
  }

  /// From now on, rwbc-* and bench_e2e* participants are ours.
  void ExpectOurs() {
    std::lock_guard<std::mutex> lock(mutex_);
    expected_ = true;
  }
  std::set<std::string> foreign() {
    std::lock_guard<std::mutex> lock(mutex_);
    return foreign_;
  }

 private:
  fdds::DomainParticipant* participant_{nullptr};
  std::mutex mutex_;
  std::set<std::string> foreign_;
  bool expected_{false};
};

// --------------------------------------------------------------------------- the tap

/// What the tap saw of one plant step. Times are CLOCK_REALTIME ns, 0 = not seen.
struct StepRecord {
  std::int64_t sensor_written_ns{0};   ///< source timestamp of SensorState k (the plant's write)
  std::int64_t command_written_ns{0};  ///< source timestamp of the first command answering k
  std::int64_t command_seen_ns{0};     ///< its arrival in this process
  std::uint16_t commands{0};           ///< commands answering k that arrived
  bool sensor_braking{false};
  bool command_brake{false};
};

/// A raw best-effort reader of one rwbc topic that hands each valid sample to \p on together with
/// its source timestamp and its arrival time (CLOCK_REALTIME ns).
template <class T, class PubSubT>
class Tap : public fdds::DataReaderListener {
 public:
  using OnSample = std::function<void(const T&, std::int64_t written_ns, std::int64_t seen_ns)>;
  Tap(rwbc::dds::Participant& p, const std::string& topic, OnSample on)
      : participant_(p), on_(std::move(on)) {
    fdds::Topic& t = p.GetTopic(topic, std::make_unique<PubSubT>());
    fdds::DataReaderQos qos = fdds::DATAREADER_QOS_DEFAULT;
    // Best-effort matches the plant's writer in both modes and never makes a writer wait.
    qos.reliability().kind = fdds::BEST_EFFORT_RELIABILITY_QOS;
    qos.durability().kind = fdds::VOLATILE_DURABILITY_QOS;
    qos.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
    qos.history().depth = 64;
    qos.resource_limits().max_instances = 1;
    qos.resource_limits().max_samples_per_instance = 64;
    qos.resource_limits().max_samples = 64;
    qos.resource_limits().allocated_samples = 64;
    if (p.data_sharing() == rwbc::dds::DataSharing::kOff) qos.data_sharing().off();
    reader_ = p.subscriber().create_datareader(&t, qos, this);
    if (reader_ == nullptr) throw std::runtime_error("tap reader on " + topic);
  }
  ~Tap() override { participant_.subscriber().delete_datareader(reader_); }
  Tap(const Tap&) = delete;
  Tap& operator=(const Tap&) = delete;
  Tap(Tap&&) = delete;
  Tap& operator=(Tap&&) = delete;

  void on_data_available(fdds::DataReader* reader) override {
    fdds::SampleInfo info;
    while (reader->take_next_sample(&sample_, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      on_(sample_, info.source_timestamp.to_ns(), RealtimeNs());
    }
  }
  void on_subscription_matched(fdds::DataReader* /*reader*/,
                               const fdds::SubscriptionMatchedStatus& status) override {
    matched_.store(status.current_count);
  }
  [[nodiscard]] int matched() const { return matched_.load(); }

 private:
  rwbc::dds::Participant& participant_;
  OnSample on_;
  T sample_;
  fdds::DataReader* reader_{nullptr};
  std::atomic<int> matched_{0};
};

/// Both taps and the per-step records they fill (sensors and commands on their own DDS threads,
/// each under the mutex; read after the taps are gone or under the mutex).
class LoopTap {
 public:
  LoopTap(rwbc::dds::Participant& p, std::size_t capacity)
      : steps_(capacity),
        sensors_(p, rwbc::dds::TopicName("", topics::kPlantSensors),
                 [this](const rwbc::SensorState& s, std::int64_t written, std::int64_t /*seen*/) {
                   std::lock_guard<std::mutex> lock(mutex_);
                   ++sensor_samples_;
                   last_sensor_step_ = s.step();
                   if (!have_sensor_sample_) {
                     sensor_sample_ = s;
                     have_sensor_sample_ = true;
                   }
                   if (s.step() >= steps_.size()) return;
                   StepRecord& r = steps_[s.step()];
                   r.sensor_written_ns = written;
                   r.sensor_braking = s.braking();
                 }),
        commands_(p, rwbc::dds::TopicName("", topics::kPlantCommand),
                  [this](const rwbc::ActuatorCommand& c, std::int64_t written, std::int64_t seen) {
                    std::lock_guard<std::mutex> lock(mutex_);
                    ++command_samples_;
                    if (!c.brake()) ++torque_commands_;
                    if (!c.brake() && !have_command_sample_) {
                      command_sample_ = c;
                      have_command_sample_ = true;
                    }
                    if (c.step() >= steps_.size()) return;
                    StepRecord& r = steps_[c.step()];
                    if (r.commands++ == 0) {
                      r.command_written_ns = written;
                      r.command_seen_ns = seen;
                      r.command_brake = c.brake();
                    }
                  }) {}

  [[nodiscard]] bool Matched() const { return sensors_.matched() > 0 && commands_.matched() > 0; }
  std::uint64_t sensor_samples() {
    std::lock_guard<std::mutex> lock(mutex_);
    return sensor_samples_;
  }
  std::uint64_t torque_commands() {
    std::lock_guard<std::mutex> lock(mutex_);
    return torque_commands_;
  }
  std::uint64_t last_sensor_step() {
    std::lock_guard<std::mutex> lock(mutex_);
    return last_sensor_step_;
  }
  /// A copy of the records (consistent: taken under the lock).
  std::vector<StepRecord> Records() {
    std::lock_guard<std::mutex> lock(mutex_);
    return steps_;
  }
  /// The first sensor sample and the first non-braking command seen (for the echo's sizes).
  bool Samples(rwbc::SensorState& s, rwbc::ActuatorCommand& c) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!have_sensor_sample_ || !have_command_sample_) return false;
    s = sensor_sample_;
    c = command_sample_;
    return true;
  }

 private:
  std::mutex mutex_;
  std::vector<StepRecord> steps_;
  std::uint64_t sensor_samples_{0};
  std::uint64_t command_samples_{0};
  std::uint64_t torque_commands_{0};
  std::uint64_t last_sensor_step_{0};
  rwbc::SensorState sensor_sample_;
  rwbc::ActuatorCommand command_sample_;
  bool have_sensor_sample_{false};
  bool have_command_sample_{false};
  // Last: the taps stop calling into the members above before those are destroyed.
  Tap<rwbc::SensorState, rwbc::SensorStatePubSubType> sensors_;
  Tap<rwbc::ActuatorCommand, rwbc::ActuatorCommandPubSubType> commands_;
};

// --------------------------------------------------------------------------- service client

/// The service as a client sees it: status and diagnostics in, lifecycle commands out.
class ServiceClient {
 public:
  struct Diag {
    std::uint64_t step{0};
    double compute_s{0.0};
    std::int64_t seen_ns{0};
  };
  struct Status {
    rwbc::ServiceStatus status;
    std::int64_t seen_ns{0};
  };

  explicit ServiceClient(rwbc::dds::Participant& p)
      : command_(p, rwbc::dds::TopicName("", topics::kCommand), rwbc::dds::ReliableQos(16)),
        status_reader_(p, rwbc::dds::TopicName("", topics::kStatus), rwbc::dds::LatchedQos(),
                       [this](const rwbc::ServiceStatus& s) {
                         std::lock_guard<std::mutex> lock(mutex_);
                         statuses_.push_back({s, RealtimeNs()});
                       }),
        diagnostics_reader_(p, rwbc::dds::TopicName("", topics::kDiagnostics),
                            rwbc::dds::BestEffortQos(), [this](const rwbc::Diagnostics& d) {
                              std::lock_guard<std::mutex> lock(mutex_);
                              diag_log_.push_back({d.step(), d.compute_time_s(), RealtimeNs()});
                            }) {}

  std::optional<rwbc::ServiceStatus> Latest() {
    std::lock_guard<std::mutex> lock(mutex_);
    if (statuses_.empty()) return std::nullopt;
    return statuses_.back().status;
  }
  /// Waits until the newest status satisfies \p pred; false on timeout or once \p alive fails.
  bool WaitFor(const std::function<bool(const rwbc::ServiceStatus&)>& pred,
               std::chrono::milliseconds timeout) {
    bool dead = false;
    const bool ok = WaitUntil(
        [&] {
          const auto s = Latest();
          dead = alive && !alive();
          return dead || (s && pred(*s));
        },
        timeout);
    return ok && !dead;
  }
  /// Checked while waiting: the processes behind the service still run.
  std::function<bool()> alive;
  bool WaitForMode(rwbc::ServiceMode mode, std::chrono::milliseconds timeout) {
    return WaitFor([mode](const rwbc::ServiceStatus& s) { return s.mode() == mode; }, timeout);
  }
  bool Send(rwbc::CommandKind kind) {
    if (!command_.WaitForMatch(10s)) return false;
    rwbc::ServiceCommand c;
    c.request_id(++request_id_);
    c.command(kind);
    return command_.Write(c);
  }
  std::vector<Diag> Diagnostics() {
    std::lock_guard<std::mutex> lock(mutex_);
    return diag_log_;
  }
  std::vector<Status> Statuses() {
    std::lock_guard<std::mutex> lock(mutex_);
    return statuses_;
  }

 private:
  std::mutex mutex_;
  std::vector<Status> statuses_;
  std::vector<Diag> diag_log_;
  std::uint64_t request_id_{0};
  rwbc::dds::Writer<rwbc::ServiceCommand> command_;
  rwbc::dds::Reader<rwbc::ServiceStatus> status_reader_;
  rwbc::dds::Reader<rwbc::Diagnostics> diagnostics_reader_;
};

/// The last status with \p mode received at or before \p until_ns (0: any time).
std::optional<rwbc::ServiceStatus> LastStatusIn(const std::vector<ServiceClient::Status>& all,
                                                rwbc::ServiceMode mode, std::int64_t until_ns) {
  std::optional<rwbc::ServiceStatus> found;
  for (const auto& s : all) {
    if (until_ns != 0 && s.seen_ns > until_ns) break;
    if (s.status.mode() == mode) found = s.status;
  }
  return found;
}

std::size_t CountFaults(const std::vector<ServiceClient::Status>& all, std::int64_t from_ns,
                        std::int64_t until_ns) {
  std::size_t faults = 0;
  rwbc::ServiceMode previous = rwbc::SERVICE_MODE_INACTIVE;
  for (const auto& s : all) {
    if (s.seen_ns >= from_ns && s.seen_ns <= until_ns &&
        s.status.mode() == rwbc::SERVICE_MODE_FAULT && previous != rwbc::SERVICE_MODE_FAULT) {
      ++faults;
    }
    previous = s.status.mode();
  }
  return faults;
}

// --------------------------------------------------------------------------- the runs

struct Options {
  std::uint64_t steps{20000};
  double realtime_s{60.0};
  int echo_samples{10000};
  std::uint32_t domain{8};
  bool auto_domain{false};
  double watchdog_ms{500.0};
  bool check{false};
  bool keep_logs{false};
};

/// One set of processes on the domain: the service, then the plant once the service is up.
struct Rig {
  std::string dir;
  std::unique_ptr<Child> service;
  std::unique_ptr<Child> plant;
};

struct LoopRun {
  bool ok{false};
  // Fast DDS files in /dev/shm (fastrtps_*, fast_datasharing_*) the service and the plant mapped
  // once ACTIVE, read from /proc/<pid>/maps; -1 if that could not be read.
  int service_shm_maps{-1};
  int plant_shm_maps{-1};
  std::string failure;
  std::vector<StepRecord> steps;
  std::vector<ServiceClient::Diag> diagnostics;
  std::vector<ServiceClient::Status> statuses;
  std::map<std::string, double> plant_stats;
  std::string plant_log;
  int plant_exit{-1};
  int service_exit{-1};
  std::int64_t active_ns{0};        ///< ACTIVE confirmed
  std::int64_t window_begin_ns{0};  ///< real time: measured window
  std::int64_t window_end_ns{0};
  std::int64_t end_ns{0};  ///< lock-step: the plant finished; real time: the window ended
  std::size_t reactivations{0};
  rwbc::SensorState sensor_sample;
  rwbc::ActuatorCommand command_sample;
  bool have_samples{false};
};

/// \return how many mappings of Fast DDS files in /dev/shm process \p pid has, -1 if its memory map
/// cannot be read.
int FastDdsShmMappings(pid_t pid) {
  std::ifstream maps("/proc/" + std::to_string(pid) + "/maps");
  if (!maps.good()) return -1;
  int n = 0;
  for (std::string line; std::getline(maps, line);) {
    if (line.find("/dev/shm/fastrtps_") != std::string::npos ||
        line.find("/dev/shm/fast_datasharing_") != std::string::npos) {
      ++n;
    }
  }
  return n;
}

/// Starts the service and the plant (lock-step with \p plant_steps, or real time), activates the
/// service, and records the loop: until the plant stops (lock-step) or for \p realtime_s seconds.
/// With \p tapped false there is no tap: the plant's and the service's writers then have one
/// reader each, as the bare echo's writers do (run.steps stays empty, no samples).
LoopRun RunLoop(const Options& o, const std::string& dir, bool lockstep, std::uint64_t plant_steps,
                double realtime_s, bool tapped = true) {
  LoopRun run;
  const std::string tag =
      std::string(lockstep ? "lockstep" : "realtime") + (tapped ? "" : "_untapped");
  const std::string stats_file = dir + "/" + tag + "_plant_stats.txt";
  auto fail = [&](const std::string& why) {
    run.failure = why + " (logs in " + dir + ")";
    return run;
  };
  Child service(
      RWBC_SERVICE_EXE,
      {"--domain", std::to_string(o.domain), "--watchdog-ms", std::to_string(o.watchdog_ms)},
      dir + "/" + tag + "_service.log");
  std::unique_ptr<Child> plant;
  {
    rwbc::dds::Participant participant(o.domain, {Profile(), ProfileName(), "bench_e2e"});
    ServiceClient client(participant);
    client.alive = [&] { return service.running() && (!plant || plant->running()); };
    if (!client.WaitFor([](const rwbc::ServiceStatus&) { return true; }, 120s)) {
      return fail("no rwbc/status from the service");
    }
    std::vector<std::string> args{"--domain",     std::to_string(o.domain),
                                  "--stats-file", stats_file,
                                  "--steps",      std::to_string(plant_steps)};
    // Lock-step: a generous timeout, so a timeout means an unanswered step, not a host stall.
    if (lockstep) args.insert(args.end(), {"--lockstep", "--lockstep-timeout-ms", "1000"});
    run.plant_log = dir + "/" + tag + "_plant.log";
    plant = std::make_unique<Child>(RWBC_PLANT_EXE, args, run.plant_log);
    if (!client.WaitFor([](const rwbc::ServiceStatus& s) { return s.plant_link_ok(); }, 120s)) {
      return fail("the service never saw the plant's sensors");
    }
    // The tap joins once the plant is stepping (so it cannot be the reader that lets a lock-step
    // plant start before the service's reader has matched).
    std::optional<LoopTap> tap;
    if (tapped) {
      tap.emplace(participant, static_cast<std::size_t>(plant_steps) + 1);
      if (!WaitUntil([&] { return tap->Matched() && tap->sensor_samples() > 10; }, 60s) ||
          !client.alive()) {
        return fail("the tap did not match the plant and the service");
      }
    }
    if (!client.Send(rwbc::COMMAND_KIND_ACTIVATE) ||
        !client.WaitForMode(rwbc::SERVICE_MODE_ACTIVE, 60s)) {
      return fail("the service did not become ACTIVE");
    }
    run.active_ns = RealtimeNs();
    run.service_shm_maps = FastDdsShmMappings(service.pid());
    run.plant_shm_maps = FastDdsShmMappings(plant->pid());
    client.alive = [&] { return service.running(); };

    if (lockstep) {
      // Bounded: a healthy run takes ~1-3 ms per step here.
      const auto timeout = 120s + std::chrono::milliseconds(20 * plant_steps);
      if (!plant->Wait(std::chrono::duration_cast<std::chrono::milliseconds>(timeout))) {
        return fail("the lock-step plant did not finish");
      }
      run.end_ns = RealtimeNs();
    } else {
      // Settle for 0.5 s after ACTIVE, then measure; re-activate after a watchdog FAULT.
      WaitUntil([] { return false; }, 500ms);
      if (StopFlag().load()) return fail("stopped by a signal");
      run.window_begin_ns = RealtimeNs();
      const auto end = Clock::now() + std::chrono::duration<double>(realtime_s);
      while (Clock::now() < end && !StopFlag().load()) {
        if (!plant->running()) return fail("the real-time plant stopped early");
        const auto s = client.Latest();
        if (s && s->mode() != rwbc::SERVICE_MODE_ACTIVE && s->plant_link_ok()) {
          if (s->mode() == rwbc::SERVICE_MODE_FAULT) client.Send(rwbc::COMMAND_KIND_CLEAR_FAULT);
          client.Send(rwbc::COMMAND_KIND_ACTIVATE);
          ++run.reactivations;
          client.WaitForMode(rwbc::SERVICE_MODE_ACTIVE, 5s);
        }
        std::this_thread::sleep_for(50ms);
      }
      run.window_end_ns = RealtimeNs();
      run.end_ns = run.window_end_ns;
      run.plant_exit = plant->Stop(20s);
    }
    if (StopFlag().load()) return fail("stopped by a signal");
    std::this_thread::sleep_for(200ms);  // late samples reach the tap
    if (tap) {
      run.have_samples = tap->Samples(run.sensor_sample, run.command_sample);
      run.steps = tap->Records();
    }
    run.diagnostics = client.Diagnostics();
    run.statuses = client.Statuses();
  }
  if (lockstep) run.plant_exit = plant->Wait(0ms).value_or(-1);
  run.service_exit = service.Stop(20s);
  run.plant_stats = ReadStats(stats_file);
  run.ok = true;
  return run;
}

/// Compute times (s) of the diagnostics samples whose step satisfies \p in.
std::vector<double> ComputeTimes(const LoopRun& run, const std::function<bool(std::uint64_t)>& in) {
  std::vector<double> v;
  for (const auto& d : run.diagnostics) {
    if (in(d.step)) v.push_back(d.compute_s);
  }
  return v;
}

void PrintStatusWindow(const char* what, const std::optional<rwbc::ServiceStatus>& s) {
  if (!s) {
    std::printf("  %-50s (no status)\n", what);
    return;
  }
  const rwbc::LoopStatistics& l = s->loop();
  std::printf("  %-50s %9.1f us %9.1f us   max %.1f us  (last 1024 of %llu steps, %llu missed)\n",
              what, 1e6 * l.compute_time_median_s(), 1e6 * l.compute_time_p99_s(),
              1e6 * l.compute_time_max_s(), static_cast<unsigned long long>(l.steps()),
              static_cast<unsigned long long>(l.sensor_samples_missed()));
}

struct Checks {
  std::vector<std::string> failed;
  void Expect(bool ok, const std::string& what) {
    std::printf("  [%s] %s\n", ok ? "ok" : "FAILED", what.c_str());
    if (!ok) failed.push_back(what);
  }
};

// Mode 1 report. \return whether the run was complete.
/// Steps named in the plant log's lock-step timeout warnings ("no command for step k").
std::vector<std::uint64_t> TimedOutSteps(const std::string& log) {
  std::vector<std::uint64_t> steps;
  std::ifstream in(log);
  const std::string key = "no command for step ";
  for (std::string line; std::getline(in, line);) {
    const auto at = line.find(key);
    if (at != std::string::npos) steps.push_back(std::stoull(line.substr(at + key.size())));
  }
  return steps;
}

/// Compute times of the ACTIVE steps that the tap saw answered with torques, paired with the
/// service side (sensor write -> command write) of the same step.
std::vector<std::pair<double, double>> ActiveComputeAndServiceSide(const LoopRun& run) {
  std::vector<std::pair<double, double>> pairs;
  for (const auto& d : run.diagnostics) {
    if (d.step >= run.steps.size()) continue;
    const StepRecord& r = run.steps[d.step];
    if (r.commands == 0 || r.sensor_written_ns == 0 || r.command_brake) continue;
    pairs.emplace_back(d.compute_s,
                       1e-9 * static_cast<double>(r.command_written_ns - r.sensor_written_ns));
  }
  return pairs;
}

/// The loop's work for the loaded echo: see main().
EchoLoad LoopLoad(const LoopRun& run) {
  EchoLoad load;
  const auto& s = run.plant_stats;
  load.ping_gap_s = std::max(0.0, Stat(s, "apply_median_s")) +
                    std::max(0.0, Stat(s, "step_wall_median_s")) +
                    std::max(0.0, Stat(s, "publish_median_s"));
  std::vector<double> compute;
  for (const auto& [c, side] : ActiveComputeAndServiceSide(run)) compute.push_back(c);
  load.echo_work_s = Percentiles(compute).median;
  return load;
}

/// The loop's figures from the plant's stats file (every step of the run).
Figures PlantLoop(const LoopRun& run) {
  const auto& s = run.plant_stats;
  return {static_cast<std::size_t>(std::max(0.0, Stat(s, "round_trip_samples"))),
          Stat(s, "round_trip_median_s"), Stat(s, "round_trip_p99_s"),
          Stat(s, "round_trip_p999_s")};
}

/// What must hold for any lock-step run, from the plant's and the service's own reports.
void CheckLockstepRun(const LoopRun& run, std::uint64_t steps, const std::string& what,
                      Checks& checks) {
  const auto& s = run.plant_stats;
  // Step 0 may time out: the plant starts once its endpoints matched the service's, and the
  // service's reader can match a moment later (plant_node.hpp, "Lock-step start").
  const std::vector<std::uint64_t> timed_out = TimedOutSteps(run.plant_log);
  const bool only_step0 =
      std::all_of(timed_out.begin(), timed_out.end(), [](std::uint64_t k) { return k == 0; });
  const double timeouts = Stat(s, "lockstep_timeouts");
  checks.Expect(run.plant_exit == 0 && Stat(s, "steps") == static_cast<double>(steps),
                what + ": the plant ran all " + std::to_string(steps) + " steps and exited 0");
  checks.Expect(timeouts >= 0.0 && timeouts <= 1.0 && only_step0 &&
                    static_cast<double>(timed_out.size()) == timeouts &&
                    Stat(s, "rejected_commands") == 0.0,
                what + ": every step after step 0 answered (no timeout, no rejected command)");
  checks.Expect(Stat(s, "round_trip_samples") == static_cast<double>(steps) - timeouts,
                what + ": the plant timed every answered step");
  const auto last = LastStatusIn(run.statuses, rwbc::SERVICE_MODE_ACTIVE, 0);
  checks.Expect(last && last->loop().steps() > 0 && last->loop().sensor_samples_missed() == 0,
                what + ": the service computed steps and missed no sensor sample");
  checks.Expect(CountFaults(run.statuses, run.active_ns, run.end_ns) == 0,
                what + ": the service stayed ACTIVE (no FAULT) until the plant finished");
}

/// \p untapped: the same lock-step run without the tap (the headline loop); \p run: with it.
void ReportLockstep(const LoopRun& untapped, const LoopRun& run, const EchoRun& before,
                    const EchoRun& after, const EchoRun& loaded, const EchoRun& plant_only,
                    const EchoLoad& load, std::uint64_t steps, Checks& checks) {
  std::vector<double> tap_active;
  std::vector<double> service_side;  // sensor write -> command write (source timestamps)
  std::map<std::uint64_t, double> service_side_of_step;
  std::uint64_t sensors_seen = 0;
  std::uint64_t braking_answers = 0;
  std::uint64_t torque_answers = 0;
  std::uint64_t duplicates = 0;
  for (std::size_t k = 0; k < run.steps.size(); ++k) {
    const StepRecord& r = run.steps[k];
    if (r.sensor_written_ns != 0) ++sensors_seen;
    if (r.commands > 1) duplicates += r.commands - 1U;
    if (r.commands == 0 || r.sensor_written_ns == 0) continue;
    if (r.command_brake) {
      ++braking_answers;
      continue;
    }
    ++torque_answers;
    tap_active.push_back(1e-9 * static_cast<double>(r.command_seen_ns - r.sensor_written_ns));
    const double w = 1e-9 * static_cast<double>(r.command_written_ns - r.sensor_written_ns);
    service_side.push_back(w);
    service_side_of_step[k] = w;
  }
  std::vector<double> compute;
  std::vector<double> service_minus_compute;
  for (const auto& d : run.diagnostics) {
    const auto it = service_side_of_step.find(d.step);
    if (it == service_side_of_step.end()) continue;
    compute.push_back(d.compute_s);
    service_minus_compute.push_back(it->second - d.compute_s);
  }
  std::vector<double> bare_listener = before.listener_s;
  bare_listener.insert(bare_listener.end(), after.listener_s.begin(), after.listener_s.end());
  std::vector<double> bare_woken = before.woken_s;
  bare_woken.insert(bare_woken.end(), after.woken_s.begin(), after.woken_s.end());
  const auto& s = run.plant_stats;
  const Figures loop = PlantLoop(untapped);
  const Figures loop_tapped = PlantLoop(run);
  const Figures bare = Percentiles(bare_woken);
  const double braked = Stat(untapped.plant_stats, "braked_steps");

  std::printf("\n== lock-step: %llu plant steps, service ACTIVE ==\n",
              static_cast<unsigned long long>(steps));
  std::printf("  round trip = sensors k written until command k is in the waiting thread's hand\n");
  Header();
  Row("loop plant->service->plant (the plant's figure)", loop);
  Row("bare Fast DDS echo, same types (before)", Percentiles(before.woken_s));
  Row("bare Fast DDS echo, same types (after)", Percentiles(after.woken_s));
  Row("bare Fast DDS echo, both", bare);
  std::printf("  %-50s %12.2f %12.2f   target <= 1.2\n", "ratio loop / bare echo",
              Ratio(loop.median, bare.median), Ratio(loop.p99, bare.p99));
  // The loop is an echo's two hops with the control step in between, so its ratio to the echo
  // is at least about 1 + compute / echo, whatever the service's own overhead (medians of
  // separate samples: an estimate).
  if (!compute.empty()) {
    const double compute_median = Percentiles(compute).median;
    std::printf("  %-50s %12.2f %12s   (compute median %.1f us, run with the tap)\n",
                "floor of that ratio: (echo + compute) / echo",
                Ratio(bare.median + compute_median, bare.median), "", 1e6 * compute_median);
  }
  const Figures bare_loaded = Percentiles(loaded.woken_s);
  std::printf(
      "  the echo with the loop's work (pinger busy %.1f us between pings, echo busy %.1f us\n"
      "  before answering: the plant's median apply + step + publish, the service's median\n"
      "  compute, both from the run with the tap):\n",
      1e6 * load.ping_gap_s, 1e6 * load.echo_work_s);
  Row("bare Fast DDS echo with the loop's work", bare_loaded);
  std::printf("  %-50s %12.2f %12.2f   target <= 1.2\n", "ratio loop / that echo",
              Ratio(loop.median, bare_loaded.median), Ratio(loop.p99, bare_loaded.p99));
  // The plant's half of that work alone: what no change in the service can take off the loop.
  // loop / bare echo = (this echo / bare echo) x (loop / this echo); the second factor is the
  // service's share (its compute and its own path).
  const Figures bare_plant_only = Percentiles(plant_only.woken_s);
  std::printf(
      "  the echo with the plant's work only (pinger busy %.1f us, the echo answers at once):\n",
      1e6 * load.ping_gap_s);
  Row("bare Fast DDS echo with the plant's work", bare_plant_only);
  std::printf("  %-50s %12.2f %12.2f   (the plant's duty cycle alone)\n",
              "ratio echo with the plant's work / bare echo",
              Ratio(bare_plant_only.median, bare.median), Ratio(bare_plant_only.p99, bare.p99));
  std::printf("  %-50s %12.2f %12.2f   (the service's share)\n",
              "ratio loop / echo with the plant's work", Ratio(loop.median, bare_plant_only.median),
              Ratio(loop.p99, bare_plant_only.p99));
  std::printf(
      "  (the plant's figure covers every step: %.0f braked steps before ACTIVE, %.2f %%)\n",
      braked, 100.0 * braked / std::max(1.0, Stat(untapped.plant_stats, "steps")));
  std::printf(
      "  the same run again with the tap, a third process reading both topics (each writer\n"
      "  then sends every sample twice; the rows below come from this run):\n");
  Row("loop with the tap (the plant's figure)", loop_tapped);
  std::printf("  %-50s %12.2f %12.2f\n", "ratio loop with the tap / bare echo",
              Ratio(loop_tapped.median, bare.median), Ratio(loop_tapped.p99, bare.p99));
  std::printf("  where the time goes, ACTIVE steps (writers' source timestamps):\n");
  Row("sensor write -> command write (service side)", Percentiles(service_side));
  Row("  minus compute, same step (diagnostics steps)", Percentiles(service_minus_compute));
  Row("compute, diagnostics of ACTIVE steps", Percentiles(compute));
  PrintStatusWindow("compute, rwbc/status window",
                    LastStatusIn(run.statuses, rwbc::SERVICE_MODE_ACTIVE, 0));
  Row("plant step CPU time", StepCpu(s));
  std::printf("  seen from a third process (tap arrival minus the plant's write):\n");
  Row("loop, ACTIVE steps, tap", Percentiles(tap_active));
  Row("bare Fast DDS echo, listener arrival, both", Percentiles(bare_listener));
  std::printf(
      "  plant: %g steps in %.2f s wall (real-time factor %.2f), %g lock-step timeouts, "
      "%g commands rejected, %g braked steps (the run with the tap)\n",
      Stat(s, "steps"), Stat(s, "wall_time_s"), Stat(s, "real_time_factor"),
      Stat(s, "lockstep_timeouts"), Stat(s, "rejected_commands"), Stat(s, "braked_steps"));
  std::printf(
      "  tap: %llu of %llu sensor samples seen; answers seen: %llu braking (before "
      "ACTIVE), %llu torque, %llu duplicates\n",
      static_cast<unsigned long long>(sensors_seen), static_cast<unsigned long long>(steps),
      static_cast<unsigned long long>(braking_answers),
      static_cast<unsigned long long>(torque_answers), static_cast<unsigned long long>(duplicates));
  CheckLockstepRun(untapped, steps, "lock-step", checks);
  CheckLockstepRun(run, steps, "lock-step with the tap", checks);
  checks.Expect(torque_answers > steps / 2,
                "lock-step with the tap: the tap saw torque commands for most steps");
  checks.Expect(!compute.empty(), "lock-step with the tap: diagnostics named ACTIVE steps");
  const bool shm = ShmProfileSelected();
  for (const auto& [r, what] : {std::pair<const LoopRun*, const char*>{&untapped, "lock-step"},
                                {&run, "lock-step with the tap"}}) {
    std::printf("  %s: Fast DDS files in /dev/shm mapped once ACTIVE: service %d, plant %d (%s)\n",
                what, r->service_shm_maps, r->plant_shm_maps, ProfileLabel().c_str());
    checks.Expect(r->service_shm_maps >= 0 && r->plant_shm_maps >= 0 &&
                      (r->service_shm_maps > 0) == shm && (r->plant_shm_maps > 0) == shm,
                  std::string(what) +
                      (shm ? ": service and plant used shared memory (loopback-shm.xml)"
                           : ": service and plant mapped nothing from /dev/shm (loopback.xml)"));
  }
}

/// The plant's own count of steps answered in time (real time, whole run).
void PrintPlantInTime(const std::map<std::string, double>& s) {
  const double judged = Stat(s, "realtime_judged_steps");
  const double in_time = Stat(s, "realtime_in_time_steps");
  std::printf(
      "  the plant's own count (whole run from the first command, start and stop included):\n"
      "  command k-1 in hand when the plant wrote sensors k:  %8.0f of %.0f  %6.2f %%\n",
      in_time, judged, judged > 0 ? 100.0 * in_time / judged : 0.0);
}

/// The real-time run without the tap (each writer has one reader): the plant's own count and
/// the service's report.
void ReportRealtimeUntapped(const LoopRun& run, double seconds, Checks& checks) {
  const auto& s = run.plant_stats;
  std::printf("\n== real time without the tap: plant at 1 kHz wall clock, %.0f s after ACTIVE ==\n",
              seconds);
  PrintPlantInTime(s);
  PrintStatusWindow("compute, rwbc/status window at the end",
                    LastStatusIn(run.statuses, rwbc::SERVICE_MODE_ACTIVE, 0));
  std::printf(
      "  watchdog FAULTs after ACTIVE: %zu, re-activations: %zu; plant: %g braked steps, %g "
      "real-time overruns (stalls > 20 ms), %g rejected\n",
      CountFaults(run.statuses, run.active_ns, run.end_ns), run.reactivations,
      Stat(s, "braked_steps"), Stat(s, "realtime_overruns"), Stat(s, "rejected_commands"));
  checks.Expect(run.plant_exit == 0,
                "real time without the tap: the plant stopped cleanly on SIGTERM");
  checks.Expect(Stat(s, "realtime_judged_steps") > 0.0,
                "real time without the tap: the plant received commands and judged steps");
  checks.Expect(Stat(s, "rejected_commands") == 0.0,
                "real time without the tap: the plant rejected no command");
}

void ReportRealtime(const LoopRun& run, double seconds, Checks& checks) {
  // Steps whose sensor sample the plant wrote inside the window.
  std::uint64_t first = 0;
  std::uint64_t last = 0;
  bool any = false;
  for (std::size_t k = 0; k < run.steps.size(); ++k) {
    const std::int64_t w = run.steps[k].sensor_written_ns;
    if (w >= run.window_begin_ns && w <= run.window_end_ns && w != 0) {
      if (!any) first = k;
      last = k;
      any = true;
    }
  }
  std::uint64_t in_time = 0;
  std::uint64_t written_in_time = 0;  // written (not yet delivered) before sensors k+1
  std::uint64_t late = 0;
  std::uint64_t missed = 0;
  std::uint64_t unknown = 0;  // sensors k+1 not seen: cannot judge
  std::uint64_t braking = 0;
  std::uint64_t braking_answers = 0;
  std::uint64_t sensors_seen = 0;
  std::vector<double> answer_s;   // sensor write -> command arrival
  std::vector<double> service_s;  // sensor write -> command write
  for (std::uint64_t k = first; any && k <= last; ++k) {
    const StepRecord& r = run.steps[k];
    if (r.sensor_written_ns != 0) ++sensors_seen;
    if (r.sensor_braking) ++braking;
    if (r.commands == 0) {
      ++missed;
      continue;
    }
    if (r.command_brake) ++braking_answers;
    if (r.sensor_written_ns != 0) {
      answer_s.push_back(1e-9 * static_cast<double>(r.command_seen_ns - r.sensor_written_ns));
      service_s.push_back(1e-9 * static_cast<double>(r.command_written_ns - r.sensor_written_ns));
    }
    const std::int64_t next =
        k + 1 < run.steps.size() ? run.steps[k + 1].sensor_written_ns : std::int64_t{0};
    if (next == 0) {
      ++unknown;
    } else if (r.command_seen_ns <= next) {
      ++in_time;
    } else {
      ++late;
    }
    if (next != 0 && r.command_written_ns <= next) ++written_in_time;
  }
  const std::uint64_t plant_steps = any ? last - first + 1 : 0;
  const auto pct = [&](std::uint64_t n) {
    return plant_steps > 0 ? 100.0 * static_cast<double>(n) / static_cast<double>(plant_steps)
                           : 0.0;
  };
  const auto in_window = [&](std::uint64_t step) { return any && step >= first && step <= last; };
  const std::vector<double> compute = ComputeTimes(run, in_window);
  const auto at_begin = LastStatusIn(run.statuses, rwbc::SERVICE_MODE_ACTIVE, run.window_begin_ns);
  const auto at_end = LastStatusIn(run.statuses, rwbc::SERVICE_MODE_ACTIVE, run.window_end_ns);
  const auto& s = run.plant_stats;

  std::printf("\n== real time: plant at 1 kHz wall clock, %.0f s measured after ACTIVE ==\n",
              seconds);
  std::printf(
      "  plant steps in the window: %llu (%.0f per wall second); tap saw %llu sensor samples\n",
      static_cast<unsigned long long>(plant_steps),
      static_cast<double>(plant_steps) /
          std::max(1e-9, 1e-9 * static_cast<double>(run.window_end_ns - run.window_begin_ns)),
      static_cast<unsigned long long>(sensors_seen));
  std::printf(
      "  in time = command k in hand before the plant writes sensors k+1 and takes the\n"
      "  newest command; judged by the tap's arrival (a lower bound: the tap, a third\n"
      "  process, reads no earlier than the plant) and by the service's write (an upper\n"
      "  bound: delivery takes time)\n");
  std::printf("  command k seen by the tap before sensors k+1:    %8llu  %6.2f %%\n",
              static_cast<unsigned long long>(in_time), pct(in_time));
  std::printf("  command k written before sensors k+1:            %8llu  %6.2f %%\n",
              static_cast<unsigned long long>(written_in_time), pct(written_in_time));
  std::printf("  command k seen by the tap later (late):          %8llu  %6.2f %%\n",
              static_cast<unsigned long long>(late), pct(late));
  std::printf("  no command answering k (missed):                 %8llu  %6.2f %%\n",
              static_cast<unsigned long long>(missed), pct(missed));
  if (unknown > 0) {
    std::printf("  answered, sensors k+1 not seen (not judged):     %8llu  %6.2f %%\n",
                static_cast<unsigned long long>(unknown), pct(unknown));
  }
  std::printf(
      "  plant braking steps (stale command, > %s):        %8llu  %6.2f %%; braking answers %llu\n",
      "20 ms", static_cast<unsigned long long>(braking), pct(braking),
      static_cast<unsigned long long>(braking_answers));
  std::optional<unsigned long long> window_steps;  // the service's, from rwbc/status
  if (at_begin && at_end) {
    const auto d_steps = at_end->loop().steps() - at_begin->loop().steps();
    window_steps = d_steps;
    const auto d_missed =
        at_end->loop().sensor_samples_missed() - at_begin->loop().sensor_samples_missed();
    std::printf(
        "  service (rwbc/status, between the window's ends, 0.5 s resolution): %llu steps "
        "computed, %llu sensor samples skipped\n",
        static_cast<unsigned long long>(d_steps), static_cast<unsigned long long>(d_missed));
  }
  std::printf("  watchdog FAULTs in the window: %zu, re-activations: %zu\n",
              CountFaults(run.statuses, run.window_begin_ns, run.window_end_ns), run.reactivations);
  Header();
  Row("sensor write -> command arrival (tap)", Percentiles(answer_s));
  Row("sensor write -> command write", Percentiles(service_s));
  Row("compute, diagnostics in the window", Percentiles(compute));
  PrintStatusWindow("compute, rwbc/status window at the end", at_end);
  Row("plant step CPU time", StepCpu(s));
  std::printf(
      "  plant (whole run, start and stop included): %g steps in %.2f s wall (x%.3f), %g "
      "braked, %g real-time overruns (stalls > 20 ms), %g rejected\n",
      Stat(s, "steps"), Stat(s, "wall_time_s"), Stat(s, "real_time_factor"),
      Stat(s, "braked_steps"), Stat(s, "realtime_overruns"), Stat(s, "rejected_commands"));
  PrintPlantInTime(s);
  checks.Expect(run.plant_exit == 0, "real time: the plant stopped cleanly on SIGTERM");
  checks.Expect(plant_steps > 0 && sensors_seen > 0, "real time: the plant stepped and published");
  checks.Expect(in_time + late > 0 && braking_answers < in_time + late,
                "real time: the service answered with torque commands");
  checks.Expect(Stat(s, "rejected_commands") == 0.0, "real time: the plant rejected no command");
  // rwbc/diagnostics comes every 100th step (10 Hz): a service the host starved of CPU (a CI
  // run with a container build beside it computed 73 steps in a 3 s window) may publish none
  // in the window. That is reported above, not a broken diagnostics path.
  const bool starved = window_steps && *window_steps < 200;
  if (compute.empty() && starved) {
    std::printf("  [note] no diagnostics in the window: the service computed %llu steps in it\n",
                *window_steps);
  }
  checks.Expect(!compute.empty() || starved, "real time: diagnostics named steps of the window");
}

void Usage() {
  std::fprintf(stderr,
               "usage: bench_e2e [--steps N] [--realtime S] [--echo-samples N] [--domain D]\n"
               "                 [--watchdog-ms MS] [--shm] [--check] [--keep-logs]\n"
               "  --steps N         lock-step plant steps (default 20000; 0: no lock-step run)\n"
               "  --realtime S      real-time run, seconds after ACTIVE (default 60; 0: none)\n"
               "  --echo-samples N  bare echo round trips before and after (default 10000)\n"
               "  --domain D|auto   DDS domain (default 8, which no test uses; auto, for ctest:\n"
               "                    one in a block of test domains this run holds alone, else a\n"
               "                    free one of 1..6)\n"
               "  --watchdog-ms MS  the service's sensor watchdog (default 500: host stalls of\n"
               "                    20-160 ms would trip the shipped 30 ms)\n"
               "  --shm             everything on config/dds/loopback-shm.xml (shared memory and\n"
               "                    data sharing) instead of the default loopback.xml (UDP)\n"
               "  --check           exit 1 unless the behaviour checks pass (never timing)\n"
               "  --keep-logs       keep the children's logs\n");
}

}  // namespace

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // progress and errors interleave in order
  InstallStopHandler();
  if (IsEchoChild(argc, argv)) return EchoChildMain(argv);
  Options o;
  try {
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      const auto value = [&]() -> std::string {
        if (i + 1 >= argc) throw std::invalid_argument(a + " needs a value");
        return argv[++i];
      };
      if (a == "--steps") {
        o.steps = std::stoull(value());
      } else if (a == "--realtime") {
        o.realtime_s = std::stod(value());
      } else if (a == "--echo-samples") {
        o.echo_samples = std::stoi(value());
      } else if (a == "--domain") {
        const std::string d = value();
        o.auto_domain = d == "auto";
        if (!o.auto_domain) o.domain = static_cast<std::uint32_t>(std::stoul(d));
      } else if (a == "--watchdog-ms") {
        o.watchdog_ms = std::stod(value());
      } else if (a == "--shm") {
        ::setenv(kShmProfileVariable, "1", 1);  // before any participant or child exists
      } else if (a == "--check") {
        o.check = true;
      } else if (a == "--keep-logs") {
        o.keep_logs = true;
      } else {
        throw std::invalid_argument("unknown option " + a);
      }
    }
    if (o.domain > 232 || o.realtime_s < 0 || o.realtime_s > 3600 || o.echo_samples < 1 ||
        o.watchdog_ms < 1) {
      throw std::invalid_argument("an option is out of range");
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_e2e: %s\n", e.what());
    Usage();
    return 2;
  }
  ::setenv("FASTRTPS_DEFAULT_PROFILES_FILE", Profile().c_str(), 1);
  const std::string self = std::filesystem::read_symlink("/proc/self/exe").string();
  char pattern[] = "/tmp/bench_e2e_XXXXXX";
  if (::mkdtemp(pattern) == nullptr) return 1;
  const std::string dir = pattern;

  // --domain auto: first the bench's id in a block of test domains that this process holds
  // alone (the lock files of tests/support/test_domain_block.hpp: no test on the host takes it
  // while the bench runs), then ids 1..6, which no test uses, from pid % 6.
  std::unique_ptr<DomainGuard> guard;
  const int tries = o.auto_domain ? 1 + 6 : 1;
  for (int t = 0; t < tries && !guard && !StopFlag().load(); ++t) {
    if (o.auto_domain) {
      const auto pid = static_cast<std::uint32_t>(::getpid());
      const auto u = static_cast<std::uint32_t>(t);
      o.domain = t == 0 ? rwbc::test::TestDomain(8) : 1U + (pid + u) % 6U;
    }
    auto candidate = std::make_unique<DomainGuard>(o.domain);
    std::this_thread::sleep_for(1500ms);  // discovery of anything already on the domain
    if (candidate->foreign().empty()) {
      candidate->ExpectOurs();
      guard = std::move(candidate);
    } else {
      std::fprintf(stderr, "bench_e2e: domain %u is in use (%s)\n", o.domain,
                   candidate->foreign().begin()->c_str());
    }
  }
  if (!guard) {
    std::fprintf(stderr, "bench_e2e: no free domain; pick one with --domain\n");
    return 1;
  }
  std::printf("bench_e2e: rwbc-plant + rwbc-service, DDS domain %u (%s), logs in %s\n", o.domain,
              ProfileLabel().c_str(), dir.c_str());
  Checks checks;
  int rc = 0;
  {
    constexpr std::size_t kJoints = kJustinJoints;
    constexpr std::size_t kWheels = kJustinWheels;
    if (o.steps > 0) {
      const EchoRun before =
          BareEchoRun(o.domain, self, dir + "/echo_before.log", kEchoTopics,
                      MakeSensors(kJoints, kWheels), kJoints, kWheels, o.echo_samples);
      const LoopRun untapped = RunLoop(o, dir, /*lockstep=*/true, o.steps, 0.0, /*tapped=*/false);
      const LoopRun run = RunLoop(o, dir, /*lockstep=*/true, o.steps, 0.0);
      if (!before.ok || !untapped.ok || !run.ok) {
        std::fprintf(stderr, "bench_e2e: lock-step run failed: %s\n",
                     !before.ok     ? "bare echo (before)"
                     : !untapped.ok ? untapped.failure.c_str()
                                    : run.failure.c_str());
        return 1;
      }
      // The second echo with the plant's own sample and the service's command sizes.
      rwbc::SensorState ping = run.sensor_sample;
      rwbc::ActuatorCommand answer = run.command_sample;
      const std::size_t joints = run.have_samples ? answer.torques_nm().size() : kJoints;
      const std::size_t wheels =
          run.have_samples ? answer.leg_velocities_m_per_s().size() : kWheels;
      if (!run.have_samples) ping = MakeSensors(kJoints, kWheels);
      const EchoRun after = BareEchoRun(o.domain, self, dir + "/echo_after.log", kEchoTopics, ping,
                                        joints, wheels, o.echo_samples);
      // Once more with the loop's work around the same DDS path: the pinger busy between pings
      // as long as the plant's median apply + step + publish, the echo busy as long as the
      // service's median compute of ACTIVE steps before it answers.
      const EchoLoad load = LoopLoad(run);
      const EchoRun loaded = BareEchoRun(o.domain, self, dir + "/echo_loaded.log", kEchoTopics,
                                         ping, joints, wheels, o.echo_samples, load);
      // And with the plant's work alone (the echo answers at once).
      const EchoRun plant_only =
          BareEchoRun(o.domain, self, dir + "/echo_plant_only.log", kEchoTopics, ping, joints,
                      wheels, o.echo_samples, EchoLoad{load.ping_gap_s, 0.0});
      if (!after.ok || !loaded.ok || !plant_only.ok) {
        std::fprintf(stderr,
                     "bench_e2e: bare echo (after, with the loop's work or the plant's) failed\n");
        return 1;
      }
      rwbc::SensorState synthetic_s = MakeSensors(kJoints, kWheels);
      rwbc::ActuatorCommand synthetic_c = MakeCommand(joints, wheels);
      rwbc::ActuatorCommand synthetic_before = MakeCommand(kJoints, kWheels);
      std::printf(
          "\nsamples: SensorState %u B (plant) / %u B (echo before), ActuatorCommand %u B "
          "(service) / %u B (echo after) / %u B (echo before)\n",
          Bytes(ping), Bytes(synthetic_s), Bytes(answer), Bytes(synthetic_c),
          Bytes(synthetic_before));
      ReportLockstep(untapped, run, before, after, loaded, plant_only, load, o.steps, checks);
      checks.Expect(run.have_samples && Bytes(ping) == Bytes(synthetic_s) &&
                        Bytes(answer) == Bytes(synthetic_before),
                    "the echo's samples have the sizes of the plant's and the service's");
    }
    if (o.realtime_s > 0) {
      const auto plant_steps = static_cast<std::uint64_t>((o.realtime_s + 120.0) * 1000.0);
      const LoopRun untapped =
          RunLoop(o, dir, /*lockstep=*/false, plant_steps, o.realtime_s, /*tapped=*/false);
      if (!untapped.ok) {
        std::fprintf(stderr, "bench_e2e: real-time run failed: %s\n", untapped.failure.c_str());
        return 1;
      }
      ReportRealtimeUntapped(untapped, o.realtime_s, checks);
      const LoopRun run = RunLoop(o, dir, /*lockstep=*/false, plant_steps, o.realtime_s);
      if (!run.ok) {
        std::fprintf(stderr, "bench_e2e: real-time run failed: %s\n", run.failure.c_str());
        return 1;
      }
      ReportRealtime(run, o.realtime_s, checks);
    }
    const std::set<std::string> foreign = guard->foreign();
    checks.Expect(foreign.empty(), "no foreign participant on the domain during the run");
    for (const std::string& f : foreign) std::printf("    foreign participant: %s\n", f.c_str());
  }
  std::printf("\nThe machine is shared: compare ratios within one run, not absolute times.\n");
  if (o.check && !checks.failed.empty()) {
    std::fflush(stdout);
    std::fprintf(stderr, "bench_e2e: %zu check(s) failed\n", checks.failed.size());
    rc = 1;
  }
  if (!o.keep_logs && rc == 0) {
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);
  }
  return rc;
}
