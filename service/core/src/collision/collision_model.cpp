#include "rwbc/core/collision/collision_model.hpp"

#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>
#include <stdexcept>

namespace rwbc::core {
namespace {

std::string HullLabel(const CollisionHull& hull, std::size_t index) {
  std::ostringstream out;
  out << "collision hull " << index << " \"" << hull.name << "\"";
  return out.str();
}

[[noreturn]] void Fail(const CollisionHull& hull, std::size_t index, const std::string& problem) {
  throw std::invalid_argument(HullLabel(hull, index) + ": " + problem);
}

std::size_t ExpectedPoints(CollisionHull::Shape shape) {
  switch (shape) {
    case CollisionHull::Shape::kPoint:
      return 1;
    case CollisionHull::Shape::kSegment:
      return 2;
    case CollisionHull::Shape::kConvex:
      return 0;  // any number >= 1
  }
  return 0;
}

}  // namespace

bool CollisionModel::IsExcluded(int a, int b) const {
  if (a == b) {
    return true;
  }
  return std::any_of(excluded.begin(), excluded.end(), [a, b](const std::pair<int, int>& p) {
    return (p.first == a && p.second == b) || (p.first == b && p.second == a);
  });
}

std::vector<std::pair<int, int>> CollisionModel::CandidatePairs() const {
  std::set<std::pair<int, int>> skip;
  for (const auto& [a, b] : excluded) {
    skip.emplace(std::min(a, b), std::max(a, b));
  }
  std::vector<std::pair<int, int>> pairs;
  const int n = static_cast<int>(hulls.size());
  for (int a = 0; a < n; ++a) {
    for (int b = a + 1; b < n; ++b) {
      if (skip.count({a, b}) == 0) {
        pairs.emplace_back(a, b);
      }
    }
  }
  return pairs;
}

void ValidateCollisionModel(const Model& model, CollisionModel& collision) {
  if (!std::isfinite(collision.activation_distance) || collision.activation_distance <= 0.0) {
    std::ostringstream out;
    out << "collision model: activation_distance = " << collision.activation_distance
        << ": expected a finite number > 0";
    throw std::invalid_argument(out.str());
  }
  std::set<std::string> names;
  for (std::size_t i = 0; i < collision.hulls.size(); ++i) {
    CollisionHull& hull = collision.hulls[i];
    if (hull.name.empty()) {
      Fail(hull, i, "empty name");
    }
    if (!names.insert(hull.name).second) {
      Fail(hull, i, "duplicate hull name");
    }
    const auto frame = model.FindFrame(hull.link);
    if (!frame) {
      Fail(hull, i,
           "link \"" + hull.link + "\" is not a link of robot \"" + model.robot_name() + "\"");
    }
    hull.frame = *frame;
    if (!std::isfinite(hull.radius) || hull.radius < 0.0) {
      std::ostringstream out;
      out << "radius = " << hull.radius << ": expected a finite number >= 0";
      Fail(hull, i, out.str());
    }
    if (hull.points_F.empty()) {
      Fail(hull, i, "no points: a hull needs at least one core point");
    }
    const std::size_t expected = ExpectedPoints(hull.shape);
    if (expected != 0 && hull.points_F.size() != expected) {
      std::ostringstream out;
      out << "has " << hull.points_F.size() << " points: a "
          << (hull.shape == CollisionHull::Shape::kPoint ? "point" : "segment") << " needs "
          << expected;
      Fail(hull, i, out.str());
    }
    for (std::size_t k = 0; k < hull.points_F.size(); ++k) {
      if (!hull.points_F[k].allFinite()) {
        Fail(hull, i, "point " + std::to_string(k) + " is not finite");
      }
    }
    if (hull.shape == CollisionHull::Shape::kSegment &&
        (hull.points_F[0] - hull.points_F[1]).norm() < 1e-9) {
      Fail(hull, i, "segment of zero length: use shape point");
    }
  }
  const int n = static_cast<int>(collision.hulls.size());
  for (const auto& [a, b] : collision.excluded) {
    if (a < 0 || a >= n || b < 0 || b >= n) {
      std::ostringstream out;
      out << "collision model: excluded pair (" << a << ", " << b << ") out of range [0, " << n
          << ")";
      throw std::invalid_argument(out.str());
    }
  }
  for (int a = 0; a < n; ++a) {
    for (int b = a + 1; b < n; ++b) {
      const int body_a = model.frame(collision.hulls[a].frame).body;
      const int body_b = model.frame(collision.hulls[b].frame).body;
      if (body_a == body_b && !collision.IsExcluded(a, b)) {
        collision.excluded.emplace_back(a, b);
      }
    }
  }
}

}  // namespace rwbc::core
