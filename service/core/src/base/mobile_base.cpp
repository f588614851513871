#include "rwbc/core/base/mobile_base.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace rwbc::core {

namespace {

constexpr double kPi = std::numbers::pi;

double WrapToPi(double a) noexcept { return std::remainder(a, 2.0 * kPi); }

// Below this ‖ν‖_L (m/s) the ICR direction is not defined; the force is below κ · 1e-100 N there.
constexpr double kMinSpeed = 1e-100;

}  // namespace

Eigen::Vector2d WheelVelocity(const Eigen::Vector2d& p_P, const Eigen::Vector2d& pdot_P,
                              const Eigen::Vector3d& nu_P) noexcept {
  return {nu_P.x() - nu_P.z() * p_P.y() + pdot_P.x(), nu_P.y() + nu_P.z() * p_P.x() + pdot_P.y()};
}

SteeringSolution SolveSteering(const Eigen::Vector2d& v_P, double current, double radius,
                               double hysteresis, SteeringBranch& branch,
                               double min_speed) noexcept {
  SteeringSolution out;
  const double speed = v_P.norm();
  if (!(speed > min_speed)) {
    out.angle = current;
    return out;
  }
  const double beta = std::atan2(v_P.y(), v_P.x());
  const double err_direct = WrapToPi(beta - current);
  const double err_flipped = WrapToPi(beta + kPi - current);
  const double err_kept = branch.flipped ? err_flipped : err_direct;
  const double err_other = branch.flipped ? err_direct : err_flipped;
  if (std::abs(err_other) + hysteresis < std::abs(err_kept)) branch.flipped = !branch.flipped;
  out.error = branch.flipped ? err_flipped : err_direct;
  out.angle = current + out.error;
  out.drive_rate = (branch.flipped ? -speed : speed) / radius;
  return out;
}

Eigen::Vector3d IcrDirection(const Eigen::Vector3d& nu_P, double length_scale) noexcept {
  const Eigen::Vector3d n(-nu_P.y(), nu_P.x(), length_scale * nu_P.z());
  const double norm = n.norm();
  if (!(norm > kMinSpeed)) return Eigen::Vector3d::Zero();
  return n / norm;
}

Eigen::Vector3d SpherePoint(const Eigen::Vector2d& p_P, double length_scale) noexcept {
  return Eigen::Vector3d(p_P.x(), p_P.y(), length_scale).normalized();
}

CubicBarrier EvaluateCubicBarrier(double x, double extent) noexcept {
  CubicBarrier b;
  if (!(x < extent) || !(extent > 0.0)) return b;
  const double s = 1.0 - std::max(x, 0.0) / extent;
  b.value = extent / 3.0 * s * s * s;
  b.slope = -s * s;
  b.curvature = 2.0 / extent * s;
  return b;
}

void BuildIcrFieldGeometry(const std::array<Eigen::Vector2d, kMaxWheels>& wheels_P, int num_wheels,
                           double length_scale, double extent_fraction, double max_extent,
                           IcrFieldGeometry& out) noexcept {
  out.num_wheels = std::clamp(num_wheels, 0, kMaxWheels);
  for (int i = 0; i < out.num_wheels; ++i) {
    const Eigen::Vector3d a(wheels_P[i].x(), wheels_P[i].y(), length_scale);
    out.norm_a[i] = a.norm();
    out.s[i] = a / out.norm_a[i];
  }
  for (int i = 0; i < out.num_wheels; ++i) {
    // Angular gap to the nearest other wheel; h and −h are the same ICR, hence |cos|.
    double gap = 0.5 * kPi;
    for (int j = 0; j < out.num_wheels; ++j) {
      if (j == i) continue;
      const double sin_ij = out.s[i].cross(out.s[j]).norm();
      const double cos_ij = std::abs(out.s[i].dot(out.s[j]));
      gap = std::min(gap, std::atan2(sin_ij, cos_ij));
    }
    const double extent = std::min(max_extent, extent_fraction * 0.5 * gap);
    out.extent[i] = std::max(extent, 0.0);
    const double s0 = std::sin(out.extent[i]);
    out.rho0[i] = s0 * s0;
  }
}

