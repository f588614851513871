// rwbc-model init: sphere-swept hulls from the URDF's collision geometry and the excluded pairs
// found by sampling (as MoveIt's setup assistant finds its disabled collision pairs).
#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <set>
#include <sstream>

#include "model_init_internal.hpp"
#include "rwbc/core/collision/collision.hpp"

namespace rwbc::tools::detail {
namespace {

using core::CollisionHull;
using Shape = core::CollisionHull::Shape;

constexpr double kBoxRadius = 0.005;       // m, sweep of a box's corner hull
constexpr double kNoMassRadius = 0.04;     // m, the plant's fallback_capsule_radius_m default
constexpr double kMinRadius = 0.01;        // m
constexpr double kMaxRadius = 0.2;         // m
constexpr double kAlwaysInContact = 0.95;  // share of the samples

double Clamp(double r) { return std::clamp(r, kMinRadius, kMaxRadius); }

DerivedHull FromPrimitive(const UrdfCollision& c) {
  DerivedHull h;
  const Eigen::Vector3d o = c.X_LC.translation();
  const Eigen::Vector3d z = c.X_LC.linear().col(2);
  switch (c.kind) {
    case UrdfCollision::Kind::kSphere:
      h.hull.shape = Shape::kPoint;
      h.hull.points_F = {o};
      h.hull.radius = c.radius;
      h.how = "the URDF's collision sphere";
      break;
    case UrdfCollision::Kind::kCylinder:
    case UrdfCollision::Kind::kCapsule:
      h.hull.shape = Shape::kSegment;
      h.hull.points_F = {o - 0.5 * c.length * z, o + 0.5 * c.length * z};
      h.hull.radius = c.radius;
      h.how = c.kind == UrdfCollision::Kind::kCapsule
                  ? "the URDF's collision capsule"
                  : "the URDF's collision cylinder (a capsule: its ends grow by the radius)";
      break;
    default:
      h.hull.shape = Shape::kConvex;
      for (int k = 0; k < 8; ++k) {
        const Eigen::Vector3d s((k & 1) ? 0.5 : -0.5, (k & 2) ? 0.5 : -0.5, (k & 4) ? 0.5 : -0.5);
        h.hull.points_F.push_back(c.X_LC * s.cwiseProduct(c.size).eval());
      }
      h.hull.radius = kBoxRadius;
      h.how = "the URDF's collision box: its 8 corners, radius " + Num(kBoxRadius) + " m";
  }
  return h;
}

/// A capsule (or hull) from the link's joint origin to its children's joint origins, radius from
/// the link's mass and inertia.
DerivedHull Fallback(const UrdfGeometry& urdf, const UrdfLink& link, const std::string& why) {
  DerivedHull h;
  std::vector<Eigen::Vector3d> pts{Eigen::Vector3d::Zero()};
  for (const UrdfJoint& j : urdf.joints) {
    if (j.parent != link.name) continue;
    const auto child = urdf.links.find(j.child);
    if (child == urdf.links.end() || (child->second.mass <= 0 && child->second.collisions.empty()))
      continue;
    const Eigen::Vector3d p = j.X_PJ.translation();
    const bool near = std::any_of(pts.begin(), pts.end(),
                                  [&](const Eigen::Vector3d& o) { return (o - p).norm() < 1e-3; });
    if (!near) pts.push_back(p);
  }
  if (pts.size() == 1 && link.com_L.norm() > 1e-3) pts = {link.com_L};
  h.hull.points_F = pts;
  h.hull.shape = pts.size() == 1   ? Shape::kPoint
                 : pts.size() == 2 ? Shape::kSegment
                                   : Shape::kConvex;
  const double m = link.mass;
  const Eigen::Matrix3d& I = link.inertia_L;
  if (m <= 1e-6 || I.trace() <= 0) {
    h.hull.radius = kNoMassRadius;
    h.how = why + ": no mass, radius " + Num(kNoMassRadius) + " m (the plant's fallback)";
  } else if (h.hull.shape == Shape::kSegment) {
    const Eigen::Vector3d u = (pts[1] - pts[0]).normalized();
    h.hull.radius = Clamp(std::sqrt(2.0 * u.dot(I * u) / m));
    h.how = why + ": a capsule from the link's joint to its child's; radius sqrt(2 I_axis / m) " +
            "of a solid cylinder with the link's mass and inertia about the capsule's axis";
  } else {
    h.hull.radius = Clamp(std::sqrt(5.0 * I.trace() / (6.0 * m)));
    h.how = why +
            (pts.size() == 1 ? ": a sphere at the link's centre of mass"
                             : ": the hull of the link's and its children's joint origins") +
            "; radius sqrt(5 tr(I) / 6m) of a solid sphere with the link's mass and inertia";
  }
  h.how += ", clamped to [" + Num(kMinRadius) + ", " + Num(kMaxRadius) + "] m";
  return h;
}

void NameHulls(const UrdfGeometry& urdf, std::vector<DerivedHull>& hulls) {
  std::map<std::string, int> per_link;
  for (const DerivedHull& h : hulls) ++per_link[h.hull.link];
  std::map<std::string, int> next;
  std::set<std::string> used;
  for (DerivedHull& h : hulls) {
    std::string name = h.hull.link;
    if (per_link[h.hull.link] > 1) {
      name += '_';
      name += std::to_string(next[h.hull.link]++);
    }
    while ((name != h.hull.link && urdf.links.count(name) > 0) || used.count(name) > 0) {
      name += "_hull";
    }
    used.insert(name);
    h.hull.name = name;
  }
}

}  // namespace

int HullBody(const core::Model& model, const core::CollisionHull& hull) {
  return model.frame(model.FrameIndex(hull.link)).body;
}

std::vector<DerivedHull> MakeHulls(const DeriveContext& c) {
  std::vector<DerivedHull> out;
  for (const core::Model::Frame& f : c.model.frames()) {
    const auto it = c.urdf.links.find(f.name);
    // The links between the root and the platform are the planar base's virtual links.
    if (it == c.urdf.links.end() ||
        (f.body > 0 && f.body != c.platform && c.base_body[static_cast<std::size_t>(f.body)])) {
      continue;
    }
    const UrdfLink& link = it->second;
    std::vector<DerivedHull> mine;
    for (const UrdfCollision& col : link.collisions) {
      if (col.kind == UrdfCollision::Kind::kMesh || col.kind == UrdfCollision::Kind::kOther) {
        mine.push_back(Fallback(c.urdf, link, "a collision mesh"));
      } else {
        mine.push_back(FromPrimitive(col));
      }
    }
    if (link.collisions.empty() && link.mass > 1e-6) {
      mine.push_back(Fallback(c.urdf, link, "no collision geometry but a mass"));
    }
    for (DerivedHull& h : mine) {
      h.hull.link = f.name;
      out.push_back(h);
    }
  }
  NameHulls(c.urdf, out);
  return out;
}

Eigen::VectorXd SampleConfiguration(const DeriveContext& c, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Eigen::VectorXd q = c.q0;
  for (int k = 0; k < c.model.nv(); ++k) {
    double lo = c.model.lower_limits()(k);
    double hi = c.model.upper_limits()(k);
    if (!std::isfinite(lo) || !std::isfinite(hi)) {
      if (c.model.coordinate_type(k) == core::JointType::kPrismatic) continue;
      lo = -std::numbers::pi;
      hi = std::numbers::pi;
    }
    const double r = u(rng);
    if (std::find(c.base_coords.begin(), c.base_coords.end(), k) == c.base_coords.end()) {
      q(k) = lo + (hi - lo) * r;
    }
  }
  return q;
}

namespace {

/// Per hull, the nearest body strictly above it that carries hulls (-1: none).
std::vector<int> HullParents(const core::Model& model, const std::vector<int>& body) {
  std::set<int> with(body.begin(), body.end());
  std::vector<int> out;
  for (const int b : body) {
    int p = b > 0 ? model.parent(b) : -1;
    while (p > 0 && with.count(p) == 0) p = model.parent(p);
    out.push_back(p >= 0 && with.count(p) > 0 ? p : -1);
  }
  return out;
}

struct PairStats {
  int i{0};
  int j{0};
  double closest{1e9};
  int contacts{0};
};

}  // namespace

std::vector<ExcludedPair> ExcludePairs(const DeriveContext& c,
                                       const std::vector<DerivedHull>& hulls) {
  core::CollisionModel cm;
  for (const DerivedHull& h : hulls) cm.hulls.push_back(h.hull);
  core::ValidateCollisionModel(c.model, cm);
  const core::HullSet set(c.model, cm);
  std::vector<int> body;
  for (const auto& h : cm.hulls) body.push_back(c.model.frame(h.frame).body);
  const std::vector<int> hull_parent = HullParents(c.model, body);
  core::Workspace ws(c.model);
  core::ForwardKinematics(c.model, ws, c.q0);
  core::HullSet placed = set;
  placed.Update(ws);
  std::vector<ExcludedPair> out;
  std::vector<PairStats> open;
  const int n = static_cast<int>(hulls.size());
  auto name = [&](int i) { return cm.hulls[static_cast<std::size_t>(i)].name; };
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      const int bi = body[static_cast<std::size_t>(i)];
      const int bj = body[static_cast<std::size_t>(j)];
      if (bi == bj) continue;  // the same rigid body: excluded by the loader itself
      if (hull_parent[static_cast<std::size_t>(i)] == bj ||
          hull_parent[static_cast<std::size_t>(j)] == bi) {
        out.push_back({name(i), name(j), "adjacent"});
        continue;
      }
      const double d = placed.Distance(i, j).distance;
      if (d <= 0.0) {
        out.push_back({name(i), name(j), "in contact at q = 0 (d = " + Num(d) + " m)"});
        continue;
      }
      open.push_back({i, j, d, 0});
    }
  }
  std::mt19937 rng(c.options.seed);
  const double d0 = c.options.activation_distance;
  for (int s = 0; s < c.options.samples; ++s) {
    core::ForwardKinematics(c.model, ws, SampleConfiguration(c, rng));
    placed.Update(ws);
    for (PairStats& p : open) {
      if (core::Culled(placed.hull(p.i), placed.hull(p.j), d0)) continue;
      const double d = placed.Distance(p.i, p.j).distance;
      p.closest = std::min(p.closest, d);
      if (d <= 0.0) ++p.contacts;
    }
  }
  const std::string tail = " in " + std::to_string(c.options.samples) + " random configurations";
  for (const PairStats& p : open) {
    if (p.contacts >= kAlwaysInContact * c.options.samples) {
      out.push_back({name(p.i), name(p.j), "in contact in " + std::to_string(p.contacts) + tail});
    } else if (p.closest >= d0) {
      out.push_back({name(p.i), name(p.j), "never within " + Num(d0) + " m" + tail});
    }
  }
  return out;
}

}  // namespace rwbc::tools::detail
