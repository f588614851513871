#include "link_groups.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <tuple>

#include "text.hpp"

namespace rwbc::plant_sim::detail {
namespace {

constexpr int kRootBody = 0;

// Parallel-axis term: m (|d|² 1 − d dᵀ) without m.
Eigen::Matrix3d SkewSquareTerm(const Eigen::Vector3d& d) {
  return d.squaredNorm() * Eigen::Matrix3d::Identity() - d * d.transpose();
}

// (mass, com, inertia about that com) of parts in one frame.
using Part = std::tuple<double, Eigen::Vector3d, Eigen::Matrix3d>;

// Inertia of the parts about their common com.
Eigen::Matrix3d InertiaAbout(const std::vector<Part>& parts, const Eigen::Vector3d& com) {
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();
  for (const auto& [m, c, I] : parts) inertia += I + m * SkewSquareTerm(c - com);
  return inertia;
}

bool IsPhysical(const Eigen::Matrix3d& I) {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(I);
  const Eigen::Vector3d ev = eig.eigenvalues();
  return !(ev.minCoeff() <= 0.0 || ev(0) + ev(1) < ev(2) * (1.0 - 1e-9));
}

// ODE-like engines reject near-singular inertia (a point mass): keeps the smallest principal
// moment at a sane fraction of the largest.
Eigen::Matrix3d WithMomentFloor(const Eigen::Matrix3d& inertia) {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(inertia);
  const double floor_moment = std::max(1e-8, 1e-4 * eig.eigenvalues().maxCoeff());
  if (!(eig.eigenvalues().minCoeff() < floor_moment)) return inertia;
  const Eigen::Vector3d ev = eig.eigenvalues().cwiseMax(floor_moment);
  return eig.eigenvectors() * ev.asDiagonal() * eig.eigenvectors().transpose();
}

void MergeBody(const std::vector<TreeLink>& links, const std::vector<int>& link_body, int b,
               double min_body_mass_kg, RigidBody& body, std::vector<std::string>& warnings) {
  const Eigen::Isometry3d X_WP = links[body.principal_link].X_WL;
  double mass = 0.0;
  Eigen::Vector3d first_moment = Eigen::Vector3d::Zero();
  std::vector<Part> parts;
  for (std::size_t l = 0; l < links.size(); ++l) {
    if (link_body[l] != b || !links[l].inertial) continue;
    const LinkInertial& in = *links[l].inertial;
    const Eigen::Isometry3d X_PI = X_WP.inverse() * links[l].X_WL * in.X_LI;
    const Eigen::Matrix3d I_P = X_PI.linear() * in.I * X_PI.linear().transpose();
    if (!IsPhysical(in.I)) {
      warnings.push_back("link '" + links[l].name +
                         "': inertia is not physical (non-positive or violates the "
                         "triangle inequality)");
    }
    parts.emplace_back(in.mass, X_PI.translation(), I_P);
    mass += in.mass;
    first_moment += in.mass * X_PI.translation();
  }
  if (mass < min_body_mass_kg) {
    if (mass > 0.0 || !parts.empty()) {
      warnings.push_back("body of link '" + links[body.principal_link].name + "': mass " +
                         Num(mass) + " kg raised to " + Num(min_body_mass_kg) + " kg");
    }
    const Eigen::Vector3d com =
        mass > 0.0 ? Eigen::Vector3d(first_moment / mass) : Eigen::Vector3d::Zero();
    parts.clear();
    mass = min_body_mass_kg;
    parts.emplace_back(mass, com, Eigen::Matrix3d::Identity() * mass * 1e-3);
    first_moment = mass * com;
  }
  const Eigen::Vector3d com = first_moment / mass;
  body.mass = mass;
  body.com_P = com;
  body.inertia_P = WithMomentFloor(InertiaAbout(parts, com));
}

}  // namespace

LinkGroups GroupLinks(const std::vector<TreeLink>& links) {
  LinkGroups groups;
  groups.link_body.assign(links.size(), kRootBody);
  groups.bodies.emplace_back();
  groups.bodies[kRootBody].principal_link = 0;
  for (std::size_t l = 1; l < links.size(); ++l) {
    const int parent_body = groups.link_body[static_cast<std::size_t>(links[l].parent)];
    if (links[l].joint < 0) {
      groups.link_body[l] = parent_body;
      continue;
    }
    RigidBody body;
    body.principal_link = static_cast<int>(l);
    body.parent_body = parent_body;
    groups.link_body[l] = static_cast<int>(groups.bodies.size());
    groups.bodies.push_back(body);
  }
  return groups;
}

void MergeInertias(const std::vector<TreeLink>& links, double min_body_mass_kg, LinkGroups& groups,
                   std::vector<std::string>& warnings) {
  for (std::size_t b = 1; b < groups.bodies.size(); ++b) {
    MergeBody(links, groups.link_body, static_cast<int>(b), min_body_mass_kg, groups.bodies[b],
              warnings);
  }
}

std::vector<CarriedBody> CarrySubtree(const std::vector<TreeLink>& links, int subtree_root,
                                      LinkGroups& groups) {
  std::vector<RigidBody>& bodies = groups.bodies;
  const int parent = bodies[static_cast<std::size_t>(subtree_root)].parent_body;
  const RigidBody& P = bodies[static_cast<std::size_t>(parent)];
  const Eigen::Isometry3d X_WP = links[static_cast<std::size_t>(P.principal_link)].X_WL;
  double mass = P.mass;
  Eigen::Vector3d first_moment = P.mass * P.com_P;
  std::vector<Part> parts{{P.mass, P.com_P, P.inertia_P}};
  std::vector<CarriedBody> carried;
  for (std::size_t b = 1; b < bodies.size(); ++b) {
    int a = static_cast<int>(b);
    while (a != kRootBody && a != subtree_root) a = bodies[static_cast<std::size_t>(a)].parent_body;
    if (a != subtree_root) continue;
    const RigidBody& B = bodies[b];
    const Eigen::Isometry3d X_PB =
        X_WP.inverse() * links[static_cast<std::size_t>(B.principal_link)].X_WL;
    const Eigen::Vector3d c_P = X_PB * B.com_P;
    parts.emplace_back(B.mass, c_P, X_PB.linear() * B.inertia_P * X_PB.linear().transpose());
    mass += B.mass;
    first_moment += B.mass * c_P;
    carried.push_back({static_cast<int>(b), parent, B.mass, c_P});
  }
  const Eigen::Vector3d com = first_moment / mass;
  RigidBody& carrier = bodies[static_cast<std::size_t>(parent)];
  carrier.mass = mass;
  carrier.com_P = com;
  carrier.inertia_P = InertiaAbout(parts, com);
  return carried;
}

std::vector<Eigen::Isometry3d> LinkFramesInBodies(const std::vector<TreeLink>& links,
                                                  const LinkGroups& groups) {
  std::vector<Eigen::Isometry3d> X_BL(links.size(), Eigen::Isometry3d::Identity());
  for (std::size_t l = 0; l < links.size(); ++l) {
    const int b = groups.link_body[l];
    const RigidBody& body = groups.bodies[static_cast<std::size_t>(b)];
    const Eigen::Isometry3d X_WP = links[static_cast<std::size_t>(body.principal_link)].X_WL;
    Eigen::Isometry3d X_WB = X_WP;
    if (b != kRootBody) X_WB.translation() = X_WP * body.com_P;
    X_BL[l] = X_WB.inverse() * links[l].X_WL;
  }
  return X_BL;
}

}  // namespace rwbc::plant_sim::detail
