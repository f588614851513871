#include "rwbc/core/collision/collision.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace rwbc::core {

using Eigen::Vector3d;

namespace {

// Convergence of GJK: stop when the upper bound ‖v‖ and the lower bound v·w/‖v‖ differ by less
// than this (m).
constexpr double kGjkGap = 1e-10;
constexpr int kGjkMaxIterations = 64;
// Below this core distance (m) the cores count as touching: the normal is taken from the
// bounding-sphere centres instead of the witness points.
constexpr double kTouching = 1e-12;

int Support(const Vector3d* p, int n, const Vector3d& dir) noexcept {
  int best = 0;
  double best_value = dir.dot(p[0]);
  for (int i = 1; i < n; ++i) {
    const double value = dir.dot(p[i]);
    if (value > best_value) {
      best_value = value;
      best = i;
    }
  }
  return best;
}

// A GJK simplex vertex: w = a − b with the support points it came from.
struct Vertex {
  Vector3d w{Vector3d::Zero()};
  Vector3d a{Vector3d::Zero()};
  Vector3d b{Vector3d::Zero()};
};

struct Simplex {
  std::array<Vertex, 4> v{};
  std::array<double, 4> lambda{};
  int n{0};
};

// Closest point of the segment (v0, v1) to the origin; reduces s to the supporting vertices.
void ClosestOnSegment(Simplex& s, int i0, int i1) noexcept {
  const Vertex v0 = s.v[i0];
  const Vertex v1 = s.v[i1];
  const Vector3d ab = v1.w - v0.w;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0.0 ? -v0.w.dot(ab) / len2 : 0.0;
  if (t <= 0.0) {
    s.v[0] = v0;
    s.lambda[0] = 1.0;
    s.n = 1;
  } else if (t >= 1.0) {
    s.v[0] = v1;
    s.lambda[0] = 1.0;
    s.n = 1;
  } else {
    s.v[0] = v0;
    s.v[1] = v1;
    s.lambda[0] = 1.0 - t;
    s.lambda[1] = t;
    s.n = 2;
  }
}

// Closest point of triangle (i0, i1, i2) to the origin by Voronoi regions (Ericson, Real-Time
// Collision Detection, 5.1.5); writes the reduced simplex into out.
void ClosestOnTriangle(const Simplex& s, int i0, int i1, int i2, Simplex& out) noexcept {
  const Vector3d& a = s.v[i0].w;
  const Vector3d& b = s.v[i1].w;
  const Vector3d& c = s.v[i2].w;
  const Vector3d ab = b - a;
  const Vector3d ac = c - a;
  const double d1 = -ab.dot(a);
  const double d2 = -ac.dot(a);
  auto one = [&](int i) {
    out.v[0] = s.v[i];
    out.lambda[0] = 1.0;
    out.n = 1;
  };
  auto two = [&](int i, int j, double t) {
    out.v[0] = s.v[i];
    out.v[1] = s.v[j];
    out.lambda[0] = 1.0 - t;
    out.lambda[1] = t;
    out.n = 2;
  };
  if (d1 <= 0.0 && d2 <= 0.0) return one(i0);
  const double d3 = -ab.dot(b);
  const double d4 = -ac.dot(b);
  if (d3 >= 0.0 && d4 <= d3) return one(i1);
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) return two(i0, i1, d1 / (d1 - d3));
  const double d5 = -ab.dot(c);
  const double d6 = -ac.dot(c);
  if (d6 >= 0.0 && d5 <= d6) return one(i2);
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) return two(i0, i2, d2 / (d2 - d6));
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0) {
    return two(i1, i2, (d4 - d3) / ((d4 - d3) + (d5 - d6)));
  }
  const double sum = va + vb + vc;
  if (!(sum > 0.0)) {
    // Degenerate (collinear) triangle: the closest of its edges.
    Simplex e;
    double best = std::numeric_limits<double>::infinity();
    const int idx[3][2] = {{i0, i1}, {i0, i2}, {i1, i2}};
    for (const auto& ij : idx) {
      Simplex t = s;
      ClosestOnSegment(t, ij[0], ij[1]);
      Vector3d p = Vector3d::Zero();
      for (int k = 0; k < t.n; ++k) p += t.lambda[k] * t.v[k].w;
      if (p.squaredNorm() < best) {
        best = p.squaredNorm();
        e = t;
      }
    }
    out = e;
    return;
  }
  const double v = vb / sum;
  const double w = vc / sum;
  out.v[0] = s.v[i0];
  out.v[1] = s.v[i1];
  out.v[2] = s.v[i2];
  out.lambda[0] = 1.0 - v - w;
  out.lambda[1] = v;
  out.lambda[2] = w;
  out.n = 3;
}

