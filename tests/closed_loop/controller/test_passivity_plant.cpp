// Passivity of the closed loop on the ODE plant (issue 4): goals fixed, no disturbance, start
// away from the goals; the storage function E = ½ q̇ᵀ M(q) q̇ + Σ controller potentials must not
// rise over 10 s beyond what the sampled loop, the plant's integrator and (with the paper's law)
// the null-space projection inject.
//
// Gravity: the plant's gravity is the potential U_g(q), the controller's compensation τ = g(q)
// the potential −U_g(q) of the same URDF, so both cancel in E; what the ODE model differs by
// (merged bodies, minimum masses) is part of the measured rise. The base is held by the
// admittance's own virtual stiction (thresholds raised to their maxima, checked every step): the
// plant's platform is a kinematic body, i.e. of infinite mass, so a moving base would exchange
// energy with the upper body that no storage function of the controller accounts for.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>

#include "closed_loop_fixture.hpp"
#include "rwbc/core/model/algorithms.hpp"

namespace {

namespace core = rwbc::core;

struct EnergyTrace {
  double e0{0.0};
  double e_end{0.0};
  double max_rise{0.0};  // max over t of E(t) − min_{s ≤ t} E(s), J
  double t_worst{0.0};
  bool base_held{true};
  // The controller's excess power Π (Controller::excess_power(), dE/dt on its model), integrated
  // over the run: ∫ Π dt against E(end) − E(0), and ∫ max(Π, 0) dt, the energy the projection
  // injected.
  double predicted_change{0.0};
  double injected{0.0};
  // With ControllerConfig::energy_tank: the rise of E + T (T the tank before the step that
  // pays for the coming interval), the tank at the end, the largest blend β, the steps with
  // β > 0, and the largest Π after the blend.
  double max_rise_with_tank{0.0};
  double tank_end{0.0};
  double max_blend{0.0};
  int blended_steps{0};
  double max_excess_power{0.0};
};

class PlantPassivity : public rwbc_test::JustinClosedLoop {
 protected:
  // Rebuilds the plant with another time step or solver (same configuration) and re-activates.
  void UsePlant(double dt, rwbc::plant_sim::Solver solver) {
    plant_config_.time_step_s = dt;
    plant_config_.solver = solver;
    plant_ = rwbc::plant_sim::LoadPlant(rwbc_test::kUrdf, plant_config_);
    input_ = plant_->ZeroInput();
    ReadSensors();
    ASSERT_EQ(controller_->Activate(*model_, state_, params_, *ws_, refs_), core::Status::kOk);
  }

