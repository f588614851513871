// rwbc-model init: the starter package it writes for Justin's URDF and for the third-party URDFs
// of RWBC_SHARED_DIR loads with the service's and the plant's own loaders (the service core is
// built from it, the ODE plant too), and what it derived matches the shipped packages: the arm
// joints, Justin's planar base and wheel modules; hulls on every arm link, adjacent pairs
// excluded, 0 < m0 < the manipulability at the start pose. PR2's casters (two wheels on one
// steer axis) are found and reported as not supported. A bad --tcp fails naming it.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "model_init.hpp"
#include "plant_yaml.hpp"
#include "rwbc/config/robot_config.hpp"
#include "rwbc/core/common/params.hpp"
#include "rwbc/core/model/algorithms.hpp"
#include "rwbc/core/tasks/manipulability_task.hpp"
#include "rwbc/plant_sim/plant.hpp"
#include "rwbc/service/config.hpp"
#include "rwbc/service/outbox.hpp"
#include "rwbc/service/service_core.hpp"
#include "shared_models.hpp"

namespace {

namespace fs = std::filesystem;
using rwbc::tools::InitOptions;
using rwbc::tools::StarterPackage;

const std::string kRobots = std::string(RWBC_CONFIG_DIR) + "/robots/";

/// Discards every message: ServiceCore is built only to see that the package configures it.
struct NullOutbox final : rwbc::service::Outbox {
  void Actuator(const rwbc::ActuatorCommand&) override {}
  void State(const rwbc::RobotState&) override {}
  void Diagnostics(const rwbc::Diagnostics&) override {}
  void GoalStatus(const rwbc::GoalStatus&) override {}
  void Status(rwbc::ServiceStatus&) override {}
  void GainStatus(const rwbc::GainStatus&) override {}
  void Description(const rwbc::RobotDescription&) override {}
};

std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// The package init writes for \p urdf with \p tcps ("NAME=FRAME"), in a fresh folder.
struct Generated {
  StarterPackage derived;
  std::string dir;
};

Generated Init(const std::string& urdf, const std::vector<std::string>& tcps,
               const std::string& name) {
  InitOptions o;
  o.urdf = urdf;
  for (const std::string& t : tcps) {
    rwbc::tools::InitTcp tcp;
    EXPECT_EQ(rwbc::tools::ParseTcpOption(t, tcp), "");
    o.tcps.push_back(tcp);
  }
  Generated g{rwbc::tools::DeriveStarterPackage(o),
              (fs::path(testing::TempDir()) / ("rwbc_model_init_" + name)).string()};
  fs::remove_all(g.dir);
  rwbc::tools::WriteStarterPackage(g.derived, g.dir);
  return g;
}

/// Loads \p dir as rwbc-service and rwbc-plant do and checks it against the shipped package
/// \p shipped (its arm_joints) and the properties every generated package has.
void CheckPackage(const Generated& g, const std::string& shipped) {
  SCOPED_TRACE(g.dir);
  const rwbc::config::RobotPackage package = rwbc::config::FindRobotPackage(g.dir);
  const rwbc::service::ServiceConfig service =
      rwbc::service::LoadServiceConfig(package.service_yaml);
  NullOutbox out;
  EXPECT_NO_THROW(rwbc::service::ServiceCore core(service, out));
  const rwbc::plant::PlantProcessConfig plant =
      rwbc::plant::LoadPlantProcessConfig(package.plant_yaml, package.model);
  EXPECT_NO_THROW(rwbc::plant_sim::LoadPlant(package.urdf, plant.sim));

  const rwbc::core::Model model = rwbc::core::Model::FromUrdfFile(
      service.urdf_path, rwbc::config::LoadModelOptions(service.model_path, true));
  const auto description = rwbc::config::LoadRobotDescriptionConfig(service.model_path);
  const auto reference =
      rwbc::config::LoadRobotDescriptionConfig(kRobots + shipped + "/model.yaml");
  ASSERT_EQ(description.arm_joints.size(), reference.arm_joints.size());
  for (std::size_t a = 0; a < reference.arm_joints.size(); ++a) {
    EXPECT_EQ(description.arm_joints[a].name, reference.arm_joints[a].name);
    EXPECT_EQ(description.arm_joints[a].joints, reference.arm_joints[a].joints);
  }
  const rwbc::core::CollisionModel collision =
      rwbc::config::LoadCollisionModel(service.collision_path, model);
  for (const auto& arm : description.arm_joints) {
    for (const std::string& j : arm.joints) {
      const int body = model.coordinate_body(model.CoordinateIndex(j));
      const bool covered =
          std::any_of(collision.hulls.begin(), collision.hulls.end(),
                      [&](const auto& h) { return model.frame(h.frame).body == body; });
      EXPECT_TRUE(covered) << "no hull on the body of " << j;
    }
  }
  int adjacent = 0;
  for (int i = 0; i < static_cast<int>(collision.hulls.size()); ++i) {
    for (int k = 0; k < static_cast<int>(collision.hulls.size()); ++k) {
      const int bi = model.frame(collision.hulls[i].frame).body;
      const int bk = model.frame(collision.hulls[k].frame).body;
      if (bi == 0 || model.parent(bi) != bk) continue;
      ++adjacent;
      EXPECT_TRUE(collision.IsExcluded(i, k))
          << collision.hulls[i].name << " and " << collision.hulls[k].name << " are adjacent";
    }
  }
  EXPECT_GT(adjacent, 0);

  // m0 from controller.yaml, against each arm's manipulability at plant.yaml's start pose.
  const rwbc::core::ParameterSet params =
      rwbc::service::LoadControllerParameters(service.controller_path);
  const double m0 = params[rwbc::core::ParamId::kManipulabilityThreshold];
  EXPECT_GT(m0, 0.0);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(model.nv());
  for (const auto& [joint, value] : plant.sim.initial_positions) {
    if (const auto k = model.FindCoordinate(joint)) q(*k) = value;
  }
  rwbc::core::Workspace ws(model);
  rwbc::core::ForwardKinematics(model, ws, q);
  for (std::size_t a = 0; a < description.arm_joints.size(); ++a) {
    std::vector<int> arm;
    for (const std::string& j : description.arm_joints[a].joints) {
      arm.push_back(model.CoordinateIndex(j));
    }
    rwbc::core::Matrix6Xd J(6, model.nv());
    rwbc::core::ComputeFrameJacobian(model, ws, model.FrameIndex(description.tcp_frames[a].frame),
                                     J);
    Eigen::VectorXd grad(model.nv());
    const double m = rwbc::core::ManipulabilityTask::Manipulability(
        J, arm, params[rwbc::core::ParamId::kManipulabilityLengthScale], grad);
    EXPECT_LT(m0, m) << description.arm_joints[a].name << " arm at the start pose";
  }
}

TEST(ModelInit, JustinPackageLoadsAndMatchesTheShippedBase) {
  const Generated g =
      Init(kRobots + "justin/justin.urdf", {"right=right_tcp", "left=left_tcp"}, "justin");
  CheckPackage(g, "justin");
  const auto generated = rwbc::config::LoadRobotDescriptionConfig(g.dir + "/model.yaml");
  const auto shipped = rwbc::config::LoadRobotDescriptionConfig(kRobots + "justin/model.yaml");
  EXPECT_EQ(generated.base_joints, shipped.base_joints);
  ASSERT_EQ(generated.base_wheels.size(), shipped.base_wheels.size());
  for (std::size_t i = 0; i < shipped.base_wheels.size(); ++i) {
    const auto& a = generated.base_wheels[i];
    const auto& b = shipped.base_wheels[i];
    EXPECT_EQ(a.name, b.name);
    EXPECT_EQ(a.leg_joint, b.leg_joint);
    EXPECT_EQ(a.steer_joint, b.steer_joint);
    EXPECT_EQ(a.wheel_joint, b.wheel_joint);
    EXPECT_NEAR((a.nominal_xy_B - b.nominal_xy_B).norm(), 0.0, 1e-3) << a.name;
    EXPECT_DOUBLE_EQ(a.wheel_radius, b.wheel_radius) << a.name;
  }
  const auto shipped_locked = rwbc::config::LoadModelOptions(kRobots + "justin/model.yaml", true);
  const auto locked = rwbc::config::LoadModelOptions(g.dir + "/model.yaml", true);
  EXPECT_EQ(locked.locked_joints.size(), shipped_locked.locked_joints.size());
}

class SharedModelInit : public ::testing::Test {
 protected:
  void SetUp() override { RWBC_SKIP_WITHOUT_SHARED_MODELS(); }
};

// Given as ${RWBC_SHARED_DIR}/models/..., the URDF path stays so in service.yaml (as the shipped
// packages name it) and the service expands it.
TEST_F(SharedModelInit, Iiwa14FromAPathWithAVariable) {
  const std::string shared = fs::path(rwbc::test::SharedModelsDir()).parent_path().string();
  setenv("RWBC_SHARED_DIR", shared.c_str(), 1);
  const Generated g = Init("${RWBC_SHARED_DIR}/models/drake_iiwa14_spheres_collision.urdf",
                           {"right=iiwa_link_ee"}, "iiwa14");
  CheckPackage(g, "iiwa14");
  EXPECT_NE(ReadText(g.dir + "/service.yaml")
                .find("urdf: \"${RWBC_SHARED_DIR}/models/drake_iiwa14_spheres_collision.urdf\""),
            std::string::npos);
}

TEST_F(SharedModelInit, PandaWithItsMimicFinger) {
  const Generated g =
      Init(rwbc::test::SharedModel("erd_panda_collision.urdf"), {"right=panda_hand_tcp"}, "panda");
  CheckPackage(g, "panda");
  // The second finger mimics the first: one hand coordinate, the mimic named in a comment.
  EXPECT_EQ(g.derived.arms[0].hand_joints, std::vector<std::string>{"panda_finger_joint1"});
  EXPECT_NE(ReadText(g.dir + "/model.yaml").find("panda_finger_joint2 mimics panda_finger_joint1"),
            std::string::npos);
}

TEST_F(SharedModelInit, Baxter) {
  CheckPackage(Init(rwbc::test::SharedModel("erd_baxter.urdf"),
                    {"right=right_gripper", "left=left_gripper"}, "baxter"),
               "baxter");
}

TEST_F(SharedModelInit, Pr2CastersAreFoundAndReportedUnsupported) {
  const Generated g = Init(rwbc::test::SharedModel("pr2_common_pr2.urdf"),
                           {"right=r_gripper_tool_frame", "left=l_gripper_tool_frame"}, "pr2");
  ASSERT_EQ(g.derived.wheels.size(), 4u);
  for (const auto& m : g.derived.wheels) {
    EXPECT_EQ(m.wheel_joints.size(), 2u) << m.name;
    EXPECT_FALSE(m.Supported()) << m.name;
    EXPECT_GT(m.wheel_radius, 0.0) << m.name;
  }
  const std::string model_yaml = ReadText(g.dir + "/model.yaml");
  EXPECT_NE(model_yaml.find("the controller does not support yet"), std::string::npos);
  // What is not supported is left out of base_wheels, so the file still loads.
  EXPECT_TRUE(rwbc::config::LoadRobotDescriptionConfig(g.dir + "/model.yaml").base_wheels.empty());
}

TEST(ModelInit, ATcpFrameNotInTheUrdfFailsNamingIt) {
  InitOptions o;
  o.urdf = kRobots + "justin/justin.urdf";
  o.tcps = {{"right", "no_such_frame"}};
  try {
    (void)rwbc::tools::DeriveStarterPackage(o);
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("'no_such_frame'"), std::string::npos) << e.what();
  }
}

TEST(ModelInit, ATcpNameWithoutAControllerSlotFailsNamingTheLimit) {
  InitOptions o;
  o.urdf = kRobots + "justin/justin.urdf";
  o.tcps = {{"middle", "right_tcp"}};
  try {
    (void)rwbc::tools::DeriveStarterPackage(o);
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("right and left"), std::string::npos) << e.what();
  }
  o.tcps = {{"right", "right_tcp"}, {"left", "left_tcp"}, {"left", "right_tcp"}};
  EXPECT_THROW((void)rwbc::tools::DeriveStarterPackage(o), std::runtime_error);
}

}  // namespace
