#include "rwbc/core/model/algorithms.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace rwbc::core {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

// Rotation by angle q about the unit axis a (Rodrigues).
Matrix3d AxisRotation(const Vector3d& a, double q) {
  const double s = std::sin(q);
  const double c = std::cos(q);
  const double t = 1.0 - c;
  Matrix3d R;
  R << t * a.x() * a.x() + c, t * a.x() * a.y() - s * a.z(), t * a.x() * a.z() + s * a.y(),
      t * a.x() * a.y() + s * a.z(), t * a.y() * a.y() + c, t * a.y() * a.z() - s * a.x(),
      t * a.x() * a.z() - s * a.y(), t * a.y() * a.z() + s * a.x(), t * a.z() * a.z() + c;
  return R;
}

// Spatial inertia (compact form at the world origin) times a spatial motion vector [ω; v].
inline Vector6d InertiaTimes(double m, const Vector3d& h, const Matrix3d& I_O, const Vector6d& s) {
  const Vector3d w = s.head<3>();
  const Vector3d v = s.tail<3>();
  Vector6d f;
  f.head<3>() = I_O * w + h.cross(v);
  f.tail<3>() = m * v - h.cross(w);
  return f;
}

// Spatial motion cross product [ω; v] ×ₘ [ω2; v2].
inline Vector6d CrossMotion(const Vector6d& a, const Vector6d& b) {
  Vector6d r;
  r.head<3>() = a.head<3>().cross(b.head<3>());
  r.tail<3>() = a.head<3>().cross(b.tail<3>()) + a.tail<3>().cross(b.head<3>());
  return r;
}

// Spatial force cross product [ω; v] ×_f [n; f].
inline Vector6d CrossForce(const Vector6d& a, const Vector6d& f) {
  Vector6d r;
  r.head<3>() = a.head<3>().cross(f.head<3>()) + a.tail<3>().cross(f.tail<3>());
  r.tail<3>() = a.head<3>().cross(f.tail<3>());
  return r;
}

// Maps coordinates to tree-joint values: x_tree[b] = Σ multiplier x[k] (+ offset if asked).
void ToTree(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& x, bool with_offset,
            Eigen::VectorXd& x_tree) {
  x_tree(0) = 0.0;
  for (int b = 1; b < model.num_bodies(); ++b) {
    double value = with_offset ? model.tree_offset(b) : 0.0;
    for (const Model::TreeTerm& t : model.tree_terms(b)) value += t.multiplier * x(t.coordinate);
    x_tree(b) = value;
  }
}

// τ = Cᵀ τ_tree.
void FromTree(const Model& model, const Eigen::VectorXd& tau_tree, Eigen::VectorXd& tau) {
  tau.setZero();
  for (int b = 1; b < model.num_bodies(); ++b) {
    for (const Model::TreeTerm& t : model.tree_terms(b))
      tau(t.coordinate) += t.multiplier * tau_tree(b);
  }
}

// The factorisation pattern: each coordinate's chain of ancestors in the model's coordinate tree,
// without the coordinates in `decoupled` (and empty for those).
void SetFactorPattern(const Model& model, const std::vector<bool>& decoupled, Workspace& ws) {
  const int nv = model.nv();
  ws.factor_begin.assign(nv + 1, 0);
  ws.factor_ancestors.clear();
  for (int k = 0; k < nv; ++k) {
    ws.factor_begin[k] = static_cast<int>(ws.factor_ancestors.size());
    if (decoupled[k]) continue;
    for (int a = model.coordinate_parent(k); a >= 0; a = model.coordinate_parent(a)) {
      if (!decoupled[a]) ws.factor_ancestors.push_back(a);
    }
  }
  ws.factor_begin[nv] = static_cast<int>(ws.factor_ancestors.size());
  const std::string violation = CheckFactorPattern(nv, ws.factor_begin, ws.factor_ancestors);
  if (!violation.empty()) throw std::logic_error("tree factorisation pattern: " + violation);
  ws.factor_d = Eigen::VectorXd::Ones(nv);
  ws.factor_l = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(ws.factor_ancestors.size()));
}

}  // namespace

