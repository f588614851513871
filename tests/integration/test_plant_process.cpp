// Integration tests of the real rwbc-plant process over DDS (loopback profile, one domain per
// test): lock-step delivery, real-time braking when commands stop, bad configuration, malformed
// commands, clean shutdown. Every wait is on a condition with a timeout.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "child_process.hpp"
#include "rwbc/dds/participant.hpp"
#include "rwbc/dds/reader.hpp"
#include "rwbc/dds/topic_name.hpp"
#include "rwbc/dds/writer.hpp"

namespace rwbc::test {
namespace {

using namespace std::chrono_literals;

const std::string kPlantExe = RWBC_PLANT_EXE;
const std::string kJustinDir = std::string(RWBC_CONFIG_DIR) + "/robots/justin";
constexpr auto kDiscoveryTimeout = 20s;
constexpr auto kSampleTimeout = 10s;

/// A robot namespace of this test process: even if another test process happens to use the same
/// domain id, its topics do not match ours.
std::string TestNamespace() { return "plant_it_" + std::to_string(::getpid()); }

/// The test side of the hardware interface: reads sensors and the plant's description, writes
/// commands.
///
/// Start-up order matters in lock-step: the plant takes its first step once it sees a command
/// writer, so the command writer is created only after the sensor reader has matched the plant's
/// sensor writer. Otherwise sample 0 could reach a reader that does not know the writer yet
/// (reliable + volatile drops it) and the run would start with a lock-step timeout.
class Commander {
 public:
  Commander(std::uint32_t domain, bool lockstep)
      : lockstep_(lockstep),
        participant_(domain, {LoopbackProfile(), "", "test_commander"}),
        description_(participant_, dds::TopicName(TestNamespace(), "plant/description"),
                     dds::LatchedQos()),
        sensors(participant_, dds::TopicName(TestNamespace(), dds::topics::kPlantSensors),
                dds::SensorQos(lockstep)) {}

  /// Waits for the plant's sensor writer and its latched description, then creates the command
  /// writer. \return false on timeout.
  bool Connect() {
    if (!sensors.WaitForMatch(kDiscoveryTimeout)) return false;
    if (!description_.WaitForData(kDiscoveryTimeout) || !description_.Take(description)) {
      return false;
    }
    commands_ = std::make_unique<dds::Writer<rwbc::ActuatorCommand>>(
        participant_, dds::TopicName(TestNamespace(), dds::topics::kPlantCommand),
        dds::SensorQos(lockstep_));
    return true;
  }

  bool Send(const rwbc::ActuatorCommand& c) { return commands_ && commands_->Write(c); }

  /// A valid command answering \p s: hold the measured torques and positions, base still.
  [[nodiscard]] rwbc::ActuatorCommand Hold(const rwbc::SensorState& s) const {
    rwbc::ActuatorCommand c;
    c.step(s.step());
    c.header().seq(s.step());
    c.modes(description.joint_modes());
    c.torques_nm(s.torques_nm());
    c.positions_rad(s.positions_rad());
    c.leg_velocities_m_per_s(std::vector<double>(description.wheel_module_names().size(), 0.0));
    return c;
  }

 private:
  bool lockstep_{false};
  dds::Participant participant_;
  dds::Reader<rwbc::RobotDescription> description_;

 public:
  rwbc::RobotDescription description;
  dds::Reader<rwbc::SensorState> sensors;

 private:
  std::unique_ptr<dds::Writer<rwbc::ActuatorCommand>> commands_;
};

class PlantProcess : public ::testing::Test {
 protected:
  std::unique_ptr<ChildProcess> Start(std::uint32_t domain, std::vector<std::string> args,
                                      const std::string& profile = LoopbackProfile()) {
    args.insert(args.end(), {"--domain", std::to_string(domain), "--namespace", TestNamespace()});
    return std::make_unique<ChildProcess>(kPlantExe, args, dir_.File("stdout.txt"),
                                          dir_.File("stderr.txt"), profile);
  }
  std::string Stderr() const { return ReadFile(dir_.File("stderr.txt")); }