  // Runs `duration` seconds from offset goals; E is evaluated on the state the controller saw.
  EnergyTrace Run(double duration) {
    core::ParameterSet set = params_.target();
    set[core::ParamId::kBaseForceThreshold] = core::Info(core::ParamId::kBaseForceThreshold).max;
    set[core::ParamId::kBaseMomentThreshold] = core::Info(core::ParamId::kBaseMomentThreshold).max;
    EXPECT_FALSE(params_.Request(set, state_.time, 0.0).has_value());
    // Both TCP goals 6 cm off and turned by 0.25 rad (as the core-model passivity test).
    for (int s = 0; s < core::kNumSides; ++s) {
      core::Pose goal = refs_.tcp[s].target();
      goal.p_W += Eigen::Vector3d(0.06, s == 0 ? -0.04 : 0.04, -0.05);
      goal.q_WF =
          Eigen::Quaterniond(Eigen::AngleAxisd(0.25, Eigen::Vector3d(1, 1, 0).normalized())) *
          goal.q_WF;
      refs_.tcp[s].SetPoint(goal);
    }
    core::Workspace energy_ws(*model_);
    EnergyTrace trace;
    double e_min = 0.0;
    double s_min = 0.0;         // running minimum of E + T
    double excess_power = 0.0;  // Π of the previous step: it acts over the step into this one
    const int steps = static_cast<int>(duration / plant_->time_step());
    for (int i = 0; i <= steps; ++i) {
      const double tank = controller_->tank_energy();  // pays for [t, t + dt]
      EXPECT_EQ(controller_->Step(*model_, state_, refs_, params_, *ws_, command_),
                core::Status::kOk)
          << "t = " << state_.time;
      trace.max_blend = std::max(trace.max_blend, command_.diagnostics.tank_blend);
      trace.blended_steps += command_.diagnostics.tank_blend > 0.0 ? 1 : 0;
      trace.max_excess_power = std::max(trace.max_excess_power, controller_->excess_power());
      trace.tank_end = controller_->tank_energy();
      trace.base_held = trace.base_held && command_.diagnostics.base_at_rest &&
                        command_.base_velocity_P.norm() == 0.0;
      core::ForwardKinematics(*model_, energy_ws, state_.q);
      core::ComputeMassMatrix(*model_, energy_ws);
      const double energy =
          core::KineticEnergy(energy_ws, state_.v) + controller_->PotentialEnergy();
      if (i == 0) {
        trace.e0 = energy;
        e_min = energy;
        s_min = energy + tank;
      }
      trace.max_rise_with_tank = std::max(trace.max_rise_with_tank, energy + tank - s_min);
      s_min = std::min(s_min, energy + tank);
      if (energy - e_min > trace.max_rise) {
        trace.max_rise = energy - e_min;
        trace.t_worst = state_.time;
      }
      e_min = std::min(e_min, energy);
      trace.e_end = energy;
      if (i > 0) {
        trace.predicted_change += excess_power * plant_->time_step();
        trace.injected += std::max(excess_power, 0.0) * plant_->time_step();
      }
      excess_power = controller_->excess_power();
      for (int k = 0; k < model_->nv(); ++k) input_.tau[index_[k]] = command_.tau(k);
      input_.position = command_.position;
      input_.base_velocity = command_.base_velocity_P;
      const auto status = plant_->Step(input_);
      EXPECT_TRUE(status.ok) << status.reason;
      if (!status.ok) break;
      ReadSensors();
    }
    return trace;
  }

  void Report(const EnergyTrace& t, double duration) const {
    std::printf(
        "Plant passivity over %.0f s, %.3g ms steps (%s): E(0) = %.4f J, E(end) = %.6f "
        "J, max rise above the running minimum %.3g J (%.2g of E(0)) at t = %.3f s; integral of "
        "the excess power %.6f J (E(end) - E(0) = %.6f J), of its positive part %.3g J\n",
        duration, 1e3 * plant_->time_step(),
        plant_config_.solver == rwbc::plant_sim::Solver::kWorldStep ? "dWorldStep"
                                                                    : "dWorldQuickStep",
        t.e0, t.e_end, t.max_rise, t.max_rise / t.e0, t.t_worst, t.predicted_change, t.e_end - t.e0,
        t.injected);
  }

  // 10 s with ControllerConfig::energy_tank (activated with the parameters in force): the base
  // held and E down to a fifth.
  EnergyTrace RunWithEnergyTank(const char* label) {
    core::ControllerConfig config = rwbc_test::JustinController();
    config.energy_tank = true;
    UseController(config);
    const double duration = 10.0;
    const EnergyTrace t = Run(duration);
    Report(t, duration);
    ReportTank(t, label);
    EXPECT_TRUE(t.base_held);
    EXPECT_LT(t.e_end, 0.2 * t.e0);
    return t;
  }

  static void ReportTank(const EnergyTrace& t, const char* label) {
    std::printf(
        "%s: max rise of E + T %.3g J (%.2g of E(0)), tank at the end %.4f J, max blend %.3g "
        "on %d steps, max excess power %.3g W\n",
        label, t.max_rise_with_tank, t.max_rise_with_tank / t.e0, t.tank_end, t.max_blend,
        t.blended_steps, t.max_excess_power);
  }

  // 10 s from offset goals: the base held, E down to a fifth, and no rise above `tolerance` E(0).
  void ExpectPassive(double tolerance) {
    const double duration = 10.0;
    const EnergyTrace t = Run(duration);
    Report(t, duration);
    EXPECT_TRUE(t.base_held);
    EXPECT_LT(t.e_end, 0.2 * t.e0);
    EXPECT_LT(t.max_rise, tolerance * t.e0);
    ExpectAccountedFor(t);
  }