Vector3d Point(const Simplex& s) noexcept {
  Vector3d p = Vector3d::Zero();
  for (int k = 0; k < s.n; ++k) p += s.lambda[k] * s.v[k].w;
  return p;
}

// Reduces s to the sub-simplex supporting its closest point to the origin.
// \return false if the origin lies inside the tetrahedron (the sets intersect).
bool Reduce(Simplex& s) noexcept {
  switch (s.n) {
    case 1:
      s.lambda[0] = 1.0;
      return true;
    case 2:
      ClosestOnSegment(s, 0, 1);
      return true;
    case 3: {
      Simplex out;
      ClosestOnTriangle(s, 0, 1, 2, out);
      s = out;
      return true;
    }
    default:
      break;
  }
  // Tetrahedron: test the origin against each face plane (Ericson 5.1.6).
  const int faces[4][4] = {{0, 1, 2, 3}, {0, 2, 3, 1}, {0, 3, 1, 2}, {1, 3, 2, 0}};
  const double scale = std::max({s.v[0].w.squaredNorm(), s.v[1].w.squaredNorm(),
                                 s.v[2].w.squaredNorm(), s.v[3].w.squaredNorm()});
  bool any_outside = false;
  double best = std::numeric_limits<double>::infinity();
  Simplex best_s;
  for (const auto& f : faces) {
    const Vector3d& a = s.v[f[0]].w;
    const Vector3d n = (s.v[f[1]].w - a).cross(s.v[f[2]].w - a);
    const double sign_o = -a.dot(n);
    const double sign_d = (s.v[f[3]].w - a).dot(n);
    // A flat tetrahedron (|sign_d| tiny) cannot contain the origin in its interior: every face
    // is a candidate.
    const bool flat = std::abs(sign_d) <= 1e-14 * scale * std::sqrt(scale);
    if (!flat && sign_o * sign_d >= 0.0) continue;
    any_outside = true;
    Simplex t;
    ClosestOnTriangle(s, f[0], f[1], f[2], t);
    const double d2 = Point(t).squaredNorm();
    if (d2 < best) {
      best = d2;
      best_s = t;
    }
  }
  if (!any_outside) return false;
  s = best_s;
  return true;
}

}  // namespace

double SegmentSegmentDistance(const Vector3d& p0, const Vector3d& p1, const Vector3d& q0,
                              const Vector3d& q1, Vector3d& c_p, Vector3d& c_q) noexcept {
  // Ericson 5.1.9 with the degenerate cases handled; s on P, t on Q.
  const Vector3d d1 = p1 - p0;
  const Vector3d d2 = q1 - q0;
  const Vector3d r = p0 - q0;
  const double a = d1.squaredNorm();
  const double e = d2.squaredNorm();
  const double f = d2.dot(r);
  constexpr double kEps = 1e-24;
  double s = 0.0;
  double t = 0.0;
  if (a <= kEps && e <= kEps) {
    // both points
  } else if (a <= kEps) {
    t = std::clamp(f / e, 0.0, 1.0);
  } else {
    const double c = d1.dot(r);
    if (e <= kEps) {
      s = std::clamp(-c / a, 0.0, 1.0);
    } else {
      const double b = d1.dot(d2);
      const double denom = a * e - b * b;
      s = denom > 1e-14 * a * e ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
      t = (b * s + f) / e;
      if (t < 0.0) {
        t = 0.0;
        s = std::clamp(-c / a, 0.0, 1.0);
      } else if (t > 1.0) {
        t = 1.0;
        s = std::clamp((b - c) / a, 0.0, 1.0);
      }
    }
  }
  c_p = p0 + s * d1;
  c_q = q0 + t * d2;
  return (c_p - c_q).norm();
}

