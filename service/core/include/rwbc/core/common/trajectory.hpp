#pragma once
/// \file
/// Goal interpolation on SE(3) (control law §12): a polynomial time law s(t) ∈ [0, 1], position
/// along the straight line, orientation by slerp with the same law; or a streamed set-point.

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace rwbc::core {

/// Time law of an interpolated goal.
enum class TimeLaw {
  kCubic,    ///< s = 3τ² − 2τ³ (the paper's third-order polynomial)
  kQuintic,  ///< s = 10τ³ − 15τ⁴ + 6τ⁵ (zero acceleration at both ends)
};

/// Value and first two derivatives of a time law at τ ∈ [0, 1] (clamped), per unit τ.
struct TimeLawSample {
  double s{0.0};
  double ds{0.0};   ///< ds/dτ
  double dds{0.0};  ///< d²s/dτ²
};

/// Evaluates a time law; τ outside [0, 1] is clamped (s = 0 or 1, derivatives 0).
[[nodiscard]] TimeLawSample EvaluateTimeLaw(TimeLaw law, double tau) noexcept;

/// A pose in world coordinates: X_WF as position and unit quaternion.
struct Pose {
  Eigen::Vector3d p_W{Eigen::Vector3d::Zero()};             ///< m
  Eigen::Quaterniond q_WF{Eigen::Quaterniond::Identity()};  ///< unit
};

/// A sampled desired frame: pose, twist [v; ω] and acceleration [a; α], world coordinates.
struct PoseSample {
  Pose pose;
  Eigen::Matrix<double, 6, 1> twist_W{Eigen::Matrix<double, 6, 1>::Zero()};
  Eigen::Matrix<double, 6, 1> accel_W{Eigen::Matrix<double, 6, 1>::Zero()};
};

/// One goal on SE(3): either a set-point (streamed or held) or an interpolation from a start
/// pose to a target over a duration. Plain data: copying allocates nothing.
class SE3Trajectory {
 public:
  /// Holds `pose` (zero twist) from now on; also what a streamed set-point uses each sample.
  /// \param twist_W optional feed-forward twist [v; ω] of the streamed set-point
  void SetPoint(const Pose& pose, const Eigen::Matrix<double, 6, 1>& twist_W =
                                      Eigen::Matrix<double, 6, 1>::Zero()) noexcept;

  /// Interpolates from `from` (usually the desired pose in force at t0) to `to` in `duration`
  /// seconds (≤ 0: jump to `to`). The shorter slerp arc is taken.
  ///
  /// \param twist0_W desired twist [v; ω] in force at t0 (e.g. of a goal being preempted): the
  ///   new trajectory starts with it and ends at rest, so the desired velocity does not jump
  ///   (a jump would step the damping force D ẋ_d). It enters through a Hermite term
  ///   T h(τ) twist0 with h(0) = h(1) = 0, h'(0) = 1, h'(1) = 0 (and h'' = 0 at both ends for
  ///   the quintic law), added to the straight line (control law §12) [chosen].
  void Start(
      const Pose& from, const Pose& to, double t0, double duration, TimeLaw law,
      const Eigen::Matrix<double, 6, 1>& twist0_W = Eigen::Matrix<double, 6, 1>::Zero()) noexcept;

  /// The desired frame at time t. Allocation-free.
  [[nodiscard]] PoseSample Sample(double t) const noexcept;

  /// True when t is at or past the end of the interpolation (always true for a set-point).
  [[nodiscard]] bool Finished(double t) const noexcept { return t >= t0_ + duration_; }
  /// True when the desired frame stands still from t on: finished, and no feed-forward twist.
  [[nodiscard]] bool AtRest(double t) const noexcept { return Finished(t) && twist_W_.isZero(0.0); }
  [[nodiscard]] const Pose& target() const noexcept { return to_; }

 private:
  Pose from_;
  Pose to_;
  Eigen::Matrix<double, 6, 1> twist_W_{Eigen::Matrix<double, 6, 1>::Zero()};
  Eigen::Matrix<double, 6, 1> twist0_W_{Eigen::Matrix<double, 6, 1>::Zero()};  ///< at t0
  double t0_{0.0};
  double duration_{0.0};
  TimeLaw law_{TimeLaw::kCubic};
  bool interpolating_{false};
};

}  // namespace rwbc::core