  // The controller's energy account holds on the plant: ∫ Π dt matches E(end) − E(0) within
  // 1 % of E(0) (what the ODE model and the sampling differ by), and every rise of E is power
  // the controller reported, not the plant's: the rise is at most 1.1 ∫ max(Π, 0) dt + 20 µJ.
  static void ExpectAccountedFor(const EnergyTrace& t) {
    EXPECT_NEAR(t.predicted_change, t.e_end - t.e0, 0.01 * t.e0);
    EXPECT_LE(t.max_rise, 1.1 * t.injected + 2e-5);
  }
};

// The plant at its default 1 kHz with dWorldStep (the exact LCP solver; PlantConfig's default).
//
// The paper's law (rwbc_test::JustinController()). Measured: max rise 1.34 mJ (1.3e-4 E(0)) at
// t = 1.80 s at 1 kHz, 1.36 mJ at 4 kHz (DISABLED_TotalEnergyAtFourKilohertz), 1.22 mJ at
// t = 1.79 s on the core's own rigid-body model at 4 kHz (unit Passivity tests): the rise does not
// shrink with the step, so it is neither dWorldStep's integration error nor the 1 kHz sampling. It
// is the law's: the level-2 impedances (posture, torso) pass through the configuration-dependent
// N, their damping as −N D q̇ (no sign while the TCPs move) and their springs as N ∂V₂/∂q
// (work (J q̇)ᵀ Λ J M̃⁻¹ ∂V₂/∂q, no sign); with N = I the core-model rise is 0, with level 2
// off 36 µJ; end stops, manipulability rows and N_c are not active in this run (see
// tests/unit/controller/test_passivity.cpp for the table). The paper's projection does not
// guarantee passivity, so the tolerance is a regression bound, not a guarantee: 3e-4 E(0)
// (3 mJ), 2.2 times the measured rise. dWorldQuickStep (50 iterations) rises by 71 mJ
// (7e-3 E(0)) within 0.15 s: its constraint error injects energy, so it is not used.
//
// The controller's excess power Π accounts for the rise: ∫ max(Π, 0) dt = 1.36 mJ against the
// measured 1.34 mJ (∫ Π dt = −9.295 J against E(end) − E(0) = −9.272 J). Π > 0 from t = 1.27
// to 1.80 s, at most 4.4 mW, while the robot creeps with E within 1 mJ of its end value: E
// passes 0.79430 J at t = 1.26 s and ends at 0.79543 J. The law's equilibrium, Jᵀ F₁ + N τ₂ = 0
// with τ₂ ≠ 0, is not the minimum of E, so E cannot be a Lyapunov function near it; added
// damping does not make it one (from rest at the minimum of E every law of the hierarchy raises
// E by 0.1 J: Passivity.NoStrictHierarchyKeepsTheTotalEnergyFromRising). Tried: −α D q̇
// (posture and base damping) whenever Π > 0, with α = Π / q̇ᵀ D q̇ capped: cap 1, rise 1.38 mJ;
// cap 3, 1.74 mJ (Π ~ |q̇| there, q̇ᵀ D q̇ ~ |q̇|²).
TEST_F(PlantPassivity, TotalEnergyRiseFromOffsetGoalsIsBoundedOnThePlant) {
  ASSERT_EQ(plant_config_.solver, rwbc::plant_sim::Solver::kWorldStep);
  const double duration = 10.0;
  const EnergyTrace t = Run(duration);
  Report(t, duration);
  EXPECT_TRUE(t.base_held);
  EXPECT_GT(t.e0, 1.0);
  EXPECT_LT(t.e_end, 0.2 * t.e0);
  EXPECT_LT(t.max_rise, 3e-4 * t.e0);
  ExpectAccountedFor(t);
}

// With the level-2 damping on the null-space velocity (nullspace_velocity_damping: −N D Nᵀ q̇
// on the upper body, control law §11) E never rises on the plant: measured max rise 0 J (E is
// non-increasing at every step of 10 s). Tolerance 1e-5 E(0) (0.1 mJ): the core model's
// integrator share (36 µJ with level 2 off) with margin. The springs' share (previous test)
// stays: it is absorbed here by the TCP damping at the paper's ζ = 0.7, not in general.
TEST_F(PlantPassivity, TotalEnergyBarelyRisesFromOffsetGoalsWithNullSpaceVelocityDamping) {
  core::ControllerConfig config = rwbc_test::JustinController();
  config.nullspace_velocity_damping = true;
  UseController(config);
  ExpectPassive(1e-5);
}

// The passive option: the damping on Nᵀ q̇ as above plus the unprojected joint damping
// −0.2 D q̇ of the posture that Fig. 14 needs with it (Fig14.PassiveOptionSettles...).
// Measured: max rise 19 µJ (1.9e-6 E(0)) at t = 9.978 s, when E is within 1 mJ of its
// final value; ∫ max(Π, 0) dt = 19 µJ: the projected springs' share, as above. Tolerance
// 1e-5 E(0).
TEST_F(PlantPassivity, PassiveOptionTotalEnergyBarelyRisesFromOffsetGoals) {
  UsePassiveOption();
  ExpectPassive(1e-5);
}

// The energy tank over the paper's law (ControllerConfig::energy_tank, controller.yaml's
// energy_tank.*: 0.5 J at the start, σ = 0.1, 2 J capacity). The tank pays what the projection
// injects, so the law runs unchanged (β = 0 at every step) while E + T never rises.
TEST_F(PlantPassivity, EnergyTankTotalWithTankNeverIncreases) {
  const EnergyTrace t = RunWithEnergyTank("Energy tank");
  EXPECT_LT(t.max_rise_with_tank, 1e-5 * t.e0);
  EXPECT_EQ(t.blended_steps, 0) << "the tank had to yield: the law is not the paper's here";
  EXPECT_GT(t.tank_end, 0.0);
  ExpectAccountedFor(t);
}

// A tank that starts empty and is never filled (σ = 0, T(0) = 0): whenever the projection would
// inject energy (Π > 0) the hierarchy yields just enough for Π = 0, so on the controller's model
// E itself, kinetic + all potentials, never rises, and the robot still comes to rest.
// On the plant this does not carry over. Measured: the blend acts on 4305 of 10001 steps (β up to
// 0.93), switching between the projected and the unprojected torque from step to step, and E
// rises by 0.74 mJ (7.4e-5 E(0), the paper's law: 1.34 mJ). ∫ Π dt = −12.71 J against
// E(end) − E(0) = −9.34 J: at 1 kHz Π sampled at the step's start no longer describes the
// step. So only the model-side guarantee and the convergence are asserted here; the tank with
// energy in it (previous test) is the usable form.
TEST_F(PlantPassivity, EmptyEnergyTankMakesTheModelsExcessPowerNonPositive) {
  core::ParameterSet set = params_.target();
  set[core::ParamId::kEnergyTankFillFraction] = 0.0;
  set[core::ParamId::kEnergyTankInitialEnergy] = 0.0;
  ASSERT_FALSE(params_.Request(set, state_.time, 0.0).has_value());
  const EnergyTrace t = RunWithEnergyTank("Empty energy tank");
  EXPECT_LE(t.max_excess_power, 1e-9);
  EXPECT_EQ(t.tank_end, 0.0);
  EXPECT_GT(t.blended_steps, 0) << "the projection never injected energy: nothing was tested";
}

// The same at 4 kHz (plant and controller), to separate the sampling's share of the rise from
// the rest. Slow (~4x); run with --gtest_also_run_disabled_tests.
TEST_F(PlantPassivity, DISABLED_TotalEnergyAtFourKilohertz) {
  UsePlant(2.5e-4, rwbc::plant_sim::Solver::kWorldStep);
  const double duration = 10.0;
  const EnergyTrace t = Run(duration);
  Report(t, duration);
  EXPECT_TRUE(t.base_held);
  EXPECT_LT(t.max_rise, 1e-3 * t.e0);
}

// The same with the iterative solver (measurement only; its constraint error is not bounded).
TEST_F(PlantPassivity, DISABLED_TotalEnergyWithQuickStep) {
  UsePlant(1e-3, rwbc::plant_sim::Solver::kQuickStep);
  const double duration = 10.0;
  const EnergyTrace t = Run(duration);
  Report(t, duration);
  EXPECT_TRUE(t.base_held);
}

}  // namespace
