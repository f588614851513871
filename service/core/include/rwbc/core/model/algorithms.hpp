#pragma once
/// \file
/// Rigid-body algorithms on (Model, Workspace): forward kinematics, frame Jacobians, J̇q̇,
/// CRBA, RNEA, gravity, Cholesky of M. None of them allocates.
///
/// Conventions: all quantities are expressed in world coordinates. A frame Jacobian J_WF
/// (6 × nv) maps q̇ to [v; ω], v the velocity of the frame's origin and ω the angular velocity,
/// both in world coordinates ("world-aligned", Pinocchio's LOCAL_WORLD_ALIGNED). Internally
/// spatial vectors are Featherstone-ordered (angular first) at the world origin.

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <string>
#include <vector>

#include "rwbc/core/model/model.hpp"

namespace rwbc::core {

using Matrix6Xd = Eigen::Matrix<double, 6, Eigen::Dynamic>;
using Vector6d = Eigen::Matrix<double, 6, 1>;

/// Every buffer the algorithms write. Sized once from a model; one per thread.
struct Workspace {
  /// Throws std::logic_error if the factorisation pattern built from the model's coordinate tree
  /// fails CheckFactorPattern (not for a Model: its coordinates come in tree order).
  explicit Workspace(const Model& model);

  // Tree-joint state (index = body), filled from q, q̇ by the algorithms.
  Eigen::VectorXd q_tree;  ///< tree-joint positions
  Eigen::VectorXd v_tree;  ///< tree-joint velocities

  // Forward kinematics (ForwardKinematics).
  std::vector<Eigen::Matrix3d> R_WB;    ///< body orientations
  std::vector<Eigen::Vector3d> p_WB;    ///< body origins, m
  std::vector<Eigen::Vector3d> z_W;     ///< tree-joint axes in world
  std::vector<Eigen::Isometry3d> X_WF;  ///< frame placements

  // Body inertias in world at the origin, and composites (mass m, first moment h = m c,
  // rotational inertia about the world origin I_O).
  std::vector<double> mass;
  std::vector<Eigen::Vector3d> h_W;
  std::vector<Eigen::Matrix3d> I_O;
  std::vector<double> c_mass;
  std::vector<Eigen::Vector3d> c_h_W;
  std::vector<Eigen::Matrix3d> c_I_O;

  // Motion subspace of each tree joint at the world origin: S = [ω; v_O].
  std::vector<Vector6d> S;

  // Velocity-dependent kinematics (ForwardVelocities): body spatial twists at the world origin
  // and classical bias accelerations (q̈ = 0) of body origins.
  std::vector<Vector6d> V;
  std::vector<Eigen::Vector3d> omega_W;       ///< body angular velocities
  std::vector<Eigen::Vector3d> vel_W;         ///< body origin velocities
  std::vector<Eigen::Vector3d> alpha_bias_W;  ///< body angular accelerations at q̈ = 0
  std::vector<Eigen::Vector3d> acc_bias_W;    ///< body origin accelerations at q̈ = 0

  // RNEA buffers.
  std::vector<Vector6d> A;  ///< spatial accelerations
  std::vector<Vector6d> F;  ///< spatial forces
  Eigen::VectorXd tau_tree;

