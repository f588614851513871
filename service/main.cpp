// rwbc-service: the whole-body controller served over DDS. See service/include/rwbc/service/
// service.hpp for the topics, config/robots/justin/service.yaml for the configuration.
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <csignal>
#include <cstdio>
#include <exception>
#include <optional>
#include <string>

#include "rwbc/config/robot_config.hpp"
#include "rwbc/dds/topic_name.hpp"
#include "rwbc/service/config.hpp"
#include "rwbc/service/service.hpp"

int main(int argc, char** argv) {
  std::string config_path = std::string(RWBC_CONFIG_DIR) + "/robots/justin/service.yaml";
  std::string robot_dir;
  std::optional<std::uint32_t> domain;
  std::optional<std::string> robot_namespace;
  std::optional<double> watchdog_ms;

  CLI::App app{
      "rwbc-service: the whole-body controller of Dietrich et al. 2012 over DDS.\n"
      "Reads rwbc/plant/sensors, rwbc/plant/description, rwbc/command, rwbc/goal/tcp,\n"
      "rwbc/goal/posture and rwbc/gains/update; writes rwbc/plant/command, rwbc/state,\n"
      "rwbc/diagnostics, rwbc/goal/status, rwbc/gains/status, rwbc/status and\n"
      "rwbc/robot_description (every name prefixed by the robot namespace). The DDS profile is\n"
      "$FASTRTPS_DEFAULT_PROFILES_FILE, else config/dds/loopback.xml. Starts INACTIVE (the plant\n"
      "brakes); send ACTIVATE on rwbc/command. SIGINT/SIGTERM end it cleanly (exit code 0); a bad\n"
      "configuration exits with code 2 and the file, key and reason.",
      "rwbc-service"};
  CLI::Option* config_option =
      app.add_option("--config", config_path,
                     "service.yaml (paths, namespace, rates, watchdog, goals)")
          ->capture_default_str();
  app.add_option("--robot", robot_dir,
                 "robot package folder: its service.yaml (instead of --config)")
      ->excludes(config_option);
  app.add_option("--domain", domain, "DDS domain id (0..232), overrides service.yaml")
      ->check(CLI::Range(0, 232));
  app.add_option("--namespace", robot_namespace,
                 "robot namespace (topic prefix), overrides "
                 "service.yaml");
  app.add_option("--watchdog-ms", watchdog_ms, "sensor watchdog in ms, overrides service.yaml")
      ->check(CLI::Range(2.0, 60000.0));
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }

  spdlog::set_default_logger(spdlog::stderr_color_mt("rwbc-service"));
  spdlog::set_pattern("[%H:%M:%S.%e] [rwbc-service] [%l] %v");

  // Block the stop signals in every thread (DDS threads inherit the mask); this thread waits for
  // them with sigwait, so no handler runs at all.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);

  try {
    if (!robot_dir.empty()) config_path = rwbc::config::FindRobotPackage(robot_dir).service_yaml;
    rwbc::service::ServiceConfig config = rwbc::service::LoadServiceConfig(config_path);
    if (domain) config.domain_id = *domain;
    if (robot_namespace) {
      if (const std::string why = rwbc::dds::ValidateNamespace(*robot_namespace); !why.empty()) {
        throw std::invalid_argument("--namespace '" + *robot_namespace + "': " + why);
      }
      config.robot_namespace = *robot_namespace;
    }
    if (watchdog_ms) config.watchdog_timeout_s = *watchdog_ms * 1e-3;
    rwbc::service::Service service(config);
    service.Start();
    int signal = 0;
    sigwait(&stop_signals, &signal);
    spdlog::info("signal {}: stopping", signal);
    service.Stop();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rwbc-service: error: %s\n", e.what());
    return 2;
  }
  return 0;
}
