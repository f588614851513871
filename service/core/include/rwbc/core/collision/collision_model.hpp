#pragma once
/// \file
/// The self-collision model: sphere-swept convex hulls attached to model frames (control law §5).

#include <Eigen/Core>
#include <string>
#include <utility>
#include <vector>

#include "rwbc/core/model/model.hpp"

namespace rwbc::core {

/// A sphere-swept convex hull: the convex hull of `points_F` (frame coordinates) grown by `radius`.
struct CollisionHull {
  /// Kinds of convex core.
  enum class Shape {
    kPoint,    ///< one point: a sphere
    kSegment,  ///< two points: a capsule
    kConvex,   ///< the convex hull of one or more points
  };

  std::string name;  ///< unique hull name
  std::string link;  ///< URDF link (model frame) the hull is attached to
  int frame{-1};     ///< index of `link` in Model::frames(); set by ValidateCollisionModel
  Shape shape{Shape::kConvex};
  std::vector<Eigen::Vector3d> points_F;  ///< core points in the frame's coordinates, m
  double radius{0.0};                     ///< sphere radius swept over the core, m (>= 0)
};

/// All hulls of a robot and which hull pairs are never checked.
struct CollisionModel {
  std::vector<CollisionHull> hulls;
  /// Excluded hull index pairs (any order; duplicates allowed).
  std::vector<std::pair<int, int>> excluded;
  double activation_distance{0.15};  ///< d0 of the repulsive potential, m
  /// Hulls repelled from external obstacles (§6): always these (the base) ...
  std::vector<std::string> obstacle_base_hulls;
  /// ... and these (the arms) while obstacles.arms > 0.5 ...
  std::vector<std::string> obstacle_arm_hulls;
  /// ... and these (the torso) while obstacles.torso > 0.5.
  std::vector<std::string> obstacle_torso_hulls;

  /// True if the pair (a, b) (either order) is excluded, or a == b.
  [[nodiscard]] bool IsExcluded(int a, int b) const;
  /// Every pair (a, b) with a < b that is not excluded, in lexicographic order.
  /// \return a new vector; call once at configure time, not per cycle.
  [[nodiscard]] std::vector<std::pair<int, int>> CandidatePairs() const;
};

/// Checks a collision model against a robot model and completes it: resolves each hull's link to
/// a frame index (`frame`), checks shapes (point: 1 point, segment: 2 distinct points, convex: >= 1
/// point; all finite), radii (finite, >= 0), unique hull names, excluded indices and the
/// activation distance (finite, > 0), and adds an exclusion for every pair of hulls on the same
/// rigid body (their distance cannot change). Throws std::invalid_argument naming the hull and the
/// problem.
void ValidateCollisionModel(const Model& model, CollisionModel& collision);

}  // namespace rwbc::core
