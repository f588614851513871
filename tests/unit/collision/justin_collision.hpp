#pragma once
// Justin's controller model and collision model for the collision tests and the benchmark.
#include <algorithm>
#include <cmath>
#include <random>
#include <string>

#include "rwbc/config/robot_config.hpp"
#include "rwbc/core/collision/collision.hpp"
#include "rwbc/core/collision/collision_model.hpp"
#include "rwbc/core/model/model.hpp"

namespace rwbc::test {

struct JustinCollision {
  JustinCollision()
      : model(core::Model::FromUrdfFile(
            std::string(RWBC_CONFIG_DIR) + "/robots/justin/justin.urdf",
            config::LoadModelOptions(std::string(RWBC_CONFIG_DIR) + "/robots/justin/model.yaml",
                                     true))),
        collision(config::LoadCollisionModel(
            std::string(RWBC_CONFIG_DIR) + "/robots/justin/collision.yaml", model)),
        hulls(model, collision) {}

  /// A random configuration inside the joint limits (base within ±1 m, any heading).
  Eigen::VectorXd RandomConfiguration(std::mt19937_64& rng) const {
    Eigen::VectorXd q(model.nv());
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    for (int k = 0; k < model.nv(); ++k) {
      double lo = model.lower_limits()(k);
      double hi = model.upper_limits()(k);
      if (!std::isfinite(lo) || !std::isfinite(hi)) {
        lo = -M_PI;
        hi = M_PI;
      }
      if (model.coordinate_type(k) == core::JointType::kPrismatic) {
        lo = std::max(lo, -1.0);
        hi = std::min(hi, 1.0);
      }
      q(k) = lo + (hi - lo) * unit(rng);
    }
    return q;
  }

  core::Model model;
  core::CollisionModel collision;
  core::HullSet hulls;
};

}  // namespace rwbc::test