Workspace::Workspace(const Model& model) {
  const int nb = model.num_bodies();
  const int nv = model.nv();
  q_tree = Eigen::VectorXd::Zero(nb);
  v_tree = Eigen::VectorXd::Zero(nb);
  R_WB.assign(nb, Matrix3d::Identity());
  p_WB.assign(nb, Vector3d::Zero());
  z_W.assign(nb, Vector3d::UnitZ());
  X_WF.assign(model.num_frames(), Eigen::Isometry3d::Identity());
  mass.assign(nb, 0.0);
  h_W.assign(nb, Vector3d::Zero());
  I_O.assign(nb, Matrix3d::Zero());
  c_mass.assign(nb, 0.0);
  c_h_W.assign(nb, Vector3d::Zero());
  c_I_O.assign(nb, Matrix3d::Zero());
  S.assign(nb, Vector6d::Zero());
  V.assign(nb, Vector6d::Zero());
  omega_W.assign(nb, Vector3d::Zero());
  vel_W.assign(nb, Vector3d::Zero());
  alpha_bias_W.assign(nb, Vector3d::Zero());
  acc_bias_W.assign(nb, Vector3d::Zero());
  A.assign(nb, Vector6d::Zero());
  F.assign(nb, Vector6d::Zero());
  tau_tree = Eigen::VectorXd::Zero(nb);
  J_WF.assign(model.num_frames(), Matrix6Xd::Zero(6, nv));
  M = Eigen::MatrixXd::Zero(nv, nv);
  SetFactorPattern(model, std::vector<bool>(nv, false), *this);
  // Computed once on the identity: Eigen leaves the status unset until compute(), and copying a
  // Workspace with it unset is undefined behaviour.
  M_llt.compute(Eigen::MatrixXd::Identity(nv, nv));
  tau = Eigen::VectorXd::Zero(nv);
  g = Eigen::VectorXd::Zero(nv);
  nle = Eigen::VectorXd::Zero(nv);
}

namespace {

// Body placements, joint axes, motion subspaces and world-frame inertias (no frames).
void BodyKinematics(const Model& model, Workspace& ws, const Eigen::Ref<const Eigen::VectorXd>& q) {
  ToTree(model, q, true, ws.q_tree);
  const int nb = model.num_bodies();
  // Root: fixed to the world at the identity.
  ws.R_WB[0].setIdentity();
  ws.p_WB[0].setZero();
  for (int b = 0; b < nb; ++b) {
    if (b > 0) {
      const int p = model.parent(b);
      const Eigen::Isometry3d& X_PJ = model.tree_joint_placement(b);
      const Vector3d& axis = model.tree_joint_axis(b);
      const Matrix3d R_WJ = ws.R_WB[p] * X_PJ.linear();
      ws.z_W[b] = R_WJ * axis;
      ws.p_WB[b] = ws.p_WB[p] + ws.R_WB[p] * X_PJ.translation();
      if (model.tree_joint_type(b) == JointType::kPrismatic) {
        ws.R_WB[b] = R_WJ;
        ws.S[b].head<3>().setZero();
        ws.S[b].tail<3>() = ws.z_W[b];
        ws.p_WB[b] += ws.z_W[b] * ws.q_tree(b);
      } else if (axis.x() == 0.0 && axis.y() == 0.0 && axis.z() == 1.0) {
        // The common case (DH-style URDFs): rotate about the joint frame's z in closed form.
        const double s = std::sin(ws.q_tree(b));
        const double c = std::cos(ws.q_tree(b));
        Matrix3d& R = ws.R_WB[b];
        R.col(0) = c * R_WJ.col(0) + s * R_WJ.col(1);
        R.col(1) = c * R_WJ.col(1) - s * R_WJ.col(0);
        R.col(2) = R_WJ.col(2);
        ws.S[b].head<3>() = ws.z_W[b];
        ws.S[b].tail<3>() = ws.p_WB[b].cross(ws.z_W[b]);
      } else {
        ws.R_WB[b] = R_WJ * AxisRotation(axis, ws.q_tree(b));
        ws.S[b].head<3>() = ws.z_W[b];
        ws.S[b].tail<3>() = ws.p_WB[b].cross(ws.z_W[b]);
      }
    }
    // World-frame inertia of body b at the world origin.
    const Model::Inertia& in = model.body_inertia(b);
    const Vector3d c = ws.p_WB[b] + ws.R_WB[b] * in.com_B;
    ws.mass[b] = in.mass;
    ws.h_W[b] = in.mass * c;
    ws.I_O[b] = ws.R_WB[b] * in.inertia_com_B * ws.R_WB[b].transpose() +
                in.mass * (c.squaredNorm() * Matrix3d::Identity() - c * c.transpose());
  }
}

}  // namespace

