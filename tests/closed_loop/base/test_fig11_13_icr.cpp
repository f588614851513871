// Paper Figs. 11–13 (control law §7, §13): a base trajectory whose ICR sweeps past two wheels at
// 5.7 cm, streamed to the base pose task, on the ODE plant's steered wheels (rate ≤ 5 rad/s).
// The base-only part of the Justin URDF is simulated (platform and wheel modules; the upper body
// plays no part in the ICR experiment and would cost ~3 ms per step).
//   Figs. 11, 12: ICR avoidance off vs on → the steering-rate peaks drop and, with it on, stay
//                 below the plant's 5 rad/s (the nominal motion alone needs ~13 rad/s and
//                 saturates); the path deviation from the nominal trajectory is reported.
//                 "On" is the field plus the workless rate limiter (icr.max_steering_rate); the
//                 field alone is run and reported too: it keeps the ICR away from the wheels but
//                 raises the peaks (the ICR, held back on approach by a radial field, is released
//                 past the wheel and sweeps round it fast).
//   Fig. 13:      ICR avoidance on, legs held vs leg repulsion on → deviation reported (the paper
//                 saw 32 % less with legs).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "../justin_fixture.hpp"
#include "rwbc/core/controller/controller.hpp"
#include "rwbc/core/model/model.hpp"
#include "rwbc/plant_sim/plant.hpp"

