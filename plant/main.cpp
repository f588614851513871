// rwbc-plant: the ODE stand-in for the robot, served over DDS. See plant/src/plant_node.hpp for
// the topics, plant/src/bridge.hpp for the joint order, config/robots/justin/plant.yaml for the
// configuration.
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "plant_node.hpp"
#include "plant_yaml.hpp"
#include "rwbc/config/robot_config.hpp"
#include "rwbc/dds/topic_name.hpp"
#include "rwbc/plant_sim/plant.hpp"

namespace {

// Set by the signal handler, read by the plant loop. A signal handler can reach nothing else.
std::atomic<bool> g_stop{false};
static_assert(std::atomic<bool>::is_always_lock_free);

extern "C" void OnStopSignal(int /*signal*/) { g_stop.store(true); }

void InstallSignalHandlers() {
  struct sigaction action {};
  action.sa_handler = OnStopSignal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = 0;  // no SA_RESTART: a blocking sleep returns and the loop sees the flag
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open the file");
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  const auto i = static_cast<std::size_t>(p * static_cast<double>(v.size() - 1));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(i), v.end());
  return v[i];
}

void WriteStats(const rwbc::plant::RunStats& s, const std::string& path) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error(path + ": cannot write the statistics file");
  out << "steps " << s.steps << "\n"
      << "sim_time_s " << s.sim_time_s << "\n"
      << "wall_time_s " << s.wall_time_s << "\n"
      << "real_time_factor " << (s.wall_time_s > 0 ? s.sim_time_s / s.wall_time_s : 0.0) << "\n"
      << "braked_steps " << s.braked_steps << "\n"
      << "rejected_commands " << s.rejected_commands << "\n"
      << "undecodable_samples " << s.undecodable_samples << "\n"
      << "lockstep_timeouts " << s.lockstep_timeouts << "\n"
      << "realtime_overruns " << s.realtime_overruns << "\n"
      << "realtime_judged_steps " << s.realtime_judged_steps << "\n"
      << "realtime_in_time_steps " << s.realtime_in_time_steps << "\n"
      << "round_trip_samples " << s.round_trip_s.size() << "\n"
      << "round_trip_median_s " << Percentile(s.round_trip_s, 0.5) << "\n"
      << "round_trip_p99_s " << Percentile(s.round_trip_s, 0.99) << "\n"
      << "round_trip_p999_s " << Percentile(s.round_trip_s, 0.999) << "\n"
      << "step_cpu_median_s " << Percentile(s.step_cpu_s, 0.5) << "\n"
      << "step_cpu_p99_s " << Percentile(s.step_cpu_s, 0.99) << "\n"
      << "step_cpu_p999_s " << Percentile(s.step_cpu_s, 0.999) << "\n";
  // Wall-time stages of one lock-step cycle (with the round trip above they add up to a cycle).
  for (const auto& [name, v] :
       {std::pair{"publish", &s.publish_wall_s}, std::pair{"apply", &s.apply_wall_s},
        std::pair{"step_wall", &s.step_wall_s}}) {
    out << name << "_median_s " << Percentile(*v, 0.5) << "\n"
        << name << "_p99_s " << Percentile(*v, 0.99) << "\n";
  }
}

/// The command line.
struct Args {
  std::string urdf_path = std::string(RWBC_CONFIG_DIR) + "/robots/justin/justin.urdf";
  std::string model_path = std::string(RWBC_CONFIG_DIR) + "/robots/justin/model.yaml";
  std::string plant_path = std::string(RWBC_CONFIG_DIR) + "/robots/justin/plant.yaml";
  std::string robot_dir;
  std::string stats_path;
  rwbc::plant::NodeOptions options;
  std::int64_t lockstep_timeout_ms = 0;
};