CoreDistanceResult GjkDistance(const Vector3d* a, int na, const Vector3d* b, int nb) noexcept {
  CoreDistanceResult result;
  Simplex s;
  Vector3d v = a[0] - b[0];
  double lower = 0.0;
  double v2 = v.squaredNorm();
  // The best simplex so far (for the witnesses); starts as the single point a[0] − b[0].
  s.v[0] = Vertex{v, a[0], b[0]};
  s.lambda[0] = 1.0;
  s.n = 1;
  int it = 0;
  bool intersecting = v2 <= kTouching * kTouching;
  while (!intersecting && it < kGjkMaxIterations) {
    ++it;
    const int ia = Support(a, na, -v);
    const int ib = Support(b, nb, v);
    const Vector3d w = a[ia] - b[ib];
    const double vnorm = std::sqrt(v2);
    lower = std::max(lower, v.dot(w) / vnorm);
    if (vnorm - lower <= kGjkGap) break;
    bool duplicate = false;
    for (int k = 0; k < s.n; ++k) duplicate = duplicate || (s.v[k].w - w).squaredNorm() == 0.0;
    if (duplicate) break;
    Simplex next = s;
    next.v[next.n] = Vertex{w, a[ia], b[ib]};
    ++next.n;
    if (!Reduce(next)) {
      intersecting = true;
      break;
    }
    const Vector3d v_next = Point(next);
    const double v2_next = v_next.squaredNorm();
    if (v2_next >= v2) break;  // no progress in floating point: keep the previous simplex
    s = next;
    v = v_next;
    v2 = v2_next;
    if (v2 <= kTouching * kTouching) intersecting = true;
  }
  result.iterations = it;
  result.p_A_W.setZero();
  result.p_B_W.setZero();
  for (int k = 0; k < s.n; ++k) {
    result.p_A_W += s.lambda[k] * s.v[k].a;
    result.p_B_W += s.lambda[k] * s.v[k].b;
  }
  result.intersecting = intersecting;
  result.distance = intersecting ? 0.0 : std::max(0.0, lower);
  return result;
}

CoreDistanceResult CoreDistance(const Vector3d* a, int na, const Vector3d* b, int nb) noexcept {
  if (na <= 2 && nb <= 2) {
    CoreDistanceResult r;
    r.distance = SegmentSegmentDistance(a[0], a[na - 1], b[0], b[nb - 1], r.p_A_W, r.p_B_W);
    r.intersecting = r.distance <= kTouching;
    return r;
  }
  return GjkDistance(a, na, b, nb);
}

double CullingLowerBound(const PlacedHull& a, const PlacedHull& b) noexcept {
  const double sphere = (a.centre_W - b.centre_W).norm() - a.bound_radius - b.bound_radius;
  const Vector3d gap =
      (a.aabb_min_W - b.aabb_max_W).cwiseMax(b.aabb_min_W - a.aabb_max_W).cwiseMax(0.0);
  return std::max(sphere, gap.norm());
}

bool Culled(const PlacedHull& a, const PlacedHull& b, double d0) noexcept {
  // Sphere gap ‖c_a − c_b‖ − r_a − r_b ≥ d₀ ⇔ ‖c_a − c_b‖² ≥ (d₀ + r_a + r_b)², both sides ≥ 0.
  if (!(d0 >= 0.0)) return CullingLowerBound(a, b) >= d0;
  const double reach = d0 + a.bound_radius + b.bound_radius;
  if ((a.centre_W - b.centre_W).squaredNorm() >= reach * reach) return true;
  const Vector3d gap =
      (a.aabb_min_W - b.aabb_max_W).cwiseMax(b.aabb_min_W - a.aabb_max_W).cwiseMax(0.0);
  return gap.squaredNorm() >= d0 * d0;
}

