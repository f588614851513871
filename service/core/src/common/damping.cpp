#include "rwbc/core/common/damping.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>

namespace rwbc::core {

namespace {

Matrix6d Symmetrised(const Matrix6d& A) { return 0.5 * (A + A.transpose()); }

void DiagonalFallback(const Matrix6d& K, const Matrix6d& Lambda, double zeta, Matrix6d& D) {
  D.setZero();
  for (int i = 0; i < 6; ++i) {
    D(i, i) = 2.0 * zeta * std::sqrt(std::max(0.0, K(i, i)) * std::max(0.0, Lambda(i, i)));
  }
}

}  // namespace

bool DampingDesign6::Compute(const Matrix6d& K, const Matrix6d& Lambda, double zeta,
                             Matrix6d& D) noexcept {
  // Control law §1: K x = λ Λ x; Eigen normalises X so that Xᵀ Λ X = I.
  const Matrix6d Ks = Symmetrised(K);
  const Matrix6d Ls = Symmetrised(Lambda);
  gen_.compute(Ks, Ls, Eigen::ComputeEigenvectors | Eigen::Ax_lBx);
  if (gen_.info() != Eigen::Success) {
    DiagonalFallback(Ks, Ls, zeta, D);
    return false;
  }
  const Matrix6d& X = gen_.eigenvectors();
  Eigen::Matrix<double, 6, 1> d;
  for (int i = 0; i < 6; ++i) d(i) = 2.0 * zeta * std::sqrt(std::max(0.0, gen_.eigenvalues()(i)));
  const Matrix6d Q = X.transpose() * Ls;  // Λ = Qᵀ Q, K = Qᵀ diag(λ) Q
  D.noalias() = Q.transpose() * d.asDiagonal() * Q;
  return true;
}

bool DampingDesign6::ComputeFromInverseInertia(const Matrix6d& K, const Matrix6d& Lambda_inv,
                                               double eps2, double zeta, Matrix6d& D) noexcept {
  Matrix6d G = Symmetrised(Lambda_inv);
  G.diagonal().array() += eps2;
  ldlt_.compute(G);
  if (ldlt_.info() != Eigen::Success) {
    D.setZero();
    return false;
  }
  const Matrix6d Lambda = ldlt_.solve(Matrix6d::Identity());
  return Compute(K, Lambda, zeta, D);
}

bool DampingDesign6::ComputeSquareRootForm(const Matrix6d& K, const Matrix6d& Lambda_inv,
                                           double zeta, Matrix6d& D, double tiny) noexcept {
  eig_.compute(Symmetrised(K));
  if (eig_.info() != Eigen::Success) return false;
  const Eigen::Matrix<double, 6, 1> k_sqrt = eig_.eigenvalues().cwiseMax(0.0).cwiseSqrt();
  const Matrix6d K_half =
      eig_.eigenvectors() * k_sqrt.asDiagonal() * eig_.eigenvectors().transpose();
  const Matrix6d S = Symmetrised(K_half * Lambda_inv * K_half);
  eig_.compute(S);
  if (eig_.info() != Eigen::Success) return false;
  Eigen::Matrix<double, 6, 1> s_inv_sqrt;
  for (int i = 0; i < 6; ++i) {
    const double s = eig_.eigenvalues()(i);
    s_inv_sqrt(i) = s > tiny ? 1.0 / std::sqrt(s) : 0.0;
  }
  const Matrix6d S_inv_half =
      eig_.eigenvectors() * s_inv_sqrt.asDiagonal() * eig_.eigenvectors().transpose();
  D.noalias() = 2.0 * zeta * K_half * S_inv_half * K_half;
  return true;
}

bool DampingDesign6::ComputeDiagonalStiffness(const Eigen::Matrix<double, 6, 1>& k,
                                              const Matrix6d& Lambda_inv, double eps2, double zeta,
                                              Matrix6d& D) noexcept {
  if (k == last_k_ && Lambda_inv == last_Lambda_inv_ && eps2 == last_eps2_ && zeta == last_zeta_) {
    D = last_D_;
    return last_ok_;
  }
  last_k_ = k;
  last_Lambda_inv_ = Lambda_inv;
  last_eps2_ = eps2;
  last_zeta_ = zeta;
  // S = K^{1/2} (Λ⁻¹ + ε² I) K^{1/2}: with K diagonal a scaling of rows and columns.
  const Eigen::Matrix<double, 6, 1> k_half = k.cwiseMax(0.0).cwiseSqrt();
  Matrix6d G = Symmetrised(Lambda_inv);
  G.diagonal().array() += eps2;
  const Matrix6d S = k_half.asDiagonal() * G * k_half.asDiagonal();
  eig_.compute(S);
  if (eig_.info() != Eigen::Success) {
    D.setZero();
    for (int i = 0; i < 6; ++i) {
      const double g = G(i, i);
      D(i, i) = g > 0.0 ? 2.0 * zeta * k_half(i) / std::sqrt(g) : 0.0;
    }
    last_D_ = D;
    last_ok_ = false;
    return false;
  }
  // Eigenvalues ascend; those below a relative threshold belong to modes without stiffness.
  const double s_max = eig_.eigenvalues()(5);
  const double tiny = 1e-12 * s_max;
  Eigen::Matrix<double, 6, 1> s_inv_sqrt;
  for (int i = 0; i < 6; ++i) {
    const double s = eig_.eigenvalues()(i);
    s_inv_sqrt(i) = s > tiny && s > 0.0 ? 2.0 * zeta / std::sqrt(s) : 0.0;
  }
  // D = K^{1/2} V diag(2ζ / √s) Vᵀ K^{1/2} = Wᵀ diag(2ζ / √s) W with W = Vᵀ K^{1/2}.
  const Matrix6d W = eig_.eigenvectors().transpose() * k_half.asDiagonal();
  D.noalias() = W.transpose() * s_inv_sqrt.asDiagonal() * W;
  last_D_ = D;
  last_ok_ = true;
  return true;
}

bool DampingDesignN::Compute(const VectorMax& k, const MatrixMax& Lambda_inv, double eps2,
                             double zeta, MatrixMax& D) noexcept {
  const auto m = k.size();
  if (m < 1 || m > kMaxRows || Lambda_inv.rows() != m || Lambda_inv.cols() != m) {
    D.setZero(std::clamp<Eigen::Index>(m, 0, kMaxRows), std::clamp<Eigen::Index>(m, 0, kMaxRows));
    return false;
  }
  // S = K^{1/2} (Λ⁻¹ + ε² I) K^{1/2}: with K diagonal a scaling of rows and columns.
  k_half_ = k.cwiseMax(0.0).cwiseSqrt();
  W_ = 0.5 * (Lambda_inv + Lambda_inv.transpose());
  W_.diagonal().array() += eps2;
  S_.noalias() = k_half_.asDiagonal() * W_ * k_half_.asDiagonal();
  eig_.compute(S_);
  D.setZero(m, m);
  if (eig_.info() != Eigen::Success) {
    for (Eigen::Index i = 0; i < m; ++i) {
      const double g = Lambda_inv(i, i) + eps2;
      D(i, i) = g > 0.0 ? 2.0 * zeta * k_half_(i) / std::sqrt(g) : 0.0;
    }
    return false;
  }
  // Eigenvalues ascend; those below a relative threshold belong to modes without stiffness (or
  // without motion), which get no damping, as in DampingDesign6::ComputeDiagonalStiffness.
  const double s_max = eig_.eigenvalues()(m - 1);
  const double tiny = 1e-12 * s_max;
  s_inv_sqrt_.resize(m);
  for (Eigen::Index i = 0; i < m; ++i) {
    const double s = eig_.eigenvalues()(i);
    s_inv_sqrt_(i) = s > tiny && s > 0.0 ? 2.0 * zeta / std::sqrt(s) : 0.0;
  }
  // D = K^{1/2} V diag(2ζ / √s) Vᵀ K^{1/2} = Wᵀ diag(2ζ / √s) W with W = Vᵀ K^{1/2}.
  W_.noalias() = eig_.eigenvectors().transpose() * k_half_.asDiagonal();
  D.noalias() = W_.transpose() * s_inv_sqrt_.asDiagonal() * W_;
  return true;
}

double DampingDesign1(double k, double j_Minv_jT, double zeta, double floor) noexcept {
  // Control law §1, one-dimensional case.
  const double lambda = 1.0 / std::max(j_Minv_jT, floor);
  return 2.0 * zeta * std::sqrt(lambda * std::max(0.0, k));
}

}  // namespace rwbc::core