  // Results.
  std::vector<Matrix6Xd> J_WF;  ///< all frame Jacobians (ComputeAllFrameJacobians)
  Eigen::MatrixXd M;            ///< joint-space inertia matrix (ComputeMassMatrix)
  /// Pattern of the tree factorisation: the ancestors of coordinate k that M couples it to,
  /// nearest first, are factor_ancestors[factor_begin[k] .. factor_begin[k + 1]). The model's
  /// coordinate tree by default; DecoupleCoordinates prunes it. The ancestors of an ancestor
  /// factor_ancestors[p] of k are the rest of k's range after p.
  std::vector<int> factor_begin;
  std::vector<int> factor_ancestors;
  /// Tree factorisation M = Lᵀ D L (FactorizeMassMatrix), packed on that pattern: D in factor_d,
  /// L(k, factor_ancestors[p]) in factor_l[p] for p in k's range (L unit lower triangular).
  Eigen::VectorXd factor_d;
  Eigen::VectorXd factor_l;
  Eigen::LLT<Eigen::MatrixXd> M_llt;  ///< dense Cholesky, used when M is not tree-sparse
  Eigen::VectorXd tau;                ///< RNEA result
  Eigen::VectorXd g;                  ///< gravity torques
  Eigen::VectorXd nle;                ///< C(q, q̇) q̇ + g(q)
};

/// Forward kinematics: body and frame placements, joint axes, motion subspaces, and the
/// world-frame body inertias. Every other algorithm below that takes no q needs this first.
/// \param q generalised positions (nv)
void ForwardKinematics(const Model& model, Workspace& ws,
                       const Eigen::Ref<const Eigen::VectorXd>& q);

/// Body twists and bias accelerations for J̇q̇. \warning call ForwardKinematics first.
/// \param v generalised velocities (nv)
void ForwardVelocities(const Model& model, Workspace& ws,
                       const Eigen::Ref<const Eigen::VectorXd>& v);

/// World-aligned Jacobian of frame f at its origin. \warning call ForwardKinematics first.
/// \param J_WF output, 6 × nv, fully overwritten
void ComputeFrameJacobian(const Model& model, const Workspace& ws, int f,
                          Eigen::Ref<Matrix6Xd> J_WF);

/// World-aligned Jacobian of a point p_W (world coordinates) rigidly attached to body b.
/// \param J output, 6 × nv, fully overwritten ([v of the point; ω])
void ComputePointJacobian(const Model& model, const Workspace& ws, int body,
                          const Eigen::Vector3d& p_W, Eigen::Ref<Matrix6Xd> J);

/// j += s Jᵥᵀ n: the gradient of nᵀ p_W for a point p_W fixed to body b, scaled by s, without
/// forming the 6 × nv Jacobian (a distance Jacobian is nᵀ (J_{p_A} − J_{p_B})).
/// \warning call ForwardKinematics first. \param j nv, accumulated into
void AddProjectedPointJacobian(const Model& model, const Workspace& ws, int body,
                               const Eigen::Vector3d& p_W, const Eigen::Vector3d& n_W, double s,
                               Eigen::Ref<Eigen::VectorXd> j);

/// All frame Jacobians into ws.J_WF. \warning call ForwardKinematics first.
void ComputeAllFrameJacobians(const Model& model, Workspace& ws);

/// J̇q̇ of frame f: [a; α] of its origin at q̈ = 0, world coordinates.
/// \warning call ForwardKinematics and ForwardVelocities first.
Vector6d FrameJdotQdot(const Model& model, const Workspace& ws, int f);

/// Joint-space inertia matrix M(q) by the composite-rigid-body algorithm into ws.M. For a
/// tree-sparse model only the tree's pattern of ws.M is written (M(k, a), a an ancestor of k);
/// the entries outside it are zero from the constructor. \warning call ForwardKinematics
/// first, and write no nonzero outside the pattern of ws.M.
const Eigen::MatrixXd& ComputeMassMatrix(const Model& model, Workspace& ws);

/// ForwardKinematics + ComputeMassMatrix. \return ws.M
const Eigen::MatrixXd& Crba(const Model& model, Workspace& ws,
                            const Eigen::Ref<const Eigen::VectorXd>& q);

/// Inverse dynamics τ = M q̈ + C q̇ + g by RNEA (runs ForwardKinematics). \return ws.tau
const Eigen::VectorXd& Rnea(const Model& model, Workspace& ws,
                            const Eigen::Ref<const Eigen::VectorXd>& q,
                            const Eigen::Ref<const Eigen::VectorXd>& v,
                            const Eigen::Ref<const Eigen::VectorXd>& a);

/// Gravity torques g(q): the torques that hold the robot at rest. \warning call
/// ForwardKinematics first. \return ws.g
const Eigen::VectorXd& ComputeGravity(const Model& model, Workspace& ws);

/// ForwardKinematics + ComputeGravity. \return ws.g
const Eigen::VectorXd& Gravity(const Model& model, Workspace& ws,
                               const Eigen::Ref<const Eigen::VectorXd>& q);

/// C(q, q̇) q̇ + g(q) (runs ForwardKinematics). \return ws.nle
const Eigen::VectorXd& NonlinearEffects(const Model& model, Workspace& ws,
                                        const Eigen::Ref<const Eigen::VectorXd>& q,
                                        const Eigen::Ref<const Eigen::VectorXd>& v);

/// Factorises ws.M: M = Lᵀ D L exploiting the tree's sparsity (Featherstone's LTDL, O(n·d²)
/// for depth d) into ws.factor_d and ws.factor_l, or a dense Cholesky into ws.M_llt when couplings
/// break the tree pattern. \return false if M is not positive definite.
bool FactorizeMassMatrix(const Model& model, Workspace& ws);

/// Prunes the factorisation pattern of ws for matrices ws.M whose rows and columns of the given
/// coordinates are zero but for their diagonal entries (M̃ = blkdiag(M_b, M_ub), control law §3,
/// with the base coordinates at the roots). Their couplings leave every ancestor chain, so
/// FactorizeMassMatrix and SolveMassMatrix skip the zeros. Allocates (configure time); throws
/// std::out_of_range for a coordinate outside [0, nv), std::logic_error if the pruned pattern
/// fails CheckFactorPattern.
/// \warning the caller must keep those rows and columns zero in every M it factorises.
void DecoupleCoordinates(const Model& model, Workspace& ws, const std::vector<int>& coordinates);

/// Checks a factorisation pattern (Workspace::factor_begin, factor_ancestors) for the invariants
/// that FactorizeMassMatrix and the solves index by without checking: nv + 1 non-decreasing
/// offsets from 0 to the number of entries; every listed ancestor a of k with 0 <= a < k; and
/// the ancestors of k's entry p equal to the rest of k's range after p. The Workspace and
/// DecoupleCoordinates check the patterns they build and throw std::logic_error if one breaks.
/// It checks the indexing only, not that the pattern covers the non-zeros of M: an empty
/// pattern passes, and factorises only a diagonal M correctly.
/// \return an empty string, or the first violation found
std::string CheckFactorPattern(int nv, const std::vector<int>& begin,
                               const std::vector<int>& ancestors);

/// Solves M X = B in place, column by column. \warning call FactorizeMassMatrix first.
/// \param B nv × k right-hand sides, overwritten with M⁻¹ B
void SolveMassMatrix(const Model& model, const Workspace& ws, Eigen::Ref<Eigen::MatrixXd> B);

/// jᵀ M⁻¹ j from the factor of FactorizeMassMatrix, with half the work of a solve: yᵀ D⁻¹ y for
/// Lᵀ y = j (tree factor), ‖L⁻¹ j‖² for the dense Cholesky M = L Lᵀ.
/// \param y nv scratch, overwritten. \warning call FactorizeMassMatrix first.
double InverseQuadraticForm(const Model& model, const Workspace& ws,
                            const Eigen::Ref<const Eigen::VectorXd>& j,
                            Eigen::Ref<Eigen::VectorXd> y);

/// Potential energy of gravity, J (zero at the world origin). \warning call ForwardKinematics
/// first.
double PotentialEnergy(const Model& model, const Workspace& ws);

/// Kinetic energy ½ q̇ᵀ M q̇, J. \warning call ComputeMassMatrix first.
double KineticEnergy(const Workspace& ws, const Eigen::Ref<const Eigen::VectorXd>& v);

/// Centre of mass of the whole robot in world coordinates. \warning call ForwardKinematics first.
Eigen::Vector3d CenterOfMass(const Model& model, const Workspace& ws);

}  // namespace rwbc::core
