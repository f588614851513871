// rwbc-model init: the manipulability threshold m0 and the start pose by sampling, the floor, the
// gains scaled to the arms' reflected inertia, the end-stop torque and the goal reach.
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <set>

#include "model_init_internal.hpp"
#include "rwbc/core/collision/collision.hpp"
#include "rwbc/core/common/params.hpp"
#include "rwbc/core/tasks/manipulability_task.hpp"

namespace rwbc::tools::detail {
namespace {

using core::Model;
using core::ParamId;

// Natural frequencies of the TCP springs in the lightest direction: those of the paper's gains
// (the defaults, K_t = 500 N/m, K_r = 100 Nm/rad) on the Justin package's arm at the start pose
// init derives for it (lightest reflected inertia 1.99 kg, 0.00555 kg m^2).
constexpr double kTranslationalHz = 2.5;
constexpr double kRotationalHz = 21.0;
constexpr double kFloorDepth = 0.1;   // m, see DecideFloor
constexpr double kClearance = 0.01;   // m, start pose: hull distances and floor
constexpr double kEffortShare = 0.5;  // end stop: share of the weakest arm joint's effort

struct ArmSamples {
  std::vector<int> coords;
  int tcp{-1};
  std::vector<double> m;               // per sample
  std::vector<Eigen::VectorXd> q_arm;  // per sample
};

double Manipulability(const Model& model, core::Workspace& ws, const ArmSamples& a,
                      const Eigen::VectorXd& q) {
  core::ForwardKinematics(model, ws, q);
  core::Matrix6Xd J(6, model.nv());
  core::ComputeFrameJacobian(model, ws, a.tcp, J);
  Eigen::VectorXd grad(model.nv());
  const double length = core::ParameterSet::Defaults()[ParamId::kManipulabilityLengthScale];
  return core::ManipulabilityTask::Manipulability(J, a.coords, length, grad);
}

ArmSamples SampleArm(const DeriveContext& c, const DerivedArm& arm, std::mt19937& rng) {
  ArmSamples a;
  for (const std::string& j : arm.joints) a.coords.push_back(c.model.CoordinateIndex(j));
  a.tcp = c.model.FrameIndex(arm.frame);
  const int n = static_cast<int>(a.coords.size());
  if (n < core::ManipulabilityTask::kMinArmJoints || n > core::ManipulabilityTask::kMaxArmJoints) {
    return a;
  }
  core::Workspace ws(c.model);
  for (int s = 0; s < c.options.samples; ++s) {
    const Eigen::VectorXd sample = SampleConfiguration(c, rng);
    Eigen::VectorXd q = c.q0;
    Eigen::VectorXd qa(n);
    for (int i = 0; i < n; ++i) q(a.coords[i]) = qa(i) = sample(a.coords[i]);
    a.m.push_back(Manipulability(c.model, ws, a, q));
    a.q_arm.push_back(qa);
  }
  return a;
}

/// Fixed base: no floor when a link of the root body reaches more than kFloorDepth below the
/// root's origin, judged by the solid sphere of its mass and inertia about its centre of mass
/// (the robot then stands on a part of itself, as a pedestal, not on z = 0).
void DecideFloor(const DeriveContext& c, StarterPackage& p) {
  if (!p.base_joints[0].empty()) {
    p.floor = true;
    p.floor_how = "a mobile base: its wheels stand on the floor";
    return;
  }
  double lowest = 0.0;
  std::string which;
  for (const auto& [name, link] : c.urdf.links) {
    const auto f = c.model.FindFrame(name);
    if (!f || c.model.frame(*f).body != 0 || link.mass <= 1e-6) continue;
    const Eigen::Vector3d com = c.model.frame(*f).X_BF * link.com_L;
    const double z = com.z() - std::sqrt(5.0 * link.inertia_L.trace() / (6.0 * link.mass));
    if (z < lowest) {
      lowest = z;
      which = name;
    }
  }
  p.floor = lowest > -kFloorDepth;
  p.floor_how = p.floor ? "a fixed base whose root links reach no deeper than " + Num(kFloorDepth) +
                              " m below its origin: it stands on z = 0"
                        : "a fixed base standing on its own " + which + ", which reaches " +
                              Num(-lowest) + " m below the root's origin (the solid sphere of " +
                              "its mass and inertia): a floor at z = 0 would cut through it";
}

struct Checker {
  core::HullSet set;
  std::vector<std::pair<int, int>> pairs;
  std::vector<double> clearance;  ///< per pair: kClearance, or half its distance at q0 if less
  std::vector<int> body;          ///< per hull
  std::vector<double> floor_clearance;  ///< per hull: kClearance, or its lowest z at q0 if less
};

Checker MakeChecker(const DeriveContext& c, const StarterPackage& p) {
  core::CollisionModel cm;
  for (const DerivedHull& h : p.hulls) cm.hulls.push_back(h.hull);
  core::ValidateCollisionModel(c.model, cm);
  std::set<std::pair<std::string, std::string>> ex;
  for (const ExcludedPair& e : p.excluded) ex.insert({e.a, e.b});
  Checker k{core::HullSet(c.model, cm), {}, {}, {}, {}};
  core::Workspace ws(c.model);
  core::ForwardKinematics(c.model, ws, c.q0);
  k.set.Update(ws);
  for (int i = 0; i < k.set.size(); ++i) {
    k.body.push_back(c.model.frame(cm.hulls[static_cast<std::size_t>(i)].frame).body);
    k.floor_clearance.push_back(std::min(kClearance, k.set.hull(i).aabb_min_W.z() - 1e-6));
    for (int j = i + 1; j < k.set.size(); ++j) {
      if (!cm.IsExcluded(i, j) && ex.count({k.set.name(i), k.set.name(j)}) == 0) {
        k.pairs.emplace_back(i, j);
        k.clearance.push_back(std::min(kClearance, 0.5 * k.set.Distance(i, j).distance));
      }
    }
  }
  return k;
}

/// The hulls the arm moves (below its first joint) are kClearance from every hull they are
/// checked against, and from the floor.
bool Clear(const DeriveContext& c, Checker& k, bool floor, int arm_root, const Eigen::VectorXd& q) {
  core::Workspace ws(c.model);
  core::ForwardKinematics(c.model, ws, q);
  k.set.Update(ws);
  auto moved = [&](int i) {
    return c.model.IsAncestor(arm_root, k.body[static_cast<std::size_t>(i)]);
  };
  for (std::size_t n = 0; n < k.pairs.size(); ++n) {
    const auto [i, j] = k.pairs[n];
    if ((moved(i) || moved(j)) && k.set.Distance(i, j).distance < k.clearance[n]) {
      return false;
    }
  }
  for (int i = 0; floor && i < k.set.size(); ++i) {
    if (moved(i) && k.set.hull(i).aabb_min_W.z() < k.floor_clearance[static_cast<std::size_t>(i)]) {
      return false;
    }
  }
  return true;
}

/// The arm's start: q = 0 (clamped) when its manipulability there is at least the samples'
/// median, else the sample nearest q = 0 with at least the median, clear of every checked pair
/// (and of the floor).
void ChooseStart(const DeriveContext& c, Checker& k, bool floor, const ArmSamples& a,
                 DerivedArm& arm, Eigen::VectorXd& q) {
  core::Workspace ws(c.model);
  arm.m_zero = Manipulability(c.model, ws, a, q);
  arm.m_start = arm.m_zero;
  if (a.m.empty() || arm.m_zero >= arm.m_median) return;
  const int n = static_cast<int>(a.coords.size());
  Eigen::VectorXd q0a(n);
  for (int i = 0; i < n; ++i) q0a(i) = c.q0(a.coords[i]);
  std::vector<int> order(a.m.size());
  for (std::size_t s = 0; s < order.size(); ++s) order[s] = static_cast<int>(s);
  std::sort(order.begin(), order.end(), [&](int x, int y) {
    return (a.q_arm[x] - q0a).squaredNorm() < (a.q_arm[y] - q0a).squaredNorm();
  });
  for (const int s : order) {
    if (a.m[s] < arm.m_median) continue;
    Eigen::VectorXd trial = q;
    for (int i = 0; i < n; ++i) trial(a.coords[i]) = a.q_arm[s](i);
    if (!Clear(c, k, floor, c.model.coordinate_body(a.coords[0]), trial)) continue;
    q = trial;
    arm.m_start = a.m[s];
    arm.start_moved = true;
    return;
  }
}

/// Smallest eigenvalue of (J M_arm⁻¹ Jᵀ)⁻¹ for the rows of J: the lightest reflected inertia.
double LightestReflected(const Eigen::MatrixXd& J, const Eigen::MatrixXd& M_arm) {
  const Eigen::MatrixXd A = J * M_arm.ldlt().solve(J.transpose());
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(A);
  return 1.0 / eig.eigenvalues().maxCoeff();
}

void ScaleGains(const DeriveContext& c, const ArmSamples& a, const Eigen::VectorXd& q,
                DerivedArm& arm) {
  core::Workspace ws(c.model);
  core::ForwardKinematics(c.model, ws, q);
  const Eigen::MatrixXd& M = core::ComputeMassMatrix(c.model, ws);
  core::Matrix6Xd J(6, c.model.nv());
  core::ComputeFrameJacobian(c.model, ws, a.tcp, J);
  const int n = static_cast<int>(a.coords.size());
  Eigen::MatrixXd Ma(n, n);
  Eigen::MatrixXd Ja(6, n);
  for (int i = 0; i < n; ++i) {
    Ja.col(i) = J.col(a.coords[i]);
    for (int j = 0; j < n; ++j) Ma(i, j) = M(a.coords[i], a.coords[j]);
  }
  const double wt = 2.0 * std::numbers::pi * kTranslationalHz;
  const double wr = 2.0 * std::numbers::pi * kRotationalHz;
  arm.reflected_mass_kg = LightestReflected(Ja.topRows(3), Ma);
  arm.reflected_inertia = LightestReflected(Ja.bottomRows(3), Ma);
  arm.stiffness_translational =
      std::clamp(std::round(wt * wt * arm.reflected_mass_kg), 50.0, 5000.0);
  arm.stiffness_rotational = std::clamp(std::round(wr * wr * arm.reflected_inertia), 5.0, 500.0);
}

}  // namespace

namespace {

void EndStopsAndReach(const DeriveContext& c, const Eigen::VectorXd& q, StarterPackage& p) {
  const double def = core::ParameterSet::Defaults()[ParamId::kJointLimitsMaxTorque];
  double weakest = std::numeric_limits<double>::infinity();
  std::string which;
  core::Workspace ws(c.model);
  core::ForwardKinematics(c.model, ws, c.q0);
  for (const DerivedArm& arm : p.arms) {
    double chain = ws.p_WB[static_cast<std::size_t>(
                               c.model.coordinate_body(c.model.CoordinateIndex(arm.joints[0])))]
                       .norm();
    Eigen::Vector3d last = Eigen::Vector3d::Zero();
    bool first = true;
    for (const std::string& j : arm.joints) {
      const int k = c.model.CoordinateIndex(j);
      const double e = c.model.effort_limits()(k);
      if (e > 0 && e < weakest) {
        weakest = e;
        which = j;
      }
      const Eigen::Vector3d at = ws.p_WB[static_cast<std::size_t>(c.model.coordinate_body(k))];
      if (!first) chain += (at - last).norm();
      last = at;
      first = false;
    }
    chain += (ws.X_WF[static_cast<std::size_t>(c.model.FrameIndex(arm.frame))].translation() - last)
                 .norm();
    p.reach_m = std::max(p.reach_m, std::ceil(12.0 * chain) / 10.0);
  }
  (void)q;
  p.end_stop_torque = std::isfinite(weakest)
                          ? std::min(def, std::floor(10.0 * kEffortShare * weakest) / 10.0)
                          : def;
  p.end_stop_how = std::isfinite(weakest)
                       ? "min(the default " + Num(def) + " Nm, " + Num(kEffortShare) +
                             " x the weakest arm joint's effort limit, " + which + " " +
                             Num(weakest) + " Nm)"
                       : "the default: no arm joint has an effort limit";
}

}  // namespace

void DeriveArmsAndStart(const DeriveContext& c, StarterPackage& p) {
  DecideFloor(c, p);
  std::mt19937 rng(c.options.seed + 1);
  std::vector<ArmSamples> samples;
  for (DerivedArm& arm : p.arms) {
    samples.push_back(SampleArm(c, arm, rng));
    std::vector<double> m = samples.back().m;
    std::sort(m.begin(), m.end());
    if (m.empty()) continue;
    arm.m_quantile15 = m[m.size() * 15 / 100];
    arm.m_median = m[m.size() / 2];
    const double m0 = arm.m_quantile15;
    p.manipulability_threshold =
        p.manipulability_threshold > 0 ? std::min(p.manipulability_threshold, m0) : m0;
  }
  Checker k = MakeChecker(c, p);
  Eigen::VectorXd q = c.q0;
  for (std::size_t i = 0; i < p.arms.size(); ++i) {
    ChooseStart(c, k, p.floor, samples[i], p.arms[i], q);
  }
  for (std::size_t i = 0; i < p.arms.size(); ++i) ScaleGains(c, samples[i], q, p.arms[i]);
  for (int k2 = 0; k2 < c.model.nv(); ++k2) {
    if (q(k2) == 0.0) continue;
    const std::string& name = c.model.coordinate_names()[k2];
    std::string how = c.q0(k2) == q(k2) ? "0 clamped into the URDF limits" : "";
    for (const DerivedArm& arm : p.arms) {
      if (how.empty() && std::find(arm.joints.begin(), arm.joints.end(), name) != arm.joints.end())
        how = arm.name + " arm: the sample nearest q = 0 with at least the median manipulability";
    }
    p.start.push_back({name, q(k2), how});
  }
  EndStopsAndReach(c, q, p);
}

}  // namespace rwbc::tools::detail
