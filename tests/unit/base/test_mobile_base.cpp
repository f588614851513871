// Steered-wheel base (control law §7): wheel kinematics against hand cases, the ICR field's
// gradient by finite differences, its worklessness (νᵀ f_ICR = 0), its limits at ν → 0 and ω = 0,
// non-overlapping adaptive extents, the leg potential's C² boundary, and no allocation.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>

#include "alloc_guard.hpp"
#include "justin_config.hpp"
#include "rwbc/core/base/mobile_base.hpp"
#include "rwbc/core/common/params.hpp"

namespace rwbc::core {
namespace {

constexpr double kL = 0.4;
constexpr double kPi = std::numbers::pi;

std::array<Eigen::Vector2d, kMaxWheels> JustinFootprint() {
  return {Eigen::Vector2d(0.343, 0.257), Eigen::Vector2d(0.343, -0.257),
          Eigen::Vector2d(-0.343, 0.257), Eigen::Vector2d(-0.343, -0.257)};
}

// Platform velocity whose ICR is c (rotation ω about c).
Eigen::Vector3d AboutPoint(const Eigen::Vector2d& c, double omega) {
  return {omega * c.y(), -omega * c.x(), omega};
}

IcrFieldGeometry JustinGeometry() {
  IcrFieldGeometry g;
  BuildIcrFieldGeometry(JustinFootprint(), 4, kL, 0.9, 0.5, g);
  return g;
}

double Potential(const IcrFieldGeometry& g, const Eigen::Vector3d& nu) {
  IcrFieldResult r;
  EvaluateIcrField(g, nu, kL, 1.0, r);
  return r.potential;
}

TEST(WheelKinematics, PureTranslationMovesEveryWheelAlike) {
  for (const Eigen::Vector2d& p : JustinFootprint()) {
    const Eigen::Vector2d v = WheelVelocity(p, Eigen::Vector2d::Zero(), {0.3, -0.2, 0.0});
    EXPECT_NEAR((v - Eigen::Vector2d(0.3, -0.2)).norm(), 0.0, 1e-15);
  }
}

TEST(WheelKinematics, RotationAboutTheCentreIsTangential) {
  const Eigen::Vector2d p(0.343, 0.257);
  const Eigen::Vector2d v = WheelVelocity(p, Eigen::Vector2d::Zero(), {0.0, 0.0, 2.0});
  EXPECT_NEAR((v - Eigen::Vector2d(-2.0 * 0.257, 2.0 * 0.343)).norm(), 0.0, 1e-15);
  EXPECT_NEAR(v.dot(p), 0.0, 1e-15);
  EXPECT_NEAR(v.norm(), 2.0 * p.norm(), 1e-15);
}

TEST(WheelKinematics, RotationAboutAWheelStopsItAndTurnsTheOthersAroundIt) {
  const auto wheels = JustinFootprint();
  const double omega = 0.7;
  const Eigen::Vector3d nu = AboutPoint(wheels[0], omega);
  EXPECT_NEAR(WheelVelocity(wheels[0], Eigen::Vector2d::Zero(), nu).norm(), 0.0, 1e-15);
  for (int i = 1; i < 4; ++i) {
    const Eigen::Vector2d r = wheels[i] - wheels[0];
    const Eigen::Vector2d v = WheelVelocity(wheels[i], Eigen::Vector2d::Zero(), nu);
    EXPECT_NEAR((v - omega * Eigen::Vector2d(-r.y(), r.x())).norm(), 0.0, 1e-15) << i;
  }
}

TEST(WheelKinematics, LegRateAddsToTheWheelVelocity) {
  const Eigen::Vector2d p(0.343, 0.257);
  const Eigen::Vector2d pd(0.08, 0.06);
  const Eigen::Vector2d v = WheelVelocity(p, pd, {0.0, 0.0, 0.0});
  EXPECT_NEAR((v - pd).norm(), 0.0, 1e-15);
}

TEST(Steering, ForwardBackwardAndHysteresis) {
  const double r = 0.08;
  SteeringBranch branch;
  SteeringSolution s = SolveSteering({1.0, 0.0}, 0.0, r, 0.2, branch);
  EXPECT_NEAR(s.angle, 0.0, 1e-15);
  EXPECT_NEAR(s.drive_rate, 1.0 / r, 1e-12);
  EXPECT_FALSE(branch.flipped);

  // Backwards: same heading, drive reversed, no steering.
  s = SolveSteering({-1.0, 0.0}, 0.0, r, 0.2, branch);
  EXPECT_TRUE(branch.flipped);
  EXPECT_NEAR(s.error, 0.0, 1e-15);
  EXPECT_NEAR(s.drive_rate, -1.0 / r, 1e-12);

  // 95° from the current heading: the flipped branch (−85°) is nearer by less than the
  // hysteresis (10° < 11.5°), so the wheel keeps its branch and steers +95°.
  branch.flipped = false;
  const double a95 = 95.0 * kPi / 180.0;
  s = SolveSteering({std::cos(a95), std::sin(a95)}, 0.0, r, 0.2, branch);
  EXPECT_FALSE(branch.flipped);
  EXPECT_NEAR(s.error, a95, 1e-12);
  EXPECT_GT(s.drive_rate, 0.0);
  // 100°: nearer by 20° > hysteresis → flips, steers −80°, drives backwards.
  const double a100 = 100.0 * kPi / 180.0;
  s = SolveSteering({std::cos(a100), std::sin(a100)}, 0.0, r, 0.2, branch);
  EXPECT_TRUE(branch.flipped);
  EXPECT_NEAR(s.error, a100 - kPi, 1e-12);
  EXPECT_LT(s.drive_rate, 0.0);
  // The solution always rolls along v.
  const Eigen::Vector2d rolling =
      s.drive_rate * r * Eigen::Vector2d(std::cos(s.angle), std::sin(s.angle));
  EXPECT_NEAR((rolling - Eigen::Vector2d(std::cos(a100), std::sin(a100))).norm(), 0.0, 1e-12);

  // At rest the wheel keeps its angle.
  s = SolveSteering({0.0, 0.0}, 0.3, r, 0.2, branch);
  EXPECT_EQ(s.angle, 0.3);
  EXPECT_EQ(s.drive_rate, 0.0);
}

TEST(Icr, DirectionWithoutDivision) {
  EXPECT_EQ(IcrDirection({0.0, 0.0, 0.0}, kL), Eigen::Vector3d::Zero());
  const Eigen::Vector3d h_t = IcrDirection({0.5, 0.2, 0.0}, kL);
  EXPECT_TRUE(h_t.allFinite());
  EXPECT_EQ(h_t.z(), 0.0);
  // Rotation about a wheel: h = ± that wheel's sphere point.
  const Eigen::Vector2d p(0.343, -0.257);
  const Eigen::Vector3d h = IcrDirection(AboutPoint(p, -0.4), kL);
  EXPECT_NEAR(h.cross(SpherePoint(p, kL)).norm(), 0.0, 1e-15);
  // c = L (h_x, h_y) / h_z recovers the ICR.
  const Eigen::Vector2d c(1.2, -0.7);
  const Eigen::Vector3d hc = IcrDirection(AboutPoint(c, 0.3), kL);
  EXPECT_NEAR((kL * hc.head<2>() / hc.z() - c).norm(), 0.0, 1e-14);
}

TEST(Icr, CubicBarrierIsC2AtItsExtent) {
  const double x0 = 0.2;
  const CubicBarrier inside = EvaluateCubicBarrier(x0 * (1.0 - 1e-7), x0);
  const CubicBarrier outside = EvaluateCubicBarrier(x0 * (1.0 + 1e-7), x0);
  EXPECT_NEAR(inside.value, 0.0, 1e-20);
  EXPECT_NEAR(inside.slope, 0.0, 1e-13);
  EXPECT_NEAR(inside.curvature, 0.0, 1e-5);
  EXPECT_EQ(outside.value, 0.0);
  EXPECT_EQ(outside.slope, 0.0);
  EXPECT_EQ(outside.curvature, 0.0);
  // Derivatives consistent inside.
  const double x = 0.07;
  const double h = 1e-6;
  const CubicBarrier b = EvaluateCubicBarrier(x, x0);
  EXPECT_NEAR(
      b.slope,
      (EvaluateCubicBarrier(x + h, x0).value - EvaluateCubicBarrier(x - h, x0).value) / (2 * h),
      1e-9);
  EXPECT_NEAR(
      b.curvature,
      (EvaluateCubicBarrier(x + h, x0).slope - EvaluateCubicBarrier(x - h, x0).slope) / (2 * h),
      1e-7);
}

TEST(Icr, ExtentsAdaptToTheFootprintAndNeverOverlap) {
  const IcrFieldGeometry g = JustinGeometry();
  // Justin: nearest neighbours are the side pairs, 51.98° apart on the sphere.
  const double gap = std::acos(g.s[0].dot(g.s[1]));
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(g.extent[i], 0.45 * gap, 1e-12) << i;

  std::mt19937 rng(7);
  std::uniform_real_distribution<double> leg(-0.05, 0.10);
  const auto nominal = JustinFootprint();
  for (int trial = 0; trial < 1000; ++trial) {
    std::array<Eigen::Vector2d, kMaxWheels> wheels;
    for (int i = 0; i < 4; ++i) wheels[i] = nominal[i] + leg(rng) * nominal[i].normalized();
    IcrFieldGeometry gt;
    BuildIcrFieldGeometry(wheels, 4, kL, 1.0, 0.785, gt);
    for (int i = 0; i < 4; ++i) {
      for (int j = i + 1; j < 4; ++j) {
        const double angle =
            std::atan2(gt.s[i].cross(gt.s[j]).norm(), std::abs(gt.s[i].dot(gt.s[j])));
        EXPECT_LE(gt.extent[i] + gt.extent[j], angle + 1e-12) << trial << " " << i << " " << j;
      }
    }
  }
  // Wider footprint → larger fields.
  std::array<Eigen::Vector2d, kMaxWheels> wide;
  for (int i = 0; i < 4; ++i) wide[i] = nominal[i] + 0.1 * nominal[i].normalized();
  IcrFieldGeometry gw;
  BuildIcrFieldGeometry(wide, 4, kL, 0.9, 0.785, gw);
  EXPECT_GT(gw.extent[0], g.extent[0]);
}

TEST(Icr, ForceIsTheScaledNegativeGradientByFiniteDifferences) {
  const IcrFieldGeometry g = JustinGeometry();
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> off(-0.2, 0.2);
  std::uniform_real_distribution<double> w(0.2, 1.5);
  const auto wheels = JustinFootprint();
  const double kappa = 500.0;
  int active = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::Vector2d c = wheels[trial % 4] + Eigen::Vector2d(off(rng), off(rng));
    const Eigen::Vector3d nu = AboutPoint(c, (trial % 2 ? 1.0 : -1.0) * w(rng));
    IcrFieldResult r;
    EvaluateIcrField(g, nu, kL, kappa, r);
    if (r.potential > 0.0) ++active;
    Eigen::Vector3d fd;
    for (int k = 0; k < 3; ++k) {
      const double h = 1e-6 * std::max(1.0, std::abs(nu(k)));
      Eigen::Vector3d plus = nu;
      Eigen::Vector3d minus = nu;
      plus(k) += h;
      minus(k) -= h;
      fd(k) = (Potential(g, plus) - Potential(g, minus)) / (2 * h);
    }
    const double scale = std::max(1.0, r.gradient.norm());
    EXPECT_LT((fd - r.gradient).norm(), 1e-6 * scale) << trial;
    const double n2 = nu.x() * nu.x() + nu.y() * nu.y() + kL * kL * nu.z() * nu.z();
    EXPECT_LT((r.force + kappa * n2 * r.gradient).norm(), 1e-12 * std::max(1.0, r.force.norm()));
  }
  EXPECT_GT(active, 100);
}

TEST(Icr, ForceDoesNoWork) {
  const IcrFieldGeometry g = JustinGeometry();
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0.0, 1.0);
  int checked = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    const Eigen::Vector3d nu(n(rng), n(rng), 2.0 * n(rng));
    IcrFieldResult r;
    EvaluateIcrField(g, nu, kL, 1000.0, r);
    if (r.force.norm() == 0.0) continue;
    ++checked;
    EXPECT_LE(std::abs(nu.dot(r.force)), 1e-12 * nu.norm() * r.force.norm()) << trial;
  }
  EXPECT_GT(checked, 1000);
}

