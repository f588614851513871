#pragma once
/// \file
/// Distances between sphere-swept convex hulls, and the two collision-avoidance tasks built on
/// them: self-collision avoidance (control law §5) and external collision avoidance (§6).
///
/// Distance engine. The cyclic path uses closed forms for point/segment cores (spheres and
/// capsules: exact) and an own GJK with a Johnson-style sub-algorithm for cores with more
/// points; both are allocation-free. FCL 0.7 serves only as a reference in tests and the benchmark
/// (tests/support/fcl_reference.hpp): its convex support function allocates a std::vector per
/// call (Convex::findExtremeVertex), so it cannot run in Step.
/// GJK returns its certified lower bound v·w/‖v‖ (w the support point in direction −v), so the
/// reported core distance never exceeds the true one; the gap to the upper bound ‖v‖ is below
/// 1e-10 m at termination.
///
/// Conventions: points and normals in world coordinates; d = d_core − r_A − r_B; the unit normal
/// n points from hull B to hull A; witness points are on the cores (fixed to their bodies).

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "rwbc/core/collision/collision_model.hpp"
#include "rwbc/core/common/damping.hpp"
#include "rwbc/core/model/algorithms.hpp"
#include "rwbc/core/model/model.hpp"
#include "rwbc/core/tasks/task.hpp"

namespace rwbc::core {

/// Closest points between two convex cores.
struct CoreDistanceResult {
  double distance{0.0};                            ///< m, ≥ 0 (0 when the cores intersect)
  Eigen::Vector3d p_A_W{Eigen::Vector3d::Zero()};  ///< witness point on core A
  Eigen::Vector3d p_B_W{Eigen::Vector3d::Zero()};  ///< witness point on core B
  bool intersecting{false};                        ///< cores overlap (witnesses meaningless)
  int iterations{0};                               ///< GJK iterations (0 for closed forms)
};

/// Exact closest points between segments [p0, p1] and [q0, q1] (degenerate segments allowed).
/// \return the distance, m; witnesses in c_p (on P) and c_q (on Q)
double SegmentSegmentDistance(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1,
                              const Eigen::Vector3d& q0, const Eigen::Vector3d& q1,
                              Eigen::Vector3d& c_p, Eigen::Vector3d& c_q) noexcept;

/// GJK distance between the convex hulls of two point sets (≥ 1 point each).
/// \param a na points of core A, world coordinates
/// \param b nb points of core B
CoreDistanceResult GjkDistance(const Eigen::Vector3d* a, int na, const Eigen::Vector3d* b,
                               int nb) noexcept;

/// Core distance by the cheapest exact method: closed form if both cores have ≤ 2 points,
/// GJK otherwise.
CoreDistanceResult CoreDistance(const Eigen::Vector3d* a, int na, const Eigen::Vector3d* b,
                                int nb) noexcept;

/// Distance between two sphere-swept hulls.
struct HullDistance {
  double distance{std::numeric_limits<double>::infinity()};  ///< d = d_core − r_A − r_B, m
  double core_distance{0.0};                                 ///< m
  Eigen::Vector3d normal_W{Eigen::Vector3d::UnitZ()};        ///< unit, from B to A
  Eigen::Vector3d p_A_W{Eigen::Vector3d::Zero()};            ///< witness on core A
  Eigen::Vector3d p_B_W{Eigen::Vector3d::Zero()};            ///< witness on core B
  bool cores_intersect{false};  ///< normal is a fallback (bounding-sphere centres)
};

/// A sphere-swept hull placed in the world for one cycle.
struct PlacedHull {
  int body{0};         ///< model body the hull moves with (0 = world)
  int first{0};        ///< index of its first core point in HullSet::points_W()
  int count{0};        ///< number of core points
  double radius{0.0};  ///< swept radius, m
  Eigen::Vector3d centre_W{Eigen::Vector3d::Zero()};    ///< bounding-sphere centre
  double bound_radius{0.0};                             ///< bounding-sphere radius incl. radius
  Eigen::Vector3d aabb_min_W{Eigen::Vector3d::Zero()};  ///< world AABB incl. radius
  Eigen::Vector3d aabb_max_W{Eigen::Vector3d::Zero()};
};

/// Lower bound on the distance of two placed hulls: the larger of the bounding-sphere gap and
/// the AABB gap. Never exceeds max(d, 0) for the true distance d (so a pair with d < d₀ is never
/// culled by `bound >= d₀`).
double CullingLowerBound(const PlacedHull& a, const PlacedHull& b) noexcept;

/// CullingLowerBound(a, b) >= d0, for d0 ≥ 0, decided without square roots (the control step
/// asks it of every candidate pair).
bool Culled(const PlacedHull& a, const PlacedHull& b, double d0) noexcept;

/// Distance of two placed hulls whose core points are given.
HullDistance PlacedHullDistance(const PlacedHull& a, const Eigen::Vector3d* points_a,
                                const PlacedHull& b, const Eigen::Vector3d* points_b) noexcept;

/// The robot's hulls in world coordinates for the current configuration. Configure-time
/// construction; Update is allocation-free.
class HullSet {
 public:
  HullSet() = default;
  /// \param collision a model completed by ValidateCollisionModel (frames resolved)
  /// Throws std::invalid_argument if a hull's frame is unresolved.
  HullSet(const Model& model, const CollisionModel& collision);

