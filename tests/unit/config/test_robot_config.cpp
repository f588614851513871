// Tests of the robot configuration loaders against the shipped Justin files and bad YAMLs.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <string>

#include "rwbc/config/config_error.hpp"
#include "rwbc/config/robot_config.hpp"
#include "rwbc/core/collision/collision_model.hpp"
#include "rwbc/core/model/model.hpp"

namespace rwbc::config {
namespace {

const std::string kJustinDir = std::string(RWBC_CONFIG_DIR) + "/robots/justin";
const std::string kCollisionData = std::string(RWBC_TEST_DATA_DIR) + "/collision";

const core::Model& JustinPlantModel() {
  static const core::Model model = core::Model::FromUrdfFile(
      kJustinDir + "/justin.urdf", LoadModelOptions(kJustinDir + "/model.yaml", false));
  return model;
}

const core::Model& JustinControllerModel() {
  static const core::Model model = core::Model::FromUrdfFile(
      kJustinDir + "/justin.urdf", LoadModelOptions(kJustinDir + "/model.yaml", true));
  return model;
}

/// The message of the ConfigError that loading `file` throws ("" if none).
std::string CollisionError(const std::string& file) {
  try {
    static_cast<void>(LoadCollisionModel(kCollisionData + "/" + file, JustinPlantModel()));
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(ModelYaml, CouplingAndLockedJoints) {
  const core::ModelOptions controller = LoadModelOptions(kJustinDir + "/model.yaml", true);
  ASSERT_EQ(controller.couplings.size(), 1u);
  const core::JointCoupling& c = controller.couplings[0];
  EXPECT_EQ(c.joint, "torso_joint_4");
  EXPECT_DOUBLE_EQ(c.offset, 0.0);
  ASSERT_EQ(c.terms.size(), 2u);
  EXPECT_EQ(c.terms[0].source, "torso_joint_2");
  EXPECT_DOUBLE_EQ(c.terms[0].multiplier, -1.0);
  EXPECT_EQ(c.terms[1].source, "torso_joint_3");
  EXPECT_DOUBLE_EQ(c.terms[1].multiplier, -1.0);
  ASSERT_EQ(controller.locked_joints.size(), 12u);
  std::set<std::string> locked;
  for (const core::LockedJoint& l : controller.locked_joints) {
    locked.insert(l.joint);
    EXPECT_DOUBLE_EQ(l.position, 0.0);
  }
  for (const char* s : {"fl", "fr", "rl", "rr"}) {
    for (const char* kind : {"leg", "steer", "wheel"}) {
      EXPECT_EQ(locked.count(std::string(kind) + "_" + s + "_joint"), 1u) << kind << " " << s;
    }
  }
  const core::ModelOptions plant = LoadModelOptions(kJustinDir + "/model.yaml", false);
  EXPECT_EQ(plant.couplings.size(), 1u);
  EXPECT_TRUE(plant.locked_joints.empty());
}

TEST(ModelYaml, RobotDescription) {
  const RobotDescriptionConfig d = LoadRobotDescriptionConfig(kJustinDir + "/model.yaml");
  EXPECT_EQ(d.position_controlled_joints,
            (std::vector<std::string>{"neck_joint_1", "neck_joint_2"}));
  ASSERT_EQ(d.tcp_frames.size(), 2u);
  EXPECT_EQ(d.tcp_frames[0].name, "right");
  EXPECT_EQ(d.tcp_frames[0].frame, "right_tcp");
  EXPECT_EQ(d.tcp_frames[1].name, "left");
  EXPECT_EQ(d.tcp_frames[1].frame, "left_tcp");
  EXPECT_EQ(d.torso_frame, "torso_frame");
  ASSERT_EQ(d.base_wheels.size(), 4u);
  EXPECT_EQ(d.base_wheels[0].name, "fl");
  EXPECT_EQ(d.base_wheels[0].steer_joint, "steer_fl_joint");
  EXPECT_DOUBLE_EQ(d.base_wheels[0].nominal_xy_B.x(), 0.343);
  EXPECT_DOUBLE_EQ(d.base_wheels[3].nominal_xy_B.y(), -0.257);
  EXPECT_DOUBLE_EQ(d.base_wheels[2].wheel_radius, 0.08);
  EXPECT_NO_THROW(ValidateRobotDescription(d, JustinControllerModel()));
}

// The controller runs on model.yaml's wheel modules (until the fix it ran on a copy compiled into
// C++ and used model.yaml's base_wheels only for their count and names): a module moved in the
// file moves in the controller's configuration, and the leg stroke is the URDF's.
TEST(ModelYaml, ControllerStructureTakesTheWheelsFromTheFile) {
  RobotDescriptionConfig d = LoadRobotDescriptionConfig(kJustinDir + "/model.yaml");
  const core::ControllerConfig c = ControllerStructure(d, JustinControllerModel());
  EXPECT_EQ(c.tcp_frames[0], "right_tcp");
  EXPECT_EQ(c.tcp_frames[1], "left_tcp");
  EXPECT_EQ(c.torso_frame, "torso_frame");
  ASSERT_EQ(c.wheels.size(), 4u);
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(c.wheels[i].name, d.base_wheels[i].name);
    EXPECT_EQ(c.wheels[i].nominal_xy_P, d.base_wheels[i].nominal_xy_B);
    EXPECT_DOUBLE_EQ(c.wheels[i].wheel_radius, 0.08);
    EXPECT_DOUBLE_EQ(c.wheels[i].leg_lower, -0.05);  // justin.urdf leg_*_joint limits
    EXPECT_DOUBLE_EQ(c.wheels[i].leg_upper, 0.1);
  }
  d.base_wheels[1].nominal_xy_B = {0.5, -0.4};
  d.base_wheels[1].wheel_radius = 0.1;
  const core::ControllerConfig moved = ControllerStructure(d, JustinControllerModel());
  EXPECT_EQ(moved.wheels[1].nominal_xy_P, Eigen::Vector2d(0.5, -0.4));
  EXPECT_DOUBLE_EQ(moved.wheels[1].wheel_radius, 0.1);
  // A leg joint that is not in the URDF is an error naming the key.
  d.base_wheels[2].leg_joint = "no_such_joint";
  try {
    static_cast<void>(ControllerStructure(d, JustinControllerModel(), "model.yaml"));
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("model.yaml: base_wheels[2].leg_joint = no_such_joint"),
              std::string::npos)
        << e.what();
  }
  d = LoadRobotDescriptionConfig(kJustinDir + "/model.yaml");
  d.tcp_frames[0].name = "third";
  EXPECT_THROW(static_cast<void>(ControllerStructure(d, JustinControllerModel())), ConfigError);
}

TEST(ModelYaml, JustinControllerModelHas46Dof) {
  EXPECT_EQ(JustinPlantModel().nv(), 58);  // 59 movable joints, torso_joint_4 coupled
  EXPECT_EQ(JustinControllerModel().nv(), 46);
}

TEST(ModelYaml, MissingFileNamesThePath) {
  try {
    static_cast<void>(LoadModelOptions(kCollisionData + "/no_such_model.yaml", true));
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("no_such_model.yaml"), std::string::npos) << e.what();
  }
}

TEST(CollisionYaml, ShippedModelLoads) {
  const core::Model& model = JustinControllerModel();
  const core::CollisionModel c = LoadCollisionModel(kJustinDir + "/collision.yaml", model);
  ASSERT_EQ(c.hulls.size(), 28u);
  EXPECT_DOUBLE_EQ(c.activation_distance, 0.15);
  std::map<std::string, int> groups;
  for (const core::CollisionHull& h : c.hulls) {
    ASSERT_GE(h.frame, 0) << h.name;
    EXPECT_EQ(model.frame(h.frame).name, h.link);
    EXPECT_GE(h.radius, 0.0);
    EXPECT_FALSE(h.points_F.empty());
    std::string group = "other";
    if (h.link.rfind("left_", 0) == 0) {
      group = "left arm";
    } else if (h.link.rfind("right_", 0) == 0) {
      group = "right arm";
    } else if (h.link == "base_link" || h.link.rfind("leg_", 0) == 0) {
      group = "base";
    } else if (h.link.rfind("torso_", 0) == 0) {
      group = "torso";
    } else if (h.link == "neck_link_1" || h.link == "head_link") {
      group = "head";
    } else if (h.link == "world") {
      group = "floor";
    }
    ++groups[group];
  }
  EXPECT_EQ(groups["left arm"], 8);
  EXPECT_EQ(groups["right arm"], 8);
  EXPECT_EQ(groups["base"], 5);
  EXPECT_EQ(groups["torso"], 4);
  EXPECT_EQ(groups["head"], 2);
  EXPECT_EQ(groups["floor"], 1);
  EXPECT_EQ(groups.count("other"), 0u);

  // Exclusions: adjacent links, the wheels and the floor; same-body pairs are added.
  const auto index = [&](const std::string& name) {
    const auto it = std::find_if(c.hulls.begin(), c.hulls.end(),
                                 [&](const core::CollisionHull& h) { return h.name == name; });
    EXPECT_NE(it, c.hulls.end()) << name;
    return static_cast<int>(it - c.hulls.begin());
  };
  EXPECT_TRUE(c.IsExcluded(index("floor"), index("base_wheel_fl")));
  EXPECT_TRUE(c.IsExcluded(index("right_upper_arm_1"), index("right_upper_arm_2")));
  EXPECT_TRUE(c.IsExcluded(index("right_palm"), index("right_fingers")));  // same body
  EXPECT_FALSE(c.IsExcluded(index("right_palm"), index("left_palm")));
  EXPECT_FALSE(c.IsExcluded(index("right_fingers"), index("head")));
  EXPECT_FALSE(c.IsExcluded(index("left_forearm_2"), index("torso_chest")));
  const auto pairs = c.CandidatePairs();
  EXPECT_GT(pairs.size(), 100u);
  EXPECT_LT(pairs.size(), 28u * 27u / 2u);
  for (const auto& [a, b] : pairs) {
    EXPECT_LT(a, b);
    EXPECT_FALSE(c.IsExcluded(a, b));
  }
}

TEST(CollisionYaml, UnknownLink) {
  const std::string e = CollisionError("unknown_link.yaml");
  EXPECT_NE(e.find("unknown_link.yaml"), std::string::npos) << e;
  EXPECT_NE(e.find("hulls[1].link = \"foo\": unknown link"), std::string::npos) << e;
}

TEST(CollisionYaml, NegativeRadius) {
  const std::string e = CollisionError("negative_radius.yaml");
  EXPECT_NE(e.find("hulls[3].radius = -0.1: expected a number >= 0"), std::string::npos) << e;
}

TEST(CollisionYaml, EmptyHull) {
  const std::string e = CollisionError("empty_hull.yaml");
  EXPECT_NE(e.find("hulls[0].points = []"), std::string::npos) << e;
  EXPECT_NE(e.find("at least one point"), std::string::npos) << e;
}

TEST(CollisionYaml, UnknownKey) {
  const std::string e = CollisionError("unknown_key.yaml");
  EXPECT_NE(e.find("hulls[0].colour: unknown key (expected one of:"), std::string::npos) << e;
}

TEST(CollisionYaml, WrongType) {
  const std::string e = CollisionError("wrong_type.yaml");
  EXPECT_NE(e.find("hulls[0].radius = \"big\": expected a number"), std::string::npos) << e;
}

TEST(CollisionYaml, BadExcludedPair) {
  const std::string e = CollisionError("bad_excluded_pair.yaml");
  EXPECT_NE(e.find("excluded_pairs[0][1] = \"nobody\""), std::string::npos) << e;
}

TEST(CollisionYaml, SegmentNeedsTwoPoints) {
  const std::string e = CollisionError("segment_three_points.yaml");
  EXPECT_NE(e.find("hulls[0].points = [[0, 0, 0], [0, 0.1, 0], [0, 0.2, 0]]"), std::string::npos)
      << e;
  EXPECT_NE(e.find("exactly 2 points"), std::string::npos) << e;
}

TEST(CollisionYaml, SyntaxErrorNamesLine) {
  try {
    static_cast<void>(
        ParseCollisionModel("hulls: [\n  {name: a\n", "inline.yaml", JustinPlantModel()));
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("inline.yaml: YAML syntax error at line"),
              std::string::npos)
        << e.what();
  }
}