void EvaluateIcrField(const IcrFieldGeometry& geometry, const Eigen::Vector3d& nu_P,
                      double length_scale, double gain, IcrFieldResult& out) noexcept {
  out.potential = 0.0;
  out.gradient.setZero();
  out.force.setZero();
  out.rho.fill(1.0);
  // n = A ν with A = [[0, −1, 0], [1, 0, 0], [0, 0, L]]; ‖n‖ = ‖ν‖_L.
  const Eigen::Vector3d n(-nu_P.y(), nu_P.x(), length_scale * nu_P.z());
  const double norm = n.norm();
  if (!(norm > kMinSpeed)) {
    out.h.setZero();
    return;
  }
  out.h = n / norm;
  const Eigen::Vector3d& h = out.h;
  // g = −‖n‖ ∇_n W, tangent to the sphere at h: ∇_n ρᵢ = −2 (h·sᵢ)(sᵢ − (h·sᵢ) h) / ‖n‖.
  Eigen::Vector3d g = Eigen::Vector3d::Zero();
  for (int i = 0; i < geometry.num_wheels; ++i) {
    const Eigen::Vector3d& s = geometry.s[i];
    const double rho = h.cross(s).squaredNorm();  // = 1 − (h·s)², without cancellation near 0
    out.rho[i] = rho;
    const CubicBarrier b = EvaluateCubicBarrier(rho, geometry.rho0[i]);
    if (b.slope == 0.0) continue;
    out.potential += b.value;
    const double c = h.dot(s);
    g += (2.0 * b.slope * c) * (s - c * h);
  }
  // Tangency to rounding: remove the residual radial part so that νᵀ f = 0 holds to 1e-16.
  g -= h.dot(g) * h;
  const Eigen::Vector3d grad_n = -g / norm;
  // ∇_ν W = Aᵀ ∇_n W, f_ν = Aᵀ f_n with f_n = −κ ‖n‖² ∇_n W = κ ‖n‖ g.
  out.gradient << grad_n.y(), -grad_n.x(), length_scale * grad_n.z();
  const Eigen::Vector3d f_n = (gain * norm) * g;
  out.force << f_n.y(), -f_n.x(), length_scale * f_n.z();
}

double LegRepulsionForce(const IcrFieldGeometry& geometry, int wheel, const Eigen::Vector3d& h,
                         const Eigen::Vector2d& leg_axis_P, double max_force) noexcept {
  if (wheel < 0 || wheel >= geometry.num_wheels || h.squaredNorm() == 0.0) return 0.0;
  const Eigen::Vector3d& s = geometry.s[wheel];
  const Eigen::Vector3d hxs = h.cross(s);
  const double d = hxs.norm();
  const double d0 = std::sqrt(geometry.rho0[wheel]);
  // At d = 0 the ICR sits on the wheel and no leg direction is preferred.
  if (!(d < d0) || !(d > 1e-12)) return 0.0;
  const Eigen::Vector3d u(leg_axis_P.x(), leg_axis_P.y(), 0.0);
  // ‖a‖ ∂s/∂ℓ = (I − s sᵀ) u.
  const Eigen::Vector3d ds = u - s.dot(u) * s;
  const double norm_a_dd_dl = hxs.dot(h.cross(ds)) / d;
  const double t = 1.0 - d / d0;
  return max_force * t * t * norm_a_dd_dl;
}

Eigen::Vector3d SteeringRateRow(const Eigen::Vector2d& p_P, const Eigen::Vector3d& n,
                                double length_scale, const Eigen::Vector2d& pdot_P) noexcept {
  // u = C n + ṗ with C = (1/L) [[0, L, −p_y], [−L, 0, p_x]] (the wheel velocity, §7).
  const double L = length_scale;
  const Eigen::Vector2d u =
      Eigen::Vector2d(n.y() - n.z() * p_P.y() / L, n.z() * p_P.x() / L - n.x()) + pdot_P;
  const double u2 = u.squaredNorm();
  if (!(u2 > 1e-18)) return Eigen::Vector3d::Zero();
  // β̇ = (u × C ṅ) / ‖u‖² = perp(u)ᵀ C ṅ / ‖u‖², perp(u) = (−u_y, u_x).
  const Eigen::Vector2d r = Eigen::Vector2d(-u.y(), u.x()) / u2;
  return {-r.y(), r.x(), (-r.x() * p_P.y() + r.y() * p_P.x()) / L};
}