  /// Places every hull from the frame placements in ws. \warning call ForwardKinematics first.
  void Update(const Workspace& ws) noexcept;

  [[nodiscard]] int size() const noexcept { return static_cast<int>(hulls_.size()); }
  [[nodiscard]] const PlacedHull& hull(int i) const noexcept { return hulls_[i]; }
  [[nodiscard]] const Eigen::Vector3d* points(int i) const noexcept {
    return points_W_.data() + hulls_[i].first;
  }
  /// Distance of hulls i and j as placed by the last Update.
  [[nodiscard]] HullDistance Distance(int i, int j) const noexcept;
  /// Name of hull i (configure-time string, for reports).
  [[nodiscard]] const std::string& name(int i) const noexcept { return names_[i]; }
  /// Index of a hull by name, or −1.
  [[nodiscard]] int Find(const std::string& name) const noexcept;
  /// Placement of hull i's frame by the last Update.
  [[nodiscard]] const Eigen::Isometry3d& pose(int i) const noexcept { return X_WF_[i]; }
  /// Core points of hull i in its frame (configure-time copy of the collision model).
  [[nodiscard]] const Eigen::Vector3d* points_F(int i) const noexcept {
    return points_F_.data() + hulls_[i].first;
  }

 private:
  std::vector<PlacedHull> hulls_;
  std::vector<int> frame_;
  std::vector<Eigen::Isometry3d> X_WF_;
  std::vector<Eigen::Vector3d> points_F_;  ///< flat, per hull [first, first + count)
  std::vector<Eigen::Vector3d> points_W_;
  std::vector<Eigen::Vector3d> centre_F_;
  std::vector<std::string> names_;
};

/// Gains of a repulsive potential (control law §5): F = F_max (1 − d/d₀)²,
/// k = 2 F_max/d₀ (1 − d/d₀), damping of ratio ζ designed jointly over the active pairs
/// (RepulsionAccumulator), plus a safety barrier of the same shape in a thin layer near contact,
/// F_b (1 − d/d_b)² for d < d_b (its stiffness adds to k):
/// F_b is chosen above every force a goal can push with (core::Validate), so no goal outplays the
/// repulsion, while the paper's F_max keeps its behaviour outside the layer.
struct CollisionGains {
  double max_force{100.0};           ///< F_max, N
  double activation_distance{0.15};  ///< d₀, m
  double damping_ratio{0.7};         ///< ζ
  double weight{1.0};                ///< torque scale in [0, 1] (ramped on / off)
  double barrier_force{0.0};         ///< F_b, N (0: no barrier)
  double barrier_distance{0.0};      ///< d_b, m (0: no barrier)
};

/// One active pair in the diagnostics.
struct ActivePair {
  std::int16_t hull_a{-1};  ///< HullSet index (or obstacle index for obstacle pairs: hull_b)
  std::int16_t hull_b{-1};
  double distance{0.0};  ///< m
  double force{0.0};     ///< repulsive force F(d) − (D_d J_d q̇)_i along n, N
};

/// Capacity of the active-pair list in the diagnostics.
inline constexpr int kMaxReportedPairs = 32;

/// What a collision task did in one step.
struct CollisionDiagnostics {
  /// Smallest distance among the pairs whose distance was computed (m); +inf if every pair was
  /// culled (then all are farther than d₀).
  double min_distance{std::numeric_limits<double>::infinity()};
  std::int16_t min_hull_a{-1};  ///< the pair at min_distance
  std::int16_t min_hull_b{-1};
  int computed_pairs{0};  ///< pairs that passed culling
  int active_pairs{0};    ///< pairs with d < d₀ (may exceed kMaxReportedPairs)
  std::array<ActivePair, kMaxReportedPairs> pairs{};  ///< the first active_pairs (capped)
  bool penetration{false};  ///< some pair had d ≤ 0 (force saturated at F_max)
  double max_force{0.0};    ///< largest |force| among active pairs, N
  /// Active pairs beyond RepulsionAccumulator::kMaxJointPairs, damped each on its own.
  int per_pair_damped{0};
};

/// The potential of one pair whose repulsion is F(d) = F_max s², s = 1 − max(d, 0)/d₀ (§5),
/// times the gains' weight: V = weight (F_max d₀ / 3) s³ for 0 ≤ d < d₀, continued linearly with
/// the saturated force for d < 0, and 0 for d ≥ d₀ (or d₀ ≤ 0). −dV/dd is the force
/// RepulsionAccumulator::Add applies before damping. J.
[[nodiscard]] double RepulsionPotential(const CollisionGains& gains, double distance) noexcept;

/// The repulsion of the active pairs, τ += w J_dᵀ (F − D_d J_d q̇) (control law §5, the paper's
/// (3)); shared by both tasks. J_d stacks the pairs' distance Jacobians (m × nv), F their forces
/// F(d), and D_d (m × m) is designed jointly by DampingDesignN from K_d = diag(k(d)) and
/// Λ_d⁻¹ = J_d M̃⁻¹ J_dᵀ, so every mode of the pairs has the ratio ζ (parallel pairs on one link
/// do not add up to √n ζ). One step: Begin, Collect for each active pair, Finish.
///
/// At most kMaxJointPairs pairs are designed jointly, the closest ones: once that many are
/// collected, a closer pair displaces the farthest collected one; the displaced pair, or the new
/// one if it is the farthest, is damped on its own at once (Add's per-pair design) and counted
/// in CollisionDiagnostics::per_pair_damped. Preallocated at construction; nothing allocates.
class RepulsionAccumulator {
 public:
  /// Capacity of the joint design (DampingDesignN::kMaxRows: the paper's experiment has 14 pairs
  /// active at once, and the m × m eigen-solve costs O(m³)).
  static constexpr int kMaxJointPairs = DampingDesignN::kMaxRows;