TEST(CollisionModel, ValidateRejectsBadHulls) {
  const core::Model& model = JustinPlantModel();
  core::CollisionModel c;
  c.hulls.push_back({"a",
                     "torso_link_4",
                     -1,
                     core::CollisionHull::Shape::kSegment,
                     {Eigen::Vector3d::Zero()},
                     0.1});
  try {
    core::ValidateCollisionModel(model, c);
    FAIL() << "expected invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("\"a\""), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("segment needs 2"), std::string::npos) << e.what();
  }
  c.hulls[0].link = "nope";
  EXPECT_THROW(core::ValidateCollisionModel(model, c), std::invalid_argument);
}

// A robot package: the URDF and model.yaml as its service.yaml names them, ${VAR} from the
// environment; a missing folder, file or variable is named.
TEST(RobotPackage, FindsTheFilesServiceYamlNamesAndNamesWhatIsMissing) {
  const RobotPackage justin = FindRobotPackage(kJustinDir);
  EXPECT_EQ(justin.urdf, std::filesystem::path(kJustinDir + "/justin.urdf").lexically_normal());
  EXPECT_EQ(justin.model, std::filesystem::path(kJustinDir + "/model.yaml").lexically_normal());
  EXPECT_NE(justin.plant_yaml.find("plant.yaml"), std::string::npos);
  const auto message = [](const std::string& dir) {
    try {
      (void)FindRobotPackage(dir);
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("/no/such/folder").find("/no/such/folder: not a folder"), std::string::npos);
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("rwbc-package-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "plant.yaml") << "robot_name: x\n";
  EXPECT_NE(message(dir.string()).find("service.yaml: missing"), std::string::npos);
  std::ofstream(dir / "service.yaml") << "urdf: ${RWBC_TEST_UNSET_VARIABLE}/robot.urdf\n";
  ::unsetenv("RWBC_TEST_UNSET_VARIABLE");
  EXPECT_NE(message(dir.string()).find("RWBC_TEST_UNSET_VARIABLE is not set"), std::string::npos)
      << message(dir.string());
  ::setenv("RWBC_TEST_UNSET_VARIABLE", kJustinDir.c_str(), 1);
  std::ofstream(dir / "service.yaml") << "urdf: ${RWBC_TEST_UNSET_VARIABLE}/justin.urdf\n"
                                      << "model: ${RWBC_TEST_UNSET_VARIABLE}/model.yaml\n";
  EXPECT_EQ(FindRobotPackage(dir.string()).urdf, justin.urdf);
  std::ofstream(dir / "service.yaml") << "urdf: nothing.urdf\n";
  EXPECT_NE(message(dir.string()).find("no such file"), std::string::npos);
  ::unsetenv("RWBC_TEST_UNSET_VARIABLE");
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace rwbc::config
