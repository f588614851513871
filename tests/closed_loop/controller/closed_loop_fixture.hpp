#pragma once
// Justin on the ODE plant driven by the whole-body controller, in one process (no DDS):
// the fixture of the paper-figure tests.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "rwbc/core/algorithms.hpp"
#include "rwbc/core/controller.hpp"
#include "rwbc/core/model.hpp"
#include "rwbc/plant_sim/plant_sim.hpp"

namespace rwbc_test {

using rwbc::plant_sim::ActuatorInput;
using rwbc::plant_sim::PlantConfig;
using rwbc::plant_sim::PlantSim;
namespace core = rwbc::core;

inline const std::string kUrdf = std::string(RWBC_CONFIG_DIR) + "/robots/justin/justin.urdf";
inline const char* const kModules[] = {"fl", "fr", "rl", "rr"};

inline PlantConfig PlantFor(const std::vector<std::pair<std::string, double>>& initial) {
  PlantConfig config;
  config.couplings = {{"torso_joint_4", {{"torso_joint_2", -1.0}, {"torso_joint_3", -1.0}}, 0.0}};
  config.position_joints = {{"neck_joint_1", 40.0}, {"neck_joint_2", 40.0}};
  const double xy[4][2] = {{0.343, 0.257}, {0.343, -0.257}, {-0.343, 0.257}, {-0.343, -0.257}};
  for (int i = 0; i < 4; ++i) {
    rwbc::plant_sim::WheelModule m;
    m.leg_joint = std::string("leg_") + kModules[i] + "_joint";
    m.steer_joint = std::string("steer_") + kModules[i] + "_joint";
    m.wheel_joint = std::string("wheel_") + kModules[i] + "_joint";
    m.nominal_contact_xy_m = {xy[i][0], xy[i][1]};
    m.wheel_radius_m = 0.08;
    config.wheel_modules.push_back(m);
  }
  for (const auto& [name, value] : initial) config.initial_positions.push_back({name, value});
  return config;
}

inline core::ModelOptions ModelFor() {
  core::ModelOptions options;
  options.couplings = {{"torso_joint_4", {{"torso_joint_2", -1.0}, {"torso_joint_3", -1.0}}, 0.0}};
  for (const char* m : kModules) {
    for (const char* kind : {"leg_", "steer_", "wheel_"}) {
      options.locked_joints.push_back({std::string(kind) + m + "_joint", 0.0});
    }
  }
  return options;
}

class JustinClosedLoop : public ::testing::Test {
 protected:
  void SetUp() override {
    const std::vector<std::pair<std::string, double>> initial = {
        {"torso_joint_2", 0.2},     {"torso_joint_3", 0.6},     {"torso_joint_4", -0.8},
        {"right_arm_joint_1", 0.3}, {"right_arm_joint_2", 0.6}, {"right_arm_joint_3", 0.2},
        {"right_arm_joint_4", 1.3}, {"right_arm_joint_5", 0.3}, {"right_arm_joint_6", 0.4},
        {"right_arm_joint_7", 0.3}, {"left_arm_joint_1", -0.3}, {"left_arm_joint_2", 0.6},
        {"left_arm_joint_3", -0.2}, {"left_arm_joint_4", 1.3},  {"left_arm_joint_5", 0.3},
        {"left_arm_joint_6", 0.4},  {"left_arm_joint_7", 0.3}};
    plant_ = PlantSim::FromUrdfFile(kUrdf, PlantFor(initial));
    model_ = std::make_unique<core::Model>(core::Model::FromUrdfFile(kUrdf, ModelFor()));
    ws_ = std::make_unique<core::Workspace>(*model_);
    controller_ = std::make_unique<core::Controller>(
        core::Controller::Configure(*model_, core::ControllerConfig{}));
    for (int k = 0; k < model_->nv(); ++k) {
      const auto j = plant_->FindJoint(model_->coordinate_names()[k]);
      ASSERT_TRUE(j.has_value()) << model_->coordinate_names()[k];
      index_.push_back(*j);
    }
    state_ = controller_->MakeState();
    refs_ = controller_->MakeReferences();
    command_ = controller_->MakeCommand();
    input_ = plant_->ZeroInput();
    ReadSensors();
    ASSERT_EQ(controller_->Activate(*model_, state_, params_, *ws_, refs_), core::Status::kOk);
  }

  void ReadSensors() {
    const auto& s = plant_->sensors();
    state_.time = s.time_s;
    for (int k = 0; k < model_->nv(); ++k) {
      state_.q(k) = s.q[index_[k]];
      state_.v(k) = s.qd[index_[k]];
    }
  }

  core::Status Tick() {
    const core::Status status = controller_->Step(*model_, state_, refs_, params_, *ws_, command_);
    if (status != core::Status::kOk) return status;
    for (int k = 0; k < model_->nv(); ++k) input_.tau[index_[k]] = command_.tau(k);
    input_.position = command_.position;
    input_.base_velocity = command_.base_velocity_P;
    if (!plant_->Step(input_).ok) return core::Status::kNumericalFailure;
    ReadSensors();
    return status;
  }

  std::unique_ptr<PlantSim> plant_;
  std::unique_ptr<core::Model> model_;
  std::unique_ptr<core::Workspace> ws_;
  std::unique_ptr<core::Controller> controller_;
  std::vector<int> index_;
  core::RampedParameters params_;
  core::RobotState state_;
  core::References refs_;
  core::Command command_;
  ActuatorInput input_;
};

}  // namespace rwbc_test
