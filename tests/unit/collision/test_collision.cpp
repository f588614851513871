// Distances between sphere-swept hulls (control law §5): property tests against exact and
// certified references, culling, distance Jacobians by finite differences, the repulsive
// torque as the gradient of the potential, allocation-free cyclic path.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <limits>
#include <random>
#include <utility>
#include <vector>

#include "alloc_guard.hpp"
#include "fcl_reference.hpp"
#include "justin_collision.hpp"
#include "justin_config.hpp"
#include "rwbc/core/collision/collision.hpp"
#include "rwbc/core/common/params.hpp"
#include "rwbc/core/controller/controller.hpp"
#include "rwbc/core/model/algorithms.hpp"
#include "rwbc/core/tasks/tasks.hpp"

namespace {

using Eigen::Vector3d;
using rwbc::core::CoreDistance;
using rwbc::core::CoreDistanceResult;
using Points = std::vector<Vector3d>;
namespace core = rwbc::core;

// M̃ stand-in for the tasks: any SPD matrix with the tree's sparsity, factorised as the
// controller does (MassMatrixFactor on a workspace of its own).
struct Factor {
  explicit Factor(const core::Model& model) : ws(model) {}
  void Set(const core::Model& model, const Eigen::MatrixXd& M) {
    ws.M = M;
    core::FactorizeMassMatrix(model, ws);
    f.Bind(model, ws);
  }
  core::Workspace ws;
  core::MassMatrixFactor f;
};

// --- independent references ------------------------------------------------------------------

// Exact distance of two segments by a different method than the library's: the minimum of the
// convex quadratic |P(s) − Q(t)|² over [0, 1]² is at the interior stationary point or on one of
// the four edges (each a clamped 1-D quadratic).
double ExactSegmentSegment(const Vector3d& p0, const Vector3d& p1, const Vector3d& q0,
                           const Vector3d& q1) {
  auto point_segment = [](const Vector3d& x, const Vector3d& a, const Vector3d& b) {
    const Vector3d ab = b - a;
    const double l2 = ab.squaredNorm();
    const double t = l2 > 0.0 ? std::clamp((x - a).dot(ab) / l2, 0.0, 1.0) : 0.0;
    return (x - (a + t * ab)).norm();
  };
  double best = std::min({point_segment(p0, q0, q1), point_segment(p1, q0, q1),
                          point_segment(q0, p0, p1), point_segment(q1, p0, p1)});
  const Vector3d u = p1 - p0;
  const Vector3d v = q1 - q0;
  const Vector3d w = p0 - q0;
  const double a = u.dot(u);
  const double b = u.dot(v);
  const double c = v.dot(v);
  const double d = u.dot(w);
  const double e = v.dot(w);
  const double den = a * c - b * b;
  if (den > 1e-12 * a * c) {
    const double s = (b * e - c * d) / den;
    const double t = (a * e - b * d) / den;
    if (s > 0.0 && s < 1.0 && t > 0.0 && t < 1.0) {
      best = std::min(best, (p0 + s * u - q0 - t * v).norm());
    }
  }
  return best;
}

// Certified lower bound on the distance of two convex hulls of point sets: the width of the slab
// separating them along unit direction n (exact from the vertices, valid for any n).
double SlabLowerBound(const Points& a, const Points& b, const Vector3d& n) {
  double min_a = std::numeric_limits<double>::infinity();
  double max_b = -std::numeric_limits<double>::infinity();
  for (const Vector3d& x : a) min_a = std::min(min_a, n.dot(x));
  for (const Vector3d& x : b) max_b = std::max(max_b, n.dot(x));
  return min_a - max_b;
}

// Upper bound by sampling: the smallest distance among random convex combinations, vertices
// and edge points of both sets.
double SampledUpperBound(const Points& a, const Points& b, std::mt19937_64& rng, int samples) {
  auto sample = [&rng](const Points& p, Points& out, int n) {
    out = p;
    std::uniform_int_distribution<std::size_t> pick(0, p.size() - 1);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    for (int i = 0; i < n; ++i) {
      const double t = unit(rng);
      out.push_back((1.0 - t) * p[pick(rng)] + t * p[pick(rng)]);
    }
  };
  Points sa;
  Points sb;
  sample(a, sa, samples);
  sample(b, sb, samples);
  double best = std::numeric_limits<double>::infinity();
  for (const Vector3d& x : sa) {
    for (const Vector3d& y : sb) best = std::min(best, (x - y).norm());
  }
  return best;
}

// --- random shapes ---------------------------------------------------------------------------

enum class Kind { kPoint, kSegment, kConvex, kBox, kFlat };

Points RandomShape(Kind kind, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_real_distribution<double> size(0.02, 0.3);
  Points p;
  switch (kind) {
    case Kind::kPoint:
      p.push_back(Vector3d::Zero());
      break;
    case Kind::kSegment:
      p.push_back(Vector3d::Zero());
      p.push_back(Vector3d(0.0, 0.0, size(rng)));
      break;
    case Kind::kConvex: {
      const int n = std::uniform_int_distribution<int>(3, 10)(rng);
      const double s = size(rng);
      for (int i = 0; i < n; ++i) p.push_back(s * Vector3d(u(rng), u(rng), u(rng)));
      break;
    }
    case Kind::kBox: {
      const Vector3d h(size(rng), size(rng), size(rng));
      for (int k = 0; k < 8; ++k) {
        p.push_back(
            Vector3d((k & 1) ? h.x() : -h.x(), (k & 2) ? h.y() : -h.y(), (k & 4) ? h.z() : -h.z()));
      }
      break;
    }
    case Kind::kFlat: {
      const double s = 2.0 * size(rng);
      p = {Vector3d(-s, -s, 0), Vector3d(s, -s, 0), Vector3d(s, s, 0), Vector3d(-s, s, 0)};
      break;
    }
  }
  Eigen::Quaterniond R(u(rng), u(rng), u(rng), u(rng));
  if (R.norm() < 1e-3) R = Eigen::Quaterniond::Identity();
  R.normalize();
  const Vector3d t(0.5 * u(rng), 0.5 * u(rng), 0.5 * u(rng));
  for (Vector3d& x : p) x = R * x + t;
  return p;
}

// --- property test ---------------------------------------------------------------------------

TEST(CoreDistance, NeverOverestimatesOver100kRandomPairs) {
  std::mt19937_64 rng(20120601);
  const Kind kinds[] = {Kind::kPoint, Kind::kSegment, Kind::kConvex, Kind::kBox, Kind::kFlat};
  constexpr int kPairs = 100000;
  double max_over_exact = 0.0;      // closed-form pairs: |mine − exact|
  double max_over_certified = 0.0;  // convex pairs: mine − certified lower bound
  double max_under = 0.0;           // convex pairs: upper bound − mine (conservatism)
  double max_over_fcl = 0.0;
  int convex_pairs = 0;
  int intersecting = 0;
  int false_intersections = 0;
  int sampled_checks = 0;
  for (int i = 0; i < kPairs; ++i) {
    const Kind ka = kinds[i % 5];
    const Kind kb = kinds[(i / 5) % 5];
    const Points a = RandomShape(ka, rng);
    const Points b = RandomShape(kb, rng);
    const CoreDistanceResult r =
        CoreDistance(a.data(), static_cast<int>(a.size()), b.data(), static_cast<int>(b.size()));
    ASSERT_TRUE(std::isfinite(r.distance));
    ASSERT_GE(r.distance, 0.0);
    if (a.size() <= 2 && b.size() <= 2) {
      const double exact = ExactSegmentSegment(a.front(), a.back(), b.front(), b.back());
      max_over_exact = std::max(max_over_exact, std::abs(r.distance - exact));
      ASSERT_LE(r.distance, exact + 1e-9) << "pair " << i;
      ASSERT_NEAR((r.p_A_W - r.p_B_W).norm(), r.distance, 1e-9);
      continue;
    }
    ++convex_pairs;
    const double fcl = rwbc_test::FclDistanceReference::Distance(a, 0.0, b, 0.0, 1e-12);
    if (r.intersecting) {
      ++intersecting;
      // Claiming contact is safe; check it is not a gross error.
      if (fcl > 1e-6) ++false_intersections;
      continue;
    }
    // Certified lower bound on the true distance from the reported normal and from the
    // direction between FCL-independent witnesses (both valid for any direction).
    const Vector3d delta = r.p_A_W - r.p_B_W;
    double lower = -std::numeric_limits<double>::infinity();
    if (delta.norm() > 0.0) lower = SlabLowerBound(a, b, delta.normalized());
    const double over = r.distance - std::max(lower, 0.0);
    max_over_certified = std::max(max_over_certified, over);
    ASSERT_LE(over, 1e-6) << "pair " << i << " kinds " << static_cast<int>(ka) << ","
                          << static_cast<int>(kb) << " mine " << r.distance << " lower " << lower;
    double upper = std::min(fcl, (r.p_A_W - r.p_B_W).norm());
    if (convex_pairs % 50 == 0) {
      upper = std::min(upper, SampledUpperBound(a, b, rng, 40));
      ++sampled_checks;
    }
    max_under = std::max(max_under, upper - r.distance);
    max_over_fcl = std::max(max_over_fcl, r.distance - fcl);
    ASSERT_LE(r.distance, fcl + 1e-6) << "pair " << i;
  }
  std::printf(
      "core distances: %d pairs (%d with a convex core, %d intersecting, %d claimed "
      "intersecting with FCL > 1e-6 m, %d sampled)\n"
      "  closed form vs exact: max |err| %.3g m\n"
      "  GJK vs certified slab lower bound: max overestimate %.3g m\n"
      "  GJK vs FCL (tol 1e-12): max (mine - fcl) %.3g m; max underestimate vs best upper bound "
      "%.3g m\n",
      kPairs, convex_pairs, intersecting, false_intersections, sampled_checks, max_over_exact,
      max_over_certified, max_over_fcl, max_under);
  EXPECT_LE(max_over_certified, 1e-6);
  EXPECT_LE(max_under, 1e-6);  // and not needlessly conservative
  EXPECT_EQ(false_intersections, 0);
}

TEST(CoreDistance, SphereSweptHullsSubtractRadiiAndNormalPointsFromBToA) {
  core::PlacedHull a;
  core::PlacedHull b;
  const Points pa = {Vector3d(0, 0, 1), Vector3d(0, 0, 2)};
  const Points pb = {Vector3d(-1, -1, 0), Vector3d(1, -1, 0), Vector3d(1, 1, 0),
                     Vector3d(-1, 1, 0)};
  a.count = 2;
  a.radius = 0.1;
  b.count = 4;
  b.radius = 0.05;
  const core::HullDistance d = core::PlacedHullDistance(a, pa.data(), b, pb.data());
  EXPECT_NEAR(d.distance, 1.0 - 0.15, 1e-9);
  EXPECT_NEAR(d.normal_W.z(), 1.0, 1e-9);
  EXPECT_FALSE(d.cores_intersect);
}

// --- Justin ----------------------------------------------------------------------------------

class Justin : public ::testing::Test {
 protected:
  rwbc::test::JustinCollision j;
};

TEST_F(Justin, CullingNeverDropsAPairCloserThanActivation) {
  core::Workspace ws(j.model);
  std::mt19937_64 rng(7);
  const auto pairs = j.collision.CandidatePairs();
  const double d0 = j.collision.activation_distance;
  int close = 0;
  int culled = 0;
  double worst = -std::numeric_limits<double>::infinity();  // lower bound − distance
  for (int c = 0; c < 3000; ++c) {
    core::ForwardKinematics(j.model, ws, j.RandomConfiguration(rng));
    j.hulls.Update(ws);
    for (const auto& [a, b] : pairs) {
      const double bound = core::CullingLowerBound(j.hulls.hull(a), j.hulls.hull(b));
      const core::HullDistance d = j.hulls.Distance(a, b);
      // The bound is a lower bound of max(d, 0): it is never negative beyond the sphere gap.
      worst = std::max(worst, bound - std::max(d.distance, 0.0));
      if (d.distance < d0) ++close;
      if (bound >= d0) ++culled;
      // The square-root-free predicate of the control step agrees (off a rounding band).
      if (std::abs(bound - d0) > 1e-12) {
        ASSERT_EQ(core::Culled(j.hulls.hull(a), j.hulls.hull(b), d0), bound >= d0);
      }
      ASSERT_FALSE(d.distance < d0 && bound >= d0)
          << j.hulls.name(a) << " / " << j.hulls.name(b) << " d " << d.distance;
    }
  }
  std::printf(
      "culling: %zu pairs x 3000 configurations, %d closer than d0, %d culled; max "
      "(bound - d) %.3g m\n",
      pairs.size(), close, culled, worst);
  EXPECT_LE(worst, 1e-9);
}

TEST_F(Justin, DistancesAgreeWithFclSweep) {
  core::Workspace ws(j.model);
  const rwbc_test::FclDistanceReference fcl(j.hulls, 1e-9);
  std::mt19937_64 rng(11);
  const auto pairs = j.collision.CandidatePairs();
  double max_over = 0.0;
  double max_abs = 0.0;
  double max_gap = 0.0;  // witness distance (an upper bound of the truth) − reported distance
  for (int c = 0; c < 300; ++c) {
    core::ForwardKinematics(j.model, ws, j.RandomConfiguration(rng));
    j.hulls.Update(ws);
    for (const auto& [a, b] : pairs) {
      const core::HullDistance d = j.hulls.Distance(a, b);
      if (d.distance <= 0.0) continue;
      const double ref = fcl.Distance(j.hulls, a, b);
      max_over = std::max(max_over, d.distance - ref);
      max_abs = std::max(max_abs, std::abs(d.distance - ref));
      const double witness =
          (d.p_A_W - d.p_B_W).norm() - j.hulls.hull(a).radius - j.hulls.hull(b).radius;
      max_gap = std::max(max_gap, witness - d.distance);
    }
  }
  // FCL (libccd GJK) stops on its own criterion and reports an upper bound: it may exceed the
  // truth by more than its tolerance. Ours may not exceed FCL, and is within max_gap of the
  // truth (its witnesses give an upper bound).
  std::printf(
      "Justin vs FCL (tol 1e-9): max (mine - fcl) %.3g m, max |diff| %.3g m; max "
      "(witness distance - mine) %.3g m\n",
      max_over, max_abs, max_gap);
  EXPECT_LE(max_over, 1e-6);
  EXPECT_LE(max_gap, 1e-6);
}

// Finds configurations with active pairs by sampling.
std::vector<Eigen::VectorXd> CloseConfigurations(const rwbc::test::JustinCollision& j, int count,
                                                 std::mt19937_64& rng) {
  core::Workspace ws(j.model);
  core::HullSet hulls(j.model, j.collision);
  const auto pairs = j.collision.CandidatePairs();
  std::vector<Eigen::VectorXd> out;
  while (static_cast<int>(out.size()) < count) {
    const Eigen::VectorXd q = j.RandomConfiguration(rng);
    core::ForwardKinematics(j.model, ws, q);
    hulls.Update(ws);
    int active = 0;
    bool penetrating = false;
    for (const auto& [a, b] : pairs) {
      const double d = hulls.Distance(a, b).distance;
      if (d < 0.15) ++active;
      if (d < 0.01) penetrating = true;
    }
    if (active >= 2 && !penetrating) out.push_back(q);
  }
  return out;
}

TEST_F(Justin, DistanceJacobianMatchesFiniteDifferences) {
  core::Workspace ws(j.model);
  std::mt19937_64 rng(3);
  const auto configs = CloseConfigurations(j, 40, rng);
  const auto pairs = j.collision.CandidatePairs();
  const int n = j.model.nv();
  Eigen::VectorXd jd(n);
  std::normal_distribution<double> g(0.0, 1.0);
  double worst = 0.0;
  int checked = 0;
  for (const Eigen::VectorXd& q : configs) {
    core::ForwardKinematics(j.model, ws, q);
    j.hulls.Update(ws);
    for (const auto& [a, b] : pairs) {
      const core::HullDistance d = j.hulls.Distance(a, b);
      if (!(d.distance < 0.15) || d.cores_intersect) continue;
      core::DistanceJacobian(j.model, ws, j.hulls.hull(a).body, j.hulls.hull(b).body, d, jd);
      Eigen::VectorXd dq(n);
      for (int k = 0; k < n; ++k) dq(k) = g(rng);
      dq.normalize();
      const double h = 1e-6;
      auto dist = [&](double s) {
        core::ForwardKinematics(j.model, ws, q + s * dq);
        j.hulls.Update(ws);
        return j.hulls.Distance(a, b).distance;
      };
      const double fd = (dist(h) - dist(-h)) / (2.0 * h);
      core::ForwardKinematics(j.model, ws, q);
      j.hulls.Update(ws);
      const double err = std::abs(fd - jd.dot(dq));
      worst = std::max(worst, err);
      ++checked;
      EXPECT_NEAR(jd.dot(dq), fd, 1e-5 * std::max(1.0, std::abs(fd)))
          << j.hulls.name(a) << " / " << j.hulls.name(b);
    }
  }
  std::printf("distance Jacobian: %d pairs checked, max |j dq - fd| %.3g\n", checked, worst);
  EXPECT_GT(checked, 40);
}

// With q̇ = 0 the task torque is −∂V/∂q of V = Σ (F_max d0 / 3)(1 − d/d0)³ (static part).
TEST_F(Justin, SelfCollisionTorqueIsTheNegativePotentialGradient) {
  core::Workspace ws(j.model);
  std::mt19937_64 rng(5);
  const auto configs = CloseConfigurations(j, 10, rng);
  const int n = j.model.nv();
  core::SelfCollisionTask task(j.model, j.collision);
  const core::CollisionGains gains{100.0, 0.15, 0.7, 1.0};
  const core::ParameterSet p = core::ParameterSet::Defaults();
  const Eigen::VectorXd v = Eigen::VectorXd::Zero(n);
  auto potential = [&](const Eigen::VectorXd& q) {
    core::ForwardKinematics(j.model, ws, q);
    j.hulls.Update(ws);
    double V = 0.0;
    for (const auto& [a, b] : task.pairs()) {
      const double d = j.hulls.Distance(a, b).distance;
      if (d < gains.activation_distance) {
        const double s = 1.0 - d / gains.activation_distance;
        V += gains.max_force * gains.activation_distance / 3.0 * s * s * s;
      }
    }
    return V;
  };
  for (const Eigen::VectorXd& q : configs) {
    core::ForwardKinematics(j.model, ws, q);
    core::ComputeMassMatrix(j.model, ws);
    const Eigen::MatrixXd M = ws.M + Eigen::MatrixXd::Identity(n, n);  // any SPD M̃ will do
    Factor factor(j.model);
    factor.Set(j.model, M);
    const core::MassMatrixFactor& llt = factor.f;
    j.hulls.Update(ws);
    const core::TaskContext ctx{j.model, ws, M, llt, q, v, p, 1e-3};
    task.Compute(ctx, j.hulls, gains);
    ASSERT_GT(task.diagnostics().active_pairs, 0);
    const Eigen::VectorXd tau = task.torque();
    const double energy = task.Energy();
    EXPECT_NEAR(energy, potential(q), 1e-12 * energy);
    EXPECT_GT(energy, 0.0);
    Eigen::VectorXd grad(n);
    for (int k = 0; k < n; ++k) {
      Eigen::VectorXd qp = q;
      Eigen::VectorXd qm = q;
      qp(k) += 1e-6;
      qm(k) -= 1e-6;
      grad(k) = (potential(qp) - potential(qm)) / 2e-6;
    }
    EXPECT_LE((tau + grad).norm(), 1e-4 * std::max(1.0, tau.norm()))
        << "tau " << tau.transpose() << "\n-grad " << -grad.transpose();
  }
}

// Controller::CollisionPotentialEnergy is the sum of the pairs' potentials the step reported
// (self-collision and one obstacle box at the base), and 0 without a collision model.
TEST_F(Justin, ControllerReportsTheCollisionPotentials) {
  std::mt19937_64 rng(11);
  const Eigen::VectorXd q = CloseConfigurations(j, 1, rng).front();
  core::ControllerConfig config = rwbc_test::JustinController();
  config.collision = j.collision;
  const core::Controller with = core::Controller::Configure(j.model, config);
  const core::Controller without =
      core::Controller::Configure(j.model, rwbc_test::JustinController());
  const core::ParameterSet p = core::ParameterSet::Defaults();
  const core::RampedParameters params(p);
  for (const bool has_collision : {true, false}) {
    core::Controller controller = has_collision ? with : without;
    core::Workspace ws(j.model);
    core::RobotState state = controller.MakeState();
    core::References refs = controller.MakeReferences();
    core::Command command = controller.MakeCommand();
    state.q = q;
    ASSERT_EQ(controller.Activate(j.model, state, params, ws, refs), core::Status::kOk);
    refs.obstacles.count = 1;
    refs.obstacles.items[0].type = core::ObstacleShape::Type::kBox;
    refs.obstacles.items[0].half_extents = Vector3d(0.1, 0.5, 0.5);
    // 0.1 m ahead of the platform's front face (as in ObstacleTask.BoxRepelsABaseHull).
    const Eigen::Matrix3d R_WB =
        Eigen::AngleAxisd(q(j.model.CoordinateIndex("base_theta_joint")), Vector3d::UnitZ())
            .toRotationMatrix();
    refs.obstacles.items[0].X_WO.linear() = R_WB;
    refs.obstacles.items[0].X_WO.translation() =
        Vector3d(q(j.model.CoordinateIndex("base_x_joint")),
                 q(j.model.CoordinateIndex("base_y_joint")), 0.0) +
        R_WB * Vector3d(0.55, 0.0, 0.5);
    ASSERT_EQ(controller.Step(j.model, state, refs, params, ws, command), core::Status::kOk);
    const core::Diagnostics& diag = command.diagnostics;
    if (!has_collision) {
      EXPECT_EQ(diag.self_collision.computed_pairs, 0);
      EXPECT_EQ(controller.CollisionPotentialEnergy(), 0.0) << "no collision model";
      continue;
    }
    const core::CollisionGains self{p[core::ParamId::kSelfCollisionMaxForce],
                                    p[core::ParamId::kSelfCollisionActivationDistance],
                                    p[core::ParamId::kSelfCollisionDampingRatio],
                                    p[core::ParamId::kSelfCollisionWeight],
                                    p[core::ParamId::kSelfCollisionBarrierForce],
                                    p[core::ParamId::kSelfCollisionBarrierDistance]};
    const core::CollisionGains external{
        p[core::ParamId::kObstaclesMaxForce],     p[core::ParamId::kObstaclesActivationDistance],
        p[core::ParamId::kObstaclesDampingRatio], p[core::ParamId::kObstaclesWeight],
        p[core::ParamId::kObstaclesBarrierForce], p[core::ParamId::kObstaclesBarrierDistance]};
    ASSERT_GT(diag.self_collision.active_pairs, 0);
    ASSERT_GT(diag.obstacles.active_pairs, 0);
    ASSERT_LE(diag.self_collision.active_pairs, core::kMaxReportedPairs);
    ASSERT_LE(diag.obstacles.active_pairs, core::kMaxReportedPairs);
    double expected = 0.0;
    for (int k = 0; k < diag.self_collision.active_pairs; ++k) {
      expected += core::RepulsionPotential(
          self, diag.self_collision.pairs[static_cast<std::size_t>(k)].distance);
    }
    for (int k = 0; k < diag.obstacles.active_pairs; ++k) {
      expected += core::RepulsionPotential(
          external, diag.obstacles.pairs[static_cast<std::size_t>(k)].distance);
    }
    EXPECT_GT(expected, 0.0);
    EXPECT_NEAR(controller.CollisionPotentialEnergy(), expected, 1e-12 * expected);
  }
}

TEST_F(Justin, DampingOpposesApproachAndPenetrationIsFlagged) {
  core::Workspace ws(j.model);
  std::mt19937_64 rng(9);
  const Eigen::VectorXd q = CloseConfigurations(j, 1, rng).front();
  const int n = j.model.nv();
  core::ForwardKinematics(j.model, ws, q);
  core::ComputeMassMatrix(j.model, ws);
  const Eigen::MatrixXd M = ws.M + Eigen::MatrixXd::Identity(n, n);
  Factor factor(j.model);
  factor.Set(j.model, M);
  const core::MassMatrixFactor& llt = factor.f;
  j.hulls.Update(ws);
  const core::ParameterSet p = core::ParameterSet::Defaults();
  core::SelfCollisionTask task(j.model, j.collision);
  Eigen::VectorXd v = Eigen::VectorXd::Zero(n);
  {
    const core::TaskContext ctx{j.model, ws, M, llt, q, v, p, 1e-3};
    task.Compute(ctx, j.hulls, {100.0, 0.15, 0.0, 1.0});
  }
  const Eigen::VectorXd tau_static = task.torque();
  // Moving along the static repulsion (apart): damping must take power out, −τ_dᵀ q̇ ≥ 0... i.e.
  // the damping torque τ − τ_static does negative work on q̇.
  v = tau_static;
  llt.solveInPlace(v);
  {
    const core::TaskContext ctx{j.model, ws, M, llt, q, v, p, 1e-3};
    task.Compute(ctx, j.hulls, {100.0, 0.15, 1.0, 1.0});
  }
  EXPECT_LT((task.torque() - tau_static).dot(v), 0.0);

  // Penetration: two overlapping hulls.
  core::PlacedHull a;
  core::PlacedHull b;
  const Points pa = {Vector3d(0, 0, 0.05)};
  const Points pb = {Vector3d(0, 0, 0)};
  a.count = 1;
  a.radius = 0.1;
  b.count = 1;
  b.radius = 0.1;
  const core::HullDistance d = core::PlacedHullDistance(a, pa.data(), b, pb.data());
  EXPECT_LT(d.distance, 0.0);
  core::RepulsionAccumulator acc(n);
  Eigen::VectorXd tau = Eigen::VectorXd::Zero(n);
  const core::TaskContext ctx{j.model, ws, M, llt, q, Eigen::VectorXd::Zero(n), p, 1e-3};
  const int body = j.hulls.hull(j.hulls.Find("left_wrist")).body;
  EXPECT_NEAR(acc.Add(ctx, {100.0, 0.15, 0.7, 1.0}, body, 0, d, tau), 100.0, 1e-9);
}

TEST_F(Justin, CyclicPathAllocatesNothing) {
  core::Workspace ws(j.model);
  std::mt19937_64 rng(13);
  const auto configs = CloseConfigurations(j, 5, rng);
  const int n = j.model.nv();
  core::SelfCollisionTask task(j.model, j.collision);
  core::ObstacleTask obstacles_task(j.model, j.hulls, {"base_platform", "base_wheel_fl"},
                                    {"left_palm", "right_palm"});
  core::Obstacles obstacles;
  obstacles.count = 3;
  obstacles.items[0].type = core::ObstacleShape::Type::kBox;
  obstacles.items[0].half_extents = Vector3d(0.5, 0.5, 0.4);
  obstacles.items[0].X_WO.translation() = Vector3d(0.3, 0.0, 0.4);
  obstacles.items[1].type = core::ObstacleShape::Type::kSphere;
  obstacles.items[1].radius = 0.3;
  obstacles.items[2].type = core::ObstacleShape::Type::kCapsule;
  obstacles.items[2].radius = 0.1;
  obstacles.items[2].half_length = 0.5;
  const core::ParameterSet p = core::ParameterSet::Defaults();
  const Eigen::VectorXd v = Eigen::VectorXd::Ones(n);
  Eigen::MatrixXd M = Eigen::MatrixXd::Identity(n, n);
  Factor factor(j.model);
  const core::MassMatrixFactor& llt = factor.f;
  int active = 0;
  for (const Eigen::VectorXd& q : configs) {
    core::ForwardKinematics(j.model, ws, q);
    core::ComputeMassMatrix(j.model, ws);
    M = ws.M + Eigen::MatrixXd::Identity(n, n);
    factor.Set(j.model, M);
    const core::TaskContext ctx{j.model, ws, M, llt, q, v, p, 1e-3};
    rwbc::test::CountAllocations guard;
    j.hulls.Update(ws);
    task.Compute(ctx, j.hulls, {});
    obstacles_task.Compute(ctx, j.hulls, obstacles, {}, true);
    EXPECT_EQ(guard.count(), 0u);
    active += task.diagnostics().active_pairs + obstacles_task.diagnostics().active_pairs;
  }
  EXPECT_GT(active, 0);
  // For the record: FCL's own distance call allocates (why it is not on the cyclic path).
  const rwbc_test::FclDistanceReference fcl(j.hulls);
  const int palm = j.hulls.Find("left_palm");
  const int chest = j.hulls.Find("torso_chest");
  rwbc::test::CountAllocations guard;
  const double d = fcl.Distance(j.hulls, palm, chest);
  std::printf("one FCL convex distance query: %zu allocations (d = %.4f m)\n", guard.count(), d);
}

TEST(ObstacleTask, BoxRepelsABaseHull) {
  rwbc::test::JustinCollision j;
  core::Workspace ws(j.model);
  const int n = j.model.nv();
  const Eigen::VectorXd q = Eigen::VectorXd::Zero(n);
  core::ForwardKinematics(j.model, ws, q);
  core::ComputeMassMatrix(j.model, ws);
  const Eigen::MatrixXd M = ws.M + Eigen::MatrixXd::Identity(n, n);
  Factor factor(j.model);
  factor.Set(j.model, M);
  const core::MassMatrixFactor& llt = factor.f;
  j.hulls.Update(ws);
  core::ObstacleTask task(j.model, j.hulls, {"base_platform"}, {});
  core::Obstacles obstacles;
  obstacles.count = 1;
  obstacles.items[0].type = core::ObstacleShape::Type::kBox;
  obstacles.items[0].half_extents = Vector3d(0.1, 0.5, 0.5);
  // Platform front face at x = 0.35 (0.3 + radius 0.05): box face 0.1 m ahead.
  obstacles.items[0].X_WO.translation() = Vector3d(0.55, 0.0, 0.5);
  const core::ParameterSet p = core::ParameterSet::Defaults();
  const core::TaskContext ctx{j.model, ws, M, llt, q, Eigen::VectorXd::Zero(n), p, 1e-3};
  task.Compute(ctx, j.hulls, obstacles, {100.0, 0.15, 0.7, 1.0}, false);
  const auto& diag = task.diagnostics();
  ASSERT_EQ(diag.active_pairs, 1);
  EXPECT_NEAR(diag.min_distance, 0.1, 1e-9);
  const int x = j.model.CoordinateIndex("base_x_joint");
  EXPECT_NEAR(task.torque()(x), -100.0 * (1.0 - 0.1 / 0.15) * (1.0 - 0.1 / 0.15), 1e-6);
  EXPECT_NEAR(task.Energy(), 100.0 * 0.15 / 3.0 * std::pow(1.0 - 0.1 / 0.15, 3), 1e-9);
}

// V(d) of one pair: −dV/dd is the force Add applies (inside the band and in penetration), V is
// continuous at d = 0 and zero from d₀ on, scales with the weight, and is zero for d₀ ≤ 0.
TEST(RepulsionPotential, IsTheIntegralOfTheRepulsiveForce) {
  const core::CollisionGains gains{100.0, 0.15, 0.7, 0.5};
  const auto force = [&](double d) {
    const double s = 1.0 - std::max(d, 0.0) / gains.activation_distance;
    return gains.weight * gains.max_force * s * s;
  };
  const double h = 1e-7;
  for (double d : {-0.05, -0.001, 0.001, 0.03, 0.1, 0.149}) {
    const double dV =
        (core::RepulsionPotential(gains, d + h) - core::RepulsionPotential(gains, d - h)) /
        (2.0 * h);
    EXPECT_NEAR(-dV, force(d), 1e-6 * gains.max_force) << "d = " << d;
  }
  EXPECT_NEAR(core::RepulsionPotential(gains, 0.0), 0.5 * 100.0 * 0.15 / 3.0, 1e-12);
  EXPECT_NEAR(core::RepulsionPotential(gains, -1e-12), core::RepulsionPotential(gains, 0.0), 1e-9);
  EXPECT_NEAR(core::RepulsionPotential(gains, 0.15 - 1e-9), 0.0, 1e-12);
  EXPECT_EQ(core::RepulsionPotential(gains, 0.15), 0.0);
  EXPECT_EQ(core::RepulsionPotential(gains, 1.0), 0.0);
  EXPECT_EQ(core::RepulsionPotential({100.0, 0.0, 0.7, 1.0}, -0.1), 0.0);
  // The safety barrier adds a second layer of the same shape near contact.
  const core::CollisionGains barrier{100.0, 0.15, 0.7, 0.5, 1500.0, 0.05};
  const auto barrier_force = [&](double d) {
    const double s = 1.0 - std::max(d, 0.0) / 0.05;
    return force(d) + (d < 0.05 ? barrier.weight * 1500.0 * s * s : 0.0);
  };
  for (double d : {-0.02, 0.001, 0.02, 0.049, 0.051, 0.1}) {
    const double dV =
        (core::RepulsionPotential(barrier, d + h) - core::RepulsionPotential(barrier, d - h)) /
        (2.0 * h);
    EXPECT_NEAR(-dV, barrier_force(d), 1e-6 * 1500.0) << "d = " << d;
  }
  EXPECT_NEAR(core::RepulsionPotential(barrier, 0.0) - core::RepulsionPotential(gains, 0.0),
              0.5 * 1500.0 * 0.05 / 3.0, 1e-9);
  const core::CollisionGains full{100.0, 0.15, 0.7, 1.0};
  EXPECT_NEAR(core::RepulsionPotential(full, 0.05), 2.0 * core::RepulsionPotential(gains, 0.05),
              1e-12);
}

// --- joint damping of the active pairs (control law §5, the paper's (3)) ---------------------

// Damping ratios of the closed loop along m distance rows x = J q: with τ = Jᵀ (−K x − D ẋ),
// ẍ = −Λ⁻¹ (K x + D ẋ), Λ⁻¹ = J M̃⁻¹ Jᵀ. One ratio −Re λ / |λ| per oscillating mode, ascending.
std::vector<double> ModalRatios(const Eigen::MatrixXd& Lambda_inv, const Eigen::VectorXd& k,
                                const Eigen::MatrixXd& D) {
  const auto m = k.size();
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(2 * m, 2 * m);
  A.topRightCorner(m, m).setIdentity();
  A.bottomLeftCorner(m, m) = -Lambda_inv * k.asDiagonal();
  A.bottomRightCorner(m, m) = -Lambda_inv * D;
  const Eigen::EigenSolver<Eigen::MatrixXd> es(A, false);
  const double scale = es.eigenvalues().cwiseAbs().maxCoeff();
  std::vector<double> ratios;
  for (Eigen::Index i = 0; i < es.eigenvalues().size(); ++i) {
    const std::complex<double> l = es.eigenvalues()(i);
    // The motion across two parallel rows is a double eigenvalue 0, which rounding splits
    // into a pair ~1e-8 scale.
    if (l.imag() > 1e-6 * scale) ratios.push_back(-l.real() / std::abs(l));
  }
  std::sort(ratios.begin(), ratios.end());
  return ratios;
}

// Two pairs between the left wrist and the chest, the wrist witness `offset` apart across n.
struct TwoPairs {
  explicit TwoPairs(rwbc::test::JustinCollision& jc)
      : j(jc), ws(j.model), n(j.model.nv()), factor(j.model) {
    q = Eigen::VectorXd::Zero(n);
    core::ForwardKinematics(j.model, ws, q);
    core::ComputeMassMatrix(j.model, ws);
    M = ws.M + Eigen::MatrixXd::Identity(n, n);
    factor.Set(j.model, M);
    j.hulls.Update(ws);
    const int wrist = j.hulls.Find("left_wrist");
    const int chest = j.hulls.Find("torso_chest");
    body_a = j.hulls.hull(wrist).body;
    body_b = j.hulls.hull(chest).body;
    p_A = j.hulls.hull(wrist).centre_W;
    normal = (p_A - j.hulls.hull(chest).centre_W).normalized();
    v = Eigen::VectorXd::LinSpaced(n, -1.0, 1.0);
  }
  [[nodiscard]] core::HullDistance Pair(double distance, const Vector3d& offset) const {
    core::HullDistance d;
    d.distance = distance;
    d.normal_W = normal;
    d.p_A_W = p_A + offset;
    d.p_B_W = d.p_A_W - distance * normal;
    return d;
  }
  [[nodiscard]] Eigen::VectorXd Row(const core::HullDistance& d) const {
    Eigen::VectorXd row(n);
    core::DistanceJacobian(j.model, ws, body_a, body_b, d, row);
    return row;
  }
  [[nodiscard]] static double Stiffness(const core::CollisionGains& g, double d) {
    return 2.0 * g.max_force / g.activation_distance * (1.0 - d / g.activation_distance);
  }
  rwbc::test::JustinCollision& j;
  core::Workspace ws;
  int n;
  Factor factor;
  Eigen::VectorXd q;
  Eigen::VectorXd v;
  Eigen::MatrixXd M;
  int body_a{0};
  int body_b{0};
  Vector3d p_A;
  Vector3d normal;
};

TEST(JointCollisionDamping, ModalDampingRatioOfTwoParallelPairsIsZeta) {
  rwbc::test::JustinCollision jc;
  const TwoPairs t(jc);
  const core::ParameterSet p = core::ParameterSet::Defaults();
  const core::TaskContext ctx{t.j.model, t.ws, t.M, t.factor.f, t.q, t.v, p, 1e-3};
  const double zeta = 0.5;  // √2 ζ stays below 1, so the per-pair loop still oscillates
  const core::CollisionGains gains{100.0, 0.15, zeta, 1.0};
  const Eigen::MatrixXd M_inv = t.M.inverse();

  // Two pairs with the same distance Jacobian row: one mode, of ratio ζ.
  const core::HullDistance d = t.Pair(0.05, Vector3d::Zero());
  core::RepulsionAccumulator acc(t.n);
  Eigen::VectorXd tau = Eigen::VectorXd::Zero(t.n);
  core::CollisionDiagnostics diag;
  acc.Begin();
  acc.Collect(ctx, gains, t.body_a, t.body_b, d, tau);
  acc.Collect(ctx, gains, t.body_a, t.body_b, d, tau);
  acc.Finish(ctx, gains, tau, diag);
  ASSERT_EQ(acc.damping().rows(), 2);
  Eigen::MatrixXd J(2, t.n);
  J.row(0) = t.Row(d).transpose();
  J.row(1) = J.row(0);
  const Eigen::MatrixXd Lambda_inv = J * M_inv * J.transpose();
  const Eigen::Vector2d k = Eigen::Vector2d::Constant(TwoPairs::Stiffness(gains, 0.05));
  const std::vector<double> joint = ModalRatios(Lambda_inv, k, Eigen::MatrixXd(acc.damping()));
  ASSERT_EQ(joint.size(), 1u);
  EXPECT_NEAR(joint[0], zeta, 1e-6);
  std::printf("two parallel pairs: joint design ratio %.9f (zeta %.2f)\n", joint[0], zeta);
  // Negative control: each pair damped on its own adds up to √2 ζ.
  Eigen::Matrix2d D_per_pair = Eigen::Matrix2d::Zero();
  for (int i = 0; i < 2; ++i) D_per_pair(i, i) = 2.0 * zeta * std::sqrt(k(i) / Lambda_inv(i, i));
  const std::vector<double> per_pair = ModalRatios(Lambda_inv, k, D_per_pair);
  ASSERT_EQ(per_pair.size(), 1u);
  EXPECT_NEAR(per_pair[0], std::sqrt(2.0) * zeta, 1e-6);
  std::printf("two parallel pairs: per-pair design ratio %.9f (sqrt(2) zeta %.9f)\n", per_pair[0],
              std::sqrt(2.0) * zeta);

  // Two hull pairs of the same links side by side (witnesses 5, 1 and 0.2 cm apart across n,
  // unequal distances): two coupled modes, each of ratio ζ.
  const Vector3d across = t.normal.unitOrthogonal();
  for (double offset : {0.05, 0.01, 0.002}) {
    const core::HullDistance d1 = t.Pair(0.04, Vector3d::Zero());
    const core::HullDistance d2 = t.Pair(0.07, offset * across);
    acc.Begin();
    acc.Collect(ctx, gains, t.body_a, t.body_b, d1, tau);
    acc.Collect(ctx, gains, t.body_a, t.body_b, d2, tau);
    acc.Finish(ctx, gains, tau, diag);
    J.row(0) = t.Row(d1).transpose();
    J.row(1) = t.Row(d2).transpose();
    const Eigen::MatrixXd Lambda_inv2 = J * M_inv * J.transpose();
    const Eigen::Vector2d k2(TwoPairs::Stiffness(gains, 0.04), TwoPairs::Stiffness(gains, 0.07));
    const std::vector<double> side = ModalRatios(Lambda_inv2, k2, Eigen::MatrixXd(acc.damping()));
    ASSERT_EQ(side.size(), 2u) << offset;
    for (double r : side) EXPECT_NEAR(r, zeta, 1e-6) << offset;
    std::printf("two pairs %.3f m apart: ratios %.9f %.9f (row cosine %.6f)\n", offset, side[0],
                side[1], Lambda_inv2(0, 1) / std::sqrt(Lambda_inv2(0, 0) * Lambda_inv2(1, 1)));
  }
}

TEST(JointCollisionDamping, OnePairIsDampedAsOnItsOwn) {
  rwbc::test::JustinCollision jc;
  const TwoPairs t(jc);
  const core::ParameterSet p = core::ParameterSet::Defaults();
  const core::TaskContext ctx{t.j.model, t.ws, t.M, t.factor.f, t.q, t.v, p, 1e-3};
  const core::CollisionGains gains{100.0, 0.15, 0.7, 0.8, 1500.0, 0.05};
  for (double distance : {0.01, 0.06, 0.12}) {
    const core::HullDistance d = t.Pair(distance, Vector3d::Zero());
    core::RepulsionAccumulator joint(t.n);
    core::RepulsionAccumulator single(t.n);
    Eigen::VectorXd tau_joint = Eigen::VectorXd::Zero(t.n);
    Eigen::VectorXd tau_single = Eigen::VectorXd::Zero(t.n);
    core::CollisionDiagnostics diag;
    joint.Begin();
    joint.Collect(ctx, gains, t.body_a, t.body_b, d, tau_joint);
    joint.Finish(ctx, gains, tau_joint, diag);
    const double f = single.Add(ctx, gains, t.body_a, t.body_b, d, tau_single);
    const Eigen::VectorXd j = t.Row(d);
    const double g = j.dot(t.M.inverse() * j);
    double force = 0.0;
    double k = 0.0;
    for (const auto& [F, r] : {std::pair{100.0, 0.15}, std::pair{1500.0, 0.05}}) {
      if (distance < r) {
        force += F * (1.0 - distance / r) * (1.0 - distance / r);
        k += 2.0 * F / r * (1.0 - distance / r);
      }
    }
    const double damping = 2.0 * 0.7 * std::sqrt(k / g);
    ASSERT_EQ(joint.damping().rows(), 1);
    EXPECT_NEAR(joint.damping()(0, 0), damping, 1e-6 * damping) << distance;
    EXPECT_NEAR(f, force - damping * j.dot(t.v), 1e-6 * std::abs(f)) << distance;
    EXPECT_NEAR(diag.pairs[0].force, f, 1e-6 * std::abs(f)) << distance;
    EXPECT_LE((tau_joint - tau_single).norm(), 1e-6 * tau_single.norm()) << distance;
    EXPECT_EQ(diag.per_pair_damped, 0);
  }
}

// More active pairs than the joint design holds: the closest kMaxJointPairs are designed jointly,
// the rest per pair and counted; nothing allocates.
TEST(JointCollisionDamping, PairsBeyondTheCapFallBackToThePerPairDesignWithoutAllocating) {
  rwbc::test::JustinCollision jc;
  const TwoPairs t(jc);
  const core::ParameterSet p = core::ParameterSet::Defaults();
  const core::TaskContext ctx{t.j.model, t.ws, t.M, t.factor.f, t.q, t.v, p, 1e-3};
  const core::CollisionGains gains{100.0, 0.15, 0.7, 1.0};
  constexpr int kCap = core::RepulsionAccumulator::kMaxJointPairs;
  constexpr int kPairs = kCap + 8;
  std::vector<core::HullDistance> pairs;
  const Vector3d across = t.normal.unitOrthogonal();
  for (int i = 0; i < kPairs; ++i) {
    // Distances 0.01 … 0.14 m, collected in a scrambled order (17 is prime to 40).
    const int rank = (17 * i) % kPairs;
    pairs.push_back(t.Pair(0.01 + 0.13 * rank / (kPairs - 1), 0.002 * rank * across));
  }
  core::RepulsionAccumulator acc(t.n);
  Eigen::VectorXd tau = Eigen::VectorXd::Zero(t.n);
  core::CollisionDiagnostics diag;
  {
    rwbc::test::CountAllocations guard;
    acc.Begin();
    for (const core::HullDistance& d : pairs) acc.Collect(ctx, gains, t.body_a, t.body_b, d, tau);
    acc.Finish(ctx, gains, tau, diag);
    EXPECT_EQ(guard.count(), 0u);
  }
  EXPECT_EQ(diag.per_pair_damped, kPairs - kCap);
  EXPECT_EQ(acc.damping().rows(), kCap);
  EXPECT_TRUE(tau.allFinite());
  // The farthest pairs (rank ≥ kCap) carry the per-pair force.
  for (int i = 0; i < core::kMaxReportedPairs; ++i) {
    const int rank = (17 * i) % kPairs;
    if (rank < kCap) continue;
    core::RepulsionAccumulator single(t.n);
    Eigen::VectorXd tau_single = Eigen::VectorXd::Zero(t.n);
    const double f =
        single.Add(ctx, gains, t.body_a, t.body_b, pairs[static_cast<std::size_t>(i)], tau_single);
    EXPECT_NEAR(diag.pairs[static_cast<std::size_t>(i)].force, f, 1e-9 * std::abs(f)) << i;
  }
}

}  // namespace