Eigen::Vector3d IcrRateLimiterForce(const std::array<Eigen::Vector2d, kMaxWheels>& wheels_P,
                                    const std::array<Eigen::Vector2d, kMaxWheels>& wheel_rates_P,
                                    int num_wheels, const Eigen::Vector3d& n,
                                    const Eigen::Vector3d& delta_n, const Eigen::Vector3d& g,
                                    double dt, double length_scale, double max_rate,
                                    double max_change) noexcept {
  Eigen::Vector3d f = Eigen::Vector3d::Zero();
  const int count = std::clamp(num_wheels, 0, kMaxWheels);
  if (!(dt > 0.0) || !(max_rate > 0.0) || !(n.norm() > kMinSpeed)) return f;
  std::array<Eigen::Vector3d, kMaxWheels> w{};
  for (int i = 0; i < count; ++i)
    w[i] = SteeringRateRow(wheels_P[i], n, length_scale, wheel_rates_P[i]);
  const double step_cap = max_rate * dt;
  Eigen::Vector3d dn = delta_n;
  // Two Gauss–Seidel sweeps over the wheels: each clips its own steering step with a force
  // along its own row w_i (w_i ⊥ n: workless); the wheel nearest the ICR dominates anyway.
  for (int sweep = 0; sweep < 2; ++sweep) {
    for (int i = 0; i < count; ++i) {
      const double gain = dt * w[i].dot(g.cwiseProduct(w[i]));
      if (!(gain > 0.0)) continue;
      const double step = w[i].dot(dn);
      const double excess = step - std::clamp(step, -step_cap, step_cap);
      if (excess == 0.0) continue;
      const double lambda = -excess / gain;
      f += lambda * w[i];
      dn += (lambda * dt) * g.cwiseProduct(w[i]);
    }
  }
  // Never more than the other forces' own effect: an estimate spoilt by a clipped or stopped
  // admittance step must not kick the base.
  const double change = (dt * g.cwiseProduct(f)).norm();
  if (change > max_change && change > 0.0) f *= max_change / change;
  return f;
}

bool StepBaseAdmittance(const Eigen::Vector2d& f_W, double m_z, double dt, const ParameterSet& p,
                        Eigen::Vector3d& velocity_W) noexcept {
  const double mass = p[ParamId::kBaseMassTranslational];
  const double damping_t = p[ParamId::kBaseDampingTranslational];
  Eigen::Vector2d momentum = mass * velocity_W.head<2>() + dt * f_W;
  const double friction_t = dt * p[ParamId::kBaseForceThreshold];
  const double momentum_norm = momentum.norm();
  bool rest_t = true;
  if (momentum_norm > friction_t) {
    momentum *= 1.0 - friction_t / momentum_norm;
    rest_t = false;
  } else {
    momentum.setZero();
  }
  Eigen::Vector2d v_xy = momentum / (mass + dt * damping_t);
  const double v_max = p[ParamId::kBaseMaxVelocityTranslational];
  if (v_xy.norm() > v_max) v_xy *= v_max / v_xy.norm();

  const double inertia = p[ParamId::kBaseInertiaRotational];
  const double damping_r = p[ParamId::kBaseDampingRotational];
  double momentum_r = inertia * velocity_W(2) + dt * m_z;
  const double friction_r = dt * p[ParamId::kBaseMomentThreshold];
  bool rest_r = true;
  if (std::abs(momentum_r) > friction_r) {
    momentum_r -= std::copysign(friction_r, momentum_r);
    rest_r = false;
  } else {
    momentum_r = 0.0;
  }
  const double w_max = p[ParamId::kBaseMaxVelocityRotational];
  const double omega = std::clamp(momentum_r / (inertia + dt * damping_r), -w_max, w_max);

  velocity_W << v_xy, omega;
  return rest_t && rest_r;
}

Eigen::Vector3d YieldToSafety(const Eigen::Vector3d& rate_W,
                              const Eigen::Vector3d& f_safety_W) noexcept {
  Eigen::Vector3d out = rate_W;
  const Eigen::Vector2d f = f_safety_W.head<2>();
  const double f_norm = f.norm();
  if (f_norm > 0.0) {
    const Eigen::Vector2d n = f / f_norm;
    const double against = out.head<2>().dot(n);
    if (against < 0.0) out.head<2>() -= against * n;
  }
  if (out(2) * f_safety_W(2) < 0.0) out(2) = 0.0;
  return out;
}

