#pragma once
// Helpers shared by the core tests: seeded random states and model paths.

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "rwbc/core/model/model.hpp"
#include "shared_models.hpp"

namespace rwbc::test {

inline std::string JustinUrdf() {
  return std::string(RWBC_CONFIG_DIR) + "/robots/justin/justin.urdf";
}
inline std::vector<std::string> SharedModelFiles() {
  return {"drake_iiwa14_spheres_collision.urdf", "erd_panda_collision.urdf", "erd_baxter.urdf",
          "pr2_common_pr2.urdf"};
}

/// Justin's controller options: the torso coupling q4 = −q2 − q3 and the wheel modules locked.
inline core::ModelOptions JustinControllerOptions() {
  core::ModelOptions o;
  o.couplings.push_back(core::JointCoupling{
      "torso_joint_4", {{"torso_joint_2", -1.0}, {"torso_joint_3", -1.0}}, 0.0});
  for (const char* s : {"fl", "fr", "rl", "rr"}) {
    for (const char* j : {"leg", "steer", "wheel"}) {
      o.locked_joints.push_back(core::LockedJoint{std::string(j) + "_" + s + "_joint", 0.0});
    }
  }
  return o;
}

/// A seeded random configuration within the limits (±π for unbounded joints).
inline Eigen::VectorXd RandomConfiguration(const core::Model& model, std::mt19937& rng) {
  Eigen::VectorXd q(model.nv());
  for (int k = 0; k < model.nv(); ++k) {
    double lo = model.lower_limits()(k);
    double hi = model.upper_limits()(k);
    if (!std::isfinite(lo) || !std::isfinite(hi)) {
      lo = -M_PI;
      hi = M_PI;
    }
    // Prismatic virtual base joints of ±100 m: stay near the origin.
    lo = std::max(lo, -3.0);
    hi = std::min(hi, 3.0);
    q(k) = std::uniform_real_distribution<double>(lo, hi)(rng);
  }
  return q;
}

inline Eigen::VectorXd RandomVector(int n, double scale, std::mt19937& rng) {
  Eigen::VectorXd v(n);
  std::uniform_real_distribution<double> u(-scale, scale);
  for (int k = 0; k < n; ++k) v(k) = u(rng);
  return v;
}

}  // namespace rwbc::test
