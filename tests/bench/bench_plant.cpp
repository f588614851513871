// Plant step time on Justin, per solver, base model and finger model. Reports median, p99 and p99.9
// of the thread CPU time of one Step (CLOCK_THREAD_CPUTIME_ID), and the ratio QuickStep / WorldStep
// from the same run.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <ctime>
#include <string>
#include <tuple>
#include <vector>

#include "justin_plant.hpp"
#include "rwbc/plant_sim/plant_sim.hpp"

namespace {

using rwbc::plant_sim::ActuatorInput;
using rwbc::plant_sim::PlantConfig;
using rwbc::plant_sim::PlantSim;
using rwbc::plant_sim::Solver;

PlantConfig JustinConfig(Solver solver, bool kinematic_platform, bool decoupled_fingers) {
  PlantConfig config = rwbc_test::JustinPlantModel();  // model.yaml's robot
  config.solver = solver;
  config.kinematic_platform = kinematic_platform;
  if (decoupled_fingers) {
    for (const char* hand : {"right", "left"}) {
      for (int f = 1; f <= 4; ++f) {
        config.decoupled_joints.push_back(std::string(hand) + "_hand_finger_" + std::to_string(f) +
                                          "_joint_1");
      }
    }
  }
  config.initial_positions = {{"torso_joint_2", 0.3},    {"torso_joint_3", 0.6},
                              {"torso_joint_4", -0.9},   {"right_arm_joint_2", 0.5},
                              {"left_arm_joint_2", 0.5}, {"right_arm_joint_4", 1.0},
                              {"left_arm_joint_4", 1.0}};
  return config;
}

double ThreadSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

void BM_PlantStepJustin(benchmark::State& state) {
  const auto solver = static_cast<Solver>(state.range(0));
  const int mode = static_cast<int>(state.range(1));  // 0 moving, 1 braked, 2 alternating
  const bool kinematic = state.range(2) != 0;
  const bool decoupled = state.range(3) != 0;
  const auto plant =
      PlantSim::FromUrdfFile(std::string(RWBC_CONFIG_DIR) + "/robots/justin/justin.urdf",
                             JustinConfig(solver, kinematic, decoupled));
  ActuatorInput in = plant->ZeroInput();
  in.base_velocity = {0.2, 0.05, 0.1};
  // Gravity on, the robot braked every other 500 steps: both motor-free and motor-heavy steps.
  std::vector<double> samples;
  samples.reserve(20000);
  std::size_t k = 0;
  for (auto _ : state) {
    in.brake = mode == 1 || (mode == 2 && (k / 500) % 2 == 1);
    const double t0 = ThreadSeconds();
    benchmark::DoNotOptimize(plant->Step(in));
    samples.push_back(ThreadSeconds() - t0);
    ++k;
  }
  std::sort(samples.begin(), samples.end());
  auto quantile = [&](double p) {
    return samples[std::min(samples.size() - 1, static_cast<std::size_t>(p * samples.size()))];
  };
  state.counters["median_us"] = 1e6 * quantile(0.5);
  state.counters["p99_us"] = 1e6 * quantile(0.99);
  state.counters["p999_us"] = 1e6 * quantile(0.999);
  state.SetLabel(std::string(solver == Solver::kWorldStep ? "dWorldStep" : "dWorldQuickStep(50)") +
                 (decoupled ? " fingers decoupled" : ""));
}
// Args: solver, mode (0 moving, 1 braked, 2 alternating), kinematic platform, decoupled fingers.
BENCHMARK(BM_PlantStepJustin)
    ->ArgsProduct({{static_cast<int>(Solver::kWorldStep), static_cast<int>(Solver::kQuickStep)},
                   {0, 1, 2},
                   {1, 0},
                   {0, 1}})
    ->Iterations(5000)
    ->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