MobileBase MobileBase::Configure(const std::vector<WheelConfig>& wheels) {
  if (wheels.size() > static_cast<std::size_t>(kMaxWheels)) {
    throw std::invalid_argument("mobile base: at most " + std::to_string(kMaxWheels) +
                                " wheels, got " + std::to_string(wheels.size()));
  }
  MobileBase b;
  b.n_ = static_cast<int>(wheels.size());
  for (int i = 0; i < b.n_; ++i) {
    const WheelConfig& w = wheels[static_cast<std::size_t>(i)];
    const std::string where = "mobile base: wheels[" + std::to_string(i) + "] (" + w.name + ")";
    if (!(w.wheel_radius > 0.0)) {
      throw std::invalid_argument(where + ": wheel_radius must be > 0, got " +
                                  std::to_string(w.wheel_radius));
    }
    if (!(w.leg_lower < w.leg_upper)) {
      throw std::invalid_argument(where + ": leg_lower must be < leg_upper, got [" +
                                  std::to_string(w.leg_lower) + ", " + std::to_string(w.leg_upper) +
                                  "]");
    }
    Eigen::Vector2d axis = w.leg_axis_P;
    if (axis.norm() < 1e-9) axis = w.nominal_xy_P;
    if (!w.nominal_xy_P.allFinite() || !axis.allFinite() || axis.norm() < 1e-9) {
      throw std::invalid_argument(where +
                                  ": needs a finite leg axis (or a non-zero nominal_xy_P for "
                                  "the radial default)");
    }
    b.nominal_[i] = w.nominal_xy_P;
    b.axis_[i] = axis.normalized();
    b.lower_[i] = w.leg_lower;
    b.upper_[i] = w.leg_upper;
  }
  b.Reset(Eigen::VectorXd());
  return b;
}

void MobileBase::Reset(const Eigen::Ref<const Eigen::VectorXd>& leg_length) noexcept {
  const bool measured = leg_length.size() == n_ && leg_length.allFinite();
  for (int i = 0; i < n_; ++i) {
    leg_[i] = measured ? std::clamp(leg_length(i), lower_[i], upper_[i]) : 0.0;
    leg_rate_[i] = 0.0;
    wheels_P_[i] = nominal_[i] + leg_[i] * axis_[i];
    last_v_[i].setZero();
  }
  have_last_v_ = false;
  // The ICR field's geometry follows the wheels: built anew from the wheels just latched (the
  // cache compares with wheels_P_, which now holds them already).
  geometry_valid_ = false;
  last_icr_.setZero();
  have_last_n_ = false;
  last_n_.setZero();
  last_force_n_.setZero();
  force_.setZero();
}

Eigen::Vector2d MobileBase::WheelPosition(int i) const noexcept {
  return nominal_[i] + leg_[i] * axis_[i];
}

void MobileBase::UpdateGeometry(double length_scale, const ParameterSet& p) noexcept {
  bool same = geometry_valid_;
  for (int i = 0; i < n_; ++i) {
    const Eigen::Vector2d w = WheelPosition(i);
    same = same && w == wheels_P_[i];
    wheels_P_[i] = w;
  }
  const std::array<double, 3> args{length_scale, p[ParamId::kIcrExtentFraction],
                                   p[ParamId::kIcrMaxExtent]};
  if (same && args == geometry_args_) return;
  BuildIcrFieldGeometry(wheels_P_, n_, args[0], args[1], args[2], geometry_);
  geometry_args_ = args;
  geometry_valid_ = true;
}

const Eigen::Vector3d& MobileBase::ComputeIcrForce(const Eigen::Vector3d& nu_P,
                                                   const ParameterSet& p) noexcept {
  const double L = p[ParamId::kIcrLengthScale];
  UpdateGeometry(L, p);
  const double weight = p[ParamId::kIcrWeight];
  EvaluateIcrField(geometry_, nu_P, L, weight * p[ParamId::kIcrGain], field_);
  force_ = field_.force;
  // n = A ν and the field force in n-space (f_ν = Aᵀ f_n).
  const Eigen::Vector3d n(-nu_P.y(), nu_P.x(), L * nu_P.z());
  Eigen::Vector3d f_n(-force_.y(), force_.x(), force_.z() / L);
  const double dt = p[ParamId::kControlPeriod];
  const double max_rate = p[ParamId::kIcrMaxSteeringRate];
  const Eigen::Vector3d g(1.0 / p[ParamId::kBaseMassTranslational],
                          1.0 / p[ParamId::kBaseMassTranslational],
                          L * L / p[ParamId::kBaseInertiaRotational]);
  const bool moving = n.norm() > kMinSpeed;
  if (weight > 0.0 && max_rate > 0.0 && have_last_n_ && moving) {
    // Other forces of this step ≈ those of the last one (one-step delay at 1 kHz): the change
    // of n since then minus what the last ICR force contributed.
    const Eigen::Vector3d dn_other = (n - last_n_) - dt * g.cwiseProduct(last_force_n_);
    const Eigen::Vector3d dn = dn_other + dt * g.cwiseProduct(f_n);
    std::array<Eigen::Vector2d, kMaxWheels> rates{};
    for (int i = 0; i < n_; ++i) rates[i] = leg_rate_[i] * axis_[i];
    const Eigen::Vector3d f_limit = weight * IcrRateLimiterForce(wheels_P_, rates, n_, n, dn, g, dt,
                                                                 L, max_rate, dn_other.norm());
    f_n += f_limit;
    force_ += Eigen::Vector3d(f_limit.y(), -f_limit.x(), L * f_limit.z());
  }
  last_n_ = n;
  last_force_n_ = f_n;
  have_last_n_ = moving;
  return force_;
}

