#pragma once
/// \file
/// The steered-wheel base (control law §7): wheel kinematics, the instantaneous centre of rotation
/// (ICR) on the unit sphere, ICR repulsion (a workless force on the base admittance) and leg
/// repulsion (a leg admittance that moves each wheel away from the ICR along its leg).
///
/// Frames: everything here is in the platform frame P (x forward, y left, z up), origin at the
/// platform centre. ν = (v_x, v_y, ω) is the platform velocity in P, m/s and rad/s.
///
/// Lifecycle: `MobileBase::Configure` (throws, allocates) → `Reset` (latches leg lengths) →
/// `ComputeIcrForce` and `UpdateLegs` each cycle (noexcept, allocation-free).

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "rwbc/core/common/params.hpp"

namespace rwbc::core {

/// Most wheel modules a base may have.
inline constexpr int kMaxWheels = 4;

// ---------------------------------------------------------------------------------------------
// Wheel kinematics

/// Velocity of wheel i's contact point in P: v_i = (v_x − ω p_y + ṗ_x, v_y + ω p_x + ṗ_y).
/// \param p_P wheel position in P, m
/// \param pdot_P wheel velocity relative to the platform (leg motion), m/s
/// \param nu_P platform velocity (v_x, v_y, ω)
[[nodiscard]] Eigen::Vector2d WheelVelocity(const Eigen::Vector2d& p_P,
                                            const Eigen::Vector2d& pdot_P,
                                            const Eigen::Vector3d& nu_P) noexcept;

/// Branch memory of one steering joint (which of the two headings β, β + π it uses).
struct SteeringBranch {
  bool flipped{false};  ///< true: the wheel rolls backwards (heading β + π, drive sign −1)
};

/// Steering angle and drive rate a wheel needs.
struct SteeringSolution {
  double angle{0.0};       ///< target steering angle, rad, on the branch nearest `current`
  double error{0.0};       ///< angle − current, rad, in [−π, π]
  double drive_rate{0.0};  ///< wheel joint rate, rad/s (negative on the flipped branch)
};

/// β = atan2(v_y, v_x) mod π: of the two headings that roll along v, keeps the current branch
/// unless the other is nearer by more than `hysteresis`; drive rate ‖v‖ / r with the branch's
/// sign. Below `min_speed` the wheel keeps its angle and does not drive.
/// \param v_P wheel velocity in P, m/s
/// \param current current steering angle, rad
/// \param radius wheel radius, m (> 0)
/// \param hysteresis rad (≥ 0)
/// \param branch in/out: the branch in use
[[nodiscard]] SteeringSolution SolveSteering(const Eigen::Vector2d& v_P, double current,
                                             double radius, double hysteresis,
                                             SteeringBranch& branch,
                                             double min_speed = 1e-6) noexcept;

// ---------------------------------------------------------------------------------------------
// ICR on the unit sphere

/// h = (−v_y, v_x, L ω) / ‖·‖: the ICR c = (−v_y/ω, v_x/ω) as the direction (c, L) (up to sign),
/// without dividing by ω; pure translation is h_z = 0. \return h, or zero for ν = 0.
[[nodiscard]] Eigen::Vector3d IcrDirection(const Eigen::Vector3d& nu_P,
                                           double length_scale) noexcept;

/// Point of the unit sphere for a point p of the floor plane: (p_x, p_y, L)/‖·‖.
[[nodiscard]] Eigen::Vector3d SpherePoint(const Eigen::Vector2d& p_P, double length_scale) noexcept;

/// C² cubic barrier on a distance-like x ≥ 0 with extent x₀ (control law §5 shape):
/// U = (x₀/3)(1 − x/x₀)³, U' = −(1 − x/x₀)², U'' = (2/x₀)(1 − x/x₀) for x < x₀, all 0 beyond.
struct CubicBarrier {
  double value{0.0};
  double slope{0.0};      ///< dU/dx
  double curvature{0.0};  ///< d²U/dx²
};
/// \param x distance-like variable, \param extent x₀ > 0
[[nodiscard]] CubicBarrier EvaluateCubicBarrier(double x, double extent) noexcept;

/// Geometry of the ICR fields for one footprint: per wheel its sphere point and the extent of
/// its field (half the angular gap to the nearest other wheel, times a fraction, capped).
struct IcrFieldGeometry {
  int num_wheels{0};
  std::array<Eigen::Vector3d, kMaxWheels> s{};  ///< wheel sphere points
  std::array<double, kMaxWheels> norm_a{};      ///< ‖(p_i, L)‖, m
  std::array<double, kMaxWheels> extent{};      ///< field radius α₀ᵢ on the sphere, rad
  std::array<double, kMaxWheels> rho0{};        ///< sin²(α₀ᵢ): extent in ρ
};

/// Builds the field geometry of a footprint. With extent_fraction ≤ 1 no two fields overlap:
/// α₀ᵢ ≤ ½ minⱼ ∠(sᵢ, ±sⱼ).
/// \param wheels_P wheel positions (first num_wheels used), m
/// \param max_extent cap on α₀, rad
void BuildIcrFieldGeometry(const std::array<Eigen::Vector2d, kMaxWheels>& wheels_P, int num_wheels,
                           double length_scale, double extent_fraction, double max_extent,
                           IcrFieldGeometry& out) noexcept;

/// ICR repulsion for one ν: W(ν) = Σᵢ Uᵢ(ρᵢ), ρᵢ = 1 − (h·sᵢ)² = ‖h × sᵢ‖², and
/// f = −κ ‖ν‖²_L ∇_ν W with ‖ν‖²_L = v_x² + v_y² + L² ω². W depends only on the direction of ν,
/// so νᵀ f = 0: the force turns ν without doing work, and it vanishes with ν.
struct IcrFieldResult {
  Eigen::Vector3d h{Eigen::Vector3d::Zero()};         ///< ICR direction (zero for ν = 0)
  double potential{0.0};                              ///< W, 1
  Eigen::Vector3d gradient{Eigen::Vector3d::Zero()};  ///< ∇_ν W, (s/m, s/m, s/rad)
  Eigen::Vector3d force{Eigen::Vector3d::Zero()};     ///< f_ICR in P, (N, N, Nm)
  std::array<double, kMaxWheels> rho{};               ///< ρᵢ
};
/// \param gain κ, Ns/m
void EvaluateIcrField(const IcrFieldGeometry& geometry, const Eigen::Vector3d& nu_P,
                      double length_scale, double gain, IcrFieldResult& out) noexcept;

/// Leg repulsion of wheel i [chosen]: potential on dᵢ = ‖h × sᵢ‖ = sin∠(h, sᵢ) (the spherical
/// form of ‖pᵢ − c‖, no division by ω), U = F ‖aᵢ‖ (d₀/3)(1 − d/d₀)³ with d₀ = sin α₀ᵢ; the force
/// along the leg (unit axis u) is f = −∂U/∂ℓ = F (1 − d/d₀)² ‖aᵢ‖ ∂d/∂ℓ (‖aᵢ‖ held constant):
/// it extends or retracts the leg so that the wheel leaves the ICR. \return N (+ = extend)
[[nodiscard]] double LegRepulsionForce(const IcrFieldGeometry& geometry, int wheel,
                                       const Eigen::Vector3d& h, const Eigen::Vector2d& leg_axis_P,
                                       double max_force) noexcept;

/// Steering rate of a wheel at a_i = (p_i, L) per unit change of n = (−v_y, v_x, L ω):
/// β̇_i = w_iᵀ ṅ, w_i = C_iᵀ perp(u)/‖u‖² with u = C_i n the wheel velocity (C_i n = (n × a_i)_xy
/// / L). w_i ⊥ n (changing only the speed does not steer). \return zero when the wheel is at the
/// ICR (‖u‖ < 1e-9 m/s) or for n = 0.
/// \param pdot_P the wheel's velocity relative to the platform (leg motion), added to u
[[nodiscard]] Eigen::Vector3d SteeringRateRow(const Eigen::Vector2d& p_P, const Eigen::Vector3d& n,
                                              double length_scale,
                                              const Eigen::Vector2d& pdot_P = {0.0, 0.0}) noexcept;

/// Workless ICR-rate limiter [chosen, control law §7: |β̇_i| ≤ ‖ṗ_i − ċ‖ / ‖p_i − c‖ — the ICR has
/// no inertia, so near a wheel a modest ICR speed already demands a large steering rate]. Given
/// the change Δn of n = A ν that the admittance is about to make in one step dt (all forces, the
/// ICR field included), returns the smallest-effort force f_n (in n-space; f_ν = Aᵀ f_n) of the
/// form Σ λ_i w_i that brings every wheel's steering step w_iᵀ Δn within ± max_rate dt. Each w_i ⊥
/// n, so νᵀ f_ν = nᵀ f_n = 0: the limiter does no work (the closed loop stays passive), it only
/// slows the turning of ν. Its effect is bounded by ‖dt G f_n‖ ≤ `max_change`.
/// \param wheels_P wheel positions (first num_wheels), \param wheel_rates_P their leg velocities
/// \param n A ν, \param delta_n predicted Δn
/// \param g diagonal of G = A M_b⁻¹ Aᵀ (1/m, 1/m, L²/I), \param max_change bound on the change
/// the limiter may make, (m/s)
[[nodiscard]] Eigen::Vector3d IcrRateLimiterForce(
    const std::array<Eigen::Vector2d, kMaxWheels>& wheels_P,
    const std::array<Eigen::Vector2d, kMaxWheels>& wheel_rates_P, int num_wheels,
    const Eigen::Vector3d& n, const Eigen::Vector3d& delta_n, const Eigen::Vector3d& g, double dt,
    double length_scale, double max_rate, double max_change) noexcept;

// ---------------------------------------------------------------------------------------------
// The base as the controller sees it

/// One wheel module.
struct WheelConfig {
  std::string name;
  Eigen::Vector2d nominal_xy_P{Eigen::Vector2d::Zero()};  ///< contact point at leg length 0, m
  /// Unit leg direction in P (+ = outward); zero = radial, nominal_xy_P / ‖nominal_xy_P‖.
  Eigen::Vector2d leg_axis_P{Eigen::Vector2d::Zero()};
  double wheel_radius{0.08};  ///< m
  double leg_lower{-0.05};    ///< m (URDF limit)
  double leg_upper{0.10};     ///< m (URDF limit)
};

/// One implicit step of the base admittance (control law §7): M_b v̇ + D_b v = (f_W, m_z) in world
/// with virtual stiction, an implicit Coulomb friction (at rest while |f| < F_s, |m_z| < M_s; the
/// friction never injects energy), and the velocity limits (base.* parameters).
/// \param velocity_W the admittance's state (x, y, θ rates, world), advanced by dt
/// \return true if the stiction holds both translation and rotation
bool StepBaseAdmittance(const Eigen::Vector2d& f_W, double m_z, double dt, const ParameterSet& p,
                        Eigen::Vector3d& velocity_W) noexcept;

/// The base pose reference's rate as a feed-forward velocity that yields to the safety tasks: the
/// part of \p rate_W (ẋ, ẏ, θ̇, world) that drives against the collision repulsion on the base
/// \p f_safety_W (f_x, f_y, m_z) is taken out (translation along the force's direction, rotation
/// against its moment), so that no goal drives the base into an obstacle or the robot's own
/// hulls past the forces the admittance sees (control law §6, §7).
Eigen::Vector3d YieldToSafety(const Eigen::Vector3d& rate_W,
                              const Eigen::Vector3d& f_safety_W) noexcept;

/// Per-step diagnostics of the base.
struct MobileBaseDiagnostics {
  Eigen::Vector3d icr_direction_P{Eigen::Vector3d::Zero()};  ///< h (zero at rest)
  /// ICR position (m) when |h_z| > 1e-6, else the last one; `icr_at_infinity` tells.
  Eigen::Vector2d icr_position_P{Eigen::Vector2d::Zero()};
  bool icr_at_infinity{true};                            ///< pure translation or at rest
  Eigen::Vector3d icr_force_P{Eigen::Vector3d::Zero()};  ///< f_ICR (N, N, Nm)
  double icr_potential{0.0};                             ///< W
  double icr_power{0.0};                                 ///< νᵀ f_ICR, W (≈ 0)
  /// Steering rate each wheel needs for the commanded motion, |β̇ᵢ| = |vᵢ × v̇ᵢ| / ‖vᵢ‖² (the
  /// tight form of ‖ṗᵢ − ċ‖ / ‖pᵢ − c‖), from consecutive commands, rad/s.
  std::array<double, kMaxWheels> steering_rate{};
  std::array<double, kMaxWheels> rho{};           ///< ρᵢ = sin² of the ICR–wheel angle
  std::array<double, kMaxWheels> field_extent{};  ///< α₀ᵢ, rad
  std::array<double, kMaxWheels> leg_length{};    ///< desired leg length (leg admittance), m
  std::array<double, kMaxWheels> leg_force{};     ///< leg repulsion, N
};

/// ICR repulsion and leg admittance of a steered-wheel base. Not thread-safe.
class MobileBase {
 public:
  MobileBase() = default;
  /// Checks and stores the wheels. Throws std::invalid_argument (with the wheel's index) for
  /// more than kMaxWheels wheels, a non-positive radius, leg_lower ≥ leg_upper or a zero
  /// position with a zero axis.
  static MobileBase Configure(const std::vector<WheelConfig>& wheels);