void ForwardKinematics(const Model& model, Workspace& ws,
                       const Eigen::Ref<const Eigen::VectorXd>& q) {
  BodyKinematics(model, ws, q);
  for (int f = 0; f < model.num_frames(); ++f) {
    const Model::Frame& fr = model.frame(f);
    Eigen::Isometry3d& X = ws.X_WF[f];
    X.linear() = ws.R_WB[fr.body] * fr.X_BF.linear();
    X.translation() = ws.p_WB[fr.body] + ws.R_WB[fr.body] * fr.X_BF.translation();
  }
}

void ForwardVelocities(const Model& model, Workspace& ws,
                       const Eigen::Ref<const Eigen::VectorXd>& v) {
  ToTree(model, v, false, ws.v_tree);
  ws.V[0].setZero();
  ws.omega_W[0].setZero();
  ws.vel_W[0].setZero();
  ws.alpha_bias_W[0].setZero();
  ws.acc_bias_W[0].setZero();
  for (int b = 1; b < model.num_bodies(); ++b) {
    const int p = model.parent(b);
    const double qd = ws.v_tree(b);
    const Vector3d& z = ws.z_W[b];
    const Vector3d& wp = ws.omega_W[p];
    const Vector3d r = ws.p_WB[b] - ws.p_WB[p];
    ws.V[b] = ws.V[p] + ws.S[b] * qd;
    ws.alpha_bias_W[b] = ws.alpha_bias_W[p];
    ws.acc_bias_W[b] = ws.acc_bias_W[p] + ws.alpha_bias_W[p].cross(r) + wp.cross(wp.cross(r));
    ws.vel_W[b] = ws.vel_W[p] + wp.cross(r);
    if (model.tree_joint_type(b) == JointType::kPrismatic) {
      ws.omega_W[b] = wp;
      ws.vel_W[b] += z * qd;
      ws.acc_bias_W[b] += 2.0 * qd * wp.cross(z);
    } else {
      ws.omega_W[b] = wp + z * qd;
      ws.alpha_bias_W[b] += qd * wp.cross(z);
    }
  }
}

void ComputePointJacobian(const Model& model, const Workspace& ws, int body, const Vector3d& p_W,
                          Eigen::Ref<Matrix6Xd> J) {
  J.setZero();
  for (int j = body; j > 0; j = model.parent(j)) {
    Vector6d col;
    if (model.tree_joint_type(j) == JointType::kPrismatic) {
      col << ws.z_W[j], Vector3d::Zero();
    } else {
      col << ws.z_W[j].cross(p_W - ws.p_WB[j]), ws.z_W[j];
    }
    for (const Model::TreeTerm& t : model.tree_terms(j)) J.col(t.coordinate) += t.multiplier * col;
  }
}

void AddProjectedPointJacobian(const Model& model, const Workspace& ws, int body,
                               const Vector3d& p_W, const Vector3d& n_W, double s,
                               Eigen::Ref<Eigen::VectorXd> j) {
  // Column of joint i: nᵀ z_i (prismatic), nᵀ (z_i × (p − p_i)) = (p − p_i) · (n × z_i) (revolute).
  for (int b = body; b > 0; b = model.parent(b)) {
    const double value = model.tree_joint_type(b) == JointType::kPrismatic
                             ? n_W.dot(ws.z_W[b])
                             : (p_W - ws.p_WB[b]).dot(n_W.cross(ws.z_W[b]));
    for (const Model::TreeTerm& t : model.tree_terms(b))
      j(t.coordinate) += s * t.multiplier * value;
  }
}

void ComputeFrameJacobian(const Model& model, const Workspace& ws, int f,
                          Eigen::Ref<Matrix6Xd> J_WF) {
  ComputePointJacobian(model, ws, model.frame(f).body, ws.X_WF[f].translation(), J_WF);
}

void ComputeAllFrameJacobians(const Model& model, Workspace& ws) {
  for (int f = 0; f < model.num_frames(); ++f) ComputeFrameJacobian(model, ws, f, ws.J_WF[f]);
}

Vector6d FrameJdotQdot(const Model& model, const Workspace& ws, int f) {
  const int b = model.frame(f).body;
  const Vector3d r = ws.X_WF[f].translation() - ws.p_WB[b];
  const Vector3d& w = ws.omega_W[b];
  Vector6d out;
  out << ws.acc_bias_W[b] + ws.alpha_bias_W[b].cross(r) + w.cross(w.cross(r)), ws.alpha_bias_W[b];
  return out;
}