void MobileBase::UpdateLegs(const Eigen::Vector3d& nu_P,
                            const Eigen::Ref<const Eigen::VectorXd>& measured_leg_length,
                            const ParameterSet& p, double dt,
                            Eigen::Ref<Eigen::VectorXd> leg_velocity,
                            MobileBaseDiagnostics& diag) noexcept {
  const double L = p[ParamId::kIcrLengthScale];
  const bool measured = measured_leg_length.size() == n_ && measured_leg_length.allFinite();
  const Eigen::Vector3d h = IcrDirection(nu_P, L);

  // Leg admittance m ℓ̈ + d ℓ̇ + k ℓ = f (implicit in d and k), held inside the limits.
  const double weight = p[ParamId::kLegsWeight];
  const double mass = p[ParamId::kLegsMass];
  const double damping = p[ParamId::kLegsDamping];
  const double stiffness = p[ParamId::kLegsStiffness];
  const double v_max = p[ParamId::kLegsMaxVelocity];
  const double margin = p[ParamId::kLegsLimitMargin];
  const double k_track = p[ParamId::kLegsTrackingGain];
  UpdateGeometry(L, p);
  for (int i = 0; i < n_; ++i) {
    const double f = weight * LegRepulsionForce(geometry_, i, h, axis_[i], p[ParamId::kLegsGain]);
    diag.leg_force[i] = f;
    double rate = 0.0;
    if (weight > 0.0) {
      rate = (mass * leg_rate_[i] + dt * (f - stiffness * leg_[i])) /
             (mass + dt * damping + dt * dt * stiffness);
      rate = std::clamp(rate, -v_max, v_max);
    }
    double leg = leg_[i] + dt * rate;
    const double lo = lower_[i] + margin;
    const double hi = upper_[i] - margin;
    if (leg < lo || leg > hi) {
      leg = std::clamp(leg, lo, hi);
      rate = 0.0;
    }
    leg_[i] = leg;
    leg_rate_[i] = rate;
    double cmd = rate;
    if (measured) cmd += k_track * (leg - measured_leg_length(i));
    if (i < leg_velocity.size()) leg_velocity(i) = std::clamp(cmd, -v_max, v_max);
    diag.leg_length[i] = leg;
  }
  UpdateGeometry(L, p);

  // Diagnostics for the new command.
  diag.icr_direction_P = h;
  diag.icr_at_infinity = !(std::abs(h.z()) > 1e-6);
  if (!diag.icr_at_infinity) last_icr_ = L * h.head<2>() / h.z();
  diag.icr_position_P = last_icr_;
  diag.icr_force_P = force_;
  diag.icr_potential = field_.potential;
  diag.icr_power = nu_P.dot(force_);
  for (int i = 0; i < kMaxWheels; ++i) {
    diag.steering_rate[i] = 0.0;
    diag.rho[i] = 1.0;
    diag.field_extent[i] = 0.0;
  }
  for (int i = 0; i < n_; ++i) {
    const Eigen::Vector2d v = WheelVelocity(wheels_P_[i], leg_rate_[i] * axis_[i], nu_P);
    if (have_last_v_ && dt > 0.0 && v.squaredNorm() > 0.0 && last_v_[i].squaredNorm() > 0.0) {
      // Heading change mod π (the drive may reverse instead of steering through π).
      const double cross = last_v_[i].x() * v.y() - last_v_[i].y() * v.x();
      const double angle = std::remainder(std::atan2(cross, last_v_[i].dot(v)), kPi);
      diag.steering_rate[i] = std::abs(angle) / dt;
    }
    last_v_[i] = v;
    diag.rho[i] = h.squaredNorm() > 0.0 ? h.cross(geometry_.s[i]).squaredNorm() : 1.0;
    diag.field_extent[i] = geometry_.extent[i];
  }
  have_last_v_ = h.squaredNorm() > 0.0;
}

}  // namespace rwbc::core
