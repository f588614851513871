// The backend-independent parts of the Plant interface.
#include "rwbc/plant_sim/plant.hpp"

#include <algorithm>

namespace rwbc::plant_sim {

std::optional<int> Plant::FindJoint(std::string_view name) const {
  const std::vector<std::string>& names = joint_names();
  for (std::size_t j = 0; j < names.size(); ++j) {
    if (names[j] == name) return static_cast<int>(j);
  }
  return std::nullopt;
}

std::vector<Obstacle> ObjectsInRange(const std::vector<WorldObject>& objects,
                                     const Eigen::Vector3d& origin_W, double range_m) {
  std::vector<Obstacle> out;
  for (const WorldObject& o : objects) {
    double bound = 0.0;
    switch (o.shape) {
      case ShapeKind::kBox:
        bound = 0.5 * o.box_size_m.norm();
        break;
      case ShapeKind::kSphere:
        bound = o.radius_m;
        break;
      case ShapeKind::kCapsule:
        bound = o.radius_m + 0.5 * o.length_m;
        break;
    }
    const double distance = std::max(0.0, (o.X_WO.translation() - origin_W).norm() - bound);
    if (distance <= range_m) out.push_back({o, distance});
  }
  return out;
}

}  // namespace rwbc::plant_sim