  [[nodiscard]] int num_wheels() const noexcept { return n_; }

  /// Latches the leg lengths (m; empty or wrong size = all 0) and stops the leg admittance.
  void Reset(const Eigen::Ref<const Eigen::VectorXd>& leg_length) noexcept;

  /// ICR repulsion force for the admittance's current velocity, in P (N, N, Nm); zero when
  /// icr.weight = 0 or for no wheels. Uses the wheel positions at the latest leg lengths.
  /// With icr.max_steering_rate > 0 it adds the workless rate limiter (IcrRateLimiterForce);
  /// the step's other forces are estimated from the change of ν since the previous call (the
  /// admittance M_b = base.mass_translational / base.inertia_rotational, dt = control.period).
  /// \return a reference into this object, valid until the next call
  const Eigen::Vector3d& ComputeIcrForce(const Eigen::Vector3d& nu_P,
                                         const ParameterSet& p) noexcept;

  /// Leg admittance m ℓ̈ + d ℓ̇ + k ℓ = f_leg (implicit Euler, ℓ within the limits), and the
  /// diagnostics for the new command ν.
  /// \param nu_P commanded platform velocity (after the admittance)
  /// \param measured_leg_length m, wheel order; empty = not measured (ℓ_d is used)
  /// \param leg_velocity out, num_wheels: ℓ̇_d + legs.tracking_gain (ℓ_d − ℓ_measured), clipped
  void UpdateLegs(const Eigen::Vector3d& nu_P,
                  const Eigen::Ref<const Eigen::VectorXd>& measured_leg_length,
                  const ParameterSet& p, double dt, Eigen::Ref<Eigen::VectorXd> leg_velocity,
                  MobileBaseDiagnostics& diag) noexcept;

