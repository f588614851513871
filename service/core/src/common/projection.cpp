#include "rwbc/core/common/projection.hpp"

#include <cmath>

namespace rwbc::core {

TaskSpaceProjector::TaskSpaceProjector(int n)
    : J_(Matrix12Xd::Zero(kMaxTaskRows, n)), Minv_JT_(MatrixX12d::Zero(n, kMaxTaskRows)) {
  // Eigen leaves a solver's status unset until compute(); copying it unset is UB.
  Lambda_ldlt_.compute(Matrix12d::Identity());
}

bool TaskSpaceProjector::Update(const Eigen::Ref<const Matrix12Xd>& J,
                                const Eigen::LLT<Eigen::MatrixXd>& Mt_llt, ProjectorType type,
                                double eps2) noexcept {
  Minv_JT_ = J.transpose();
  // Control law §3: M̃⁻¹ Jᵀ.
  if (type == ProjectorType::kDynamicallyConsistent) Mt_llt.solveInPlace(Minv_JT_);
  return UpdateWithMinvJT(J, Minv_JT_, type, eps2);
}

bool TaskSpaceProjector::UpdateWithMinvJT(const Eigen::Ref<const Matrix12Xd>& J,
                                          const Eigen::Ref<const MatrixX12d>& Minv_JT,
                                          ProjectorType type, double eps2) noexcept {
  return UpdateWithMinvJT(J, Minv_JT, type, eps2, Eigen::Matrix<double, kMaxTaskRows, 1>::Ones());
}

bool TaskSpaceProjector::UpdateWithMinvJT(
    const Eigen::Ref<const Matrix12Xd>& J, const Eigen::Ref<const MatrixX12d>& Minv_JT,
    ProjectorType type, double eps2, const Eigen::Matrix<double, kMaxTaskRows, 1>& a) noexcept {
  type_ = type;
  a_ = a.cwiseMax(0.0).cwiseMin(1.0);
  valid_ = false;
  if (type == ProjectorType::kNone) return true;
  J_ = J;
  if (type == ProjectorType::kStatic) {
    Minv_JT_ = J.transpose();
  } else if (Minv_JT.data() != Minv_JT_.data()) {
    Minv_JT_ = Minv_JT;
  }
  G_.noalias() = J_ * Minv_JT_;
  return Factorize(eps2);
}

bool TaskSpaceProjector::UpdateWithProducts(
    const Eigen::Ref<const Matrix12Xd>& J, const Eigen::Ref<const MatrixX12d>& Minv_JT,
    const Matrix12d& G, ProjectorType type, double eps2,
    const Eigen::Matrix<double, kMaxTaskRows, 1>& a) noexcept {
  if (type != ProjectorType::kDynamicallyConsistent) {
    return UpdateWithMinvJT(J, Minv_JT, type, eps2, a);
  }
  type_ = type;
  a_ = a.cwiseMax(0.0).cwiseMin(1.0);
  valid_ = false;
  J_ = J;
  if (Minv_JT.data() != Minv_JT_.data()) Minv_JT_ = Minv_JT;
  G_ = G;
  return Factorize(eps2);
}

bool TaskSpaceProjector::Factorize(double eps2) noexcept {
  // B = A G A + (I − A) diag(G) (§4 with the task weights as activations; B = G at A = I).
  Matrix12d B = a_.asDiagonal() * (0.5 * (G_ + G_.transpose())) * a_.asDiagonal();
  for (int r = 0; r < kMaxTaskRows; ++r) {
    if (J_.row(r).squaredNorm() == 0.0) {
      B.row(r).setZero();
      B.col(r).setZero();
      B(r, r) = 1.0;
      a_(r) = 0.0;
    } else {
      B(r, r) += (1.0 - a_(r)) * G_(r, r) + eps2;
    }
  }
  Lambda_ldlt_.compute(B);
  valid_ = Lambda_ldlt_.info() == Eigen::Success && Lambda_ldlt_.isPositive();
  return valid_;
}

void TaskSpaceProjector::Apply(Eigen::Ref<Eigen::VectorXd> tau) const noexcept {
  if (!valid_) return;
  // N τ = τ − Jᵀ A B⁻¹ A (J M̃⁻¹ τ) (Λ = B⁻¹ at A = I), and J M̃⁻¹ τ = (M̃⁻¹ Jᵀ)ᵀ τ since M̃
  // is symmetric.
  const Eigen::Matrix<double, kMaxTaskRows, 1> y = a_.cwiseProduct(Minv_JT_.transpose() * tau);
  const Eigen::Matrix<double, kMaxTaskRows, 1> f = a_.cwiseProduct(Lambda_ldlt_.solve(y));
  tau.noalias() -= J_.transpose() * f;
}

void TaskSpaceProjector::ApplyTranspose(Eigen::Ref<Eigen::VectorXd> v) const noexcept {
  if (!valid_) return;
  // Nᵀ v = v − M̃⁻¹ Jᵀ A B⁻¹ A J v (Λ = B⁻¹ at A = I).
  const Eigen::Matrix<double, kMaxTaskRows, 1> y = a_.cwiseProduct(J_ * v);
  const Eigen::Matrix<double, kMaxTaskRows, 1> f = a_.cwiseProduct(Lambda_ldlt_.solve(y));
  v.noalias() -= Minv_JT_ * f;
}

ContinuousProjector::ContinuousProjector(int n, int max_rows)
    : JcT_(Eigen::MatrixXd::Zero(n, max_rows)),
      Minv_JcT_(Eigen::MatrixXd::Zero(n, max_rows)),
      L_(Eigen::MatrixXd::Zero(max_rows, max_rows)),
      diagG_(Eigen::VectorXd::Zero(max_rows)),
      y_(Eigen::VectorXd::Zero(max_rows)) {}

bool ContinuousProjector::AddRow(const Eigen::Ref<const Eigen::VectorXd>& jT,
                                 const Eigen::Ref<const Eigen::VectorXd>& Minv_jT,
                                 double a) noexcept {
  const double ai = a > 1.0 ? 1.0 : a;
  if (!(ai > 0.0) || k_ >= L_.rows() || jT.size() != JcT_.rows() || Minv_jT.size() != JcT_.rows()) {
    return false;
  }
  // A zero row (a manipulability gradient at m = 0) would make B singular and drop every row.
  const double g = jT.dot(Minv_jT);
  if (!(g > 0.0)) return false;
  // Fold A into the stored columns: Ĵᵀ = Jcᵀ A (control law §4, [chosen]).
  JcT_.col(k_) = ai * jT;
  Minv_JcT_.col(k_) = ai * Minv_jT;
  diagG_(k_) = (1.0 - ai) * g;
  ++k_;
  return true;
}

bool ContinuousProjector::Factorize() noexcept {
  // B = Ĵ M̃⁻¹ Ĵᵀ + (I − A) diag(G), factorised in place (lower Cholesky, no allocation).
  for (int i = 0; i < k_; ++i) {
    for (int j = 0; j <= i; ++j) {
      double b = JcT_.col(i).dot(Minv_JcT_.col(j));
      if (i == j) b += diagG_(i);
      for (int m = 0; m < j; ++m) b -= L_(i, m) * L_(j, m);
      if (i == j) {
        if (!(b > 1e-300)) {
          k_ = 0;
          return false;
        }
        L_(i, i) = std::sqrt(b);
      } else {
        L_(i, j) = b / L_(j, j);
      }
    }
  }
  return true;
}

bool ContinuousProjector::Update(const Eigen::Ref<const Eigen::MatrixXd>& JcT,
                                 const Eigen::Ref<const Eigen::MatrixXd>& Minv_JcT,
                                 const Eigen::Ref<const Eigen::VectorXd>& a) noexcept {
  k_ = 0;
  const int k_in = static_cast<int>(a.size());
  if (k_in > L_.rows() || JcT.cols() != k_in || Minv_JcT.cols() != k_in) return false;
  for (int i = 0; i < k_in; ++i) AddRow(JcT.col(i), Minv_JcT.col(i), a(i));
  return Factorize();
}

void ContinuousProjector::Apply(Eigen::Ref<Eigen::VectorXd> tau) noexcept {
  if (k_ == 0) return;
  // y = B⁻¹ Ĵ M̃⁻¹ τ; τ ← τ − Ĵᵀ y.
  auto y = y_.head(k_);
  y.noalias() = Minv_JcT_.leftCols(k_).transpose() * tau;
  for (int i = 0; i < k_; ++i) {
    double s = y(i);
    for (int m = 0; m < i; ++m) s -= L_(i, m) * y(m);
    y(i) = s / L_(i, i);
  }
  for (int i = k_ - 1; i >= 0; --i) {
    double s = y(i);
    for (int m = i + 1; m < k_; ++m) s -= L_(m, i) * y(m);
    y(i) = s / L_(i, i);
  }
  tau.noalias() -= JcT_.leftCols(k_) * y;
}

}  // namespace rwbc::core
