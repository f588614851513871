// Closed loop, one process, no DDS: the core's gravity torques g(q) hold the ODE Justin still,
// and the plant's measured torques at rest equal g(q). Together they show that the core's model
// and the plant's physics agree (masses, com offsets, frames, the torso coupling).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <tuple>
#include <vector>

#include "justin_fixture.hpp"
#include "rwbc/core/model/algorithms.hpp"
#include "rwbc/core/model/model.hpp"
#include "rwbc/plant_sim/plant.hpp"

namespace {

/// A figure for the test report (RecordProperty), three significant digits.
std::string Sci(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.3g", v);
  return buf;
}

using rwbc::plant_sim::ActuatorInput;
using rwbc::plant_sim::Plant;
using rwbc::plant_sim::PlantConfig;

using rwbc_test::kUrdf;

PlantConfig JustinPlantConfig(bool decoupled_fingers) {
  PlantConfig config = rwbc_test::JustinPlant({{"torso_joint_1", 0.2},
                                               {"torso_joint_2", 0.3},
                                               {"torso_joint_3", 0.6},
                                               {"torso_joint_4", -0.9},
                                               {"right_arm_joint_1", 0.3},
                                               {"right_arm_joint_2", 0.5},
                                               {"right_arm_joint_4", 1.0},
                                               {"right_arm_joint_6", 0.4},
                                               {"left_arm_joint_1", -0.3},
                                               {"left_arm_joint_2", 0.5},
                                               {"left_arm_joint_4", 1.0},
                                               {"left_arm_joint_6", -0.4},
                                               {"neck_joint_2", 0.2},
                                               {"right_hand_finger_1_joint_2", 0.3}});
  if (decoupled_fingers) {  // as in config/robots/justin/plant.yaml
    for (const char* hand : {"right", "left"}) {
      for (int f = 1; f <= 4; ++f) {
        config.decoupled_joints.push_back(std::string(hand) + "_hand_finger_" + std::to_string(f) +
                                          "_joint_1");
      }
    }
  }
  return config;
}

/// Parameter: fingers decoupled (PlantConfig::decoupled_joints) or one island with the hand.
class GravityHold : public ::testing::TestWithParam<bool> {
 protected:
  void SetUp() override {
    plant_ = rwbc::plant_sim::LoadPlant(kUrdf, JustinPlantConfig(GetParam()));
    model_ = std::make_unique<rwbc::core::Model>(
        rwbc::core::Model::FromUrdfFile(kUrdf, rwbc_test::JustinModel()));
    ws_ = std::make_unique<rwbc::core::Workspace>(*model_);
    for (int k = 0; k < model_->nv(); ++k) {
      const auto j = plant_->FindJoint(model_->coordinate_names()[k]);
      ASSERT_TRUE(j.has_value()) << model_->coordinate_names()[k];
      plant_index_.push_back(*j);
    }
    q_.resize(model_->nv());
  }

  const Eigen::VectorXd& CoreGravity() {
    for (int k = 0; k < model_->nv(); ++k) q_[k] = plant_->sensors().q[plant_index_[k]];
    return rwbc::core::Gravity(*model_, *ws_, q_);
  }

  std::unique_ptr<Plant> plant_;
  std::unique_ptr<rwbc::core::Model> model_;
  std::unique_ptr<rwbc::core::Workspace> ws_;
  std::vector<int> plant_index_;  // core coordinate → plant joint
  Eigen::VectorXd q_;
};

TEST_P(GravityHold, CommandingGravityKeepsJustinStillFor10s) {
  ASSERT_EQ(model_->nv(), 46);
  const Eigen::VectorXd q0 = plant_->sensors().q;
  ActuatorInput in = plant_->ZeroInput();
  double drift = 0.0;
  int worst = 0;
  for (int step = 0; step < 10000; ++step) {
    const Eigen::VectorXd& g = CoreGravity();
    for (int k = 0; k < model_->nv(); ++k) in.tau[plant_index_[k]] = g[k];
    ASSERT_TRUE(plant_->Step(in).ok);
    for (int k = 0; k < model_->nv(); ++k) {
      const int j = plant_index_[k];
      const double d = std::abs(plant_->sensors().q[j] - q0[j]);
      if (d > drift) {
        drift = d;
        worst = j;
      }
    }
  }
  EXPECT_LE(drift, 1e-3) << "worst joint " << plant_->joint_names()[worst];
  RecordProperty("max_drift_rad", Sci(drift));
  EXPECT_TRUE(plant_->ground_truth().contacts.empty());
}

TEST_P(GravityHold, MeasuredTorquesAtRestEqualGravity) {
  // Braked with zero command: every joint is held by its own ODE motor, so the torque sensors
  // read what ODE's constraint solver needs to hold the robot — independent of the core.
  ActuatorInput in = plant_->ZeroInput();
  in.brake = true;
  for (int step = 0; step < 500; ++step) ASSERT_TRUE(plant_->Step(in).ok);
  const Eigen::VectorXd& g = CoreGravity();
  int checked = 0;
  double worst = 0.0;
  for (int k = 3; k < model_->nv(); ++k) {  // the virtual base joints have no torque sensor
    const int j = plant_index_[k];
    const double measured = plant_->sensors().tau[j];
    EXPECT_NEAR(measured, g[k], 0.01 * std::abs(g[k]) + 1e-3) << model_->coordinate_names()[k];
    checked += std::abs(g[k]) > 1.0 ? 1 : 0;
    worst = std::max(worst, std::abs(measured - g[k]) / (std::abs(g[k]) + 0.1));
  }
  EXPECT_GT(checked, 10);
  RecordProperty("worst_relative_torque_error", Sci(worst));
}

INSTANTIATE_TEST_SUITE_P(Fingers, GravityHold, ::testing::Bool(),
                         [](const ::testing::TestParamInfo<bool>& param_info) {
                           return param_info.param ? std::string("Decoupled")
                                                   : std::string("OneIsland");
                         });

}  // namespace
