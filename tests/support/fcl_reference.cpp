// FCL 0.7 reference distances, avoiding its traps: distance_tolerance set explicitly
// (at its default 1e-6 convex GJK distances were seen to overestimate by centimetres, the
// unsafe direction), GST_LIBCCD (never GST_INDEP: it overestimates, and with signed distance
// it aborts on an assert), DistanceResult cleared before every query.
#include "fcl_reference.hpp"

#include <fcl/geometry/shape/capsule.h>
#include <fcl/geometry/shape/convex.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/distance.h>
#include <fcl/narrowphase/distance_request.h>
#include <fcl/narrowphase/distance_result.h>

#include <Eigen/Geometry>
#include <memory>
#include <vector>

namespace rwbc_test {

using rwbc::core::HullSet;
using rwbc::core::PlacedHull;

namespace {

struct FclGeometry {
  std::shared_ptr<fcl::CollisionGeometryd> shape;
  Eigen::Isometry3d X_FG{Eigen::Isometry3d::Identity()};  ///< geometry in the hull's frame
  double subtract{0.0};  ///< radius FCL's shape does not include (convex cores)
};

// Faces of the convex hull of a small point set by brute force over all triples: a triangle is
// a face if every point lies on its inner side. Coplanar sets get both orientations; overlapping
// triangles of a planar face are kept (FCL's support function only reads the vertices).
std::vector<int> HullFaces(const std::vector<Eigen::Vector3d>& p, int& num_faces) {
  std::vector<int> faces;
  num_faces = 0;
  const int n = static_cast<int>(p.size());
  double scale = 0.0;
  for (const auto& x : p) scale = std::max(scale, x.norm());
  const double eps = 1e-9 * std::max(1.0, scale * scale);
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      for (int k = j + 1; k < n; ++k) {
        const Eigen::Vector3d normal = (p[j] - p[i]).cross(p[k] - p[i]);
        if (normal.norm() <= eps) continue;
        bool all_below = true;
        bool all_above = true;
        for (int m = 0; m < n; ++m) {
          const double s = normal.dot(p[m] - p[i]);
          all_below = all_below && s <= eps;
          all_above = all_above && s >= -eps;
        }
        if (all_below) faces.insert(faces.end(), {3, i, j, k}), ++num_faces;
        if (all_above) faces.insert(faces.end(), {3, i, k, j}), ++num_faces;
      }
    }
  }
  return faces;
}

FclGeometry MakeGeometry(const std::vector<Eigen::Vector3d>& points, double radius) {
  FclGeometry g;
  if (points.size() == 1) {
    g.shape = std::make_shared<fcl::Sphered>(radius);
    g.X_FG.translation() = points[0];
  } else if (points.size() == 2) {
    const Eigen::Vector3d axis = points[1] - points[0];
    g.shape = std::make_shared<fcl::Capsuled>(radius, axis.norm());
    g.X_FG.translation() = 0.5 * (points[0] + points[1]);
    g.X_FG.linear() =
        Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), axis).toRotationMatrix();
  } else {
    auto vertices = std::make_shared<std::vector<Eigen::Vector3d>>(points);
    int num_faces = 0;
    auto faces = std::make_shared<std::vector<int>>(HullFaces(points, num_faces));
    g.shape = std::make_shared<fcl::Convexd>(vertices, num_faces, faces);
    g.subtract = radius;
  }
  return g;
}

double Query(const FclGeometry& a, const Eigen::Isometry3d& X_WA, const FclGeometry& b,
             const Eigen::Isometry3d& X_WB, double tolerance) {
  fcl::DistanceRequestd request;
  request.enable_nearest_points = false;
  request.enable_signed_distance = false;
  request.distance_tolerance = tolerance;
  request.gjk_solver_type = fcl::GST_LIBCCD;
  fcl::DistanceResultd result;
  result.clear();
  const fcl::Transform3d T_a(X_WA * a.X_FG);
  const fcl::Transform3d T_b(X_WB * b.X_FG);
  fcl::distance(a.shape.get(), T_a, b.shape.get(), T_b, request, result);
  return result.min_distance - a.subtract - b.subtract;
}

}  // namespace

struct FclDistanceReference::Impl {
  std::vector<FclGeometry> geometry;
  double tolerance{1e-9};
};

FclDistanceReference::FclDistanceReference(const HullSet& hulls, double tolerance)
    : impl_(std::make_unique<Impl>()) {
  impl_->tolerance = tolerance;
  for (int i = 0; i < hulls.size(); ++i) {
    const PlacedHull& h = hulls.hull(i);
    std::vector<Eigen::Vector3d> points(hulls.points_F(i), hulls.points_F(i) + h.count);
    impl_->geometry.push_back(MakeGeometry(points, h.radius));
  }
}

FclDistanceReference::~FclDistanceReference() = default;
FclDistanceReference::FclDistanceReference(FclDistanceReference&&) noexcept = default;
FclDistanceReference& FclDistanceReference::operator=(FclDistanceReference&&) noexcept = default;

double FclDistanceReference::Distance(const HullSet& hulls, int i, int j) const {
  return Query(impl_->geometry[static_cast<std::size_t>(i)], hulls.pose(i),
               impl_->geometry[static_cast<std::size_t>(j)], hulls.pose(j), impl_->tolerance);
}

double FclDistanceReference::Distance(const std::vector<Eigen::Vector3d>& a, double r_a,
                                      const std::vector<Eigen::Vector3d>& b, double r_b,
                                      double tolerance) {
  const FclGeometry ga = MakeGeometry(a, r_a);
  const FclGeometry gb = MakeGeometry(b, r_b);
  return Query(ga, Eigen::Isometry3d::Identity(), gb, Eigen::Isometry3d::Identity(), tolerance);
}

}  // namespace rwbc_test
