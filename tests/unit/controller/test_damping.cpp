#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <random>

#include "rwbc/core/damping.hpp"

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

TEST(Damping, SingularInverseInertiaStaysFinite) {
  // Λ⁻¹ of rank 5 (a kinematic singularity): the regularised design stays finite and bounded.
  Matrix6d Lambda_inv = Matrix6d::Identity();
  Lambda_inv(2, 2) = 0.0;
  const Matrix6d K = 500.0 * Matrix6d::Identity();
  DampingDesign6 design;
  Matrix6d D;
  ASSERT_TRUE(design.ComputeFromInverseInertia(K, Lambda_inv, 1e-4, 0.7, D));
  EXPECT_TRUE(D.allFinite());
  EXPECT_NEAR(D(2, 2), 2.0 * 0.7 * std::sqrt(500.0 / 1e-4), 1e-6 * D(2, 2));
  EXPECT_NEAR(D(0, 0), 2.0 * 0.7 * std::sqrt(500.0 / (1.0 + 1e-4)), 1e-9);
}

TEST(Damping, OneDimensional) {
  // λ = 1/(j M⁻¹ jᵀ) = 2 kg, k = 200 N/m → D = 2 ζ √(400) = 28 Ns/m at ζ = 0.7.
  EXPECT_NEAR(DampingDesign1(200.0, 0.5, 0.7), 28.0, 1e-12);
  EXPECT_TRUE(std::isfinite(DampingDesign1(200.0, 0.0, 0.7)));
  EXPECT_EQ(DampingDesign1(0.0, 0.5, 0.7), 0.0);
}

}  // namespace
}  // namespace rwbc::core