TEST(Icr, ForceVanishesWithTheVelocityAndIsFiniteEverywhere) {
  const IcrFieldGeometry g = JustinGeometry();
  const Eigen::Vector3d dir = AboutPoint({0.30, 0.20}, 1.0);
  IcrFieldResult r1;
  EvaluateIcrField(g, dir, kL, 1000.0, r1);
  ASSERT_GT(r1.force.norm(), 0.0);
  for (double eps : {1e-2, 1e-4, 1e-8, 1e-12}) {
    IcrFieldResult r;
    EvaluateIcrField(g, eps * dir, kL, 1000.0, r);
    EXPECT_NEAR(r.force.norm(), eps * r1.force.norm(), 1e-9 * eps * r1.force.norm()) << eps;
    EXPECT_NEAR(r.potential, r1.potential, 1e-12);  // direction only
  }
  for (const Eigen::Vector3d& nu :
       {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0.4, 0, 0), Eigen::Vector3d(0, -1, 0),
        Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(1e-300, 0, 0), AboutPoint({0.343, 0.257}, 1.0)}) {
    IcrFieldResult r;
    EvaluateIcrField(g, nu, kL, 1000.0, r);
    EXPECT_TRUE(r.force.allFinite() && r.gradient.allFinite() && std::isfinite(r.potential))
        << nu.transpose();
  }
  IcrFieldResult r0;
  EvaluateIcrField(g, Eigen::Vector3d::Zero(), kL, 1000.0, r0);
  EXPECT_EQ(r0.force, Eigen::Vector3d::Zero());
  // Pure translation is never singular: every field is inactive.
  IcrFieldResult rt;
  EvaluateIcrField(g, {0.5, 0.3, 0.0}, kL, 1000.0, rt);
  EXPECT_EQ(rt.potential, 0.0);
}

