#pragma once
/// \file
/// Joint end stops and their rows of the continuous projector (control law §9, §4).

#include <Eigen/Core>
#include <array>
#include <vector>

#include "rwbc/core/common/damping.hpp"
#include "rwbc/core/tasks/task.hpp"

namespace rwbc::core {

/// A joint-limit row r·q ∈ [lower, upper] (a single joint: r = e_i; Justin's torso:
/// q1 + q2 ∈ [0, 135°]).
struct LimitRow {
  std::array<int, 3> coordinate{-1, -1, -1};  ///< up to three terms
  std::array<double, 3> coefficient{0.0, 0.0, 0.0};
  int terms{0};
  double lower{0.0};  ///< rad or m
  double upper{0.0};  ///< rad or m
};

/// Joint end stops (control law §9): in the band q_a inside a limit, s = (q_min + q_a − r·q)/q_a,
/// τ = +τ_max s² rᵀ (mirrored at the upper limit), s clipped to [0, 1]; damping from §1 with
/// k = (2τ_max/q_a) s and λ = 1/(r M̃⁻¹ rᵀ). Also provides the rows and activations for the
/// continuous projector (§4): activation s_a = clip((q_a − d)/(q_a/2), 0, 1) with d the distance
/// to the limit, a = 6s⁵ − 15s⁴ + 10s³, rate-limited to |ȧ| ≤ 1/T.
class JointLimitTask : public TaskOutput {
 public:
  JointLimitTask() = default;
  JointLimitTask(int nv, std::vector<LimitRow> rows);

  void Compute(const TaskContext& ctx) noexcept;
  /// Sets the projector activations to their targets without rate limit (on activation).
  void ResetActivations(const TaskContext& ctx) noexcept;

  /// Rows with a > 0 for the continuous projector: transposes (nv × k), M̃⁻¹ rᵀ (nv × k) and
  /// activations (k), k = active_rows().
  [[nodiscard]] Eigen::Ref<const Eigen::MatrixXd> active_JT() const noexcept {
    return JT_.leftCols(k_);
  }
  [[nodiscard]] Eigen::Ref<const Eigen::MatrixXd> active_Minv_JT() const noexcept {
    return Minv_JT_.leftCols(k_);
  }
  [[nodiscard]] Eigen::Ref<const Eigen::VectorXd> active_activation() const noexcept {
    return a_active_.head(k_);
  }
  [[nodiscard]] int active_rows() const noexcept { return k_; }
  [[nodiscard]] int num_rows() const noexcept { return static_cast<int>(rows_.size()); }
  // Energy(): w Σ τ_max q_a s³/3 of the last step (continued linearly for s > 1), J.

 private:
  double RowValue(const LimitRow& row, const Eigen::Ref<const Eigen::VectorXd>& x) const noexcept;
  double TargetActivation(const LimitRow& row, double value, double band) const noexcept;

  std::vector<LimitRow> rows_;
  std::vector<double> activation_;  // per row, rate-limited
  Eigen::MatrixXd JT_;              // nv × rows
  Eigen::MatrixXd Minv_JT_;         // nv × rows
  Eigen::VectorXd a_active_;
  Eigen::VectorXd col_;  // nv scratch
  int k_{0};
};

}  // namespace rwbc::core
