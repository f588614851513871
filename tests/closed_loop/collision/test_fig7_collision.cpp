// Paper Fig. 7 (control law §5, §13): gravity-compensation mode (all impedances off) with the
// safety tasks on; the left forearm is pushed onto the right one for ζ ∈ {0, 0.3, 0.7, 1.0, 1.3}
// → every hull distance stays > 0; the peak repulsive force and the rebound speed fall as ζ
// rises. After the push, E = ½ q̇ᵀ M q̇ + PotentialEnergy() + CollisionPotentialEnergy() never
// rises for ζ > 0 and is kept by the undamped repulsion (ζ = 0); without the collision
// potentials it would rise, by a third of E with ζ = 0.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "../justin_fixture.hpp"
#include "justin_collision.hpp"
#include "rwbc/core/controller/controller.hpp"
#include "rwbc/core/model/algorithms.hpp"
#include "rwbc/plant_sim/plant.hpp"

namespace {

using rwbc::plant_sim::ActuatorInput;
namespace core = rwbc::core;

constexpr double kPushForce = 80.0;    // N, on the left forearm towards the right one
constexpr double kPushDuration = 0.1;  // s

// Arms crossed in front of the body: forearm hulls 0.28 m apart, every other pair > 0.12 m
// (found by a seeded search over the collision model).
const std::vector<std::pair<std::string, double>> kInitial = {
    {"right_arm_joint_1", 0.319}, {"right_arm_joint_2", 0.518}, {"right_arm_joint_3", 1.189},
    {"right_arm_joint_4", 1.505}, {"right_arm_joint_5", 0.939}, {"right_arm_joint_6", -0.217},
    {"right_arm_joint_7", 0.656}, {"left_arm_joint_1", -0.259}, {"left_arm_joint_2", -0.405},
    {"left_arm_joint_3", -0.785}, {"left_arm_joint_4", 1.718},  {"left_arm_joint_5", -0.975},
    {"left_arm_joint_6", 0.680},  {"left_arm_joint_7", -0.617}};

struct ThrowResult {
  double zeta{0.0};
  double min_distance{1e9};    // over all computed pairs and all steps, m
  double min_forearms{1e9};    // closest forearm pair, m
  double peak_force{0.0};      // largest repulsive force of a forearm pair, N
  double approach_speed{0.0};  // −ḋ of the forearm pair when it enters d0, m/s
  double rebound_speed{0.0};   // largest +ḋ after the closest approach, m/s
  bool penetration{false};
  bool ok{true};
  // Storage after the push, E = ½ q̇ᵀ M q̇ + PotentialEnergy() + CollisionPotentialEnergy(): its
  // largest rise above its running minimum, and the same without the collision potentials, J.
  bool energy_started{false};
  double energy_after_push{0.0};
  double energy_rise{0.0};
  double energy_rise_without_collision{0.0};
};

ThrowResult Throw(double zeta) {
  rwbc::test::JustinCollision j;
  auto plant = rwbc::plant_sim::LoadPlant(rwbc_test::kUrdf, rwbc_test::JustinPlant(kInitial));
  core::ControllerConfig config = rwbc_test::JustinController();
  config.collision = j.collision;
  auto controller =
      std::make_unique<core::Controller>(core::Controller::Configure(j.model, config));
  core::Workspace ws(j.model);
  std::vector<int> index;
  for (int k = 0; k < j.model.nv(); ++k)
    index.push_back(*plant->FindJoint(j.model.coordinate_names()[k]));

  // Gravity-compensation mode: every impedance and the null-space damping off; end stops and
  // the safety tasks stay on.
  core::ParameterSet p = core::ParameterSet::Defaults();
  for (core::ParamId id :
       {core::ParamId::kCartesianRightWeight, core::ParamId::kCartesianLeftWeight,
        core::ParamId::kTorsoWeight, core::ParamId::kBasePoseWeight, core::ParamId::kPostureWeight,
        core::ParamId::kManipulabilityWeight}) {
    p[id] = 0.0;
  }
  p[core::ParamId::kNullspaceDampingGain] = 0.0;
  p[core::ParamId::kSelfCollisionDampingRatio] = zeta;
  const core::RampedParameters params(p);

  core::RobotState state = controller->MakeState();
  core::References refs = controller->MakeReferences();
  core::Command command = controller->MakeCommand();
  ActuatorInput input = plant->ZeroInput();
  auto read = [&] { rwbc_test::ReadState(*plant, index, state, false); };
  read();
  ThrowResult run;
  run.zeta = zeta;
  if (controller->Activate(j.model, state, params, ws, refs) != core::Status::kOk) {
    run.ok = false;
    return run;
  }
  // Forearm hulls and the push direction (from the right forearm towards the left one).
  const std::vector<int> left = {j.hulls.Find("left_forearm_1"), j.hulls.Find("left_forearm_2")};
  const std::vector<int> right = {j.hulls.Find("right_forearm_1"), j.hulls.Find("right_forearm_2")};
  int pair_a = left[0];
  int pair_b = right[0];
  auto forearms = [&](const core::HullSet& h) { return h.Distance(pair_a, pair_b); };
  core::ForwardKinematics(j.model, ws, state.q);
  j.hulls.Update(ws);
  // Track the closest forearm pair of the start pose (a fixed pair: the minimum over several
  // pairs would jump when the closest pair changes).
  double closest = 1e9;
  for (int a : left) {
    for (int b : right) {
      const double d = j.hulls.Distance(a, b).distance;
      if (d < closest) {
        closest = d;
        pair_a = a;
        pair_b = b;
      }
    }
  }
  const core::HullDistance d_start = forearms(j.hulls);
  rwbc::plant_sim::Disturbance push;
  push.link = "left_arm_link_4";
  push.force_W = -kPushForce * d_start.normal_W;
  push.point_L = Eigen::Vector3d(0.0, -0.15, 0.0);  // along the forearm, near the wrist
  push.duration_s = kPushDuration;
  plant->ApplyDisturbance(push);

  const double dt = plant->time_step();
  core::Workspace energy_ws(j.model);
  double energy_min = 0.0;
  double energy_min_without = 0.0;
  double d_prev = d_start.distance;
  double t_min = -1.0;
  bool entered = false;
  for (int i = 0; i < static_cast<int>(1.2 / dt); ++i) {
    if (controller->Step(j.model, state, refs, params, ws, command) != core::Status::kOk) {
      run.ok = false;
      break;
    }
    // E of the state the controller was given (its potentials are those of that state), after
    // the push has ended.
    if (state.time > kPushDuration) {
      core::Crba(j.model, energy_ws, state.q);
      const double kinetic = 0.5 * state.v.dot(energy_ws.M * state.v);
      const double without = kinetic + controller->PotentialEnergy();
      const double energy = without + controller->CollisionPotentialEnergy();
      if (!run.energy_started) {
        run.energy_started = true;
        run.energy_after_push = energy;
        energy_min = energy;
        energy_min_without = without;
      }
      energy_min = std::min(energy_min, energy);
      energy_min_without = std::min(energy_min_without, without);
      run.energy_rise = std::max(run.energy_rise, energy - energy_min);
      run.energy_rise_without_collision =
          std::max(run.energy_rise_without_collision, without - energy_min_without);
    }
    rwbc_test::WriteCommand(command, index, input, false);
    if (!plant->Step(input).ok) {
      run.ok = false;
      break;
    }
    const core::CollisionDiagnostics& diag = command.diagnostics.self_collision;
    run.min_distance = std::min(run.min_distance, diag.min_distance);
    run.penetration = run.penetration || diag.penetration;
    const core::HullSet& hulls = controller->hulls();
    const double d = forearms(hulls).distance;
    for (int k = 0; k < std::min(diag.active_pairs, core::kMaxReportedPairs); ++k) {
      const core::ActivePair& pair = diag.pairs[static_cast<std::size_t>(k)];
      if (std::min(pair.hull_a, pair.hull_b) == std::min(pair_a, pair_b) &&
          std::max(pair.hull_a, pair.hull_b) == std::max(pair_a, pair_b)) {
        run.peak_force = std::max(run.peak_force, pair.force);
      }
    }
    const double speed = (d - d_prev) / dt;
    if (!entered && d < 0.15) {
      entered = true;
      run.approach_speed = -speed;
    }
    if (d < run.min_forearms) {
      run.min_forearms = d;
      t_min = state.time;
    } else if (t_min > 0.0) {
      run.rebound_speed = std::max(run.rebound_speed, speed);
    }
    d_prev = d;
    read();
  }
  return run;
}

TEST(Fig7, ForearmThrownOntoForearmNeverTouches) {
  std::vector<ThrowResult> runs;
  for (double zeta : {0.0, 0.3, 0.7, 1.0, 1.3}) runs.push_back(Throw(zeta));
  std::printf(
      "Fig. 7: left forearm pushed onto the right (%.0f N for %.2f s), F_max 100 N, d0 0.15 m\n",
      kPushForce, kPushDuration);
  std::printf(
      "   zeta | approach m/s | min d forearms m | min d all m | peak force N | rebound m/s\n");
  for (const ThrowResult& r : runs) {
    std::printf("  %5.2f | %12.3f | %16.4f | %11.4f | %12.1f | %11.3f\n", r.zeta, r.approach_speed,
                r.min_forearms, r.min_distance, r.peak_force, r.rebound_speed);
  }
  std::printf(
      "after the push, E = kinetic + PotentialEnergy + CollisionPotentialEnergy:\n"
      "   zeta | E at push end J | largest rise of E J | the same without collision J\n");
  for (const ThrowResult& r : runs) {
    std::printf("  %5.2f | %15.4f | %19.3g | %28.3g\n", r.zeta, r.energy_after_push, r.energy_rise,
                r.energy_rise_without_collision);
  }
  for (const ThrowResult& r : runs) {
    EXPECT_TRUE(r.ok) << "zeta " << r.zeta;
    EXPECT_FALSE(r.penetration) << "zeta " << r.zeta;
    EXPECT_GT(r.min_distance, 0.0) << "zeta " << r.zeta;
    EXPECT_LT(r.min_forearms, 0.15) << "the push must reach the activation zone, zeta " << r.zeta;
  }
  // The repulsion's potential closes the energy account: with ζ = 0 E gains only what the 1 kHz
  // sampling and the plant's integration add (measured 3.3 mJ of 4.0 J), with ζ > 0 the damping
  // only takes from it (measured 0), and the account without the collision potentials misses
  // what the repulsion stores (measured 1.51 J with ζ = 0, 0.151 J with ζ = 0.3).
  for (const ThrowResult& r : runs) {
    ASSERT_TRUE(r.energy_started) << "zeta " << r.zeta;
    ASSERT_GT(r.energy_after_push, 0.0) << "zeta " << r.zeta;
    const double tolerance = r.zeta > 0.0 ? 1e-6 : 1e-2;
    EXPECT_LE(r.energy_rise, tolerance * r.energy_after_push) << "zeta " << r.zeta;
  }
  EXPECT_GT(runs[0].energy_rise_without_collision, 0.1 * runs[0].energy_after_push);
  EXPECT_GT(runs[1].energy_rise_without_collision, 0.01 * runs[1].energy_after_push)
      << "zeta 0.3 (measured 0.151 J of 3.83 J)";

  // Loose trend: the most damped run rebounds slower and more gently than the undamped one.
  EXPECT_LT(runs.back().rebound_speed, runs.front().rebound_speed);
  EXPECT_LE(runs.back().rebound_speed, 0.7 * runs.front().rebound_speed);
}

}  // namespace