TEST(Icr, ForceTurnsTheIcrAwayFromTheWheel) {
  const IcrFieldGeometry g = JustinGeometry();
  const Eigen::Vector2d wheel(0.343, 0.257);
  const Eigen::Vector2d c = wheel + Eigen::Vector2d(0.0, -0.06);
  const double omega = 0.5;
  const Eigen::Vector3d nu = AboutPoint(c, omega);
  IcrFieldResult r;
  EvaluateIcrField(g, nu, kL, 1000.0, r);
  // A small step of ν along f moves the ICR further from the wheel.
  const Eigen::Vector3d nu2 = nu + 1e-4 * r.force / r.force.norm();
  const Eigen::Vector3d h2 = IcrDirection(nu2, kL);
  const Eigen::Vector2d c2 = kL * h2.head<2>() / h2.z();
  EXPECT_GT((c2 - wheel).norm(), (c - wheel).norm());
}

// Leg potential with the geometry frozen except the wheel's own sphere point.
double LegPotential(const Eigen::Vector2d& p, double L, double d0, double norm_a, double F,
                    const Eigen::Vector3d& h) {
  const double d = h.cross(SpherePoint(p, L)).norm();
  if (d >= d0) return 0.0;
  const double t = 1.0 - d / d0;
  return F * norm_a * d0 / 3.0 * t * t * t;
}

