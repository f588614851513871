// service.yaml and controller.yaml loaders: the shipped files load; errors name file, key, value.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "rwbc/service/config.hpp"

namespace {

using rwbc::service::LoadServiceConfig;
using rwbc::service::ParseControllerParameters;
using rwbc::service::ServiceConfigError;

const std::string kDir = std::string(RWBC_CONFIG_DIR) + "/robots/justin";

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const ServiceConfigError& e) {
    return e.what();
  }
  return "";
}

/// A service.yaml next to the shipped robot files (paths relative to it work).
class TempServiceYaml {
 public:
  explicit TempServiceYaml(const std::string& extra) {
    path_ = (std::filesystem::temp_directory_path() /
             ("rwbc_service_yaml_" + std::to_string(::getpid()) + ".yaml"))
                .string();
    std::ofstream(path_) << "urdf: " << kDir << "/justin.urdf\nmodel: " << kDir
                         << "/model.yaml\ncollision: " << kDir
                         << "/collision.yaml\ncontroller: " << kDir << "/controller.yaml\n"
                         << extra;
  }
  ~TempServiceYaml() { std::filesystem::remove(path_); }
  TempServiceYaml(const TempServiceYaml&) = delete;
  TempServiceYaml& operator=(const TempServiceYaml&) = delete;
  TempServiceYaml(TempServiceYaml&&) = delete;
  TempServiceYaml& operator=(TempServiceYaml&&) = delete;
  [[nodiscard]] const std::string& path() const { return path_; }

 private:
  std::string path_;
};

TEST(ServiceConfig, ShippedFileLoads) {
  const auto c = LoadServiceConfig(kDir + "/service.yaml");
  EXPECT_EQ(c.urdf_path, kDir + "/justin.urdf");
  EXPECT_DOUBLE_EQ(c.watchdog_timeout_s, 0.03);
  EXPECT_FALSE(c.resume_on_recovery);
  EXPECT_DOUBLE_EQ(c.state_rate_hz, 100.0);
  EXPECT_DOUBLE_EQ(c.goals.max_distance_m, 2.5);
}

TEST(ServiceConfig, ErrorsNameFileKeyAndValue) {
  {
    TempServiceYaml y("watchdog: {timeout_ms: -3}\n");
    const std::string e = ErrorOf([&] { LoadServiceConfig(y.path()); });
    EXPECT_NE(e.find("watchdog.timeout_ms = -3"), std::string::npos) << e;
    EXPECT_NE(e.find(y.path()), std::string::npos) << e;
  }
  // Values that parse but would break the loop: a watchdog below the 2 ms poll or beyond the
  // command line's 60 s (1e13 ms overflowed the clock's nanoseconds), rates that overflow the
  // publishing period.
  for (const char* bad : {"watchdog: {timeout_ms: 1}\n", "watchdog: {timeout_ms: 1e13}\n",
                          "rates: {status_hz: 1e-300}\n", "rates: {state_hz: 1e9}\n"}) {
    TempServiceYaml y(bad);
    const std::string e = ErrorOf([&] { LoadServiceConfig(y.path()); });
    EXPECT_NE(e.find("expected a number in ["), std::string::npos) << bad << ": " << e;
  }
  {
    TempServiceYaml y("watchdog: {timeout_ms: 1e13}\n");
    const std::string e = ErrorOf([&] { LoadServiceConfig(y.path()); });
    EXPECT_NE(e.find("watchdog.timeout_ms"), std::string::npos) << e;
    EXPECT_NE(e.find("[2, 60000]"), std::string::npos) << e;
  }
  {
    TempServiceYaml y("rates: {state_hz: 10, bogus: 1}\n");
    const std::string e = ErrorOf([&] { LoadServiceConfig(y.path()); });
    EXPECT_NE(e.find("rates.bogus"), std::string::npos) << e;
  }
  {
    TempServiceYaml y("robot_namespace: \"9bad\"\n");
    EXPECT_NE(ErrorOf([&] { LoadServiceConfig(y.path()); }).find("robot_namespace"),
              std::string::npos);
  }
  {
    TempServiceYaml y("goals: {min_duration_s: 5, max_duration_s: 1}\n");
    EXPECT_NE(ErrorOf([&] { LoadServiceConfig(y.path()); }).find("goals.min_duration_s"),
              std::string::npos);
  }
  // An instant stiffness step into gravity compensation (or of a task's weight) is refused.
  for (const char* bad : {"ramps: {mode_s: 0}\n", "ramps: {task_s: 0.01}\n"}) {
    TempServiceYaml y(bad);
    const std::string e = ErrorOf([&] { LoadServiceConfig(y.path()); });
    EXPECT_NE(e.find("expected a number in [0.05, 60] (a shorter ramp is a torque step)"),
              std::string::npos)
        << bad << ": " << e;
  }
  const std::string missing = ErrorOf([] { LoadServiceConfig("/nonexistent/service.yaml"); });
  EXPECT_NE(missing.find("/nonexistent/service.yaml"), std::string::npos) << missing;
}

