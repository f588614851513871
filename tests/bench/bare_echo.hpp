#pragma once
// The anchor of the DDS benchmarks (bench_plant_dds, bench_e2e): a bare Fast DDS echo between
// this process and a child, with the rwbc sample types and sizes and the lock-step sensor QoS,
// but none of rwbc's wrappers, threads or work. Shared here so both benchmarks measure the same
// thing.
//
// Two ways to run it:
//  - back to back: ping, answer, ping again (the classic echo);
//  - with the loop's work (EchoLoad): the pinging thread is busy for `ping_gap_s` before each
//    ping, as the plant is busy stepping between two round trips, and the echo is busy for
//    `echo_work_s` before it answers, as the service computes. The DDS path is the same; only the
//    duty cycle of the threads around it changes. On these virtual machines a thread that was busy
//    (and a receive thread that sat idle meanwhile) answers measurably later than one in a tight
//    loop, so the loop's figure is compared with both anchors.
#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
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
#include <functional>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "rwbc/dds/participant.hpp"
#include "rwbc/dds/qos.hpp"
#include "rwbc/dds/shm_cleanup.hpp"
#include "rwbc/dds/topics.hpp"

namespace rwbc::bench {

namespace fdds = eprosima::fastdds::dds;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

/// Round trips thrown away after matching (first-sample effects).
constexpr int kEchoWarmup = 200;

/// Set by the benchmarks' SIGINT/SIGTERM handler.
inline std::atomic<bool>& StopFlag() {
  static std::atomic<bool> stop{false};
  return stop;
}

/// SIGINT and SIGTERM set StopFlag() (a benchmark's children and loops end cleanly).
inline void InstallStopHandler() {
  struct sigaction action {};
  action.sa_handler = [](int /*signal*/) { StopFlag().store(true); };
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

/// Set (to any value) in the environment, before children are started, to run a bench and its
/// children on config/dds/loopback-shm.xml instead of the default loopback.xml.
inline constexpr const char* kShmProfileVariable = "RWBC_BENCH_SHM_PROFILE";

inline bool ShmProfileSelected() { return std::getenv(kShmProfileVariable) != nullptr; }

/// \return the DDS profile file of this run: loopback.xml, or loopback-shm.xml if selected.
inline std::string Profile() {
  return std::string(RWBC_CONFIG_DIR) +
         (ShmProfileSelected() ? "/dds/loopback-shm.xml" : "/dds/loopback.xml");
}
/// \return the participant profile inside Profile().
inline std::string ProfileName() {
  return ShmProfileSelected() ? "rwbc_loopback_shm" : rwbc::dds::kLoopbackProfileName;
}
/// \return Profile()'s file name, for printouts.
inline std::string ProfileLabel() {
  return ShmProfileSelected() ? "loopback-shm.xml" : "loopback.xml";
}

/// CLOCK_REALTIME in ns: the clock of Fast DDS's source timestamps.
inline std::int64_t RealtimeNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

struct Figures {
  std::size_t n{0};
  double median{0.0};
  double p99{0.0};
  double p999{0.0};
};

inline Figures Percentiles(std::vector<double> v) {
  Figures f;
  f.n = v.size();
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

/// Keeps the calling thread busy for \p seconds (a stand-in for a plant step or a control step:
/// on the CPU, not asleep).
inline void BusyFor(double seconds) {
  if (seconds <= 0.0) return;
  const auto until = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                        std::chrono::duration<double>(seconds));
  while (Clock::now() < until) {
  }
}

/// A child process: SIGTERM and a bounded wait, then SIGKILL and reaping, in every path; the
/// shared-memory files of a killed child (data-sharing segments and ports) are removed. The child
/// dies with this process.
class Child {
 public:
  Child(const std::string& exe, std::vector<std::string> args, const std::string& log_file) {
    args.insert(args.begin(), exe);
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    const std::string profile = Profile();
    const pid_t parent = ::getpid();
    pid_ = ::fork();
    if (pid_ < 0) throw std::runtime_error("fork failed");
    if (pid_ == 0) {
      ::prctl(PR_SET_PDEATHSIG, SIGTERM);
      if (::getppid() != parent) ::_exit(127);  // the parent died before prctl
      const int log = ::open(log_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (log >= 0) {
        ::dup2(log, STDOUT_FILENO);
        ::dup2(log, STDERR_FILENO);
      }
      ::setenv("FASTRTPS_DEFAULT_PROFILES_FILE", profile.c_str(), 1);
      ::execv(exe.c_str(), argv.data());
      ::_exit(127);
    }
  }
  ~Child() { Stop(5s); }
  [[nodiscard]] pid_t pid() const { return pid_; }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;
  Child(Child&&) = delete;
  Child& operator=(Child&&) = delete;

  /// Waits up to \p timeout for the child to end. \return its exit code (128 + n if killed by
  /// signal n), or nullopt if it still runs.
  std::optional<int> Wait(std::chrono::milliseconds timeout) {
    const auto deadline = Clock::now() + timeout;
    while (!exit_code_) {
      int status = 0;
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        exit_code_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
        break;
      }
      if (Clock::now() > deadline) break;
      std::this_thread::sleep_for(5ms);
    }
    return exit_code_;
  }

  /// SIGTERM, up to \p grace for a clean exit, else SIGKILL. \return the exit code.
  int Stop(std::chrono::milliseconds grace) {
    if (pid_ <= 0) return -1;
    if (!exit_code_) {
      ::kill(pid_, SIGTERM);
      if (!Wait(grace)) {
        ::kill(pid_, SIGKILL);
        int status = 0;
        ::waitpid(pid_, &status, 0);
        exit_code_ = 128 + SIGKILL;
        // Data-sharing segments of dead processes (fastdds shm clean leaves them), then ports.
        [[maybe_unused]] const auto shm = rwbc::dds::RemoveDeadDataSharingSegments();
        [[maybe_unused]] const int rc = std::system("fastdds shm clean > /dev/null 2>&1");
      }
    }
    return *exit_code_;
  }

  [[nodiscard]] bool running() { return !Wait(0ms).has_value(); }

 private:
  pid_t pid_{-1};
  std::optional<int> exit_code_;
};

/// A raw Fast DDS participant with one writer and one reader (the rwbc types, registered as the
/// rwbc wrappers do, with the lock-step sensor QoS); the listener either echoes (busy for
/// `echo_work_s`, then answers with `reply` carrying the sample's step) or records the arrival and
/// wakes a waiting thread.
template <class In, class InPubSub, class Out, class OutPubSub>
class BareEndpoint : public fdds::DataReaderListener {
 public:
  BareEndpoint(std::uint32_t domain, const std::string& in_topic, const std::string& out_topic,
               bool echo, const char* name)
      : echo_(echo) {
    auto* factory = fdds::DomainParticipantFactory::get_instance();
    factory->load_XML_profiles_file(Profile());
    fdds::DomainParticipantQos qos;
    factory->get_participant_qos_from_profile(ProfileName(), qos);
    qos.name(name);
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
    // The same QoS as the plant's and the service's endpoints, data-sharing included.
    const rwbc::dds::Qos q = rwbc::dds::SensorQos(/*lock_step=*/true);
    const rwbc::dds::DataSharing sharing = rwbc::dds::DataSharingFor(qos);
    writer_ = publisher_->create_datawriter(out_topic_, rwbc::dds::MakeWriterQos(q, sharing));
    reader_ = subscriber_->create_datareader(in_topic_, rwbc::dds::MakeReaderQos(q, sharing), this);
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

  Out reply;                ///< what an echo sends back (sized once)
  double echo_work_s{0.0};  ///< an echo's busy time before it answers

  void on_data_available(fdds::DataReader* reader) override {
    fdds::SampleInfo info;
    while (reader->take_next_sample(&in_, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      if (echo_) {
        BusyFor(echo_work_s);
        reply.step(in_.step());
        writer_->write(&reply);
      } else {
        const std::int64_t seen = RealtimeNs();
        {
          std::lock_guard<std::mutex> lock(mutex_);
          last_step_ = in_.step();
          last_seen_ns_ = seen;
          ++arrivals_;
        }
        arrived_.notify_one();
      }
    }
  }

  bool Write(Out& sample) { return writer_->write(&sample); }

  /// Waits up to \p timeout for a sample answering \p step. \return its arrival time in the
  /// listener (CLOCK_REALTIME ns), or 0 on timeout.
  std::int64_t WaitFor(std::uint64_t step, std::chrono::milliseconds timeout) {
    std::unique_lock<std::mutex> lock(mutex_);
    const bool ok =
        arrived_.wait_for(lock, timeout, [&] { return arrivals_ > 0 && last_step_ == step; });
    return ok ? last_seen_ns_ : 0;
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
  std::int64_t last_seen_ns_{0};
  std::uint64_t arrivals_{0};
};

// This process writes SensorState (as the plant), the echo child answers ActuatorCommand.
using BarePing = BareEndpoint<rwbc::ActuatorCommand, rwbc::ActuatorCommandPubSubType,
                              rwbc::SensorState, rwbc::SensorStatePubSubType>;
using BareEcho = BareEndpoint<rwbc::SensorState, rwbc::SensorStatePubSubType, rwbc::ActuatorCommand,
                              rwbc::ActuatorCommandPubSubType>;

/// Justin's plant on the wire: 43 joints, 4 wheel modules.
constexpr std::size_t kJustinJoints = 43;
constexpr std::size_t kJustinWheels = 4;

inline rwbc::SensorState MakeSensors(std::size_t joints, std::size_t wheels) {
  rwbc::SensorState s;
  s.positions_rad(std::vector<double>(joints, 0.1));
  s.velocities_rad_per_s(std::vector<double>(joints, 0.0));
  s.torques_nm(std::vector<double>(joints, 1.0));
  for (auto* v : {&s.steering_angles_rad(), &s.steering_rates_rad_per_s(),
                  &s.wheel_speeds_rad_per_s(), &s.leg_lengths_m(), &s.leg_velocities_m_per_s()}) {
    v->assign(wheels, 0.0);
  }
  return s;
}

inline rwbc::ActuatorCommand MakeCommand(std::size_t joints, std::size_t wheels) {
  rwbc::ActuatorCommand c;
  c.modes(std::vector<rwbc::JointMode>(joints, rwbc::JOINT_MODE_TORQUE));
  c.torques_nm(std::vector<double>(joints, 0.0));
  c.positions_rad(std::vector<double>(joints, 0.0));
  c.leg_velocities_m_per_s(std::vector<double>(wheels, 0.0));
  return c;
}

inline std::uint32_t Bytes(rwbc::SensorState& s) {
  rwbc::SensorStatePubSubType t;
  return t.getSerializedSizeProvider(&s)();
}
inline std::uint32_t Bytes(rwbc::ActuatorCommand& c) {
  rwbc::ActuatorCommandPubSubType t;
  return t.getSerializedSizeProvider(&c)();
}

/// The work around the DDS path (see the file comment); zero = back to back.
struct EchoLoad {
  double ping_gap_s{0.0};   ///< the pinging thread's busy time before each ping
  double echo_work_s{0.0};  ///< the echo's busy time before each answer
};

/// The echo child's command line: `--echo-child DOMAIN JOINTS WHEELS TOPIC_PREFIX WORK_US`.
constexpr int kEchoChildArgc = 7;
inline bool IsEchoChild(int argc, char** argv) {
  return argc == kEchoChildArgc && std::string(argv[1]) == "--echo-child";
}

/// The echo child's main: answers until SIGTERM (or 600 s).
inline int EchoChildMain(char** argv) {
  const auto domain = static_cast<std::uint32_t>(std::stoul(argv[2]));
  const std::string prefix = argv[5];
  const std::string name = prefix + "_echo";
  BareEcho echo(domain, prefix + "/ping", prefix + "/pong", /*echo=*/true, name.c_str());
  echo.reply = MakeCommand(std::stoul(argv[3]), std::stoul(argv[4]));
  echo.echo_work_s = 1e-6 * std::stod(argv[6]);
  const auto deadline = Clock::now() + 600s;
  while (!StopFlag().load() && Clock::now() < deadline) std::this_thread::sleep_for(20ms);
  return 0;
}

struct EchoRun {
  std::vector<double> listener_s;  ///< listener arrival - write (as a tap measures)
  std::vector<double> woken_s;     ///< write until the waiting thread holds it (as the plant)
  bool ok{false};
};

/// \p samples round trips of \p ping between this process and an echo child (started from \p self
/// with IsEchoChild's command line, its output in \p log) answering ActuatorCommand samples of
/// \p joints and \p wheels, on topics under \p prefix (participants \p prefix_ping and
/// \p prefix_echo), with \p load.
inline EchoRun BareEchoRun(std::uint32_t domain, const std::string& self, const std::string& log,
                           const std::string& prefix, rwbc::SensorState ping, std::size_t joints,
                           std::size_t wheels, int samples, EchoLoad load = {}) {
  EchoRun run;
  Child child(self,
              {"--echo-child", std::to_string(domain), std::to_string(joints),
               std::to_string(wheels), prefix, std::to_string(1e6 * load.echo_work_s)},
              log);
  {
    const std::string name = prefix + "_ping";
    BarePing pinger(domain, prefix + "/pong", prefix + "/ping", /*echo=*/false, name.c_str());
    const auto match_deadline = Clock::now() + 30s;
    while (!pinger.Matched()) {
      if (StopFlag().load() || Clock::now() > match_deadline) return run;
      std::this_thread::sleep_for(5ms);
    }
    run.listener_s.reserve(static_cast<std::size_t>(samples));
    run.woken_s.reserve(static_cast<std::size_t>(samples));
    for (int i = 0; i < kEchoWarmup + samples && !StopFlag().load(); ++i) {
      BusyFor(load.ping_gap_s);
      ping.step(static_cast<std::uint64_t>(i) + 1);
      const std::int64_t written = RealtimeNs();
      const auto t0 = Clock::now();
      pinger.Write(ping);
      // The first samples after matching can be lost (reliable + volatile): resend on timeout.
      std::int64_t seen = 0;
      for (int tries = 0; (seen = pinger.WaitFor(ping.step(), 1000ms)) == 0; ++tries) {
        if (tries > 5 || StopFlag().load()) return run;
        pinger.Write(ping);
      }
      if (i < kEchoWarmup) continue;
      run.woken_s.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
      run.listener_s.push_back(1e-9 * static_cast<double>(seen - written));
    }
  }
  run.ok = child.Stop(20s) == 0 && !StopFlag().load();
  return run;
}

}  // namespace rwbc::bench
