#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <random>

#include "rwbc/core/common/damping.hpp"

namespace rwbc::core {
namespace {

Matrix6d RandomSpd(std::mt19937& rng, double scale, double floor) {
  std::normal_distribution<double> n(0.0, 1.0);
  Matrix6d A;
  for (int i = 0; i < 36; ++i) A(i / 6, i % 6) = n(rng);
  return scale * (A * A.transpose()) + floor * Matrix6d::Identity();
}

// Modal damping ratios of Λ ẍ + D ẋ + K x = 0 from the eigenvalues of the first-order system.
Eigen::VectorXd ModalDampingRatios(const Matrix6d& Lambda, const Matrix6d& D, const Matrix6d& K) {
  Eigen::Matrix<double, 12, 12> A = Eigen::Matrix<double, 12, 12>::Zero();
  const Matrix6d Li = Lambda.inverse();
  A.topRightCorner<6, 6>().setIdentity();
  A.bottomLeftCorner<6, 6>() = -Li * K;
  A.bottomRightCorner<6, 6>() = -Li * D;
  Eigen::EigenSolver<Eigen::Matrix<double, 12, 12>> es(A);
  Eigen::VectorXd zeta(12);
  for (int i = 0; i < 12; ++i) {
    const std::complex<double> s = es.eigenvalues()(i);
    zeta(i) = -s.real() / std::abs(s);
  }
  return zeta;
}

TEST(Damping, ModalRatiosEqualZeta6D) {
  std::mt19937 rng(7);
  DampingDesign6 design;
  for (int trial = 0; trial < 20; ++trial) {
    const Matrix6d Lambda = RandomSpd(rng, 2.0, 0.1);
    const Matrix6d K = RandomSpd(rng, 300.0, 1.0);
    for (double zeta : {0.1, 0.7, 0.95}) {
      Matrix6d D;
      ASSERT_TRUE(design.Compute(K, Lambda, zeta, D));
      EXPECT_LT((D - D.transpose()).norm(), 1e-9 * D.norm());
      const Eigen::VectorXd ratios = ModalDampingRatios(Lambda, D, K);
      for (int i = 0; i < 12; ++i) EXPECT_NEAR(ratios(i), zeta, 1e-6) << "trial " << trial;
    }
  }
}

TEST(Damping, SquareRootAndRegularisedFormsAgree) {
  std::mt19937 rng(11);
  DampingDesign6 design;
  for (int trial = 0; trial < 10; ++trial) {
    const Matrix6d Lambda = RandomSpd(rng, 1.0, 0.5);
    const Matrix6d K = RandomSpd(rng, 100.0, 5.0);
    const Matrix6d Lambda_inv = Lambda.inverse();
    Matrix6d D0, D1, D2;
    ASSERT_TRUE(design.Compute(K, Lambda, 0.7, D0));
    ASSERT_TRUE(design.ComputeSquareRootForm(K, Lambda_inv, 0.7, D1));
    ASSERT_TRUE(design.ComputeFromInverseInertia(K, Lambda_inv, 0.0, 0.7, D2));
    EXPECT_LT((D0 - D1).norm(), 1e-8 * D0.norm());
    EXPECT_LT((D0 - D2).norm(), 1e-8 * D0.norm());
  }
}

// Λ⁻¹ = diag(1, 1, 0, 1, 1, 1) (rank 5, a kinematic singularity), K = 500 I, ε² = 1e-4, ζ = 0.7:
// the regularised design stays finite, bounded by the inertia 1/ε² in the singular direction.
Matrix6d SingularInverseInertia() {
  Matrix6d Lambda_inv = Matrix6d::Identity();
  Lambda_inv(2, 2) = 0.0;
  return Lambda_inv;
}
void ExpectSingularDesign(const Matrix6d& D) {
  EXPECT_TRUE(D.allFinite());
  EXPECT_NEAR(D(2, 2), 2.0 * 0.7 * std::sqrt(500.0 / 1e-4), 1e-6 * D(2, 2));
  EXPECT_NEAR(D(0, 0), 2.0 * 0.7 * std::sqrt(500.0 / (1.0 + 1e-4)), 1e-9);
}

TEST(Damping, SingularInverseInertiaStaysFinite) {
  DampingDesign6 design;
  Matrix6d D;
  ASSERT_TRUE(design.ComputeFromInverseInertia(500.0 * Matrix6d::Identity(),
                                               SingularInverseInertia(), 1e-4, 0.7, D));
  ExpectSingularDesign(D);
}

// The design for K = diag(k) with half of k zero: no damping on the modes without stiffness, and
// on the stiff block the 3-D design with that block of Λ⁻¹ + ε² I (the inertia its subspace sees).
Matrix6d BlockDesign(const Eigen::Matrix<double, 6, 1>& k, const Matrix6d& Lambda_inv, double eps2,
                     double zeta, int offset) {
  Eigen::Matrix3d G = Lambda_inv.block<3, 3>(offset, offset);
  G.diagonal().array() += eps2;
  const Eigen::Vector3d kh = k.segment<3>(offset).cwiseSqrt();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(kh.asDiagonal() * G * kh.asDiagonal());
  const Eigen::Matrix3d W = es.eigenvectors().transpose() * kh.asDiagonal();
  Matrix6d D = Matrix6d::Zero();
  D.block<3, 3>(offset, offset) =
      W.transpose() * (2.0 * zeta * es.eigenvalues().cwiseSqrt().cwiseInverse()).asDiagonal() * W;
  return D;
}

TEST(Damping, DiagonalStiffnessFormAgreesWithTheRegularisedForm) {
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> stiffness(10.0, 3000.0);
  DampingDesign6 design;
  DampingDesign6 reference;
  for (int trial = 0; trial < 20; ++trial) {
    const Matrix6d Lambda_inv = RandomSpd(rng, 1.0, 0.01);
    Eigen::Matrix<double, 6, 1> k;
    for (int i = 0; i < 6; ++i) k(i) = stiffness(rng);
    const int zero_block = trial % 4 == 1 ? 3 : (trial % 4 == 2 ? 0 : -1);
    if (zero_block >= 0) k.segment<3>(zero_block).setZero();
    for (double eps2 : {0.0, 1e-3}) {
      Matrix6d D, D_ref;
      ASSERT_TRUE(design.ComputeDiagonalStiffness(k, Lambda_inv, eps2, 0.7, D));
      ASSERT_TRUE(reference.ComputeFromInverseInertia(Matrix6d(k.asDiagonal()), Lambda_inv, eps2,
                                                      0.7, D_ref));
      EXPECT_LT((D - D.transpose()).norm(), 1e-12 * D.norm());
      if (zero_block < 0) {
        EXPECT_LT((D - D_ref).norm(), 1e-8 * D_ref.norm()) << "trial " << trial;
      } else {
        // Against the exact block design this form is at rounding level; the generalised
        // eigen-solver of ComputeFromInverseInertia lost up to 1.4e-6 (relative) here.
        const Matrix6d D_block = BlockDesign(k, Lambda_inv, eps2, 0.7, 3 - zero_block);
        EXPECT_LT((D - D_block).norm(), 1e-12 * D_block.norm()) << "trial " << trial;
        EXPECT_LT((D_ref - D_block).norm(), 1e-5 * D_block.norm()) << "trial " << trial;
      }
      // The same arguments again give the same matrix (the kept result).
      Matrix6d D_again = Matrix6d::Constant(1.0);
      ASSERT_TRUE(design.ComputeDiagonalStiffness(k, Lambda_inv, eps2, 0.7, D_again));
      EXPECT_EQ(D_again, D);
    }
  }
}

TEST(Damping, DiagonalStiffnessFormAtASingularity) {
  const Matrix6d Lambda_inv = SingularInverseInertia();
  DampingDesign6 design;
  Matrix6d D;
  ASSERT_TRUE(design.ComputeDiagonalStiffness(Eigen::Matrix<double, 6, 1>::Constant(500.0),
                                              Lambda_inv, 1e-4, 0.7, D));
  ExpectSingularDesign(D);
  // No stiffness at all: no damping.
  ASSERT_TRUE(design.ComputeDiagonalStiffness(Eigen::Matrix<double, 6, 1>::Zero(), Lambda_inv, 1e-4,
                                              0.7, D));
  EXPECT_EQ(D, Matrix6d::Zero());
}

TEST(Damping, OneDimensional) {
  // λ = 1/(j M⁻¹ jᵀ) = 2 kg, k = 200 N/m → D = 2 ζ √(400) = 28 Ns/m at ζ = 0.7.
  EXPECT_NEAR(DampingDesign1(200.0, 0.5, 0.7), 28.0, 1e-12);
  EXPECT_TRUE(std::isfinite(DampingDesign1(200.0, 0.0, 0.7)));
  EXPECT_EQ(DampingDesign1(0.0, 0.5, 0.7), 0.0);
}

}  // namespace
}  // namespace rwbc::core