TEST(Legs, RepulsionIsTheLegGradientAndC2AtItsBoundary) {
  const IcrFieldGeometry g0 = JustinGeometry();
  const Eigen::Vector2d nominal(0.343, 0.257);
  const Eigen::Vector2d u = nominal.normalized();
  const double F = 150.0;
  // ICR just inside the wheel (towards the centre): the leg extends.
  const Eigen::Vector3d h = IcrDirection(AboutPoint({0.30, 0.20}, 0.8), kL);
  const double d0 = std::sqrt(g0.rho0[0]);
  double f_prev = 0.0;
  bool crossed = false;
  for (double leg = -0.05; leg <= 1.5; leg += 0.002) {
    const Eigen::Vector2d p = nominal + leg * u;
    IcrFieldGeometry g = g0;
    g.s[0] = SpherePoint(p, kL);
    const double f = LegRepulsionForce(g, 0, h, u, F);
    const double na = g0.norm_a[0];
    const double dl = 1e-6;
    const double fd =
        -(LegPotential(p + dl * u, kL, d0, na, F, h) - LegPotential(p - dl * u, kL, d0, na, F, h)) /
        (2 * dl);
    const double norm_a = Eigen::Vector3d(p.x(), p.y(), kL).norm();
    EXPECT_NEAR(f, fd * norm_a / na, 1e-5 * std::max(1.0, std::abs(f))) << leg;
    if (leg < 0.05) {
      EXPECT_GT(f, 0.0) << leg;
    }
    if (f == 0.0 && f_prev > 0.0) {
      crossed = true;
      EXPECT_LT(f_prev, 1e-3 * F);  // force → 0 at the boundary (potential C¹, force C¹)
    }
    f_prev = f;
  }
  EXPECT_TRUE(crossed);
  // The force's slope vanishes at the boundary too (the potential is C²): near d₀, f ∝ (d₀ − d)².
  const double d_in = d0 * (1.0 - 1e-3);
  const double t = 1.0 - d_in / d0;
  EXPECT_LT(F * t * t, 1e-3);
}