/// Parses the command line into \p a. \return nullopt to go on, else the exit code.
std::optional<int> ParseArgs(int argc, char** argv, Args& a) {
  CLI::App app{
      "rwbc-plant: ODE simulation of the robot behind its hardware interface over DDS.\n"
      "Publishes rwbc/plant/sensors (one SensorState per step), rwbc/plant/description (latched:\n"
      "joint order), rwbc/plant/obstacles, and the debug topics rwbc/plant/ground_truth and\n"
      "rwbc/plant/contacts; reads rwbc/plant/command and rwbc/plant/disturbance. The DDS profile\n"
      "is $FASTRTPS_DEFAULT_PROFILES_FILE, else config/dds/loopback.xml. Brakes whenever valid,\n"
      "timely commands are missing. SIGINT/SIGTERM end it cleanly (exit code 0).",
      "rwbc-plant"};
  CLI::Option* urdf_option =
      app.add_option("--urdf", a.urdf_path, "robot URDF")->capture_default_str();
  CLI::Option* model_option =
      app.add_option("--model", a.model_path,
                     "model.yaml (couplings, position joints, wheel modules)")
          ->capture_default_str();
  CLI::Option* config_option =
      app.add_option("--config", a.plant_path, "plant.yaml (physics, world, initial pose, clock)")
          ->capture_default_str();
  app.add_option("--robot", a.robot_dir,
                 "robot package folder: its plant.yaml, and the URDF and model.yaml its "
                 "service.yaml names (instead of --urdf, --model and --config)")
      ->excludes(urdf_option)
      ->excludes(model_option)
      ->excludes(config_option);
  app.add_option("--domain", a.options.domain_id, "DDS domain id (0..232)")
      ->check(CLI::Range(0, 232))
      ->capture_default_str();
  app.add_option("--namespace", a.options.robot_namespace, "robot namespace (topic prefix)");
  app.add_flag("--lockstep", a.options.lockstep,
               "step only when the command answering the last sensor sample arrived");
  app.add_option("--lockstep-timeout-ms", a.lockstep_timeout_ms,
                 "lock-step: brake and step after this long without the command "
                 "(default: plant.yaml lockstep.timeout_ms)")
      ->check(CLI::Range(std::int64_t{1}, std::int64_t{600000}));
  app.add_option("--steps", a.options.max_steps, "stop after N steps (0 = run until stopped)")
      ->capture_default_str();
  app.add_option("--stats-file", a.stats_path,
                 "write run statistics (steps, real-time factor, round trip, step time) here");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  return std::nullopt;
}

}  // namespace

int main(int argc, char** argv) {
  Args args;
  if (const std::optional<int> code = ParseArgs(argc, argv, args)) return *code;
  std::string& urdf_path = args.urdf_path;
  std::string& model_path = args.model_path;
  std::string& plant_path = args.plant_path;
  const std::string& robot_dir = args.robot_dir;
  const std::string& stats_path = args.stats_path;
  rwbc::plant::NodeOptions& options = args.options;
  const std::int64_t lockstep_timeout_ms = args.lockstep_timeout_ms;

  spdlog::set_default_logger(spdlog::stderr_color_mt("rwbc-plant"));
  spdlog::set_pattern("[%H:%M:%S.%e] [rwbc-plant] [%l] %v");
  InstallSignalHandlers();

  try {
    const std::string ns_error = rwbc::dds::ValidateNamespace(options.robot_namespace);
    if (!ns_error.empty()) throw std::runtime_error("--namespace: " + ns_error);
    if (!robot_dir.empty()) {
      const rwbc::config::RobotPackage package = rwbc::config::FindRobotPackage(robot_dir);
      urdf_path = package.urdf;
      model_path = package.model;
      plant_path = package.plant_yaml;
    }
    const rwbc::plant::PlantProcessConfig config =
        rwbc::plant::LoadPlantProcessConfig(plant_path, model_path);
    options.lockstep_timeout_ms =
        lockstep_timeout_ms > 0 ? lockstep_timeout_ms : config.lockstep_timeout_ms;
    options.urdf_text = ReadText(urdf_path);
    std::unique_ptr<rwbc::plant_sim::Plant> sim;
    try {
      sim = rwbc::plant_sim::LoadPlant(urdf_path, config.sim);
    } catch (const rwbc::plant_sim::PlantError& e) {
      throw std::runtime_error("cannot build the plant from " + urdf_path + " with " + plant_path +
                               " and " + model_path + ": " + e.what());
    }
    for (const std::string& w : sim->warnings()) spdlog::debug("plant: {}", w);

    const rwbc::plant::RunStats stats = rwbc::plant::RunPlant(*sim, config, options, g_stop);
    spdlog::info(
        "stopped after {} steps: sim {:.3f} s in {:.3f} s wall (x{:.2f}), {} braked, {} "
        "commands rejected, {} undecodable samples dropped, {} lock-step timeouts, {} real-time "
        "overruns",
        stats.steps, stats.sim_time_s, stats.wall_time_s,
        stats.wall_time_s > 0 ? stats.sim_time_s / stats.wall_time_s : 0.0, stats.braked_steps,
        stats.rejected_commands, stats.undecodable_samples, stats.lockstep_timeouts,
        stats.realtime_overruns);
    if (!stats_path.empty()) WriteStats(stats, stats_path);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rwbc-plant: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
