#pragma once
/// \file
/// FCL 0.7 as the reference for rwbc's hull distances (tests and the collision benchmark only;
/// the production library does not link FCL).

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "rwbc/core/collision/collision.hpp"

namespace rwbc_test {

using rwbc::core::HullSet;

/// Reference distances by FCL 0.7 (GJK of libccd, distance_tolerance settable, GST_LIBCCD):
/// spheres and capsules as fcl::Sphere / fcl::Capsule with their radius, convex cores as
/// fcl::Convex (faces from a brute-force hull) with the radius subtracted afterwards. Not for the
/// cyclic path: FCL allocates in every distance call.
class FclDistanceReference {
 public:
  /// \param tolerance FCL's DistanceRequest::distance_tolerance
  explicit FclDistanceReference(const HullSet& hulls, double tolerance = 1e-9);
  ~FclDistanceReference();
  FclDistanceReference(const FclDistanceReference&) = delete;
  FclDistanceReference& operator=(const FclDistanceReference&) = delete;
  FclDistanceReference(FclDistanceReference&&) noexcept;
  FclDistanceReference& operator=(FclDistanceReference&&) noexcept;

  /// Distance d of hulls i and j as placed in `hulls` (the HullSet given at construction or one
  /// built from the same model). Negative values are not signed distances: FCL reports −1 or 0
  /// on contact.
  [[nodiscard]] double Distance(const HullSet& hulls, int i, int j) const;

  /// Distance of two free convex point sets grown by radii (each set: 1 point → sphere, 2 →
  /// capsule, more → convex), world coordinates. For property tests.
  [[nodiscard]] static double Distance(const std::vector<Eigen::Vector3d>& a, double r_a,
                                       const std::vector<Eigen::Vector3d>& b, double r_b,
                                       double tolerance);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace rwbc_test