  RepulsionAccumulator() = default;
  explicit RepulsionAccumulator(int nv);

  /// Starts a step: no pair collected.
  void Begin() noexcept;
  /// Adds one pair with d < d₀ to the step (its torque follows in Finish, or at once if it falls
  /// back to the per-pair design). Call in the order the pairs are recorded in the diagnostics.
  /// \param body_b 0 for a world-fixed B (obstacle, floor)
  void Collect(const TaskContext& ctx, const CollisionGains& gains, int body_a, int body_b,
               const HullDistance& d, Eigen::Ref<Eigen::VectorXd> tau) noexcept;
  /// Designs D_d for the collected pairs, adds their torque to tau, and writes the force along n
  /// of every pair (F − (D_d J_d q̇)_i, N) into diag.pairs[i].force (i the Collect order, capped
  /// at kMaxReportedPairs), diag.max_force and diag.per_pair_damped. \warning after Begin and the
  /// Collects of the same step and context.
  void Finish(const TaskContext& ctx, const CollisionGains& gains, Eigen::Ref<Eigen::VectorXd> tau,
              CollisionDiagnostics& diag) noexcept;

  /// One pair on its own, D_d = 2ζ √(k / (j_d M̃⁻¹ j_dᵀ)) (control law §1, one-dimensional case):
  /// adds its torque to tau. The fallback beyond kMaxJointPairs, and the reference the joint
  /// design reduces to for one pair. \param body_b 0 for a world-fixed B (obstacle, floor)
  /// \return the force along n applied (N)
  double Add(const TaskContext& ctx, const CollisionGains& gains, int body_a, int body_b,
             const HullDistance& d, Eigen::Ref<Eigen::VectorXd> tau) noexcept;
  /// Distance Jacobian j_d (1 × nv) of the last Add.
  [[nodiscard]] const Eigen::VectorXd& distance_jacobian() const noexcept { return j_; }
  /// D_d of the last Finish (m × m, m the jointly designed pairs, in Collect order of the pairs
  /// that stayed). N s/m.
  [[nodiscard]] const DampingDesignN::MatrixMax& damping() const noexcept { return D_; }

 private:
  // The per-pair design of one row j with its force and stiffness: torque into tau, force back.
  double AddPerPair(const TaskContext& ctx, const CollisionGains& gains,
                    const Eigen::Ref<const Eigen::VectorXd>& j, double force, double stiffness,
                    Eigen::Ref<Eigen::VectorXd> tau) noexcept;
  void SetForce(int ordinal, double force) noexcept;

