// The shipped set-up holding still when each command reaches the plant one or two steps late, as
// in real time (rwbc-plant without --lockstep applies the newest command it has: at best the one
// that answers the previous step's sensors). One process, no DDS: plant.yaml's start pose and
// decoupled fingers, collision.yaml's hulls, the controller's default parameters (controller.yaml),
// every reference latched at activation and nothing moving it.
//
// Found with the real processes in real time: with posture.hand_stiffness 1 Nm/rad
// the fingers started to swing within a second of ACTIVATE (0.2 rad standard deviation) and took
// the arms with them (TCP errors up to 0.19 m, the base turning by 0.15 rad), while lock-step
// runs, where the command answers the sensors of the same step, held still. In the live service
// (rwbc-gains set posture.hand_stiffness=...) 0.85 held, 1.0 did not. This test reproduces it
// without DDS: with the command one step late, hand stiffness 1.0 loses the hold; the shipped
// value (0.1) holds with one to four steps of delay.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <deque>
#include <string>
#include <utility>
#include <vector>

#include "closed_loop_fixture.hpp"
#include "rwbc/core/controller/controller.hpp"
#include "rwbc/core/model/algorithms.hpp"
#include "rwbc/core/model/model.hpp"
#include "rwbc/plant_sim/plant.hpp"
#include "service_setup.hpp"

namespace {

namespace core = rwbc::core;

/// What a hold with delayed commands did.
struct Hold {
  double max_tcp_error_m{0.0};   ///< both TCPs, against their latched targets
  double max_finger_speed{0.0};  ///< rad/s, any finger joint
  double max_joint_drift{0.0};   ///< rad, any torque-controlled joint from its start
  bool ok{true};                 ///< every controller and plant step succeeded
};

class CommandDelay : public rwbc_test::JustinClosedLoop {
 protected:
  void SetUp() override { Build(rwbc_test::ServicePlant(), rwbc_test::ServiceController); }

  /// Sets posture.hand_stiffness (at once, before any step).
  void SetHandStiffness(double k) {
    core::ParameterSet set = params_.target();
    set[core::ParamId::kPostureHandStiffness] = k;
    ASSERT_FALSE(params_.Request(set, state_.time, 0.0).has_value());
  }

  /// `seconds` of plant time; the plant applies the command computed `delay` steps earlier
  /// (braking until the first one exists, as rwbc-plant does before its first command).
  Hold RunHold(int delay, double seconds) {
    Hold h;
    const int right = model_->FrameIndex("right_tcp");
    const int left = model_->FrameIndex("left_tcp");
    const core::Pose right_target = refs_.tcp[0].target();
    const core::Pose left_target = refs_.tcp[1].target();
    std::vector<int> fingers;
    for (int k = 0; k < model_->nv(); ++k) {
      if (model_->coordinate_names()[k].find("_hand_finger_") != std::string::npos) {
        fingers.push_back(k);
      }
    }
    const Eigen::VectorXd q0 = state_.q;
    std::deque<rwbc::plant_sim::ActuatorInput> queue;
    const int steps = static_cast<int>(std::lround(seconds / 1e-3));
    for (int step = 0; step < steps; ++step) {
      if (controller_->Step(*model_, state_, refs_, params_, *ws_, command_) != core::Status::kOk) {
        h.ok = false;
        break;
      }
      rwbc_test::WriteCommand(command_, index_, input_, false);
      queue.push_back(input_);
      rwbc::plant_sim::ActuatorInput applied = plant_->ZeroInput();
      applied.brake = true;
      if (static_cast<int>(queue.size()) > delay) {
        applied = queue.front();
        queue.pop_front();
      }
      if (!plant_->Step(applied).ok) {
        h.ok = false;
        break;
      }
      ReadSensors();
      core::ForwardKinematics(*model_, *ws_, state_.q);
      h.max_tcp_error_m =
          std::max({h.max_tcp_error_m, (ws_->X_WF[right].translation() - right_target.p_W).norm(),
                    (ws_->X_WF[left].translation() - left_target.p_W).norm()});
      for (int k : fingers)
        h.max_finger_speed = std::max(h.max_finger_speed, std::abs(state_.v(k)));
      for (int k = 3; k < model_->nv(); ++k) {
        h.max_joint_drift = std::max(h.max_joint_drift, std::abs(state_.q(k) - q0(k)));
      }
    }
    std::printf(
        "  delay %d step(s), hand stiffness %.2f Nm/rad: TCP error <= %.2e m, finger "
        "speed <= %.3f rad/s, joint drift <= %.2e rad\n",
        delay, params_.target()[core::ParamId::kPostureHandStiffness], h.max_tcp_error_m,
        h.max_finger_speed, h.max_joint_drift);
    return h;
  }
};

// The shipped parameters with the command 1 to 4 steps late (1: real time on an idle host;
// more: late samples): the hold keeps both TCPs within a millimetre and the fingers still.
// Measured when this was written: TCP error 4.0e-05 m (the settling after activation) and finger
// speed <= 0.001 rad/s for every delay; with 5 steps the fingers break loose even at 0.1 Nm/rad.
class CommandDelayOf : public CommandDelay, public ::testing::WithParamInterface<int> {};

TEST_P(CommandDelayOf, ShippedParametersHoldStill) {
  ASSERT_DOUBLE_EQ(params_.target()[core::ParamId::kPostureHandStiffness], 0.1)
      << "the default posture.hand_stiffness (code, = controller.yaml) changed: check the delays "
         "again";
  const Hold h = RunHold(GetParam(), 4.0);
  ASSERT_TRUE(h.ok);
  EXPECT_LT(h.max_tcp_error_m, 1e-3);
  EXPECT_LT(h.max_finger_speed, 0.05);
  EXPECT_LT(h.max_joint_drift, 5e-3);
  RecordProperty("max_tcp_error_m", std::to_string(h.max_tcp_error_m));
}

INSTANTIATE_TEST_SUITE_P(Steps, CommandDelayOf, ::testing::Values(1, 2, 3, 4),
                         [](const ::testing::TestParamInfo<int>& param_info) {
                           return std::to_string(param_info.param) + "Late";
                         });

// The value shipped before (1 Nm/rad): held in lock-step, not with one step of delay.
// Kept as the test's check on itself: the delay above is what makes the difference.
TEST_F(CommandDelay, OldHandStiffnessHoldsInLockStepButNotWithOneStepOfDelay) {
  SetHandStiffness(1.0);
  const Hold lockstep = RunHold(0, 4.0);
  ASSERT_TRUE(lockstep.ok);
  EXPECT_LT(lockstep.max_tcp_error_m, 1e-3);
  const Hold delayed = RunHold(1, 4.0);
  EXPECT_TRUE(!delayed.ok || delayed.max_tcp_error_m > 1e-2 || delayed.max_finger_speed > 1.0)
      << "hand stiffness 1.0 held with one step of delay: this test no longer shows the effect";
}

}  // namespace
