#pragma once
// Justin on the ODE plant driven by the whole-body controller, in one process (no DDS):
// the fixture of the paper-figure tests.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "../justin_fixture.hpp"
#include "rwbc/core/controller/controller.hpp"
#include "rwbc/core/model/algorithms.hpp"
#include "rwbc/core/model/model.hpp"
#include "rwbc/plant_sim/plant.hpp"

namespace rwbc_test {

using rwbc::plant_sim::ActuatorInput;
using rwbc::plant_sim::Plant;
using rwbc::plant_sim::PlantConfig;
namespace core = rwbc::core;

class JustinClosedLoop : public ::testing::Test {
 protected:
  void SetUp() override { Build(JustinPlant(kArmsInFront), rwbc_test::JustinController()); }

  // Plant, model and controller; `config` may be a function of the model (collision hulls).
  void Build(const PlantConfig& plant_config, const core::ControllerConfig& config) {
    Build(plant_config, [&config](const core::Model&) { return config; });
  }
  template <typename ConfigForModel>
  void Build(const PlantConfig& plant_config, ConfigForModel config_for_model) {
    plant_config_ = plant_config;
    plant_ = rwbc::plant_sim::LoadPlant(kUrdf, plant_config_);
    model_ = std::make_unique<core::Model>(core::Model::FromUrdfFile(kUrdf, JustinModel()));
    ws_ = std::make_unique<core::Workspace>(*model_);
    controller_ = std::make_unique<core::Controller>(
        core::Controller::Configure(*model_, config_for_model(*model_)));
    index_.clear();  // Build may run more than once per test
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

  void ReadSensors() { ReadState(*plant_, index_, state_, false); }

  // Reconfigures the controller (same model) and re-activates it on the current state.
  void UseController(const core::ControllerConfig& config) {
    controller_ = std::make_unique<core::Controller>(core::Controller::Configure(*model_, config));
    ASSERT_EQ(controller_->Activate(*model_, state_, params_, *ws_, refs_), core::Status::kOk);
  }

  // The passive option (ControllerConfig::nullspace_velocity_damping): level-2 damping on
  // Nᵀ q̇ and posture.joint_damping_fraction 0.2 (service.yaml / controller.yaml comments).
  void UsePassiveOption() {
    core::ControllerConfig config = rwbc_test::JustinController();
    config.nullspace_velocity_damping = true;
    UseController(config);
    core::ParameterSet set = params_.target();
    set[core::ParamId::kPostureJointDampingFraction] = 0.2;
    ASSERT_FALSE(params_.Request(set, state_.time, 0.0).has_value());
  }

  core::Status Tick() {
    const core::Status status = controller_->Step(*model_, state_, refs_, params_, *ws_, command_);
    if (status != core::Status::kOk) return status;
    WriteCommand(command_, index_, input_, false);
    if (!plant_->Step(input_).ok) return core::Status::kNumericalFailure;
    ReadSensors();
    return status;
  }

  PlantConfig plant_config_;  // what plant_ was built with
  std::unique_ptr<Plant> plant_;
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
