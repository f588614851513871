#pragma once
// Rigid bodies of a robot's link tree (engine-independent): links joined by fixed joints form
// one body, a movable joint starts a new one; the body's mass properties are the merged
// inertias of its links, in the frame of its first ("principal") link.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

namespace rwbc::plant_sim::detail {

// Mass properties of one link, about its inertial frame.
struct LinkInertial {
  double mass{0.0};                                       // kg, > 0
  Eigen::Isometry3d X_LI{Eigen::Isometry3d::Identity()};  // inertial frame in the link frame
  Eigen::Matrix3d I{Eigen::Matrix3d::Zero()};             // rotational inertia, kg m²
};

// A link of the tree, parents before children (link 0 is the root).
struct TreeLink {
  std::string name;
  int parent{-1};  // parent link, -1 for the root
  int joint{-1};   // the movable joint from the parent, -1 for a fixed joint or the root
  Eigen::Isometry3d X_WL{Eigen::Isometry3d::Identity()};  // at the initial joint positions
  std::optional<LinkInertial> inertial;                   // none: massless link
};

struct RigidBody {
  int principal_link{-1};  // its first link, whose axes are the body's
  int parent_body{-1};     // -1 for the root group
  double mass{0.0};
  Eigen::Vector3d com_P{Eigen::Vector3d::Zero()};      // centre of mass, principal link frame
  Eigen::Matrix3d inertia_P{Eigen::Matrix3d::Zero()};  // about the com, principal link axes
};

struct LinkGroups {
  std::vector<int> link_body;     // body of each link
  std::vector<RigidBody> bodies;  // body 0: the root group (welded to the world, no mass)
};

// Groups links into bodies. Mass properties stay zero (MergeInertias).
LinkGroups GroupLinks(const std::vector<TreeLink>& links);

// Sets each body's (except the root group's) mass, com and inertia from its links' inertials.
// A body lighter than \p min_body_mass_kg gets that mass as a small sphere at its com; a
// near-singular inertia is raised to 1e-4 of its largest principal moment. Repairs and
// unphysical link inertias are reported in \p warnings.
void MergeInertias(const std::vector<TreeLink>& links, double min_body_mass_kg, LinkGroups& groups,
                   std::vector<std::string>& warnings);

// A body of a subtree whose mass its parent carries (CarrySubtree).
struct CarriedBody {
  int body{-1};
  int parent_body{-1};  // the body that carries it
  double mass{0.0};
  Eigen::Vector3d com_ref_P{Eigen::Vector3d::Zero()};  // its com, parent's principal link frame
};

// Adds the mass properties of the subtree of bodies below and including \p subtree_root to its
// parent body, rigidly at the initial pose (the subtree's bodies keep their own). \return the
// bodies carried, in body order
std::vector<CarriedBody> CarrySubtree(const std::vector<TreeLink>& links, int subtree_root,
                                      LinkGroups& groups);

// Each link's frame in its body's frame (body frame: principal link axes at the com; the root
// group's frame is its principal link's).
std::vector<Eigen::Isometry3d> LinkFramesInBodies(const std::vector<TreeLink>& links,
                                                  const LinkGroups& groups);

}  // namespace rwbc::plant_sim::detail
