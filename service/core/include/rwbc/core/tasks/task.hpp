#pragma once
/// \file
/// What every task shares: its output (torque, report, energy, spring power), what it reads in
/// one step (TaskContext) and the factor of M̃ it solves with. None allocates in Compute.

#include <Eigen/Core>
#include <algorithm>
#include <utility>

#include "rwbc/core/common/params.hpp"
#include "rwbc/core/model/algorithms.hpp"
#include "rwbc/core/model/model.hpp"

namespace rwbc::core {

/// Activity of one task in one step, for diagnostics.
struct TaskReport {
  double torque_norm{0.0};  ///< ‖τ_task‖₂ (before projection), Nm
  bool active{false};
};

/// What every task fills in each step, preallocated (size nv): its torque, its report, and for a
/// task with a spring the spring's potential energy and power. The controller's potential energy
/// and passivity observer sum these over the task table (control law §13).
class TaskOutput {
 public:
  [[nodiscard]] const Eigen::VectorXd& torque() const noexcept { return tau_; }
  [[nodiscard]] const TaskReport& report() const noexcept { return report_; }
  /// The spring's potential energy at the last Compute, J (0 for a task without a spring).
  [[nodiscard]] double Energy() const noexcept { return energy_; }
  /// Power of the task's spring alone on the last step's velocity, −∂V/∂q q̇ (references
  /// frozen), W: Controller::excess_power()'s account.
  [[nodiscard]] double SpringPower() const noexcept { return spring_power_; }

 protected:
  TaskOutput() = default;
  explicit TaskOutput(Eigen::VectorXd tau) : tau_(std::move(tau)) {}

  Eigen::VectorXd tau_;
  TaskReport report_;
  double energy_{0.0};
  double spring_power_{0.0};
};

/// Factorisation of M̃ = blkdiag(M_b, M_ub) (control law §3). M̃ keeps the kinematic tree's
/// sparsity pattern, so it is factorised with the tree LᵀDL of FactorizeMassMatrix on a
/// workspace of its own whose M holds M̃. Solves allocate nothing.
class MassMatrixFactor {
 public:
  MassMatrixFactor() = default;
  /// Binds the model and the workspace whose factor_d and factor_l (or M_llt) hold the factor of M̃.
  void Bind(const Model& model, const Workspace& ws) noexcept {
    model_ = &model;
    ws_ = &ws;
  }
  /// B ← M̃⁻¹ B, B nv × k (a vector, a matrix or a column block of one).
  /// \warning the bound workspace must hold the factor of the current M̃.
  void solveInPlace(Eigen::Ref<Eigen::MatrixXd> B) const noexcept {
    SolveMassMatrix(*model_, *ws_, B);
  }
  /// jᵀ M̃⁻¹ j (half a solve). \param scratch nv, overwritten
  [[nodiscard]] double InverseQuadraticForm(const Eigen::Ref<const Eigen::VectorXd>& j,
                                            Eigen::Ref<Eigen::VectorXd> scratch) const noexcept {
    return core::InverseQuadraticForm(*model_, *ws_, j, scratch);
  }

 private:
  const Model* model_{nullptr};
  const Workspace* ws_{nullptr};
};

/// What every task reads in one step. The rigid-body workspace must hold ForwardKinematics,
/// M(q) and g(q) of the current q; Mt_llt is the factor of M̃ = blkdiag(M_b, M_ub) (the name
/// is kept from the dense-Cholesky version: `ctx.Mt_llt.solveInPlace(x)` gives M̃⁻¹ x).
struct TaskContext {
  const Model& model;
  const Workspace& ws;
  const Eigen::MatrixXd& Mt;                  ///< M̃, nv × nv
  const MassMatrixFactor& Mt_llt;             ///< factor of M̃
  const Eigen::Ref<const Eigen::VectorXd> q;  ///< nv
  const Eigen::Ref<const Eigen::VectorXd> v;  ///< nv
  const ParameterSet& p;                      ///< parameters in force this step
  double dt{1e-3};                            ///< s
  /// The measured q̇ when v is another velocity (the null-space velocity Nᵀ q̇ the level-2
  /// damping may act on), for SpringPower(); nullptr: v is q̇.
  const Eigen::VectorXd* q_dot{nullptr};
  [[nodiscard]] Eigen::Ref<const Eigen::VectorXd> measured_v() const noexcept {
    return q_dot != nullptr ? Eigen::Ref<const Eigen::VectorXd>(*q_dot) : v;
  }
};

/// Quintic smoothstep 6s⁵ − 15s⁴ + 10s³ on s clipped to [0, 1]: C² at both ends (control law §4
/// [chosen]), the activation of the end stops' and manipulability rows.
[[nodiscard]] inline double Smoothstep5(double s) noexcept {
  s = std::clamp(s, 0.0, 1.0);
  return s * s * s * (10.0 + s * (-15.0 + 6.0 * s));
}

}  // namespace rwbc::core