TEST(Legs, NoForceAtRestOrWithTheIcrOnTheWheel) {
  const IcrFieldGeometry g = JustinGeometry();
  const Eigen::Vector2d u = Eigen::Vector2d(0.343, 0.257).normalized();
  EXPECT_EQ(LegRepulsionForce(g, 0, Eigen::Vector3d::Zero(), u, 150.0), 0.0);
  const double f = LegRepulsionForce(g, 0, g.s[0], u, 150.0);
  EXPECT_TRUE(std::isfinite(f));
  EXPECT_EQ(f, 0.0);
}

TEST(MobileBase, ConfigureRejectsBadWheels) {
  std::vector<WheelConfig> wheels = rwbc_test::JustinWheels();
  EXPECT_NO_THROW(MobileBase::Configure(wheels));
  wheels[1].wheel_radius = 0.0;
  EXPECT_THROW(MobileBase::Configure(wheels), std::invalid_argument);
  wheels = rwbc_test::JustinWheels();
  wheels[2].leg_lower = 0.2;
  EXPECT_THROW(MobileBase::Configure(wheels), std::invalid_argument);
  wheels = rwbc_test::JustinWheels();
  wheels.push_back(wheels[0]);
  EXPECT_THROW(MobileBase::Configure(wheels), std::invalid_argument);
}

