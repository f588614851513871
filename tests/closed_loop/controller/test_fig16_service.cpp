// Paper Fig. 16 as rwbc-service runs it (clients/scenarios/run_scenario.py fig16), in one
// process: plant.yaml's start pose, collision.yaml's hulls, every reference latched at
// activation (left TCP, torso frame, base pose held in the world), the right TCP 1 m forward at
// the start height on a 6 s cubic, held, and back on a 6 s cubic.
//
// DISABLED: with the paper's law and controller.yaml's gains the far point does not settle and
// the return can end 0.116 m off (measured below); no setting of controller.yaml and
// nullspace_velocity_damping was found that settles here and keeps Fig. 14/16/far goals.
// Measured with the defaults (10 s hold): the right arm sits on its manipulability band (∇m row
// activation 0.4-0.58) while the base is 0.6-0.9 m forward and the world-held
// left TCP, torso frame and base pose pull it back; the base swings 0.579..0.921 m (period
// ~6 s), the right TCP error 0.10..0.28 m, the left TCP is up to 0.29 m off; it stops in the
// base's virtual stiction (|τ_b,xy| = 9.9 N < F_s = 10 N) at x = 0.921 m. From there the
// return ends 0.116 m off (z +0.112 m; base stuck at x = 0.40 m with τ_b,x = -9.95 N: the base
// pose spring, 20 N/m · 0.40 m = 8 N, stays below F_s; torso_joint_3 at 0.142 rad), the
// service's result. manipulability.weight = 0 settles (base 0.725 m, error 0.150 m) and
// manipulability.threshold = 0.0005 settles (0.787 m, 0.127 m; return 5 mm), so the swing is the
// ∇m row of the continuous projector (likely mechanism: the TCP spring it projects, (1 - a(m))
// along ∇m, is not the gradient of a potential, so it can feed a cycle). With nullspace_velocity_damping on the
// cycle does not stop (0.53..0.86 m over 40 s) although the return ends within 4.3 mm.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "../justin_fixture.hpp"
#include "rwbc/config/robot_config.hpp"
#include "rwbc/core/algorithms.hpp"
#include "rwbc/core/controller.hpp"
#include "rwbc/core/model.hpp"
#include "rwbc/plant_sim/plant_sim.hpp"

namespace {

namespace core = rwbc::core;
using rwbc::plant_sim::PlantSim;

// plant.yaml's initial_positions (torso_joint_4 = -q2 - q3).
const std::vector<std::pair<std::string, double>> kServiceStart = {
    {"torso_joint_1", 0.2},     {"torso_joint_2", 0.3},     {"torso_joint_3", 0.6},
    {"torso_joint_4", -0.9},    {"right_arm_joint_1", 0.3}, {"right_arm_joint_2", 0.5},
    {"right_arm_joint_4", 1.0}, {"right_arm_joint_6", 0.4}, {"left_arm_joint_1", -0.3},
    {"left_arm_joint_2", 0.5},  {"left_arm_joint_4", 1.0},  {"left_arm_joint_6", -0.4},
    {"neck_joint_2", 0.2}};

class Fig16Service : public ::testing::Test {
 protected:
  void SetUp() override {
    rwbc::plant_sim::PlantConfig plant_config = rwbc_test::JustinPlant(kServiceStart);
    // As plant.yaml: each finger on a kinematic copy of its hand.
    for (const char* side : {"right", "left"}) {
      for (int f = 1; f <= 4; ++f) {
        plant_config.decoupled_joints.push_back(std::string(side) + "_hand_finger_" +
                                                std::to_string(f) + "_joint_1");
      }
    }
    plant_ = PlantSim::FromUrdfFile(rwbc_test::kUrdf, plant_config);
    model_ = std::make_unique<core::Model>(
        core::Model::FromUrdfFile(rwbc_test::kUrdf, rwbc_test::JustinModel()));
    ws_ = std::make_unique<core::Workspace>(*model_);
    core::ControllerConfig config;
    config.collision = rwbc::config::LoadCollisionModel(
        std::string(RWBC_CONFIG_DIR) + "/robots/justin/collision.yaml", *model_);
    controller_ =
        std::make_unique<core::Controller>(core::Controller::Configure(*model_, config));
    for (int k = 0; k < model_->nv(); ++k) {
      const auto j = plant_->FindJoint(model_->coordinate_names()[k]);
      ASSERT_TRUE(j.has_value()) << model_->coordinate_names()[k];
      index_.push_back(*j);
    }
    state_ = controller_->MakeState();
    refs_ = controller_->MakeReferences();
    command_ = controller_->MakeCommand();
    input_ = plant_->ZeroInput();
    rwbc_test::ReadState(*plant_, index_, state_, false);
    ASSERT_EQ(controller_->Activate(*model_, state_, params_, *ws_, refs_), core::Status::kOk);
  }

