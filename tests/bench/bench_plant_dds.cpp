// bench_plant_dds: the plant process over DDS, on Justin.
//  1. Lock-step real-time factor of the real rwbc-plant process with a trivial echo commander
//     (this process) over DDS: sim time / wall time, target >= 3.
//  2. The DDS round trip plant -> commander -> plant (measured inside the plant: sensors k
//     written until command k in hand) beside a bare Fast DDS echo of samples of the same types
//     and sizes between this process and a child, in the same run; ratio, target <= 1.2.
// Both echo sides answer from the DDS listener; both measuring sides wake a waiting thread, as
// the plant does. Median, p99 (p99.9 for information). All DDS on loopback (loopback.xml), one
// domain chosen from the pid.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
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
#include <map>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "rwbc/dds/participant.hpp"
#include "rwbc/dds/qos.hpp"
#include "rwbc/dds/reader.hpp"
#include "rwbc/dds/topic_name.hpp"
#include "rwbc/dds/writer.hpp"

namespace {

namespace fdds = eprosima::fastdds::dds;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

constexpr std::size_t kJoints = 43;  // Justin's plant joints on the wire
constexpr std::size_t kWheels = 4;
constexpr std::uint64_t kPlantSteps = 10000;
constexpr int kEchoSamples = 10000;
constexpr int kEchoWarmup = 200;

std::atomic<bool> g_stop{false};
extern "C" void OnStop(int /*signal*/) { g_stop.store(true); }

std::string Profile() { return std::string(RWBC_CONFIG_DIR) + "/dds/loopback.xml"; }

struct Figures {
  double median{0.0};
  double p99{0.0};
  double p999{0.0};
};

Figures Percentiles(std::vector<double> v) {
  Figures f;
  if (v.empty()) return f;
  std::sort(v.begin(), v.end());
  auto at = [&](double p) {
    return v[static_cast<std::size_t>(p * static_cast<double>(v.size() - 1))];
  };
  f.median = at(0.5);
  f.p99 = at(0.99);
  f.p999 = at(0.999);
  return f;
}

rwbc::SensorState MakeSensors() {
  rwbc::SensorState s;
  s.positions_rad(std::vector<double>(kJoints, 0.1));
  s.velocities_rad_per_s(std::vector<double>(kJoints, 0.0));
  s.torques_nm(std::vector<double>(kJoints, 1.0));
  for (auto* v : {&s.steering_angles_rad(), &s.steering_rates_rad_per_s(),
                  &s.wheel_speeds_rad_per_s(), &s.leg_lengths_m(), &s.leg_velocities_m_per_s()}) {
    v->assign(kWheels, 0.0);
  }
  return s;
}

// ------------------------------------------------------------------- bare Fast DDS endpoints

/// A raw Fast DDS participant with one writer and one reader; the reader's listener either
/// echoes (writes `reply` with the sample's step) or hands the step to a waiting thread.
template <class In, class InPubSub, class Out, class OutPubSub>
class BareEndpoint : public fdds::DataReaderListener {
 public:
  BareEndpoint(std::uint32_t domain, const char* in_topic, const char* out_topic, bool echo)
      : echo_(echo) {
    auto* factory = fdds::DomainParticipantFactory::get_instance();
    factory->load_XML_profiles_file(Profile());
    fdds::DomainParticipantQos qos;
    factory->get_participant_qos_from_profile(rwbc::dds::kLoopbackProfileName, qos);
    participant_ = factory->create_participant(domain, qos);
    if (participant_ == nullptr) throw std::runtime_error("bare participant");
    fdds::TypeSupport in_type(new InPubSub());
    fdds::TypeSupport out_type(new OutPubSub());
    in_type->auto_fill_type_information(false);
    in_type->auto_fill_type_object(false);
    out_type->auto_fill_type_information(false);
    out_type->auto_fill_type_object(false);
    in_type.register_type(participant_);
    out_type.register_type(participant_);
    in_topic_ =
        participant_->create_topic(in_topic, in_type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
    out_topic_ =
        participant_->create_topic(out_topic, out_type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
    publisher_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
    subscriber_ = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
    const rwbc::dds::Qos q = rwbc::dds::SensorQos(/*lock_step=*/true);
    writer_ = publisher_->create_datawriter(out_topic_, rwbc::dds::MakeWriterQos(q));
    reader_ = subscriber_->create_datareader(in_topic_, rwbc::dds::MakeReaderQos(q), this);
    if (writer_ == nullptr || reader_ == nullptr) throw std::runtime_error("bare endpoints");
  }
  ~BareEndpoint() override {
    subscriber_->delete_datareader(reader_);
    publisher_->delete_datawriter(writer_);
    participant_->delete_subscriber(subscriber_);
    participant_->delete_publisher(publisher_);
    participant_->delete_topic(in_topic_);
    participant_->delete_topic(out_topic_);
    fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
  }
  BareEndpoint(const BareEndpoint&) = delete;
  BareEndpoint& operator=(const BareEndpoint&) = delete;
  BareEndpoint(BareEndpoint&&) = delete;
  BareEndpoint& operator=(BareEndpoint&&) = delete;

  Out reply;  ///< what an echo sends back (sized once)

  void on_data_available(fdds::DataReader* reader) override {
    fdds::SampleInfo info;
    while (reader->take_next_sample(&in_, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      if (echo_) {
        reply.step(in_.step());
        writer_->write(&reply);
      } else {
        {
          std::lock_guard<std::mutex> lock(mutex_);
          last_step_ = in_.step();
          ++arrivals_;
        }
        arrived_.notify_one();
      }
    }
  }

  bool Write(Out& sample) { return writer_->write(&sample); }

  /// Waits up to \p timeout for a sample answering \p step.
  bool WaitFor(std::uint64_t step, std::chrono::milliseconds timeout) {
    std::unique_lock<std::mutex> lock(mutex_);
    return arrived_.wait_for(lock, timeout, [&] { return arrivals_ > 0 && last_step_ == step; });
  }

  bool Matched() {
    fdds::PublicationMatchedStatus pub;
    fdds::SubscriptionMatchedStatus sub;
    writer_->get_publication_matched_status(pub);
    reader_->get_subscription_matched_status(sub);
    return pub.current_count > 0 && sub.current_count > 0;
  }

 private:
  bool echo_{false};
  In in_;
  fdds::DomainParticipant* participant_{nullptr};
  fdds::Topic* in_topic_{nullptr};
  fdds::Topic* out_topic_{nullptr};
  fdds::Publisher* publisher_{nullptr};
  fdds::Subscriber* subscriber_{nullptr};
  fdds::DataWriter* writer_{nullptr};
  fdds::DataReader* reader_{nullptr};
  std::mutex mutex_;
  std::condition_variable arrived_;
  std::uint64_t last_step_{0};
  std::uint64_t arrivals_{0};
};

// Ping: this process writes SensorState (as the plant), the echo child answers ActuatorCommand.
using BarePing = BareEndpoint<rwbc::ActuatorCommand, rwbc::ActuatorCommandPubSubType,
                              rwbc::SensorState, rwbc::SensorStatePubSubType>;
using BareEcho = BareEndpoint<rwbc::SensorState, rwbc::SensorStatePubSubType, rwbc::ActuatorCommand,
                              rwbc::ActuatorCommandPubSubType>;

rwbc::ActuatorCommand MakeCommand() {
  rwbc::ActuatorCommand c;
  c.modes(std::vector<rwbc::JointMode>(kJoints, rwbc::JOINT_MODE_TORQUE));
  c.torques_nm(std::vector<double>(kJoints, 0.0));
  c.positions_rad(std::vector<double>(kJoints, 0.0));
  c.leg_velocities_m_per_s(std::vector<double>(kWheels, 0.0));
  return c;
}

int EchoChild(std::uint32_t domain) {
  BareEcho echo(domain, "bench/ping", "bench/pong", /*echo=*/true);
  echo.reply = MakeCommand();
  const auto deadline = Clock::now() + 300s;
  while (!g_stop.load() && Clock::now() < deadline) std::this_thread::sleep_for(20ms);
  return 0;
}

/// A child process, killed and reaped in every path.
class Child {
 public:
  Child(const std::string& exe, std::vector<std::string> args, const std::string& err_file) {
    args.insert(args.begin(), exe);
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    const std::string profile = Profile();
    pid_ = ::fork();
    if (pid_ == 0) {
      const int err = ::open(err_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (err >= 0) ::dup2(err, STDERR_FILENO);
      ::setenv("FASTRTPS_DEFAULT_PROFILES_FILE", profile.c_str(), 1);
      ::execv(exe.c_str(), argv.data());
      ::_exit(127);
    }
  }
  ~Child() {
    if (pid_ > 0 && !done_) {
      ::kill(pid_, SIGKILL);
      int status = 0;
      ::waitpid(pid_, &status, 0);
      [[maybe_unused]] const int rc = std::system("fastdds shm clean > /dev/null 2>&1");
    }
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;
  Child(Child&&) = delete;
  Child& operator=(Child&&) = delete;
  /// SIGTERM (if \p terminate) and wait up to \p timeout. \return exit code or -1.
  int Finish(bool terminate, std::chrono::seconds timeout) {
    if (terminate) ::kill(pid_, SIGTERM);
    const auto deadline = Clock::now() + timeout;
    while (Clock::now() < deadline) {
      int status = 0;
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        done_ = true;
        return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      }
      std::this_thread::sleep_for(5ms);
    }
    return -1;
  }

 private:
  pid_t pid_{-1};
  bool done_{false};
};

/// Round trips of the bare echo, seconds. Empty on failure.
std::vector<double> BareEchoRoundTrips(std::uint32_t domain, const std::string& self,
                                       const std::string& err_file) {
  std::vector<double> rtt;
  Child child(self, {"--echo-child", std::to_string(domain)}, err_file);
  {
    BarePing ping(domain, "bench/pong", "bench/ping", /*echo=*/false);
    const auto match_deadline = Clock::now() + 20s;
    while (!ping.Matched()) {
      if (Clock::now() > match_deadline) return {};
      std::this_thread::sleep_for(5ms);
    }
    rwbc::SensorState s = MakeSensors();
    rtt.reserve(kEchoSamples);
    for (int i = 0; i < kEchoWarmup + kEchoSamples; ++i) {
      s.step(static_cast<std::uint64_t>(i) + 1);
      const auto t0 = Clock::now();
      ping.Write(s);
      // The first samples after matching can be lost (reliable + volatile): resend on timeout.
      int tries = 0;
      while (!ping.WaitFor(s.step(), 1000ms)) {
        if (++tries > 5) return {};
        ping.Write(s);
      }
      if (i >= kEchoWarmup) rtt.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
    }
  }
  child.Finish(true, 20s);
  return rtt;
}

struct PlantRun {
  std::map<std::string, double> stats;
  double commander_wall_s{0.0};
  bool ok{false};
};

PlantRun LockStepPlant(std::uint32_t domain, const std::string& dir,
                       const std::string& plant_config) {
  PlantRun run;
  const std::string stats_file = dir + "/plant_stats.txt";
  std::vector<std::string> args{
      "--lockstep",   "--steps", std::to_string(kPlantSteps), "--domain", std::to_string(domain),
      "--stats-file", stats_file};
  if (!plant_config.empty()) args.insert(args.end(), {"--config", plant_config});
  Child plant(RWBC_PLANT_EXE, args, dir + "/plant_stderr.txt");
  {
    rwbc::dds::Participant participant(domain, {Profile(), "", "bench_echo"});
    rwbc::ActuatorCommand answer = MakeCommand();
    std::unique_ptr<rwbc::dds::Writer<rwbc::ActuatorCommand>> writer;
    std::atomic<std::uint64_t> last{0};
    std::atomic<bool> ready{false};
    // Trivial echo: answer every sample from the listener with a fixed, valid command.
    rwbc::dds::Reader<rwbc::SensorState> reader(
        participant, rwbc::dds::TopicName("", rwbc::dds::topics::kPlantSensors),
        rwbc::dds::SensorQos(true), [&](const rwbc::SensorState& s) {
          if (!ready.load()) return;
          answer.step(s.step());
          writer->Write(answer);
          last.store(s.step());
        });
    if (!reader.WaitForMatch(20s)) return run;
    writer = std::make_unique<rwbc::dds::Writer<rwbc::ActuatorCommand>>(
        participant, rwbc::dds::TopicName("", rwbc::dds::topics::kPlantCommand),
        rwbc::dds::SensorQos(true));
    ready.store(true);
    const auto t0 = Clock::now();
    const auto deadline = t0 + 120s;
    while (last.load() < kPlantSteps && Clock::now() < deadline) std::this_thread::sleep_for(2ms);
    run.commander_wall_s = std::chrono::duration<double>(Clock::now() - t0).count();
    if (plant.Finish(false, 30s) != 0) return run;
    ready.store(false);
  }
  std::ifstream in(stats_file);
  std::string key;
  double value = 0.0;
  while (in >> key >> value) run.stats[key] = value;
  run.ok = run.stats.count("steps") == 1;
  return run;
}

}  // namespace

int main(int argc, char** argv) {
  struct sigaction action {};
  action.sa_handler = OnStop;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
  if (argc == 3 && std::string(argv[1]) == "--echo-child") {
    return EchoChild(static_cast<std::uint32_t>(std::stoul(argv[2])));
  }
  // Optional: --config PLANT_YAML (default: the shipped config/robots/justin/plant.yaml).
  const std::string plant_config =
      argc == 3 && std::string(argv[1]) == "--config" ? std::string(argv[2]) : std::string();
  if (argc > 1 && plant_config.empty()) {
    std::fprintf(stderr, "usage: bench_plant_dds [--config plant.yaml]\n");
    return 2;
  }
  ::setenv("FASTRTPS_DEFAULT_PROFILES_FILE", Profile().c_str(), 1);
  const std::uint32_t domain = 10U + 10U * (static_cast<std::uint32_t>(::getpid()) % 22U) + 9U;
  const std::string self = std::filesystem::read_symlink("/proc/self/exe").string();
  char pattern[] = "/tmp/bench_plant_dds_XXXXXX";
  const std::string dir = ::mkdtemp(pattern) != nullptr ? pattern : "/tmp";

  std::printf("bench_plant_dds: Justin, %zu joints, DDS domain %u (loopback.xml)\n", kJoints,
              domain);
  const std::vector<double> bare_before = BareEchoRoundTrips(domain, self, dir + "/echo1.txt");
  const PlantRun plant = LockStepPlant(domain, dir, plant_config);
  const std::vector<double> bare_after = BareEchoRoundTrips(domain, self, dir + "/echo2.txt");
  if (bare_before.empty() || bare_after.empty() || !plant.ok) {
    std::fprintf(stderr, "bench_plant_dds: a run failed (see %s)\n", dir.c_str());
    return 1;
  }
  std::vector<double> bare = bare_before;
  bare.insert(bare.end(), bare_after.begin(), bare_after.end());
  const Figures b = Percentiles(bare);
  const Figures b1 = Percentiles(bare_before);
  const Figures b2 = Percentiles(bare_after);
  const auto& s = plant.stats;
  const double rtf = s.at("real_time_factor");

  std::printf("\n%-44s %12s %12s %12s\n", "", "median", "p99", "p99.9");
  auto row = [](const char* name, double m, double p99, double p999) {
    std::printf("%-44s %10.1f us %10.1f us %10.1f us\n", name, 1e6 * m, 1e6 * p99, 1e6 * p999);
  };
  row("plant step CPU time (plant.yaml solver)", s.at("step_cpu_median_s"), s.at("step_cpu_p99_s"),
      s.at("step_cpu_p999_s"));
  row("round trip plant->commander->plant", s.at("round_trip_median_s"), s.at("round_trip_p99_s"),
      s.at("round_trip_p999_s"));
  // Where a lock-step cycle's wall time goes (the round trip above is the rest).
  for (const auto& [key, name] : {std::pair{"publish", "  cycle: publish (debug topics, sensors)"},
                                  std::pair{"apply", "  cycle: apply command"},
                                  std::pair{"step_wall", "  cycle: plant step, wall time"}}) {
    const std::string k(key);
    if (s.count(k + "_median_s") != 0) {
      row(name, s.at(k + "_median_s"), s.at(k + "_p99_s"), 0.0);
    }
  }
  std::printf("%-44s %10.1f us\n", "  cycle: wall time per step (mean)",
              1e6 * s.at("wall_time_s") / s.at("steps"));
  row("bare Fast DDS echo, same types (before)", b1.median, b1.p99, b1.p999);
  row("bare Fast DDS echo, same types (after)", b2.median, b2.p99, b2.p999);
  row("bare Fast DDS echo, both runs", b.median, b.p99, b.p999);
  std::printf("%-44s %12.2f %12.2f %12s   target <= 1.2\n", "ratio plant round trip / bare echo",
              s.at("round_trip_median_s") / b.median, s.at("round_trip_p99_s") / b.p99, "");
  std::printf("%-44s %12.2f %12s %12s   target >= 3 (%g steps, %.2f s wall)\n",
              "lock-step real-time factor (sim / wall)", rtf, "", "", s.at("steps"),
              s.at("wall_time_s"));
  if (s.count("step_wall_median_s") != 0) {
    // The machines stall now and then for milliseconds (ENVIRONMENT.md), which the mean cycle
    // and so the factor above include; one cycle of median stages shows what the code costs.
    const double cycle = s.at("publish_median_s") + s.at("round_trip_median_s") +
                         s.at("apply_median_s") + s.at("step_wall_median_s");
    std::printf("%-44s %12.2f %12s %12s   (sim step / sum of stage medians, %.1f us)\n",
                "lock-step factor of a median cycle", s.at("sim_time_s") / s.at("steps") / cycle,
                "", "", 1e6 * cycle);
  }
  std::printf("%-44s %12g\n", "lock-step timeouts", s.at("lockstep_timeouts"));
  std::error_code ec;
  std::filesystem::remove_all(dir, ec);
  return 0;
}