TEST(ServiceConfig, HierarchySection) {
  const auto shipped = LoadServiceConfig(kDir + "/service.yaml");
  EXPECT_EQ(shipped.hierarchy.projector, rwbc::core::ProjectorType::kDynamicallyConsistent);
  EXPECT_TRUE(shipped.hierarchy.limits_above_tcp);
  EXPECT_TRUE(shipped.hierarchy.manipulability_constraint);
  EXPECT_FALSE(shipped.hierarchy.nullspace_velocity_damping);
  {
    TempServiceYaml y(
        "hierarchy: {projector: static, limits_above_tcp: false, manipulability_constraint: "
        "false, nullspace_velocity_damping: true}\n");
    const auto c = LoadServiceConfig(y.path());
    EXPECT_EQ(c.hierarchy.projector, rwbc::core::ProjectorType::kStatic);
    EXPECT_FALSE(c.hierarchy.limits_above_tcp);
    EXPECT_FALSE(c.hierarchy.manipulability_constraint);
    EXPECT_TRUE(c.hierarchy.nullspace_velocity_damping);
  }
  {
    TempServiceYaml y("hierarchy: {projector: dynamic}\n");
    const std::string e = ErrorOf([&] { LoadServiceConfig(y.path()); });
    EXPECT_NE(e.find("hierarchy.projector"), std::string::npos) << e;
    EXPECT_NE(e.find("dynamically_consistent, static or none"), std::string::npos) << e;
  }
  {
    TempServiceYaml y("hierarchy: {nullspace_velocity_damping: 3}\n");
    const std::string e = ErrorOf([&] { LoadServiceConfig(y.path()); });
    EXPECT_NE(e.find("hierarchy.nullspace_velocity_damping"), std::string::npos) << e;
  }
  EXPECT_FALSE(shipped.hierarchy.energy_tank);
  {
    TempServiceYaml y("hierarchy: {energy_tank: true}\n");
    EXPECT_TRUE(LoadServiceConfig(y.path()).hierarchy.energy_tank);
  }
  {
    TempServiceYaml y("hierarchy: {energy_tank: true, nullspace_velocity_damping: true}\n");
    const std::string e = ErrorOf([&] { LoadServiceConfig(y.path()); });
    EXPECT_NE(e.find("hierarchy.energy_tank"), std::string::npos) << e;
    EXPECT_NE(e.find("exclude each other"), std::string::npos) << e;
  }
  {
    TempServiceYaml y("hierarchy: {projecter: static}\n");
    EXPECT_NE(ErrorOf([&] { LoadServiceConfig(y.path()); }).find("hierarchy.projecter"),
              std::string::npos);
  }
}

TEST(ServiceConfig, ControlThreadPriority) {
  EXPECT_EQ(LoadServiceConfig(kDir + "/service.yaml").control_thread_priority, 50);
  {
    TempServiceYaml y("");
    EXPECT_EQ(LoadServiceConfig(y.path()).control_thread_priority, 0)
        << "without the key: the default scheduler";
  }
  {
    TempServiceYaml y("control_thread: {priority: 0}\n");
    EXPECT_EQ(LoadServiceConfig(y.path()).control_thread_priority, 0);
  }
  {
    TempServiceYaml y("control_thread: {priority: 99}\n");
    EXPECT_EQ(LoadServiceConfig(y.path()).control_thread_priority, 99);
  }
  // Values as they read in the file: numbers bare, strings quoted.
  for (const char* bad : {"100", "-1", "12.5", "\"high\""}) {
    TempServiceYaml y(std::string("control_thread: {priority: ") + bad + "}\n");
    const std::string e = ErrorOf([&] { LoadServiceConfig(y.path()); });
    EXPECT_NE(e.find(std::string("control_thread.priority = ") + bad), std::string::npos) << e;
  }
  {
    TempServiceYaml y("control_thread: {prio: 10}\n");
    EXPECT_NE(ErrorOf([&] { LoadServiceConfig(y.path()); }).find("control_thread.prio"),
              std::string::npos);
  }
}

TEST(ServiceConfig, MissingRobotFileIsNamed) {
  const std::string path =
      (std::filesystem::temp_directory_path() / "rwbc_bad_paths.yaml").string();
  std::ofstream(path) << "urdf: nowhere.urdf\n";
  const std::string e = ErrorOf([&] { LoadServiceConfig(path); });
  std::filesystem::remove(path);
  EXPECT_NE(e.find("urdf = \"nowhere.urdf\""), std::string::npos) << e;
  EXPECT_NE(e.find("(line 1)"), std::string::npos) << e;
  EXPECT_NE(e.find("no such file"), std::string::npos) << e;
}

TEST(ControllerParameters, ShippedFileEqualsDefaults) {
  const auto set = rwbc::service::LoadControllerParameters(kDir + "/controller.yaml");
  EXPECT_EQ(set.values, rwbc::core::ParameterSet::Defaults().values);
}

TEST(ControllerParameters, ValuesAreApplied) {
  const auto set =
      ParseControllerParameters("cartesian:\n  right:\n    stiffness_translational: 800\n", "x");
  EXPECT_EQ(set[rwbc::core::ParamId::kCartesianRightStiffnessTranslational], 800.0);
}

TEST(ControllerParameters, UnknownNameOutOfRangeAndNonNumberAreErrors) {
  std::string e = ErrorOf([] {
    ParseControllerParameters("cartesian:\n  right:\n    stifness: 800\n", "controller.yaml");
  });
  EXPECT_NE(e.find("controller.yaml: cartesian.right.stifness"), std::string::npos) << e;
  EXPECT_NE(e.find("unknown parameter"), std::string::npos) << e;
  e = ErrorOf([] { ParseControllerParameters("posture: {stiffness: -1}\n", "c.yaml"); });
  EXPECT_NE(e.find("posture.stiffness = -1"), std::string::npos) << e;
  e = ErrorOf([] { ParseControllerParameters("posture: {stiffness: soft}\n", "c.yaml"); });
  EXPECT_NE(e.find("expected a finite number"), std::string::npos) << e;
  e = ErrorOf([] { ParseControllerParameters("posture: [1, 2\n", "c.yaml"); });
  EXPECT_NE(e.find("c.yaml: YAML syntax error at line 2"), std::string::npos) << e;
}

}  // namespace