HullDistance PlacedHullDistance(const PlacedHull& a, const Vector3d* points_a, const PlacedHull& b,
                                const Vector3d* points_b) noexcept {
  HullDistance d;
  const CoreDistanceResult core = CoreDistance(points_a, a.count, points_b, b.count);
  d.core_distance = core.distance;
  d.distance = core.distance - a.radius - b.radius;
  d.p_A_W = core.p_A_W;
  d.p_B_W = core.p_B_W;
  const Vector3d delta = core.p_A_W - core.p_B_W;
  const double len = delta.norm();
  d.cores_intersect = core.intersecting || len <= kTouching;
  if (!d.cores_intersect) {
    d.normal_W = delta / len;
  } else {
    const Vector3d c = a.centre_W - b.centre_W;
    d.normal_W = c.norm() > kTouching ? Vector3d(c.normalized()) : Vector3d::UnitZ();
  }
  return d;
}

// ---------------------------------------------------------------------------------------------

HullSet::HullSet(const Model& model, const CollisionModel& collision) {
  const int n = static_cast<int>(collision.hulls.size());
  hulls_.resize(static_cast<std::size_t>(n));
  frame_.resize(static_cast<std::size_t>(n));
  X_WF_.assign(static_cast<std::size_t>(n), Eigen::Isometry3d::Identity());
  centre_F_.resize(static_cast<std::size_t>(n));
  names_.resize(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    const CollisionHull& h = collision.hulls[static_cast<std::size_t>(i)];
    if (h.frame < 0 || h.frame >= model.num_frames() || h.points_F.empty()) {
      throw std::invalid_argument("HullSet: hull '" + h.name +
                                  "' has no resolved frame or no points (call "
                                  "ValidateCollisionModel first)");
    }
    PlacedHull& p = hulls_[static_cast<std::size_t>(i)];
    p.body = model.frame(h.frame).body;
    p.first = static_cast<int>(points_F_.size());
    p.count = static_cast<int>(h.points_F.size());
    p.radius = h.radius;
    frame_[static_cast<std::size_t>(i)] = h.frame;
    names_[static_cast<std::size_t>(i)] = h.name;
    Vector3d lo = h.points_F.front();
    Vector3d hi = lo;
    for (const Vector3d& x : h.points_F) {
      points_F_.push_back(x);
      lo = lo.cwiseMin(x);
      hi = hi.cwiseMax(x);
    }
    const Vector3d c = 0.5 * (lo + hi);
    double r = 0.0;
    for (const Vector3d& x : h.points_F) r = std::max(r, (x - c).norm());
    centre_F_[static_cast<std::size_t>(i)] = c;
    p.bound_radius = r + h.radius;
  }
  points_W_ = points_F_;
}