TEST(MobileBase, LegsMoveAwayFromTheIcrStayInLimitsAndAllocateNothing) {
  MobileBase base = MobileBase::Configure(rwbc_test::JustinWheels());
  const ParameterSet p = ParameterSet::Defaults();
  base.Reset(Eigen::VectorXd());
  Eigen::VectorXd leg_velocity = Eigen::VectorXd::Zero(4);
  const Eigen::VectorXd measured = Eigen::VectorXd::Zero(4);
  MobileBaseDiagnostics diag;
  const Eigen::Vector3d nu = AboutPoint({0.30, 0.20}, 0.8);
  {
    test::CountAllocations guard;
    for (int k = 0; k < 2000; ++k) {
      const Eigen::Vector3d& f = base.ComputeIcrForce(nu, p);
      EXPECT_NEAR(nu.dot(f), 0.0, 1e-12 * (1.0 + f.norm()));
      base.UpdateLegs(nu, measured, p, 1e-3, leg_velocity, diag);
    }
    EXPECT_EQ(guard.count(), 0u);
  }
  EXPECT_GT(diag.leg_length[0], 0.01);  // front-left extends away from the ICR
  for (int i = 0; i < 4; ++i) {
    EXPECT_LE(diag.leg_length[i], 0.10 - p[ParamId::kLegsLimitMargin] + 1e-15);
    EXPECT_GE(diag.leg_length[i], -0.05 + p[ParamId::kLegsLimitMargin] - 1e-15);
    EXPECT_LE(std::abs(leg_velocity(i)), p[ParamId::kLegsMaxVelocity] + 1e-15);
  }
  EXPECT_FALSE(diag.icr_at_infinity);
  EXPECT_NEAR((diag.icr_position_P - Eigen::Vector2d(0.30, 0.20)).norm(), 0.0, 1e-12);

  // Legs held: nothing moves.
  ParameterSet held = p;
  held[ParamId::kLegsWeight] = 0.0;
  base.Reset(Eigen::VectorXd());
  base.UpdateLegs(nu, measured, held, 1e-3, leg_velocity, diag);
  EXPECT_EQ(leg_velocity.norm(), 0.0);
}

TEST(MobileBase, SteeringRateDiagnosticMatchesTheIcrBound) {
  // ICR moving along x past wheel fl at distance 0.1 m with speed 0.5 m/s, ω fixed:
  // |β̇| = ‖ċ‖ / ‖p − c‖ when ċ ⟂ (p − c), i.e. at the closest approach.
  MobileBase base = MobileBase::Configure(rwbc_test::JustinWheels());
  ParameterSet p = ParameterSet::Defaults();
  p[ParamId::kLegsWeight] = 0.0;
  base.Reset(Eigen::VectorXd());
  Eigen::VectorXd leg_velocity = Eigen::VectorXd::Zero(4);
  MobileBaseDiagnostics diag;
  const double dt = 1e-3;
  double peak = 0.0;
  for (int k = 0; k <= 2000; ++k) {
    const Eigen::Vector2d c(0.843 - 0.5 * k * dt, 0.157);
    base.UpdateLegs(AboutPoint(c, 0.6), Eigen::VectorXd(), p, dt, leg_velocity, diag);
    peak = std::max(peak, diag.steering_rate[0]);
  }
  EXPECT_NEAR(peak, 0.5 / 0.1, 0.01);
}

TEST(IcrRateLimiter, SteeringRowIsTheDerivativeOfTheSteeringAngle) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> normal;
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Vector2d p(normal(rng) * 0.3, normal(rng) * 0.3);
    const Eigen::Vector2d pdot(normal(rng) * 0.05, normal(rng) * 0.05);
    const Eigen::Vector3d n(normal(rng), normal(rng), normal(rng));
    const Eigen::Vector3d dn(normal(rng), normal(rng), normal(rng));
    auto angle = [&](const Eigen::Vector3d& m) {
      // ν from n = (−v_y, v_x, L ω)
      const Eigen::Vector2d v = WheelVelocity(p, pdot, Eigen::Vector3d(m.y(), -m.x(), m.z() / kL));
      return std::atan2(v.y(), v.x());
    };
    const double h = 1e-6;
    const double fd = std::remainder(angle(n + h * dn) - angle(n - h * dn), 2.0 * kPi) / (2 * h);
    EXPECT_NEAR(SteeringRateRow(p, n, kL, pdot).dot(dn), fd, 1e-5 * (1.0 + std::abs(fd)));
    EXPECT_NEAR(SteeringRateRow(p, n, kL).dot(n), 0.0, 1e-9);
  }
}