const Eigen::MatrixXd& ComputeMassMatrix(const Model& model, Workspace& ws) {
  const int nb = model.num_bodies();
  for (int b = 0; b < nb; ++b) {
    ws.c_mass[b] = ws.mass[b];
    ws.c_h_W[b] = ws.h_W[b];
    ws.c_I_O[b] = ws.I_O[b];
  }
  // Composite inertias: in world coordinates at a common point they simply add.
  for (int b = nb - 1; b >= 1; --b) {
    const int p = model.parent(b);
    ws.c_mass[p] += ws.c_mass[b];
    ws.c_h_W[p] += ws.c_h_W[b];
    ws.c_I_O[p] += ws.c_I_O[b];
  }
  // Only the tree's pattern of M is written below: with it, zero only that (M(k, a), a an
  // ancestor of k); entries outside it stay zero from the constructor.
  if (model.has_tree_sparse_mass_matrix()) {
    for (int k = 0; k < model.nv(); ++k) {
      ws.M(k, k) = 0.0;
      for (int a = model.coordinate_parent(k); a >= 0; a = model.coordinate_parent(a)) {
        ws.M(k, a) = 0.0;
        ws.M(a, k) = 0.0;
      }
    }
  } else {
    ws.M.setZero();
  }
  for (int i = 1; i < nb; ++i) {
    const Vector6d Fi = InertiaTimes(ws.c_mass[i], ws.c_h_W[i], ws.c_I_O[i], ws.S[i]);
    const int a = model.tree_coordinate(i);
    for (int j = i; j > 0; j = model.parent(j)) {
      const double m_ij = ws.S[j].dot(Fi);
      const int c = model.tree_coordinate(j);
      if (a >= 0 && c >= 0) {
        // Fast path: both tree joints are plain coordinates.
        ws.M(a, c) += m_ij;
        if (j != i) ws.M(c, a) += m_ij;
        continue;
      }
      for (const Model::TreeTerm& ti : model.tree_terms(i)) {
        for (const Model::TreeTerm& tj : model.tree_terms(j)) {
          const double value = ti.multiplier * tj.multiplier * m_ij;
          ws.M(ti.coordinate, tj.coordinate) += value;
          if (j != i) ws.M(tj.coordinate, ti.coordinate) += value;
        }
      }
    }
  }
  return ws.M;
}

const Eigen::MatrixXd& Crba(const Model& model, Workspace& ws,
                            const Eigen::Ref<const Eigen::VectorXd>& q) {
  BodyKinematics(model, ws, q);
  return ComputeMassMatrix(model, ws);
}

const Eigen::VectorXd& Rnea(const Model& model, Workspace& ws,
                            const Eigen::Ref<const Eigen::VectorXd>& q,
                            const Eigen::Ref<const Eigen::VectorXd>& v,
                            const Eigen::Ref<const Eigen::VectorXd>& a) {
  BodyKinematics(model, ws, q);
  ToTree(model, v, false, ws.v_tree);
  // The tree accelerations reuse tau_tree as scratch until the backward pass.
  Eigen::VectorXd& a_tree = ws.tau_tree;
  ToTree(model, a, false, a_tree);
  const int nb = model.num_bodies();
  // Gravity enters as an upward acceleration of the world.
  ws.V[0].setZero();
  ws.A[0] << Vector3d::Zero(), -model.gravity_W();
  for (int b = 1; b < nb; ++b) {
    const int p = model.parent(b);
    const Vector6d Sqd = ws.S[b] * ws.v_tree(b);
    ws.V[b] = ws.V[p] + Sqd;
    ws.A[b] = ws.A[p] + ws.S[b] * a_tree(b) + CrossMotion(ws.V[b], Sqd);
  }
  for (int b = 0; b < nb; ++b) {
    const Vector6d IV = InertiaTimes(ws.mass[b], ws.h_W[b], ws.I_O[b], ws.V[b]);
    ws.F[b] = InertiaTimes(ws.mass[b], ws.h_W[b], ws.I_O[b], ws.A[b]) + CrossForce(ws.V[b], IV);
  }
  for (int b = nb - 1; b >= 1; --b) {
    ws.tau_tree(b) = ws.S[b].dot(ws.F[b]);
    ws.F[model.parent(b)] += ws.F[b];
  }
  ws.tau_tree(0) = 0.0;
  FromTree(model, ws.tau_tree, ws.tau);
  return ws.tau;
}