void HullSet::Update(const Workspace& ws) noexcept {
  const int n = size();
  for (int i = 0; i < n; ++i) {
    PlacedHull& h = hulls_[static_cast<std::size_t>(i)];
    const Eigen::Isometry3d& X =
        ws.X_WF[static_cast<std::size_t>(frame_[static_cast<std::size_t>(i)])];
    X_WF_[static_cast<std::size_t>(i)] = X;
    const Eigen::Matrix3d R = X.linear();
    const Vector3d t = X.translation();
    Vector3d lo = Vector3d::Constant(std::numeric_limits<double>::infinity());
    Vector3d hi = -lo;
    for (int k = h.first; k < h.first + h.count; ++k) {
      const Vector3d p = R * points_F_[static_cast<std::size_t>(k)] + t;
      points_W_[static_cast<std::size_t>(k)] = p;
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    h.centre_W = R * centre_F_[static_cast<std::size_t>(i)] + t;
    h.aabb_min_W = lo.array() - h.radius;
    h.aabb_max_W = hi.array() + h.radius;
  }
}

HullDistance HullSet::Distance(int i, int j) const noexcept {
  return PlacedHullDistance(hull(i), points(i), hull(j), points(j));
}

int HullSet::Find(const std::string& name) const noexcept {
  for (int i = 0; i < size(); ++i) {
    if (names_[static_cast<std::size_t>(i)] == name) return i;
  }
  return -1;
}

// ---------------------------------------------------------------------------------------------

void DistanceJacobian(const Model& model, const Workspace& ws, int body_a, int body_b,
                      const HullDistance& d, Eigen::Ref<Eigen::VectorXd> j) noexcept {
  // ḋ = nᵀ (ṗ_A − ṗ_B) with p_A, p_B the core witnesses fixed to their bodies (the change of the
  // witnesses themselves is orthogonal to n at the optimum).
  j.setZero();
  AddProjectedPointJacobian(model, ws, body_a, d.p_A_W, d.normal_W, 1.0, j);
  if (body_b > 0) AddProjectedPointJacobian(model, ws, body_b, d.p_B_W, d.normal_W, -1.0, j);
}

RepulsionAccumulator::RepulsionAccumulator(int nv)
    : j_(Eigen::VectorXd::Zero(nv)),
      scratch_(Eigen::VectorXd::Zero(nv)),
      Jt_(Eigen::MatrixXd::Zero(nv, kMaxJointPairs)),
      MinvJt_(Eigen::MatrixXd::Zero(nv, kMaxJointPairs)) {}

namespace {

// A pair whose distance no coordinate moves (j M̃⁻¹ jᵀ below this, 1/kg) gets no damping; its
// torque is ≈ 0 anyway.
constexpr double kMinInverseMass = 1e-12;
// ε² of the joint design relative to the largest j M̃⁻¹ jᵀ of the step: only a numerical floor
// (nearly parallel pairs make Λ_d⁻¹ nearly singular), bounding a mode's inertia by 1e9 times the
// lightest pair's. Relative, because j M̃⁻¹ jᵀ spans decades (a pair the base must move: ~1e-3
// 1/kg); not cartesian.inverse_inertia_regularisation (1e-4 1/kg), which would move one pair's
// damping by up to ~5 % away from the per-pair design. This moves it by 5e-10 relative.
constexpr double kJointDampingRelativeRegularisation = 1e-9;

/// V of one quadratic layer F (1 − d/r)² below r, linear (force F) in penetration.
double LayerPotential(double force, double range, double distance) noexcept {
  if (!(distance < range) || !(range > 0.0)) return 0.0;
  const double s = 1.0 - std::max(distance, 0.0) / range;
  const double inside = force * range / 3.0 * s * s * s;
  return distance < 0.0 ? inside - force * distance : inside;
}

/// Force and stiffness −dF/dd of one layer at `distance` (saturated at contact).
void AddLayer(double force, double range, double distance, double& f, double& k) noexcept {
  if (!(distance < range) || !(range > 0.0)) return;
  const double s = 1.0 - std::max(distance, 0.0) / range;
  f += force * s * s;
  k += 2.0 * force / range * s;
}

}  // namespace

double RepulsionPotential(const CollisionGains& gains, double distance) noexcept {
  return gains.weight * (LayerPotential(gains.max_force, gains.activation_distance, distance) +
                         LayerPotential(gains.barrier_force, gains.barrier_distance, distance));
}

double RepulsionAccumulator::Add(const TaskContext& ctx, const CollisionGains& gains, int body_a,
                                 int body_b, const HullDistance& d,
                                 Eigen::Ref<Eigen::VectorXd> tau) noexcept {
  const double d0 = std::max(gains.activation_distance, gains.barrier_distance);
  if (!(d.distance < d0) || !(d0 > 0.0)) return 0.0;
  DistanceJacobian(ctx.model, ctx.ws, body_a, body_b, d, j_);
  // Penetration (d ≤ 0) saturates at the value at contact.
  double force = 0.0;
  double stiffness = 0.0;
  AddLayer(gains.max_force, gains.activation_distance, d.distance, force, stiffness);
  AddLayer(gains.barrier_force, gains.barrier_distance, d.distance, force, stiffness);
  return AddPerPair(ctx, gains, j_, force, stiffness, tau);
}

double RepulsionAccumulator::AddPerPair(const TaskContext& ctx, const CollisionGains& gains,
                                        const Eigen::Ref<const Eigen::VectorXd>& j, double force,
                                        double stiffness,
                                        Eigen::Ref<Eigen::VectorXd> tau) noexcept {
  const double inverse_mass = ctx.Mt_llt.InverseQuadraticForm(j, scratch_);
  const double damping = inverse_mass > kMinInverseMass
                             ? 2.0 * gains.damping_ratio * std::sqrt(stiffness / inverse_mass)
                             : 0.0;
  const double f = force - damping * j.dot(ctx.v);
  tau += (gains.weight * f) * j;
  return f;
}

void RepulsionAccumulator::Begin() noexcept {
  rows_ = 0;
  collected_ = 0;
  per_pair_ = 0;
  max_abs_force_ = 0.0;
  force_by_ordinal_.fill(0.0);
}

void RepulsionAccumulator::SetForce(int ordinal, double force) noexcept {
  if (ordinal >= 0 && ordinal < kMaxReportedPairs) {
    force_by_ordinal_[static_cast<std::size_t>(ordinal)] = force;
  }
  max_abs_force_ = std::max(max_abs_force_, std::abs(force));
}

void RepulsionAccumulator::Collect(const TaskContext& ctx, const CollisionGains& gains, int body_a,
                                   int body_b, const HullDistance& d,
                                   Eigen::Ref<Eigen::VectorXd> tau) noexcept {
  const int ordinal = collected_++;
  const double d0 = std::max(gains.activation_distance, gains.barrier_distance);
  if (!(d.distance < d0) || !(d0 > 0.0)) return;
  double force = 0.0;
  double stiffness = 0.0;
  AddLayer(gains.max_force, gains.activation_distance, d.distance, force, stiffness);
  AddLayer(gains.barrier_force, gains.barrier_distance, d.distance, force, stiffness);
  int slot = rows_;
  if (rows_ < kMaxJointPairs) {
    ++rows_;
  } else {
    // Full: the farthest of the collected pairs and the new one, whichever is farther, leaves
    // the joint design and is damped on its own (the closest pairs, with the largest stiffness,
    // keep the joint design).
    const auto far =
        static_cast<int>(std::max_element(distance_.begin(), distance_.end()) - distance_.begin());
    ++per_pair_;
    if (!(d.distance < distance_[static_cast<std::size_t>(far)])) {
      DistanceJacobian(ctx.model, ctx.ws, body_a, body_b, d, j_);
      SetForce(ordinal, AddPerPair(ctx, gains, j_, force, stiffness, tau));
      return;
    }
    const auto f = static_cast<std::size_t>(far);
    SetForce(ordinal_[f], AddPerPair(ctx, gains, Jt_.col(far), force_[f], stiffness_[f], tau));
    slot = far;
  }
  const auto s = static_cast<std::size_t>(slot);
  DistanceJacobian(ctx.model, ctx.ws, body_a, body_b, d, Jt_.col(slot));
  force_[s] = force;
  stiffness_[s] = stiffness;
  distance_[s] = d.distance;
  ordinal_[s] = ordinal;
}

void RepulsionAccumulator::Finish(const TaskContext& ctx, const CollisionGains& gains,
                                  Eigen::Ref<Eigen::VectorXd> tau,
                                  CollisionDiagnostics& diag) noexcept {
  const int m = rows_;
  D_.resize(m, m);
  if (m > 0) {
    // Λ_d⁻¹ = J_d M̃⁻¹ J_dᵀ on the preallocated columns.
    MinvJt_.leftCols(m) = Jt_.leftCols(m);
    ctx.Mt_llt.solveInPlace(MinvJt_.leftCols(m));
    Lambda_inv_.resize(m, m);
    k_.resize(m);
    for (int a = 0; a < m; ++a) {
      for (int b = 0; b <= a; ++b) {
        const double g = 0.5 * (Jt_.col(a).dot(MinvJt_.col(b)) + Jt_.col(b).dot(MinvJt_.col(a)));
        Lambda_inv_(a, b) = g;
        Lambda_inv_(b, a) = g;
      }
      // A row no coordinate moves gets no damping, as in the per-pair design.
      k_(a) = Lambda_inv_(a, a) > kMinInverseMass ? stiffness_[static_cast<std::size_t>(a)] : 0.0;
    }
    const double eps2 = kJointDampingRelativeRegularisation * Lambda_inv_.diagonal().maxCoeff();
    design_.Compute(k_, Lambda_inv_, eps2, gains.damping_ratio, D_);
    // f = F − D_d J_d q̇, τ += w J_dᵀ f.
    x_dot_.resize(m);
    for (int a = 0; a < m; ++a) x_dot_(a) = Jt_.col(a).dot(ctx.v);
    for (int a = 0; a < m; ++a) {
      const auto s = static_cast<std::size_t>(a);
      const double f = force_[s] - D_.row(a).dot(x_dot_);
      tau += (gains.weight * f) * Jt_.col(a);
      SetForce(ordinal_[s], f);
    }
  }
  const int reported = std::min(collected_, kMaxReportedPairs);
  for (int i = 0; i < reported; ++i) {
    diag.pairs[static_cast<std::size_t>(i)].force = force_by_ordinal_[static_cast<std::size_t>(i)];
  }
  diag.max_force = max_abs_force_;
  diag.per_pair_damped = per_pair_;
}

namespace {

// The pair's force follows in RepulsionAccumulator::Finish.
void Record(CollisionDiagnostics& diag, int a, int b, double distance) {
  if (diag.active_pairs < kMaxReportedPairs) {
    diag.pairs[static_cast<std::size_t>(diag.active_pairs)] =
        ActivePair{static_cast<std::int16_t>(a), static_cast<std::int16_t>(b), distance, 0.0};
  }
  ++diag.active_pairs;
  if (distance <= 0.0) diag.penetration = true;
}

void Reset(CollisionDiagnostics& diag) {
  diag.min_distance = std::numeric_limits<double>::infinity();
  diag.min_hull_a = -1;
  diag.min_hull_b = -1;
  diag.computed_pairs = 0;
  diag.active_pairs = 0;
  diag.penetration = false;
  diag.max_force = 0.0;
  diag.per_pair_damped = 0;
}

void TrackMin(CollisionDiagnostics& diag, int a, int b, double distance) {
  ++diag.computed_pairs;
  if (distance < diag.min_distance) {
    diag.min_distance = distance;
    diag.min_hull_a = static_cast<std::int16_t>(a);
    diag.min_hull_b = static_cast<std::int16_t>(b);
  }
}

}  // namespace

SelfCollisionTask::SelfCollisionTask(const Model& model, const CollisionModel& collision)
    : TaskOutput(Eigen::VectorXd::Zero(model.nv())),
      pairs_(collision.CandidatePairs()),
      acc_(model.nv()) {}

void SelfCollisionTask::Compute(const TaskContext& ctx, const HullSet& hulls,
                                const CollisionGains& gains) noexcept {
  tau_.setZero();
  energy_ = 0.0;
  Reset(diag_);
  acc_.Begin();
  const double d0 = std::max(gains.activation_distance, gains.barrier_distance);
  for (const auto& [a, b] : pairs_) {
    const PlacedHull& ha = hulls.hull(a);
    const PlacedHull& hb = hulls.hull(b);
    if (Culled(ha, hb, d0)) continue;
    const HullDistance d = hulls.Distance(a, b);
    TrackMin(diag_, a, b, d.distance);
    if (!(d.distance < d0)) continue;
    // Put the world-fixed hull (floor) second so that its Jacobian is skipped.
    if (ha.body == 0) {
      HullDistance flipped = d;
      flipped.normal_W = -d.normal_W;
      std::swap(flipped.p_A_W, flipped.p_B_W);
      acc_.Collect(ctx, gains, hb.body, ha.body, flipped, tau_);
    } else {
      acc_.Collect(ctx, gains, ha.body, hb.body, d, tau_);
    }
    energy_ += RepulsionPotential(gains, d.distance);
    Record(diag_, a, b, d.distance);
  }
  acc_.Finish(ctx, gains, tau_, diag_);
  report_ = TaskReport{tau_.norm(), diag_.active_pairs > 0};
}

// ---------------------------------------------------------------------------------------------

PlacedHull PlaceObstacle(const ObstacleShape& shape, std::array<Vector3d, 8>& points_W) noexcept {
  PlacedHull h;
  h.body = 0;
  h.first = 0;
  const Eigen::Isometry3d& X = shape.X_WO;
  switch (shape.type) {
    case ObstacleShape::Type::kSphere:
      points_W[0] = X.translation();
      h.count = 1;
      h.radius = shape.radius;
      break;
    case ObstacleShape::Type::kCapsule:
      points_W[0] = X * Vector3d(0.0, 0.0, -shape.half_length);
      points_W[1] = X * Vector3d(0.0, 0.0, shape.half_length);
      h.count = 2;
      h.radius = shape.radius;
      break;
    case ObstacleShape::Type::kBox:
      for (int k = 0; k < 8; ++k) {
        const Vector3d corner((k & 1) ? 1.0 : -1.0, (k & 2) ? 1.0 : -1.0, (k & 4) ? 1.0 : -1.0);
        points_W[static_cast<std::size_t>(k)] = X * corner.cwiseProduct(shape.half_extents);
      }
      h.count = 8;
      h.radius = 0.0;
      break;
  }
  Vector3d lo = points_W[0];
  Vector3d hi = lo;
  for (int k = 1; k < h.count; ++k) {
    lo = lo.cwiseMin(points_W[static_cast<std::size_t>(k)]);
    hi = hi.cwiseMax(points_W[static_cast<std::size_t>(k)]);
  }
  h.centre_W = 0.5 * (lo + hi);
  double r = 0.0;
  for (int k = 0; k < h.count; ++k) {
    r = std::max(r, (points_W[static_cast<std::size_t>(k)] - h.centre_W).norm());
  }
  h.bound_radius = r + h.radius;
  h.aabb_min_W = lo.array() - h.radius;
  h.aabb_max_W = hi.array() + h.radius;
  return h;
}

ObstacleTask::ObstacleTask(const Model& model, const HullSet& hulls,
                           const std::vector<std::string>& base_hulls,
                           const std::vector<std::string>& arm_hulls,
                           const std::vector<std::string>& torso_hulls)
    : TaskOutput(Eigen::VectorXd::Zero(model.nv())), acc_(model.nv()) {
  auto resolve = [&hulls](const std::vector<std::string>& names, std::vector<int>& out) {
    for (const std::string& name : names) {
      const int i = hulls.Find(name);
      if (i < 0) throw std::invalid_argument("ObstacleTask: unknown hull '" + name + "'");
      out.push_back(i);
    }
  };
  resolve(base_hulls, base_);
  resolve(arm_hulls, arm_);
  resolve(torso_hulls, torso_);
}

void ObstacleTask::Compute(const TaskContext& ctx, const HullSet& hulls, const Obstacles& obstacles,
                           const CollisionGains& gains, bool arms_enabled,
                           bool torso_enabled) noexcept {
  tau_.setZero();
  energy_ = 0.0;
  Reset(diag_);
  acc_.Begin();
  const double d0 = std::max(gains.activation_distance, gains.barrier_distance);
  const int count = std::clamp(obstacles.count, 0, Obstacles::kCapacity);
  std::array<Vector3d, 8> points{};
  auto repel = [&](const std::vector<int>& group, const PlacedHull& obstacle, int o) {
    for (int i : group) {
      const PlacedHull& h = hulls.hull(i);
      if (Culled(h, obstacle, d0)) continue;
      const HullDistance d = PlacedHullDistance(h, hulls.points(i), obstacle, points.data());
      TrackMin(diag_, i, o, d.distance);
      if (!(d.distance < d0)) continue;
      acc_.Collect(ctx, gains, h.body, 0, d, tau_);
      energy_ += RepulsionPotential(gains, d.distance);
      Record(diag_, i, o, d.distance);
    }
  };
  for (int o = 0; o < count; ++o) {
    const PlacedHull obstacle = PlaceObstacle(obstacles.items[static_cast<std::size_t>(o)], points);
    repel(base_, obstacle, o);
    if (arms_enabled) repel(arm_, obstacle, o);
    if (torso_enabled) repel(torso_, obstacle, o);
  }
  acc_.Finish(ctx, gains, tau_, diag_);
  report_ = TaskReport{tau_.norm(), diag_.active_pairs > 0};
}

}  // namespace rwbc::core