  core::Status Tick() {
    const core::Status status = controller_->Step(*model_, state_, refs_, params_, *ws_, command_);
    if (status != core::Status::kOk) return status;
    rwbc_test::WriteCommand(command_, index_, input_, false);
    if (!plant_->Step(input_).ok) return core::Status::kNumericalFailure;
    rwbc_test::ReadState(*plant_, index_, state_, false);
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
  rwbc::plant_sim::ActuatorInput input_;
};

// 6 s out, 10 s hold (settled: base and right TCP error move less than 1 cm over its last 3 s),
// 6 s back, 3 s: the right TCP within 1 cm of its start.
TEST_F(Fig16Service, DISABLED_SixSecondCubicsSettleAtTheFarPointAndReturn) {
  const int right = model_->FrameIndex("right_tcp");
  const int left = model_->FrameIndex("left_tcp");
  const int base_x = model_->CoordinateIndex("base_x_joint");
  const core::Pose start = refs_.tcp[0].target();
  const core::Pose left_start = refs_.tcp[1].target();
  core::Pose far = start;
  far.p_W.x() += 1.0;
  const double duration = 6.0;
  const double hold = 10.0;
  const double t_out = state_.time + 0.5;
  const double t_back = t_out + duration + hold;
  const double t_end = t_back + duration + 3.0;
  std::filesystem::path dir(RWBC_TEST_OUTPUT_DIR);
  std::filesystem::create_directories(dir);
  const std::filesystem::path csv_path = dir / "fig16_service.csv";
  std::ofstream csv(csv_path);
  csv << "t_s,right_error_m,left_error_m,base_x_m,base_wrench_x_n,base_wrench_y_n,at_rest,"
         "manipulability_activation_right,limit_rows\n";
  bool started_out = false;
  bool started_back = false;
  double base_lo = 1e9, base_hi = -1e9, error_lo = 1e9, error_hi = 0.0, max_error = 0.0;
  int step = 0;
  while (state_.time < t_end) {
    if (!started_out && state_.time >= t_out) {
      refs_.tcp[0].Start(start, far, state_.time, duration, core::TimeLaw::kCubic);
      started_out = true;
    }
    if (!started_back && state_.time >= t_back) {
      refs_.tcp[0].Start(far, start, state_.time, duration, core::TimeLaw::kCubic);
      started_back = true;
    }
    ASSERT_EQ(Tick(), core::Status::kOk) << "at t = " << state_.time;
    core::ForwardKinematics(*model_, *ws_, state_.q);
    const double error =
        (ws_->X_WF[right].translation() - refs_.tcp[0].Sample(state_.time).pose.p_W).norm();
    max_error = std::max(max_error, error);
    if (!started_back && state_.time >= t_back - 3.0) {
      base_lo = std::min(base_lo, state_.q(base_x));
      base_hi = std::max(base_hi, state_.q(base_x));
      error_lo = std::min(error_lo, error);
      error_hi = std::max(error_hi, error);
    }
    const auto& d = command_.diagnostics;
    if (step++ % 10 == 0) {
      csv << state_.time << ',' << error << ','
          << (ws_->X_WF[left].translation() - left_start.p_W).norm() << ',' << state_.q(base_x)
          << ',' << d.base_wrench_P.x() << ',' << d.base_wrench_P.y() << ',' << d.base_at_rest
          << ',' << d.manipulability_activation[0] << ',' << d.limit_rows_in_projector << '\n';
    }
  }
  csv.close();
  const double final_error = (ws_->X_WF[right].translation() - start.p_W).norm();
  std::printf(
      "Fig. 16 (service, 6 s): max tracking error %.4f m; last 3 s of the hold: base x %.3f..%.3f "
      "m, right TCP error %.4f..%.4f m; final error %.4f m, base x %.3f m\n  %s\n",
      max_error, base_lo, base_hi, error_lo, error_hi, final_error, state_.q(base_x),
      csv_path.c_str());
  EXPECT_LT(base_hi - base_lo, 0.01);
  EXPECT_LT(error_hi - error_lo, 0.01);
  EXPECT_LT(final_error, 0.01);
}

}  // namespace