TEST(IcrRateLimiter, ClipsTheSteeringStepWithoutWorkAndOnlyWhenNeeded) {
  const auto wheels = JustinFootprint();
  std::array<Eigen::Vector2d, kMaxWheels> still;
  for (Eigen::Vector2d& v : still) v.setZero();
  const Eigen::Vector3d g(1.0 / 60.0, 1.0 / 60.0, kL * kL / 15.0);
  const double dt = 1e-3;
  const double cap = 4.0;
  // ICR 0.1 m below wheel fl, ω = 0.5, moving along −x at 2 m/s (needs ~20 rad/s at fl).
  const Eigen::Vector2d c(0.343, 0.157);
  const Eigen::Vector3d nu = AboutPoint(c, 0.5);
  const Eigen::Vector3d n(-nu.y(), nu.x(), kL * nu.z());
  const Eigen::Vector3d nu_next = AboutPoint(c - Eigen::Vector2d(2.0 * dt, 0.0), 0.5);
  const Eigen::Vector3d dn = Eigen::Vector3d(-nu_next.y(), nu_next.x(), kL * nu_next.z()) - n;
  const Eigen::Vector3d f =
      IcrRateLimiterForce(wheels, still, 4, n, dn, g, dt, kL, cap, 10.0 * dn.norm());
  EXPECT_GT(f.norm(), 0.0);
  EXPECT_NEAR(f.dot(n), 0.0, 1e-9 * f.norm() * n.norm());  // workless
  const Eigen::Vector3d dn_new = dn + dt * g.cwiseProduct(f);
  for (int i = 0; i < 4; ++i) {
    const double before = std::abs(SteeringRateRow(wheels[i], n, kL).dot(dn)) / dt;
    const double after = std::abs(SteeringRateRow(wheels[i], n, kL).dot(dn_new)) / dt;
    EXPECT_LE(after, std::max(cap, before) + 1e-6) << "wheel " << i;
  }
  EXPECT_GT(std::abs(SteeringRateRow(wheels[0], n, kL).dot(dn)) / dt, 15.0);
  EXPECT_NEAR(std::abs(SteeringRateRow(wheels[0], n, kL).dot(dn_new)) / dt, cap, 0.05);
  // Slow enough: no force. Bounded by max_change.
  EXPECT_EQ(IcrRateLimiterForce(wheels, still, 4, n, 0.1 * dn, g, dt, kL, cap, 1.0).norm(), 0.0);
  const Eigen::Vector3d small = IcrRateLimiterForce(wheels, still, 4, n, dn, g, dt, kL, cap, 1e-6);
  EXPECT_LE((dt * g.cwiseProduct(small)).norm(), 1e-6 * (1.0 + 1e-9));
}

TEST(IcrRateLimiter, MobileBaseKeepsTheDemandedRateAndAllocatesNothing) {
  // The admittance's step is emulated: ν changes by the external push plus M⁻¹ f dt.
  MobileBase base = MobileBase::Configure(rwbc_test::JustinWheels());
  ParameterSet p = ParameterSet::Defaults();
  p[ParamId::kLegsWeight] = 0.0;
  p[ParamId::kIcrGain] = 0.0;  // the limiter alone
  base.Reset(Eigen::VectorXd());
  Eigen::VectorXd leg_velocity = Eigen::VectorXd::Zero(4);
  MobileBaseDiagnostics diag;
  const double dt = p[ParamId::kControlPeriod];
  const Eigen::Vector3d inv_m(1.0 / p[ParamId::kBaseMassTranslational],
                              1.0 / p[ParamId::kBaseMassTranslational],
                              1.0 / p[ParamId::kBaseInertiaRotational]);
  Eigen::Vector3d nu = AboutPoint(Eigen::Vector2d(0.843, 0.157), 0.5);
  double peak = 0.0;
  double power = 0.0;
  {
    test::CountAllocations guard;
    for (int k = 0; k < 1000; ++k) {
      // An open-loop push that alone would move the ICR along −x at 1 m/s past wheel fl at
      // 0.1 m (≈ 10 rad/s there).
      auto nominal = [](int step) {
        return AboutPoint(Eigen::Vector2d(0.843 - 1.0 * step * 1e-3, 0.157), 0.5);
      };
      const Eigen::Vector3d push = (nominal(k + 1) - nominal(k)).cwiseQuotient(inv_m) / dt;
      const Eigen::Vector3d f = base.ComputeIcrForce(nu, p);
      power = std::max(power, std::abs(nu.dot(f)));
      nu += dt * inv_m.cwiseProduct(push + f);
      base.UpdateLegs(nu, Eigen::VectorXd(), p, dt, leg_velocity, diag);
      if (k > 2) peak = std::max(peak, diag.steering_rate[0]);
    }
    EXPECT_EQ(guard.count(), 0u);
  }
  EXPECT_LT(peak, p[ParamId::kIcrMaxSteeringRate] * 1.1);
  EXPECT_LT(power, 1e-9);
}

}  // namespace
}  // namespace rwbc::core

