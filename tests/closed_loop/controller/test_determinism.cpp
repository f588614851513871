// Deterministic lock-step: the same plant configuration, seed and inputs give bit-identical
// trajectories. One closed-loop scenario (a 0.2 m step of the right TCP and a push on the base
// goal, 1.5 s) runs twice, each on a fresh plant and controller, and every sample of q, q̇, the
// commanded torques and the base velocity command is compared with ==, not a tolerance.
#include <gtest/gtest.h>

#include <vector>

#include "closed_loop_fixture.hpp"

namespace {

namespace core = rwbc::core;

class Scenario : public rwbc_test::JustinClosedLoop {
 public:
  void SetUp() override {}  // each Run builds its own plant and controller
  using Trace = std::vector<double>;

  Trace Run(std::uint32_t seed) {
    rwbc::plant_sim::PlantConfig plant = rwbc_test::JustinPlant(rwbc_test::kArmsInFront);
    plant.seed = seed;
    Build(plant, rwbc_test::JustinController());
    Trace trace;
    const double dt = plant_->time_step();
    for (int i = 0; i < static_cast<int>(1.5 / dt); ++i) {
      if (i == static_cast<int>(0.2 / dt)) {
        core::Pose goal = refs_.tcp[0].target();
        goal.p_W.x() += 0.2;
        refs_.tcp[0].SetPoint(goal);
        refs_.base_pose_W.x() += 0.3;
      }
      if (Tick() != core::Status::kOk) {
        ADD_FAILURE() << "step " << i;
        return trace;
      }
      trace.insert(trace.end(), state_.q.data(), state_.q.data() + state_.q.size());
      trace.insert(trace.end(), state_.v.data(), state_.v.data() + state_.v.size());
      trace.insert(trace.end(), command_.tau.data(), command_.tau.data() + command_.tau.size());
      trace.insert(trace.end(), command_.base_velocity_P.data(),
                   command_.base_velocity_P.data() + 3);
    }
    return trace;
  }
};

TEST_F(Scenario, SameSeedAndInputsGiveBitIdenticalTrajectories) {
  const Trace first = Run(7);
  const Trace second = Run(7);
  ASSERT_EQ(first.size(), second.size());
  ASSERT_FALSE(first.empty());
  std::size_t differing = 0;
  std::size_t first_difference = first.size();
  for (std::size_t i = 0; i < first.size(); ++i) {
    if (first[i] != second[i]) {
      ++differing;
      first_difference = std::min(first_difference, i);
    }
  }
  EXPECT_EQ(differing, 0u) << "first difference at value " << first_difference << " of "
                           << first.size();
  // The scenario moves the robot: a trace that stood still would compare equal trivially.
  const std::size_t per_step = first.size() / static_cast<std::size_t>(1.5 / plant_->time_step());
  double largest_change = 0.0;
  for (std::size_t i = 0; i < per_step / 3; ++i) {
    largest_change =
        std::max(largest_change, std::abs(first[first.size() - per_step + i] - first[i]));
  }
  EXPECT_GT(largest_change, 0.05);
}

}  // namespace