const Eigen::VectorXd& ComputeGravity(const Model& model, Workspace& ws) {
  const int nb = model.num_bodies();
  for (int b = 0; b < nb; ++b) {
    ws.c_mass[b] = ws.mass[b];
    ws.c_h_W[b] = ws.h_W[b];
  }
  for (int b = nb - 1; b >= 1; --b) {
    ws.c_mass[model.parent(b)] += ws.c_mass[b];
    ws.c_h_W[model.parent(b)] += ws.c_h_W[b];
  }
  // Force of the subtree's weight with the world accelerating upwards at −g: [h × (−g); −m g].
  const Vector3d minus_g = -model.gravity_W();
  ws.tau_tree(0) = 0.0;
  for (int b = 1; b < nb; ++b) {
    Vector6d Fg;
    Fg << ws.c_h_W[b].cross(minus_g), ws.c_mass[b] * minus_g;
    ws.tau_tree(b) = ws.S[b].dot(Fg);
  }
  FromTree(model, ws.tau_tree, ws.g);
  return ws.g;
}

const Eigen::VectorXd& Gravity(const Model& model, Workspace& ws,
                               const Eigen::Ref<const Eigen::VectorXd>& q) {
  BodyKinematics(model, ws, q);
  return ComputeGravity(model, ws);
}

const Eigen::VectorXd& NonlinearEffects(const Model& model, Workspace& ws,
                                        const Eigen::Ref<const Eigen::VectorXd>& q,
                                        const Eigen::Ref<const Eigen::VectorXd>& v) {
  // RNEA with q̈ = 0; a zero vector view without allocation.
  ws.nle.setZero();
  Rnea(model, ws, q, v, ws.nle);
  ws.nle = ws.tau;
  return ws.nle;
}

bool FactorizeMassMatrix(const Model& model, Workspace& ws) {
  if (!model.has_tree_sparse_mass_matrix()) {
    ws.M_llt.compute(ws.M);
    return ws.M_llt.info() == Eigen::Success;
  }
  // Featherstone, RBDA §6.5: M = Lᵀ D L with L unit lower triangular on the tree pattern, packed
  // (Workspace::factor_l). The ancestors of an ancestor a = chain[p] of k are the rest of k's
  // chain after p, so a's packed entries line up with k's from p + 1 on: every inner loop is a
  // contiguous axpy.
  const int n = model.nv();
  const int* const chain = ws.factor_ancestors.data();
  const int* const begin = ws.factor_begin.data();
  double* const d = ws.factor_d.data();
  double* const l = ws.factor_l.data();
  for (int k = 0; k < n; ++k) {
    d[k] = ws.M(k, k);
    const double* const mk = ws.M.col(k).data();
    for (int p = begin[k]; p < begin[k + 1]; ++p) l[p] = mk[chain[p]];
  }
  for (int k = n - 1; k >= 0; --k) {
    const double dk = d[k];
    if (!(dk > 0.0)) return false;
    const int end = begin[k + 1];
    for (int p = begin[k]; p < end; ++p) {
      const double lkp = l[p];
      const double t = lkp / dk;
      d[chain[p]] -= lkp * t;
      double* const la = l + begin[chain[p]] - (p + 1);  // la[r] is L(a, chain[r]) for r > p
      for (int r = p + 1; r < end; ++r) la[r] -= l[r] * t;
      l[p] = t;
    }
  }
  return true;
}

void DecoupleCoordinates(const Model& model, Workspace& ws, const std::vector<int>& coordinates) {
  std::vector<bool> decoupled(model.nv(), false);
  for (int k : coordinates) decoupled.at(k) = true;
  SetFactorPattern(model, decoupled, ws);
}