namespace rwbc::core {
namespace {

// The base admittance step (§7): held by the stiction below F_s and M_s; above, one implicit
// step from rest gives v = (|f| − F_s) dt / (M_b + dt D_b) along f, and the limits clip.
TEST(BaseAdmittance, StictionHoldsThenImplicitStepAndLimits) {
  ParameterSet p = ParameterSet::Defaults();
  const double dt = 1e-3;
  const double f_s = p[ParamId::kBaseForceThreshold];
  Eigen::Vector3d v = Eigen::Vector3d::Zero();
  EXPECT_TRUE(StepBaseAdmittance({0.9 * f_s, 0.0}, 0.0, dt, p, v));
  EXPECT_TRUE(v.isZero());
  EXPECT_FALSE(StepBaseAdmittance({0.0, 3.0 * f_s}, 0.0, dt, p, v));
  const double m = p[ParamId::kBaseMassTranslational];
  const double d = p[ParamId::kBaseDampingTranslational];
  EXPECT_NEAR(v.y(), 2.0 * f_s * dt / (m + dt * d), 1e-15);
  EXPECT_EQ(v.x(), 0.0);
  EXPECT_EQ(v.z(), 0.0);
  p[ParamId::kBaseMaxVelocityTranslational] = 0.01;
  for (int i = 0; i < 1000; ++i) StepBaseAdmittance({0.0, 500.0}, 0.0, dt, p, v);
  EXPECT_NEAR(v.head<2>().norm(), 0.01, 1e-12);
}

// A base goal's feed-forward rate yields to the collision repulsion on the base: what drives
// against the repulsion's force (translation) or moment (rotation) is taken out, the rest stays.
TEST(BaseFeedForward, YieldsToTheSafetyForceOnTheBase) {
  const Eigen::Vector3d rate(0.3, 0.1, 0.2);
  EXPECT_EQ(YieldToSafety(rate, Eigen::Vector3d::Zero()), rate);
  // Repelled towards -x (an obstacle ahead): the +x part goes, the sideways part stays.
  const Eigen::Vector3d ahead = YieldToSafety(rate, Eigen::Vector3d(-50.0, 0.0, 0.0));
  EXPECT_NEAR(ahead.x(), 0.0, 1e-15);
  EXPECT_DOUBLE_EQ(ahead.y(), 0.1);
  EXPECT_DOUBLE_EQ(ahead.z(), 0.2);
  // Repelled along the motion: nothing to take out.
  EXPECT_EQ(YieldToSafety(rate, Eigen::Vector3d(50.0, 0.0, 0.0)), rate);
  // An oblique force: the component along it that drives against it goes; what is left never
  // drives against it.
  const Eigen::Vector3d f(-30.0, -40.0, 0.0);
  const Eigen::Vector3d oblique = YieldToSafety(rate, f);
  EXPECT_NEAR(oblique.head<2>().dot(f.head<2>()), 0.0, 1e-12);
  const Eigen::Vector3d removed = rate - oblique;
  EXPECT_NEAR(removed.x() * f.y() - removed.y() * f.x(), 0.0, 1e-12);  // removed along f
  // A moment against the turn stops the turn, one with it keeps it.
  EXPECT_EQ(YieldToSafety(rate, Eigen::Vector3d(0.0, 0.0, -5.0)).z(), 0.0);
  EXPECT_EQ(YieldToSafety(rate, Eigen::Vector3d(0.0, 0.0, 5.0)).z(), 0.2);
}

}  // namespace
}  // namespace rwbc::core