namespace {

using rwbc::plant_sim::Plant;
using rwbc::plant_sim::PlantConfig;
namespace core = rwbc::core;

using rwbc_test::kUrdf;

// The Justin URDF cut down to the virtual base joints, the platform and the wheel modules.
std::string BaseOnlyUrdf() {
  std::ifstream in(kUrdf);
  std::stringstream buffer;
  buffer << in.rdbuf();
  const std::string urdf = buffer.str();
  std::set<std::string> keep{"world", "base_x_link", "base_y_link", "base_link"};
  for (const auto& m : rwbc_test::JustinPlantModel().wheel_modules) {
    for (const std::string& joint : {m.leg_joint, m.steer_joint, m.wheel_joint}) {
      keep.insert(joint.substr(0, joint.rfind("_joint")) + "_link");  // leg_fl_joint → leg_fl_link
    }
  }
  std::string out = "<?xml version=\"1.0\"?>\n<robot name=\"justin_base\">\n";
  const std::regex link(R"re(<link\s+name="([^"]+)"[\s\S]*?</link>)re");
  for (auto it = std::sregex_iterator(urdf.begin(), urdf.end(), link); it != std::sregex_iterator();
       ++it) {
    if (keep.count((*it)[1].str()) != 0) out += "  " + it->str() + "\n";
  }
  const std::regex joint(
      R"re(<joint\s+name="[^"]+"[\s\S]*?<child\s+link="([^"]+)"[\s\S]*?</joint>)re");
  for (auto it = std::sregex_iterator(urdf.begin(), urdf.end(), joint);
       it != std::sregex_iterator(); ++it) {
    if (keep.count((*it)[1].str()) != 0) out += "  " + it->str() + "\n";
  }
  return out + "</robot>\n";
}

PlantConfig BasePlant() {
  PlantConfig config;
  config.self_collision = false;
  const PlantConfig justin = rwbc_test::JustinPlantModel();
  config.wheel_modules = justin.wheel_modules;
  config.base = justin.base;
  return config;
}

core::ControllerConfig BaseController() {
  core::ControllerConfig config = rwbc_test::JustinController();
  config.tcp_frames = {"", ""};
  config.torso_frame = "";
  config.position_controlled_joints.clear();
  config.arm_joints = {std::vector<std::string>{}, std::vector<std::string>{}};
  config.hand_joint_prefixes.clear();
  config.linear_limits.clear();
  return config;
}

// Nominal motion: rotation at ω about an ICR moving along y = kIcrY from x = +1.2 to −1.2 at
// 0.6 m/s (closest approach to wheels fl and rl: 0.057 m), with a smooth speed ramp.
constexpr double kOmega = 0.5;
constexpr double kIcrY = 0.2;
constexpr double kIcrSpeed = 0.6;
constexpr double kStart = 0.3;  // s before the motion starts
constexpr double kRamp = 0.5;   // s
constexpr double kDuration = 4.6;
constexpr double kSettled = 1.2;  // s: wheels aligned with the nominal motion

Eigen::Vector2d NominalIcr(double t) {
  return {1.5 - kIcrSpeed * std::max(0.0, t - kStart), kIcrY};
}
Eigen::Vector3d NominalVelocity(double t) {
  if (t < kStart) return Eigen::Vector3d::Zero();
  const double s = std::min(1.0, (t - kStart) / kRamp);
  const double scale = s * s * (3.0 - 2.0 * s);
  const Eigen::Vector2d c = NominalIcr(t);
  return scale * Eigen::Vector3d(kOmega * c.y(), -kOmega * c.x(), kOmega);
}

struct RunResult {
  std::array<double, 4> peak_steering_measured{};  // |β̇| from the plant, rad/s
  std::array<double, 4> peak_steering_demand{};    // implied by the command, rad/s
  double rms_path_deviation{0.0};                  // platform position vs nominal, m
  double max_path_deviation{0.0};
  double rms_icr_deviation{0.0};  // commanded ICR vs nominal ICR (platform frame), m
  double min_icr_wheel_distance{1e9};
  std::array<double, 4> max_leg{};
  std::vector<std::array<double, 8>> trace;  // t, c_x, c_y, β̇ fl, fr, rl, rr, leg fl
};

// max_rate < 0: the default icr.max_steering_rate; 0: the rate limiter off (the field alone).
RunResult Simulate(bool icr, bool legs, double icr_gain = 3000.0, double legs_gain = 600.0,
                   double max_rate = -1.0) {
  const std::string urdf = BaseOnlyUrdf();
  const std::unique_ptr<Plant> owned = rwbc::plant_sim::MakePlant(urdf, BasePlant());
  Plant& plant = *owned;
  core::ModelOptions options;
  for (const auto& m : rwbc_test::JustinPlantModel().wheel_modules) {
    for (const std::string& joint : {m.leg_joint, m.steer_joint, m.wheel_joint}) {
      options.locked_joints.push_back({joint, 0.0});
    }
  }
  const core::Model model = core::Model::FromUrdfString(urdf, options);
  core::Workspace ws(model);
  core::Controller controller = core::Controller::Configure(model, BaseController());
  core::ParameterSet p = core::ParameterSet::Defaults();
  p[core::ParamId::kBasePoseStiffnessTranslational] = 3000.0;
  p[core::ParamId::kBasePoseStiffnessRotational] = 1000.0;
  // A stiff tracking spring, unsaturated (and the safety barriers above it, core::Validate).
  p[core::ParamId::kBasePoseMaxForce] = 2000.0;
  p[core::ParamId::kSelfCollisionBarrierForce] = 6000.0;
  p[core::ParamId::kObstaclesBarrierForce] = 6000.0;
  p[core::ParamId::kBaseDampingTranslational] = 1.0;
  p[core::ParamId::kBaseDampingRotational] = 0.1;
  p[core::ParamId::kBaseForceThreshold] = 0.0;
  p[core::ParamId::kBaseMomentThreshold] = 0.0;
  p[core::ParamId::kBaseMaxVelocityTranslational] = 2.0;
  p[core::ParamId::kBaseMaxVelocityRotational] = 3.0;
  p[core::ParamId::kIcrWeight] = icr ? 1.0 : 0.0;
  p[core::ParamId::kLegsWeight] = legs ? 1.0 : 0.0;
  p[core::ParamId::kIcrGain] = icr_gain;
  p[core::ParamId::kLegsGain] = legs_gain;
  if (max_rate >= 0.0) p[core::ParamId::kIcrMaxSteeringRate] = max_rate;
  const core::RampedParameters params(p);

  std::vector<int> index;
  for (int k = 0; k < model.nv(); ++k)
    index.push_back(*plant.FindJoint(model.coordinate_names()[k]));
  core::RobotState state = controller.MakeState();
  state.leg_length = Eigen::VectorXd::Zero(4);
  core::References refs = controller.MakeReferences();
  core::Command command = controller.MakeCommand();
  auto input = plant.ZeroInput();
  auto read = [&] { rwbc_test::ReadState(plant, index, state, true); };
  read();
  EXPECT_EQ(controller.Activate(model, state, params, ws, refs), core::Status::kOk);

  RunResult run;
  Eigen::Vector3d nominal_W = refs.base_pose_W;
  const double dt = plant.time_step();
  const int steps = static_cast<int>(kDuration / dt);
  double sum_path = 0.0;
  double sum_icr = 0.0;
  int icr_samples = 0;
  for (int i = 0; i < steps; ++i) {
    // Nominal pose: ν integrated in the world (exact rotation over the step).
    const double t = state.time;
    const Eigen::Vector3d nu = NominalVelocity(t + 0.5 * dt);
    nominal_W.head<2>() +=
        Eigen::Rotation2Dd(nominal_W.z() + 0.5 * dt * nu.z()) * nu.head<2>() * dt;
    nominal_W.z() += nu.z() * dt;
    refs.base_pose_W = nominal_W;

    EXPECT_EQ(controller.Step(model, state, refs, params, ws, command), core::Status::kOk);
    input.base_velocity = command.base_velocity_P;
    input.leg_velocity = command.leg_velocity;
    EXPECT_TRUE(plant.Step(input).ok);
    read();

    const auto& s = plant.sensors();
    const core::MobileBaseDiagnostics& d = command.diagnostics.base;
    // Peaks after the initial alignment of the wheels (they start at 0 and saturate turning in).
    for (int w = 0; w < 4 && t > kSettled; ++w) {
      run.peak_steering_measured[w] =
          std::max(run.peak_steering_measured[w], std::abs(s.steering_rate[w]));
      run.peak_steering_demand[w] = std::max(run.peak_steering_demand[w], d.steering_rate[w]);
      run.max_leg[w] = std::max(run.max_leg[w], s.leg_length[w]);
    }
    const Eigen::Vector3d truth = plant.ground_truth().base_pose;
    const double e = (truth.head<2>() - nominal_W.head<2>()).norm();
    sum_path += e * e;
    run.max_path_deviation = std::max(run.max_path_deviation, e);
    if (t > kStart + kRamp && !d.icr_at_infinity) {
      const Eigen::Vector2d c = d.icr_position_P;
      const double ec = (c - NominalIcr(t)).norm();
      sum_icr += ec * ec;
      ++icr_samples;
      for (int w = 0; w < 4; ++w) {
        const Eigen::Vector2d wheel_p =
            Eigen::Vector2d(w < 2 ? 0.343 : -0.343, w % 2 ? -0.257 : 0.257);
        run.min_icr_wheel_distance = std::min(run.min_icr_wheel_distance, (c - wheel_p).norm());
      }
    }
    if (i % 50 == 0) {
      run.trace.push_back({t, d.icr_position_P.x(), d.icr_position_P.y(), s.steering_rate[0],
                           s.steering_rate[1], s.steering_rate[2], s.steering_rate[3],
                           s.leg_length[0]});
    }
  }
  run.rms_path_deviation = std::sqrt(sum_path / steps);
  run.rms_icr_deviation = std::sqrt(sum_icr / std::max(1, icr_samples));
  return run;
}

void Print(const char* name, const RunResult& r) {
  std::printf(
      "%-22s peak |steer rate| measured (fl fr rl rr) %.2f %.2f %.2f %.2f rad/s; demanded %.2f "
      "%.2f %.2f %.2f rad/s\n%-22s path deviation rms %.4f m max %.4f m; ICR deviation rms "
      "%.4f m; closest ICR-wheel %.4f m; max leg fl %.3f rl %.3f m\n",
      name, r.peak_steering_measured[0], r.peak_steering_measured[1], r.peak_steering_measured[2],
      r.peak_steering_measured[3], r.peak_steering_demand[0], r.peak_steering_demand[1],
      r.peak_steering_demand[2], r.peak_steering_demand[3], "", r.rms_path_deviation,
      r.max_path_deviation, r.rms_icr_deviation, r.min_icr_wheel_distance, r.max_leg[0],
      r.max_leg[2]);
}

double Peak(const std::array<double, 4>& a) { return *std::max_element(a.begin(), a.end()); }

TEST(Fig11to13, DISABLED_GainSweep) {
  for (double g : {1000.0, 3000.0, 6000.0, 12000.0}) {
    char name[64];
    std::snprintf(name, sizeof name, "kappa %.0f", g);
    Print(name, Simulate(true, false, g));
    for (double gl : {300.0, 1000.0}) {
      std::snprintf(name, sizeof name, "kappa %.0f legs %.0f", g, gl);
      Print(name, Simulate(true, true, g, gl));
    }
  }
}

TEST(Fig11to13, IcrRepulsionLowersSteeringPeaksAndLegsReduceTheDeviation) {
  const RunResult off = Simulate(false, false);
  const RunResult field = Simulate(true, false, 1000.0, 600.0, 0.0);
  const RunResult on = Simulate(true, false, 1000.0);
  const RunResult legs = Simulate(true, true, 1000.0, 1000.0);
  Print("ICR off, legs held", off);
  Print("field only (no limit)", field);
  Print("ICR on, legs held", on);
  Print("ICR on, legs on", legs);
  std::printf("Fig. 11/12 trace (every 50 ms): t  c_x c_y [off | on | on+legs]  steer fl rl\n");
  for (std::size_t k = 0; k < off.trace.size(); k += 4) {
    std::printf(
        "%.2f  %6.3f %6.3f | %6.3f %6.3f | %6.3f %6.3f   fl %5.2f %5.2f %5.2f  rl %5.2f "
        "%5.2f %5.2f  leg %.3f\n",
        off.trace[k][0], off.trace[k][1], off.trace[k][2], on.trace[k][1], on.trace[k][2],
        legs.trace[k][1], legs.trace[k][2], off.trace[k][3], on.trace[k][3], legs.trace[k][3],
        off.trace[k][5], on.trace[k][5], legs.trace[k][5], legs.trace[k][7]);
  }
  const double peak_off = Peak(off.peak_steering_demand);
  const double peak_on = Peak(on.peak_steering_demand);
  std::printf(
      "Fig. 12: steering-rate demand peak %.2f → %.2f rad/s (%+.0f %%; field alone %.2f); "
      "measured at the plant %.2f → %.2f rad/s (field alone %.2f)\n",
      peak_off, peak_on, 100.0 * (peak_on / peak_off - 1.0), Peak(field.peak_steering_demand),
      Peak(off.peak_steering_measured), Peak(on.peak_steering_measured),
      Peak(field.peak_steering_measured));
  std::printf(
      "Fig. 13: ICR deviation rms %.4f m (legs held) → %.4f m (legs on): %+.0f %%; path "
      "deviation rms %.4f → %.4f m: %+.0f %% (paper: −32 %%)\n",
      on.rms_icr_deviation, legs.rms_icr_deviation,
      100.0 * (legs.rms_icr_deviation / on.rms_icr_deviation - 1.0), on.rms_path_deviation,
      legs.rms_path_deviation, 100.0 * (legs.rms_path_deviation / on.rms_path_deviation - 1.0));

  // Without avoidance the trajectory is infeasible: the steering saturates at the plant.
  EXPECT_GE(Peak(off.peak_steering_measured), 4.99);
  // With it the peaks drop, demanded and measured, and stay below the plant's limit.
  EXPECT_LT(peak_on, 0.5 * peak_off);
  EXPECT_LT(Peak(on.peak_steering_measured), 4.9);
  EXPECT_LT(peak_on, 4.9);
  // The ICR keeps (at least twice) further from the wheels.
  EXPECT_GT(on.min_icr_wheel_distance, 2.0 * off.min_icr_wheel_distance);
  // The price: a (bounded) deviation from the nominal path.
  EXPECT_LT(on.rms_path_deviation, 1.2 * off.rms_path_deviation);
  // Fig. 13: with leg repulsion the deviation from the nominal trajectory is lower than with
  // the legs held, for the ICR and for the path (measured: -18 % and -4 %; the paper saw -32 %,
  // which is reported above, not asserted).
  EXPECT_LT(legs.rms_icr_deviation, on.rms_icr_deviation);
  EXPECT_LT(legs.rms_path_deviation, on.rms_path_deviation);
  // The legs extend away from the ICR and stay inside their limits. NOT asserted: their
  // steering peaks (the leg rate reverses as the ICR passes a wheel and turns it fast; the
  // limiter accounts for the leg rate but not for its change).
  EXPECT_GT(legs.max_leg[0], 0.005);
  for (double leg : legs.max_leg) EXPECT_LE(leg, 0.10 + 1e-6);
}

}  // namespace