  TempDir dir_;
};

TEST_F(PlantProcess, LockStepDeliversOneSamplePerCommandOver10000Steps) {
  constexpr std::uint64_t kSteps = 10000;
  const std::uint32_t domain = IntegrationDomain(1);
  const std::string stats = dir_.File("stats.txt");
  auto plant = Start(domain, {"--lockstep", "--steps", std::to_string(kSteps),
                              "--lockstep-timeout-ms", "5000", "--stats-file", stats});
  {
    Commander commander(domain, /*lockstep=*/true);
    ASSERT_TRUE(commander.Connect()) << Stderr();
    ASSERT_EQ(commander.description.joint_names().size(), 43U);

    rwbc::SensorState s;
    rwbc::SensorState extra;
    std::uint64_t received = 0;
    std::uint64_t braked = 0;
    for (;;) {
      ASSERT_TRUE(commander.sensors.WaitForData(kSampleTimeout))
          << "no sample after " << received << " samples\n"
          << Stderr();
      ASSERT_TRUE(commander.sensors.Take(s));
      ASSERT_EQ(s.step(), received) << "lost or reordered sample";
      ASSERT_EQ(s.header().seq(), received);
      ASSERT_EQ(s.positions_rad().size(), 43U);
      ++received;
      braked += (s.step() > 0 && s.braking()) ? 1 : 0;
      if (s.step() == kSteps) break;
      // Exactly one sample per command: nothing else may be waiting before we answer.
      ASSERT_FALSE(commander.sensors.Take(extra)) << "extra sample at step " << extra.step();
      ASSERT_TRUE(commander.Send(commander.Hold(s)));
    }
    EXPECT_EQ(received, kSteps + 1);
    EXPECT_EQ(braked, 0U) << "valid commands were not applied";
    EXPECT_NEAR(s.sim_time_s(), 0.001 * kSteps, 1e-9);
  }
  ASSERT_EQ(plant->Wait(30s), 0) << Stderr();
  const auto figures = ReadStats(stats);
  EXPECT_EQ(figures.at("steps"), static_cast<double>(kSteps));
  EXPECT_EQ(figures.at("lockstep_timeouts"), 0.0);
  EXPECT_EQ(figures.at("rejected_commands"), 0.0);
  EXPECT_EQ(figures.at("round_trip_samples"), static_cast<double>(kSteps));
}

TEST_F(PlantProcess, RealTimeBrakesWithin50msWhenCommandsStop) {
  const std::uint32_t domain = IntegrationDomain(2);
  const std::string stats_file = dir_.File("stats.txt");
  auto plant = Start(domain, {"--stats-file", stats_file});
  Commander commander(domain, /*lockstep=*/false);
  ASSERT_TRUE(commander.Connect()) << Stderr();

  // Command until the plant has applied our commands for a while (it brakes before the first).
  rwbc::SensorState s;
  std::uint64_t last_answered = 0;
  int applied = 0;
  const auto deadline = std::chrono::steady_clock::now() + 30s;
  while (applied < 300) {
    ASSERT_LT(std::chrono::steady_clock::now(), deadline) << "plant never left the brake";
    ASSERT_TRUE(commander.sensors.WaitForData(kSampleTimeout)) << Stderr();
    bool got = false;
    while (commander.sensors.Take(s)) got = true;  // best-effort: answer the newest
    if (!got) continue;
    applied += s.braking() ? 0 : 1;
    ASSERT_TRUE(commander.Send(commander.Hold(s)));
    last_answered = s.step();
  }

  // The commander falls silent; the plant must brake within 50 ms of plant time.
  std::uint64_t first_braked = 0;
  int braked_after = 0;
  int released_after = 0;
  const auto deadline2 = std::chrono::steady_clock::now() + 30s;
  while (braked_after < 100) {
    ASSERT_LT(std::chrono::steady_clock::now(), deadline2) << "plant never braked";
    ASSERT_TRUE(commander.sensors.WaitForData(kSampleTimeout)) << Stderr();
    while (commander.sensors.Take(s)) {
      if (s.step() <= last_answered) continue;
      if (s.braking()) {
        if (first_braked == 0) first_braked = s.step();
        ++braked_after;
      } else if (first_braked != 0) {
        ++released_after;
      }
    }
  }
  ASSERT_GT(first_braked, last_answered);
  EXPECT_LE(first_braked - last_answered, 50U)
      << "last command answered step " << last_answered << ", first braked step " << first_braked;
  EXPECT_EQ(released_after, 0) << "the brake let go without new commands";

  plant->Signal(SIGTERM);
  EXPECT_EQ(plant->Wait(20s), 0) << Stderr();
  EXPECT_NE(Stderr().find("braking"), std::string::npos) << Stderr();

  // The plant's own in-time count: every step after our last answer is judged and late (its
  // newest command answers an older step), so at least the 100 braked steps are.
  const auto stats = ReadStats(stats_file);
  const double judged = stats.at("realtime_judged_steps");
  const double in_time = stats.at("realtime_in_time_steps");
  std::printf("plant: %.0f steps judged, %.0f answered in time (%.1f %%)\n", judged, in_time,
              judged > 0 ? 100.0 * in_time / judged : 0.0);
  EXPECT_GE(judged, 300.0 + 100.0);
  EXPECT_LE(in_time, judged);
  EXPECT_GE(judged - in_time, 100.0) << "the steps after the commander fell silent are late";
}

struct BadInput {
  const char* name;
  const char* plant_yaml;  // nullptr: the shipped plant.yaml
  const char* urdf;        // nullptr: the shipped URDF
  const char* expected;    // substring of stderr
};

class PlantBadInput : public PlantProcess, public ::testing::WithParamInterface<BadInput> {};

TEST_P(PlantBadInput, ExitsNonZeroWithTheMessage) {
  const BadInput& p = GetParam();
  const std::string plant_yaml =
      p.plant_yaml != nullptr ? dir_.Write("plant.yaml", p.plant_yaml) : kJustinDir + "/plant.yaml";
  const std::string urdf =
      p.urdf != nullptr ? dir_.Write("robot.urdf", p.urdf) : kJustinDir + "/justin.urdf";
  auto plant = Start(IntegrationDomain(3),
                     {"--config", plant_yaml, "--urdf", urdf, "--steps", "1", "--lockstep"});
  const auto code = plant->Wait(60s);
  ASSERT_TRUE(code.has_value()) << "still running";
  EXPECT_NE(*code, 0);
  EXPECT_NE(Stderr().find(p.expected), std::string::npos) << "expected '" << p.expected << "' in:\n"
                                                          << Stderr();
  if (p.urdf != nullptr) {
    EXPECT_NE(Stderr().find(urdf), std::string::npos) << "names the file";
  }
}

INSTANTIATE_TEST_SUITE_P(
    Config, PlantBadInput,
    ::testing::Values(
        BadInput{"NegativeIterations", "solver: {type: quickstep, iterations: -3}\n", nullptr,
                 "plant.yaml: solver.iterations = -3: expected an integer in [1, 10000]"},
        BadInput{"UnknownKey", "time_stepp_s: 0.001\n", nullptr,
                 "plant.yaml: time_stepp_s: unknown key"},
        BadInput{"UnknownSolver", "solver: {type: euler}\n", nullptr,
                 "plant.yaml: solver.type = \"euler\": expected worldstep or quickstep"},
        BadInput{"BoxWithoutSize",
                 "world_objects:\n  - {name: t, shape: box, position_m: [1, 0, 0]}\n", nullptr,
                 "world_objects[0].size_m = null: expected it for shape box"},
        BadInput{"NotYaml", "solver: [1, 2\n", nullptr, "plant.yaml: YAML syntax error at line 2"},
        BadInput{"UnknownInitialJoint", "initial_positions: {elbow_of_nobody: 0.1}\n", nullptr,
                 "elbow_of_nobody"},
        BadInput{"UrdfNotXml", nullptr, "this is not a robot", "URDF could not be parsed"},
        BadInput{"UrdfMissingJointOfModel", nullptr, "<robot name='r'><link name='a'/></robot>",
                 "is not a movable joint of the URDF"}),
    [](const ::testing::TestParamInfo<BadInput>& param_info) {
      return std::string(param_info.param.name);
    });

TEST_F(PlantProcess, MissingConfigFileExitsNonZero) {
  auto plant = Start(IntegrationDomain(4), {"--config", dir_.File("nowhere.yaml"), "--steps", "1"});
  const auto code = plant->Wait(60s);
  ASSERT_TRUE(code.has_value());
  EXPECT_NE(*code, 0);
  EXPECT_NE(Stderr().find("nowhere.yaml: cannot open the file"), std::string::npos) << Stderr();
}

TEST_F(PlantProcess, MalformedCommandsAreRejectedAndTheRobotBrakes) {
  const std::uint32_t domain = IntegrationDomain(5);
  // The shipped configuration, with every rejection logged (no rate limit).
  std::string yaml = ReadFile(kJustinDir + "/plant.yaml");
  const std::string limit = "invalid_command_period_s: 1.0";
  ASSERT_NE(yaml.find(limit), std::string::npos);
  yaml.replace(yaml.find(limit), limit.size(), "invalid_command_period_s: 0.0");
  const std::string stats = dir_.File("stats.txt");
  auto plant = Start(domain, {"--lockstep", "--steps", "40", "--lockstep-timeout-ms", "5000",
                              "--config", dir_.Write("plant.yaml", yaml), "--stats-file", stats});
  {
    Commander commander(domain, /*lockstep=*/true);
    ASSERT_TRUE(commander.Connect()) << Stderr();
    const std::set<std::uint64_t> malformed{10, 20, 30};
    rwbc::SensorState s;
    for (std::uint64_t k = 0; k <= 40; ++k) {
      ASSERT_TRUE(commander.sensors.WaitForData(kSampleTimeout)) << k << "\n" << Stderr();
      ASSERT_TRUE(commander.sensors.Take(s));
      ASSERT_EQ(s.step(), k);
      if (k > 0) {
        EXPECT_EQ(s.braking(), malformed.count(k - 1) == 1) << "step " << k;
      }
      if (k == 40) break;
      rwbc::ActuatorCommand c = commander.Hold(s);
      if (k == 10) c.torques_nm(std::vector<double>(3, 0.0));
      if (k == 20) c.torques_nm()[5] = std::numeric_limits<double>::quiet_NaN();
      if (k == 30) c.modes()[0] = rwbc::JOINT_MODE_POSITION;
      ASSERT_TRUE(commander.Send(c));
    }
  }
  ASSERT_EQ(plant->Wait(30s), 0) << Stderr();
  const std::string log = Stderr();
  EXPECT_NE(log.find("command for step 10 rejected: torques_nm has 3 entries, expected 43"),
            std::string::npos)
      << log;
  EXPECT_NE(log.find("command for step 20 rejected: torques_nm[5]"), std::string::npos) << log;
  EXPECT_NE(log.find("is nan"), std::string::npos) << log;
  EXPECT_NE(log.find("command for step 30 rejected: modes[0]"), std::string::npos) << log;
  EXPECT_EQ(ReadStats(stats).at("rejected_commands"), 3.0);
}

// Port files of Fast DDS's shared-memory transport for domain d: ports 7400 + 250 d ... + 249.
std::set<std::string> ShmPortFilesOfDomain(std::uint32_t domain) {
  std::set<std::string> names;
  for (const auto& entry : std::filesystem::directory_iterator("/dev/shm")) {
    const std::string name = entry.path().filename().string();
    const std::string tag = "fastrtps_port";
    const auto pos = name.find(tag);
    if (pos == std::string::npos) continue;
    const std::uint32_t port =
        static_cast<std::uint32_t>(std::strtoul(name.c_str() + pos + tag.size(), nullptr, 10));
    if (port >= 7400 + 250 * domain && port < 7400 + 250 * (domain + 1)) names.insert(name);
  }
  return names;
}

// \return the Fast DDS files in /dev/shm (transport ports, data-sharing segments) that process
// \p pid maps or holds open now. Fails the test if its memory map or open files cannot be read.
std::set<std::string> FastDdsShmFilesOf(pid_t pid) {
  std::set<std::string> names;
  const std::string proc = "/proc/" + std::to_string(pid);
  const auto add = [&](std::string path) {
    if (path.rfind("/dev/shm/", 0) != 0) return;
    path.erase(0, 9);
    if (const auto space = path.find(' '); space != std::string::npos) path.resize(space);
    if (path.find("fastrtps_") != std::string::npos ||
        path.find("fast_datasharing_") != std::string::npos) {
      names.insert(path);
    }
  };
  std::ifstream maps(proc + "/maps");
  EXPECT_TRUE(maps.good()) << "cannot read " << proc << "/maps";
  for (std::string line; std::getline(maps, line);) {
    if (const auto pos = line.find("/dev/shm/"); pos != std::string::npos) add(line.substr(pos));
  }
  std::error_code ec;
  std::filesystem::directory_iterator fds(proc + "/fd", ec);
  EXPECT_FALSE(ec) << "cannot list " << proc << "/fd: " << ec.message();
  for (const auto& entry : fds) {
    std::error_code link_ec;
    const auto target = std::filesystem::read_symlink(entry.path(), link_ec).string();
    if (!link_ec) add(target);  // an fd closed meanwhile
  }
  return names;
}

TEST_F(PlantProcess, DefaultProfileKillNineLeavesNoSharedMemory) {
  // With loopback.xml no process maps anything from /dev/shm, so a kill -9 leaves no file and
  // no locked shared mutex behind (Fast DDS 2.9's would make live peers terminate).
  const std::uint32_t domain = IntegrationDomain(6);
  auto plant = Start(domain, {});
  {
    Commander commander(domain, /*lockstep=*/false);
    ASSERT_TRUE(commander.sensors.WaitForData(kDiscoveryTimeout)) << Stderr();
    // The plant is up and publishing to this process: the check below is about a live process.
    EXPECT_TRUE(FastDdsShmFilesOf(plant->pid()).empty())
        << ::testing::PrintToString(FastDdsShmFilesOf(plant->pid()));
    EXPECT_TRUE(FastDdsShmFilesOf(::getpid()).empty())
        << ::testing::PrintToString(FastDdsShmFilesOf(::getpid()));
    EXPECT_TRUE(ShmPortFilesOfDomain(domain).empty())
        << ::testing::PrintToString(ShmPortFilesOfDomain(domain));
    plant->Signal(SIGKILL);
    EXPECT_TRUE(plant->Wait(20s).has_value());
  }
  EXPECT_TRUE(rwbc::dds::DataSharingSegmentsOfPid(plant->pid()).empty());
  EXPECT_TRUE(ShmPortFilesOfDomain(domain).empty())
      << ::testing::PrintToString(ShmPortFilesOfDomain(domain));
}

TEST_F(PlantProcess, ShmProfileSigtermEndsCleanlyWithoutSharedMemoryLeftovers) {
  // Port files are counted per domain, so this test needs a domain no concurrent test uses:
  // every other test picks 10..232 from its pid; 7 is reserved for this one.
  const std::uint32_t domain = 7;
  // Segments left by a killed earlier run would be counted: remove stale (unused) ones first.
  ASSERT_TRUE(CleanSharedMemoryOfDeadProcesses());
  // The shared-memory profile: the one that has something to leave behind.
  auto plant = Start(domain, {}, LoopbackShmProfile());
  {
    Commander commander(domain, /*lockstep=*/false);
    ASSERT_TRUE(commander.sensors.WaitForData(kDiscoveryTimeout)) << Stderr();
    // The check below is not vacuous: the running plant has segments named with its pid.
    EXPECT_FALSE(rwbc::dds::DataSharingSegmentsOfPid(plant->pid()).empty());
    plant->Signal(SIGTERM);
    EXPECT_EQ(plant->Wait(20s), 0) << Stderr();
  }
  // Its data-sharing segments (named with its pid) went with it; `fastdds shm clean` would not
  // have removed them.
  EXPECT_TRUE(NoDataSharingSegmentsOf(plant->pid()));
  EXPECT_NE(Stderr().find("stopped after"), std::string::npos) << Stderr();
  // The commander (this process) has gone too; give the file system a moment, bounded.
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  while (!ShmPortFilesOfDomain(domain).empty() && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(50ms);
  }
  EXPECT_TRUE(ShmPortFilesOfDomain(domain).empty())
      << ::testing::PrintToString(ShmPortFilesOfDomain(domain));
}

}  // namespace
}  // namespace rwbc::test