  Eigen::VectorXd j_;
  Eigen::VectorXd scratch_;
  // The collected pairs, one column (or entry) per row of the joint design.
  Eigen::MatrixXd Jt_;                              ///< J_dᵀ, nv × kMaxJointPairs
  Eigen::MatrixXd MinvJt_;                          ///< M̃⁻¹ J_dᵀ, nv × kMaxJointPairs
  std::array<double, kMaxJointPairs> force_{};      ///< F(d), N
  std::array<double, kMaxJointPairs> stiffness_{};  ///< k(d), N/m
  std::array<double, kMaxJointPairs> distance_{};   ///< d, m
  std::array<int, kMaxJointPairs> ordinal_{};       ///< Collect order since Begin
  int rows_{0};
  int collected_{0};
  int per_pair_{0};
  double max_abs_force_{0.0};
  std::array<double, kMaxReportedPairs> force_by_ordinal_{};
  DampingDesignN design_;
  DampingDesignN::MatrixMax Lambda_inv_;
  DampingDesignN::MatrixMax D_;
  DampingDesignN::VectorMax k_;
  DampingDesignN::VectorMax x_dot_;  ///< J_d q̇, m/s
};

/// Computes the distance Jacobian j_d = nᵀ (J_{p_A} − J_{p_B}) into j (nv).
/// \warning call ForwardKinematics first.
void DistanceJacobian(const Model& model, const Workspace& ws, int body_a, int body_b,
                      const HullDistance& d, Eigen::Ref<Eigen::VectorXd> j) noexcept;

/// Self-collision avoidance (control law §5): every candidate pair of the collision model, culled
/// by CullingLowerBound against d₀, repelled with the C² potential; the damping of the active
/// pairs is designed jointly over their stacked distance Jacobians (the paper's (3),
/// RepulsionAccumulator: up to kMaxJointPairs closest pairs, the rest per pair). All hull pairs
/// of two links are summed.
class SelfCollisionTask : public TaskOutput {
 public:
  SelfCollisionTask() = default;
  /// \param collision validated collision model (its candidate pairs are taken once)
  SelfCollisionTask(const Model& model, const CollisionModel& collision);

  /// \param hulls placed by HullSet::Update for the current q
  void Compute(const TaskContext& ctx, const HullSet& hulls, const CollisionGains& gains) noexcept;

  [[nodiscard]] const CollisionDiagnostics& diagnostics() const noexcept { return diag_; }
  [[nodiscard]] const std::vector<std::pair<int, int>>& pairs() const noexcept { return pairs_; }
  // Energy(): Σ RepulsionPotential over the pairs of the last Compute, J: with q̇ = 0 and no two
  // hull cores intersecting, torque() = −∂/∂q of it.

 private:
  std::vector<std::pair<int, int>> pairs_;
  RepulsionAccumulator acc_;
  CollisionDiagnostics diag_;
};

/// An obstacle in world coordinates (§6): a sphere, a box or a capsule.
struct ObstacleShape {
  enum class Type : std::uint8_t { kSphere, kBox, kCapsule };
  Type type{Type::kSphere};
  Eigen::Isometry3d X_WO{Eigen::Isometry3d::Identity()};  ///< obstacle pose in world
  Eigen::Vector3d half_extents{Eigen::Vector3d::Zero()};  ///< box half sizes (x, y, z), m
  double radius{0.0};                                     ///< sphere / capsule radius, m
  double half_length{0.0};  ///< capsule half length along the obstacle's z, m
};

/// A fixed-capacity set of obstacles (set by the caller each cycle; copying allocates nothing).
struct Obstacles {
  static constexpr int kCapacity = 16;
  std::array<ObstacleShape, kCapacity> items{};
  int count{0};  ///< valid entries [0, count); clamped to kCapacity
};

/// External collision avoidance (§6): the base hulls and, when enabled, the arm and the torso hulls
/// are repelled from obstacles with the same potential and damping as SelfCollisionTask (the
/// (hull, obstacle) pairs of one step designed jointly among themselves).
class ObstacleTask : public TaskOutput {
 public:
  ObstacleTask() = default;
  /// \param base_hulls, arm_hulls, torso_hulls hull names of the HullSet; throws
  /// std::invalid_argument for an unknown name
  ObstacleTask(const Model& model, const HullSet& hulls, const std::vector<std::string>& base_hulls,
               const std::vector<std::string>& arm_hulls,
               const std::vector<std::string>& torso_hulls = {});

  /// \param arms_enabled also repel the arm hulls; \p torso_enabled the torso hulls
  void Compute(const TaskContext& ctx, const HullSet& hulls, const Obstacles& obstacles,
               const CollisionGains& gains, bool arms_enabled, bool torso_enabled = false) noexcept;

  /// Pairs report (hull index, obstacle index).
  [[nodiscard]] const CollisionDiagnostics& diagnostics() const noexcept { return diag_; }
  // Energy(): Σ RepulsionPotential over the (hull, obstacle) pairs of the last Compute, J, for the
  // obstacles where they were then.

 private:
  std::vector<int> base_;
  std::vector<int> arm_;
  std::vector<int> torso_;
  RepulsionAccumulator acc_;
  CollisionDiagnostics diag_;
};

/// Places an obstacle as a sphere-swept hull: points (≤ 8) into points_W, returns the placed
/// hull (body 0).
PlacedHull PlaceObstacle(const ObstacleShape& shape,
                         std::array<Eigen::Vector3d, 8>& points_W) noexcept;

}  // namespace rwbc::core