  /// Wheel position in P at the current desired leg length, m.
  [[nodiscard]] Eigen::Vector2d WheelPosition(int i) const noexcept;

 private:
  void UpdateGeometry(double length_scale, const ParameterSet& p) noexcept;

  int n_{0};
  std::array<Eigen::Vector2d, kMaxWheels> nominal_{};
  std::array<Eigen::Vector2d, kMaxWheels> axis_{};
  std::array<double, kMaxWheels> lower_{};
  std::array<double, kMaxWheels> upper_{};

  std::array<double, kMaxWheels> leg_{};       ///< ℓ_d, m
  std::array<double, kMaxWheels> leg_rate_{};  ///< ℓ̇_d, m/s
  std::array<Eigen::Vector2d, kMaxWheels> wheels_P_{};
  std::array<Eigen::Vector2d, kMaxWheels> last_v_{};
  bool have_last_v_{false};
  IcrFieldGeometry geometry_;
  // The arguments geometry_ was built from (UpdateGeometry rebuilds it only when they change:
  // while the legs rest, twice of its three calls a step).
  std::array<double, 3> geometry_args_{-1.0, -1.0, -1.0};
  bool geometry_valid_{false};
  IcrFieldResult field_;
  Eigen::Vector3d force_{Eigen::Vector3d::Zero()};
  Eigen::Vector2d last_icr_{Eigen::Vector2d::Zero()};
  // Rate limiter memory: n = A ν and the n-space force of the previous ComputeIcrForce.
  Eigen::Vector3d last_n_{Eigen::Vector3d::Zero()};
  Eigen::Vector3d last_force_n_{Eigen::Vector3d::Zero()};
  bool have_last_n_{false};
};

}  // namespace rwbc::core
