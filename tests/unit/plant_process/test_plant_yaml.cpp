// plant.yaml + model.yaml → PlantProcessConfig: the shipped files, and path-level errors.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <string>

#include "plant_yaml.hpp"

namespace rwbc::plant {
namespace {

const std::string kDir = std::string(RWBC_CONFIG_DIR) + "/robots/justin";

std::string Read(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string ErrorOf(const std::string& plant_yaml) {
  try {
    ParsePlantProcessConfig(plant_yaml, "plant.yaml", Read(kDir + "/model.yaml"), "model.yaml");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "no error";
}

TEST(PlantYaml, ShippedJustinFilesLoad) {
  const PlantProcessConfig c = LoadPlantProcessConfig(kDir + "/plant.yaml", kDir + "/model.yaml");
  EXPECT_EQ(c.robot_name, "justin");
  EXPECT_EQ(c.sim.solver, plant_sim::Solver::kWorldStep);
  EXPECT_EQ(c.sim.quickstep_iterations, 50);
  ASSERT_EQ(c.sim.decoupled_joints.size(), 8U);
  EXPECT_EQ(c.sim.decoupled_joints[4], "left_hand_finger_1_joint_1");
  EXPECT_DOUBLE_EQ(c.sim.time_step_s, 0.001);
  ASSERT_EQ(c.sim.world_objects.size(), 2U);
  EXPECT_EQ(c.sim.world_objects[0].name, "table");
  EXPECT_NEAR(c.sim.world_objects[1].X_WO.translation().x(), 1.45, 1e-12);
  ASSERT_EQ(c.sim.wheel_modules.size(), 4U);
  EXPECT_EQ(c.wheel_module_names, (std::vector<std::string>{"fl", "fr", "rl", "rr"}));
  EXPECT_DOUBLE_EQ(c.sim.wheel_modules[2].wheel_radius_m, 0.08);
  EXPECT_DOUBLE_EQ(c.sim.wheel_modules[0].steering_rate_limit_rad_per_s, 5.0);
  ASSERT_EQ(c.sim.position_joints.size(), 2U);
  EXPECT_EQ(c.sim.position_joints[0].joint, "neck_joint_1");
  ASSERT_EQ(c.sim.couplings.size(), 1U);
  EXPECT_EQ(c.sim.couplings[0].terms.size(), 2U);
  EXPECT_DOUBLE_EQ(c.command_max_age_s, 0.02);
  EXPECT_EQ(c.lockstep_timeout_ms, 100);
  EXPECT_EQ(c.lockstep_spin_us, 300);
  EXPECT_EQ(c.ground_truth_links.size(), 4U);
}

TEST(PlantYaml, ErrorsNameFileKeyValueAndExpectation) {
  EXPECT_EQ(ErrorOf("solver: {iters: 3}\n"),
            "plant.yaml: solver.iters: unknown key (expected one of: type, iterations, erp, cfm) "
            "(line 1)");
  EXPECT_EQ(ErrorOf("time_step_s: 0.5\n"),
            "plant.yaml: time_step_s = 0.5: expected a number >= 1e-05 and <= 0.01 (line 1)");
  EXPECT_EQ(ErrorOf("floor: maybe\n"),
            "plant.yaml: floor = \"maybe\": expected true or false (line 1)");
  EXPECT_EQ(ErrorOf("realtime: {command_max_age_s: 0}\n"),
            "plant.yaml: realtime.command_max_age_s = 0: expected a number > 0 and <= 10 (line 1)");
  EXPECT_NE(ErrorOf("world_objects:\n  - {name: c, shape: capsule, radius_m: 0.1, position_m: "
                    "[0, 0, 1]}\n")
                .find("world_objects[0].length_m = null: expected it for shape capsule"),
            std::string::npos);
  EXPECT_NE(ErrorOf("world_objects:\n  - {name: b, shape: sphere, radius_m: 0.1, position_m: [0, "
                    "0]}\n")
                .find("world_objects[0].position_m = [0, 0]: expected a list of 3 numbers"),
            std::string::npos);
  EXPECT_NE(ErrorOf("").find("expected a map (empty file?)"), std::string::npos);
  EXPECT_NE(ErrorOf("ground_truth_links: [a, '']\n").find("ground_truth_links[1]"),
            std::string::npos);
}

TEST(PlantYaml, ModelYamlErrorsNameModelYaml) {
  try {
    ParsePlantProcessConfig("{}", "plant.yaml", "base_wheels: [{name: fl}]", "model.yaml");
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    // model.yaml goes through the service's parser (rwbc::config::ParseModelYaml): one parser.
    EXPECT_NE(std::string(e.what()).find("model.yaml: base_wheels[0]: missing key \"leg_joint\""),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace rwbc::plant
