#pragma once
/// \file
/// What `rwbc-model init` reads from a URDF beyond rwbc's model: each link's collision elements and
/// inertial, and each joint's parent, child, origin and mimic source (rwbc::core::Model keeps
/// neither the geometry nor the fixed joints).

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <map>
#include <string>
#include <vector>

namespace rwbc::tools {

/// A URDF <collision> element.
struct UrdfCollision {
  enum class Kind { kSphere, kCylinder, kCapsule, kBox, kMesh, kOther };
  Kind kind{Kind::kOther};
  Eigen::Isometry3d X_LC{Eigen::Isometry3d::Identity()};  ///< in the link frame
  double radius{0.0};                                     ///< sphere, cylinder, capsule; m
  double length{0.0};                                     ///< cylinder, capsule; m
  Eigen::Vector3d size{Eigen::Vector3d::Zero()};          ///< box edge lengths, m
};

/// A URDF <link>.
struct UrdfLink {
  std::string name;
  std::vector<UrdfCollision> collisions;
  double mass{0.0};                                    ///< kg
  Eigen::Vector3d com_L{Eigen::Vector3d::Zero()};      ///< m
  Eigen::Matrix3d inertia_L{Eigen::Matrix3d::Zero()};  ///< about the com, link axes
};

/// A URDF <joint>.
struct UrdfJoint {
  std::string name;
  std::string type;
  std::string parent;
  std::string child;
  Eigen::Isometry3d X_PJ{Eigen::Isometry3d::Identity()};  ///< in the parent link frame
  std::string mimic_source;                               ///< "" if not a mimic joint
};

/// The parts of a URDF init reads.
struct UrdfGeometry {
  std::string robot_name;
  std::map<std::string, UrdfLink> links;
  std::vector<UrdfJoint> joints;  ///< in file order
};

/// Reads \p path. \throws std::runtime_error naming the file.
UrdfGeometry ReadUrdfGeometry(const std::string& path);

}  // namespace rwbc::tools
