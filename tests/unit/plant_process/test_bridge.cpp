// Message ↔ simulation conversions of rwbc-plant on Justin: joint order, command validation.
#include <gtest/gtest.h>

#include <limits>
#include <memory>
#include <string>

#include "bridge.hpp"
#include "plant_yaml.hpp"

namespace rwbc::plant {
namespace {

const std::string kDir = std::string(RWBC_CONFIG_DIR) + "/robots/justin";

class Bridge : public ::testing::Test {
 protected:
  void SetUp() override {
    config_ = LoadPlantProcessConfig(kDir + "/plant.yaml", kDir + "/model.yaml");
    sim_ = plant_sim::LoadPlant(kDir + "/justin.urdf", config_.sim);
    map_ = JointMap::FromPlant(*sim_);
    input_ = sim_->ZeroInput();
  }

  rwbc::ActuatorCommand Valid() const {
    rwbc::ActuatorCommand c;
    c.modes(map_.modes);
    c.torques_nm(std::vector<double>(map_.size(), 1.5));
    c.positions_rad(std::vector<double>(map_.size(), 0.25));
    c.leg_velocities_m_per_s(std::vector<double>(4, 0.01));
    c.base_velocity().vx_m_per_s(0.1);
    return c;
  }

  PlantProcessConfig config_;
  std::unique_ptr<plant_sim::Plant> sim_;
  JointMap map_;
  plant_sim::ActuatorInput input_;
};

TEST_F(Bridge, JointOrderIsTheActuatedUpperBodyInUrdfOrder) {
  ASSERT_EQ(map_.size(), 43U);
  EXPECT_EQ(map_.names.front(), "torso_joint_1");
  EXPECT_EQ(map_.names[3], "right_arm_joint_1") << "torso_joint_4 is coupled, not actuated";
  EXPECT_EQ(map_.names[41], "neck_joint_1");
  EXPECT_EQ(map_.names[42], "neck_joint_2");
  EXPECT_EQ(map_.modes[41], rwbc::JOINT_MODE_POSITION);
  EXPECT_EQ(map_.modes[0], rwbc::JOINT_MODE_TORQUE);
  EXPECT_EQ(map_.servo_index[42], 1);
  for (const std::string& n : map_.names) {
    EXPECT_EQ(n.find("base_"), std::string::npos) << n;
    EXPECT_EQ(n.find("wheel_"), std::string::npos) << n;
    EXPECT_EQ(n.find("leg_"), std::string::npos) << n;
    EXPECT_EQ(n.find("steer_"), std::string::npos) << n;
  }
  EXPECT_EQ(map_.leg_plant_index.size(), 4U);
}

TEST_F(Bridge, ValidCommandIsApplied) {
  ASSERT_EQ(CommandToInput(Valid(), map_, input_), "");
  EXPECT_FALSE(input_.brake);
  EXPECT_DOUBLE_EQ(input_.tau[map_.plant_index[0]], 1.5);
  EXPECT_DOUBLE_EQ(input_.position[1], 0.25);
  EXPECT_DOUBLE_EQ(input_.leg_velocity[3], 0.01);
  EXPECT_DOUBLE_EQ(input_.base_velocity.x(), 0.1);
}

TEST_F(Bridge, MalformedCommandsAreRejectedWithTheField) {
  rwbc::ActuatorCommand c = Valid();
  c.torques_nm().resize(3);
  EXPECT_EQ(CommandToInput(c, map_, input_), "torques_nm has 3 entries, expected 43");
  c = Valid();
  c.torques_nm()[2] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(CommandToInput(c, map_, input_), "torques_nm[2] (torso_joint_3) is nan");
  c = Valid();
  c.positions_rad()[42] = std::numeric_limits<double>::infinity();
  EXPECT_EQ(CommandToInput(c, map_, input_), "positions_rad[42] (neck_joint_2) is inf");
  c = Valid();
  c.modes()[41] = rwbc::JOINT_MODE_TORQUE;
  EXPECT_NE(CommandToInput(c, map_, input_).find("modes[41] (neck_joint_1) is TORQUE"),
            std::string::npos);
  c = Valid();
  c.leg_velocities_m_per_s().clear();
  EXPECT_EQ(CommandToInput(c, map_, input_), "leg_velocities_m_per_s has 0 entries, expected 4");
  c = Valid();
  c.base_velocity().vtheta_rad_per_s(std::numeric_limits<double>::quiet_NaN());
  EXPECT_EQ(CommandToInput(c, map_, input_), "base_velocity.vtheta_rad_per_s is nan");
  // Nothing of a rejected command was written.
  EXPECT_DOUBLE_EQ(input_.tau[map_.plant_index[0]], 0.0);
}

TEST_F(Bridge, BrakeCommandNeedsNoSequences) {
  rwbc::ActuatorCommand c;
  c.brake(true);
  EXPECT_EQ(CommandToInput(c, map_, input_), "");
  EXPECT_TRUE(input_.brake);
}

TEST_F(Bridge, SensorStateHasOneEntryPerPublishedJointAndWheel) {
  rwbc::SensorState s;
  FillSensorState(*sim_, map_, s);
  EXPECT_EQ(s.positions_rad().size(), 43U);
  EXPECT_EQ(s.torques_nm().size(), 43U);
  EXPECT_EQ(s.steering_angles_rad().size(), 4U);
  EXPECT_EQ(s.leg_velocities_m_per_s().size(), 4U);
  EXPECT_DOUBLE_EQ(s.positions_rad()[0], 0.2) << "torso_joint_1 starts where plant.yaml says";
  rwbc::ObstacleArray obstacles;
  FillObstacles(*sim_, config_.tof_range_m, obstacles);
  EXPECT_EQ(obstacles.obstacles().size(), 2U) << "table and box within the ToF range";
}

}  // namespace
}  // namespace rwbc::plant
