// bench_plant_dds: the plant process over DDS, on Justin.
//  1. Lock-step real-time factor of the real rwbc-plant process with a trivial echo commander
//     (this process) over DDS: sim time / wall time, target >= 3.
//  2. The DDS round trip plant -> commander -> plant (measured inside the plant: sensors k
//     written until command k in hand) beside a bare Fast DDS echo of samples of the same types
//     and sizes between this process and a child, in the same run; ratio, target <= 1.2.
// Both echo sides answer from the DDS listener; both measuring sides wake a waiting thread, as
// the plant does. The echo (bare_echo.hpp) runs back to back before and after the plant, and once
// more with the pinging thread busy between pings for as long as the plant's median apply + step
// + publish: the same DDS path at the plant's duty cycle. Median, p99 (p99.9 for information). All
// DDS on loopback (loopback.xml, or loopback-shm.xml with RWBC_BENCH_SHM_PROFILE set), one domain
// chosen from the pid.
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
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

constexpr std::size_t kJoints = kJustinJoints;
constexpr std::size_t kWheels = kJustinWheels;
constexpr std::uint64_t kPlantSteps = 10000;
constexpr int kEchoSamples = 10000;
constexpr const char* kEchoTopics = "bench";

/// Round trips of the bare echo, seconds. Empty on failure.
std::vector<double> BareEchoRoundTrips(std::uint32_t domain, const std::string& self,
                                       const std::string& log, EchoLoad load = {}) {
  EchoRun run = BareEchoRun(domain, self, log, kEchoTopics, MakeSensors(kJoints, kWheels), kJoints,
                            kWheels, kEchoSamples, load);
  return run.ok ? run.woken_s : std::vector<double>{};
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
    rwbc::dds::Participant participant(domain, {Profile(), ProfileName(), "bench_echo"});
    rwbc::ActuatorCommand answer = MakeCommand(kJoints, kWheels);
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
    if (plant.Wait(30s).value_or(-1) != 0) return run;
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
  InstallStopHandler();
  if (IsEchoChild(argc, argv)) return EchoChildMain(argv);
  // Optional: --config PLANT_YAML (default: the shipped config/robots/justin/plant.yaml).
  const std::string plant_config =
      argc == 3 && std::string(argv[1]) == "--config" ? std::string(argv[2]) : std::string();
  if (argc > 1 && plant_config.empty()) {
    std::fprintf(stderr, "usage: bench_plant_dds [--config plant.yaml]\n");
    return 2;
  }
  ::setenv("FASTRTPS_DEFAULT_PROFILES_FILE", Profile().c_str(), 1);
  const std::uint32_t domain = rwbc::test::TestDomain(9);  // a block no test on the host holds
  const std::string self = std::filesystem::read_symlink("/proc/self/exe").string();
  char pattern[] = "/tmp/bench_plant_dds_XXXXXX";
  const std::string dir = ::mkdtemp(pattern) != nullptr ? pattern : "/tmp";

  std::printf("bench_plant_dds: Justin, %zu joints, DDS domain %u (%s)\n", kJoints, domain,
              ProfileLabel().c_str());
  const std::vector<double> bare_before = BareEchoRoundTrips(domain, self, dir + "/echo1.txt");
  const PlantRun plant = LockStepPlant(domain, dir, plant_config);
  const std::vector<double> bare_after = BareEchoRoundTrips(domain, self, dir + "/echo2.txt");
  // The echo again, its pinging thread busy between two pings for as long as the plant is between
  // two round trips (apply, step, publish: the medians of this run's stage timers).
  EchoLoad plant_like;
  if (plant.ok && plant.stats.count("step_wall_median_s") != 0) {
    plant_like.ping_gap_s = plant.stats.at("apply_median_s") +
                            plant.stats.at("step_wall_median_s") +
                            plant.stats.at("publish_median_s");
  }
  const std::vector<double> bare_loaded =
      plant_like.ping_gap_s > 0.0 ? BareEchoRoundTrips(domain, self, dir + "/echo3.txt", plant_like)
                                  : std::vector<double>{};
  if (bare_before.empty() || bare_after.empty() || bare_loaded.empty() || !plant.ok) {
    std::fprintf(stderr, "bench_plant_dds: a run failed (see %s)\n", dir.c_str());
    return 1;
  }
  std::vector<double> bare = bare_before;
  bare.insert(bare.end(), bare_after.begin(), bare_after.end());
  const Figures b = Percentiles(bare);
  const Figures b1 = Percentiles(bare_before);
  const Figures b2 = Percentiles(bare_after);
  const Figures b3 = Percentiles(bare_loaded);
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
  std::printf(
      "bare echo with the plant's duty cycle (pinging thread busy %.1f us between pings):\n",
      1e6 * plant_like.ping_gap_s);
  row("  bare Fast DDS echo, plant-like pinger", b3.median, b3.p99, b3.p999);
  std::printf("%-44s %12.2f %12.2f %12s   target <= 1.2\n", "  ratio plant round trip / that echo",
              s.at("round_trip_median_s") / b3.median, s.at("round_trip_p99_s") / b3.p99, "");
  std::printf("%-44s %12.2f %12s %12s   target >= 3 (%g steps, %.2f s wall)\n",
              "lock-step real-time factor (sim / wall)", rtf, "", "", s.at("steps"),
              s.at("wall_time_s"));
  if (s.count("step_wall_median_s") != 0) {
    // The hosts' virtual CPUs stall now and then for milliseconds, which the mean cycle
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
