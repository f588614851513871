#pragma once
/// \file
/// The steps of DeriveStarterPackage, shared by its source files (not an interface).

#include <random>
#include <string>
#include <vector>

#include "model_init.hpp"
#include "model_init_urdf.hpp"
#include "rwbc/core/model/algorithms.hpp"
#include "rwbc/core/model/model.hpp"

namespace rwbc::tools::detail {

/// The controller's model (wheel module joints locked) and what the steps share.
struct DeriveContext {
  const InitOptions& options;
  const UrdfGeometry& urdf;
  const core::Model& model;
  std::vector<int> children;     ///< per body: number of child bodies
  std::vector<bool> base_body;   ///< per body: root or moved by the planar base chain
  Eigen::VectorXd q0;            ///< q = 0 clamped into the limits
  std::vector<int> base_coords;  ///< coordinates of the planar base (not sampled)
  int platform{0};               ///< the body of the base's θ joint (0: a fixed base)
};

/// Bodies of `model` that carry each hull (frame's body).
int HullBody(const core::Model& model, const core::CollisionHull& hull);

/// A random configuration: every coordinate except the base's uniform within its limits
/// ([-π, π] for a joint without limits; an unlimited prismatic joint stays at q0).
Eigen::VectorXd SampleConfiguration(const DeriveContext& c, std::mt19937& rng);

/// The hulls from the URDF's collision geometry (and the fallback capsules).
std::vector<DerivedHull> MakeHulls(const DeriveContext& c);

/// Adjacent, contact-at-q0, always-in-contact and never-within-d0 pairs.
std::vector<ExcludedPair> ExcludePairs(const DeriveContext& c,
                                       const std::vector<DerivedHull>& hulls);

/// The manipulability statistics of each arm, m0, and the start pose; then the gains.
void DeriveArmsAndStart(const DeriveContext& c, StarterPackage& p);

/// A number as the YAML files write it.
std::string Num(double v);

}  // namespace rwbc::tools::detail