std::string CheckFactorPattern(int nv, const std::vector<int>& begin,
                               const std::vector<int>& ancestors) {
  const auto num = [](auto x) { return std::to_string(x); };
  if (nv < 0) return "nv is negative (" + num(nv) + ")";
  if (begin.size() != static_cast<std::size_t>(nv) + 1) {
    return "factor_begin has " + num(begin.size()) +
           " offsets, expected nv + 1 = " + num(static_cast<long long>(nv) + 1);
  }
  if (begin.front() != 0) return "factor_begin[0] is " + num(begin.front()) + ", expected 0";
  if (begin.back() != static_cast<int>(ancestors.size())) {
    return "factor_begin[nv] is " + num(begin.back()) + ", expected the " + num(ancestors.size()) +
           " entries of factor_ancestors";
  }
  for (int k = 0; k < nv; ++k) {
    if (begin[k + 1] < begin[k]) {
      return "factor_begin decreases at coordinate " + num(k) + " (" + num(begin[k]) + " > " +
             num(begin[k + 1]) + ")";
    }
  }
  for (int k = 0; k < nv; ++k) {
    const int end = begin[k + 1];
    for (int p = begin[k]; p < end; ++p) {
      const int a = ancestors[p];
      if (a < 0 || a >= k) {
        return "coordinate " + num(k) + " lists ancestor " + num(a) +
               ", not a coordinate before it";
      }
      // a's chain must be k's chain after p, entry for entry: the factorisation's inner loop
      // writes a's entries at the offsets of k's.
      if (begin[a + 1] - begin[a] != end - (p + 1)) {
        return "ancestor " + num(a) + " of coordinate " + num(k) + " has " +
               num(begin[a + 1] - begin[a]) + " ancestors, but " + num(k) + " lists " +
               num(end - (p + 1)) + " after it";
      }
      for (int r = p + 1; r < end; ++r) {
        if (ancestors[begin[a] + (r - p - 1)] != ancestors[r]) {
          return "the ancestors of " + num(a) + " differ from those coordinate " + num(k) +
                 " lists after it";
        }
      }
    }
  }
  return {};
}

void SolveMassMatrix(const Model& model, const Workspace& ws, Eigen::Ref<Eigen::MatrixXd> B) {
  if (!model.has_tree_sparse_mass_matrix()) {
    ws.M_llt.solveInPlace(B);
    return;
  }
  const int n = model.nv();
  const int* const chain = ws.factor_ancestors.data();
  const int* const begin = ws.factor_begin.data();
  const double* const d = ws.factor_d.data();
  const double* const l = ws.factor_l.data();
  for (int c = 0; c < B.cols(); ++c) {
    auto x = B.col(c);
    // Lᵀ y = b (leaves to root), then D z = y, then L x = z (root to leaves).
    // A zero x(k) changes nothing (a Jacobian column is zero on the coordinates past its body).
    for (int k = n - 1; k >= 0; --k) {
      const double xk = x(k);
      if (xk == 0.0) continue;
      for (int p = begin[k]; p < begin[k + 1]; ++p) x(chain[p]) -= l[p] * xk;
    }
    for (int k = 0; k < n; ++k) x(k) /= d[k];
    for (int k = 0; k < n; ++k) {
      double xk = x(k);
      for (int p = begin[k]; p < begin[k + 1]; ++p) xk -= l[p] * x(chain[p]);
      x(k) = xk;
    }
  }
}

double InverseQuadraticForm(const Model& model, const Workspace& ws,
                            const Eigen::Ref<const Eigen::VectorXd>& j,
                            Eigen::Ref<Eigen::VectorXd> y) {
  y = j;
  if (!model.has_tree_sparse_mass_matrix()) {
    ws.M_llt.matrixL().solveInPlace(y);
    return y.squaredNorm();
  }
  const int* const chain = ws.factor_ancestors.data();
  const int* const begin = ws.factor_begin.data();
  const double* const d = ws.factor_d.data();
  const double* const l = ws.factor_l.data();
  double sum = 0.0;
  // Lᵀ y = j from the leaves to the root: y(k) is final once every descendant of k is done.
  for (int k = model.nv() - 1; k >= 0; --k) {
    const double yk = y(k);
    if (yk == 0.0) continue;
    sum += yk * yk / d[k];
    for (int p = begin[k]; p < begin[k + 1]; ++p) y(chain[p]) -= l[p] * yk;
  }
  return sum;
}

double PotentialEnergy(const Model& model, const Workspace& ws) {
  double V = 0.0;
  for (int b = 0; b < model.num_bodies(); ++b) V -= model.gravity_W().dot(ws.h_W[b]);
  return V;
}

double KineticEnergy(const Workspace& ws, const Eigen::Ref<const Eigen::VectorXd>& v) {
  return 0.5 * v.dot(ws.M * v);
}

Vector3d CenterOfMass(const Model& model, const Workspace& ws) {
  Vector3d h = Vector3d::Zero();
  double m = 0.0;
  for (int b = 0; b < model.num_bodies(); ++b) {
    h += ws.h_W[b];
    m += ws.mass[b];
  }
  return m > 0.0 ? Vector3d(h / m) : Vector3d::Zero();
}

}  // namespace rwbc::core
