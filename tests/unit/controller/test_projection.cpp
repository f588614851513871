#include <gtest/gtest.h>

#include <Eigen/LU>
#include <algorithm>
#include <random>

#include "rwbc/core/common/projection.hpp"

namespace rwbc::core {
namespace {

constexpr int kN = 20;

struct Problem {
  Eigen::MatrixXd M;
  Eigen::LLT<Eigen::MatrixXd> llt;
  Matrix12Xd J;
};

Problem MakeProblem(unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  Problem p;
  Eigen::MatrixXd A(kN, kN);
  for (int i = 0; i < kN * kN; ++i) A(i / kN, i % kN) = n(rng);
  p.M = A * A.transpose() + 0.5 * Eigen::MatrixXd::Identity(kN, kN);
  p.llt.compute(p.M);
  p.J = Matrix12Xd(kMaxTaskRows, kN);
  for (int i = 0; i < kMaxTaskRows * kN; ++i) p.J(i / kN, i % kN) = n(rng);
  return p;
}

Eigen::MatrixXd Dense(const TaskSpaceProjector& P) {
  Eigen::MatrixXd N = Eigen::MatrixXd::Identity(kN, kN);
  for (int c = 0; c < kN; ++c) {
    Eigen::VectorXd col = N.col(c);
    P.Apply(col);
    N.col(c) = col;
  }
  return N;
}

TEST(Projection, DynamicallyConsistentLevel2CausesNoTaskAcceleration) {
  const Problem p = MakeProblem(3);
  TaskSpaceProjector P(kN);
  ASSERT_TRUE(P.Update(p.J, p.llt, ProjectorType::kDynamicallyConsistent, 0.0));
  std::mt19937 rng(5);
  std::normal_distribution<double> n(0.0, 10.0);
  for (int trial = 0; trial < 10; ++trial) {
    Eigen::VectorXd tau(kN);
    for (int i = 0; i < kN; ++i) tau(i) = n(rng);
    Eigen::VectorXd projected = tau;
    P.Apply(projected);
    const Eigen::VectorXd acc = p.J * p.llt.solve(projected);
    EXPECT_LT(acc.norm(), 1e-9 * tau.norm());
  }
  // Nᵀ is the transpose of N.
  const Eigen::MatrixXd N = Dense(P);
  Eigen::VectorXd v = Eigen::VectorXd::LinSpaced(kN, -1.0, 1.0);
  const Eigen::VectorXd expected = N.transpose() * v;
  P.ApplyTranspose(v);
  EXPECT_LT((v - expected).norm(), 1e-10);
  // A projector: N² = N.
  EXPECT_LT((N * N - N).norm(), 1e-8);
}

TEST(Projection, StaticRemovesTheRowSpace) {
  const Problem p = MakeProblem(4);
  TaskSpaceProjector P(kN);
  ASSERT_TRUE(P.Update(p.J, p.llt, ProjectorType::kStatic, 0.0));
  const Eigen::MatrixXd N = Dense(P);
  EXPECT_LT((N * p.J.transpose()).norm(), 1e-9);
  EXPECT_LT((N - N.transpose()).norm(), 1e-9);
}

TEST(Projection, ZeroRowsAreDecoupled) {
  Problem p = MakeProblem(6);
  p.J.bottomRows<6>().setZero();  // one TCP only
  TaskSpaceProjector P(kN);
  ASSERT_TRUE(P.Update(p.J, p.llt, ProjectorType::kDynamicallyConsistent, 0.0));
  const Eigen::MatrixXd N = Dense(P);
  const Eigen::MatrixXd J6 = p.J.topRows<6>();
  const Eigen::MatrixXd MinvJT = p.llt.solve(J6.transpose());
  const Eigen::MatrixXd expected = Eigen::MatrixXd::Identity(kN, kN) -
                                   J6.transpose() * (J6 * MinvJT).inverse() * MinvJT.transpose();
  EXPECT_LT((N - expected).norm(), 1e-9);
}

// A TCP's weight activates its rows: weights 1 give the full projector, a weight 0 the
// projector of the other TCP alone (its arm goes to level 2), continuous in between, and Nᵀ
// stays the transpose of N.
TEST(Projection, TaskWeightsActivateTheirRowsContinuously) {
  const Problem p = MakeProblem(8);
  using Vector12d = Eigen::Matrix<double, kMaxTaskRows, 1>;
  const auto dense = [&](const Vector12d& a) {
    TaskSpaceProjector P(kN);
    EXPECT_TRUE(P.UpdateWithMinvJT(p.J, p.llt.solve(p.J.transpose()),
                                   ProjectorType::kDynamicallyConsistent, 0.0, a));
    return Dense(P);
  };
  TaskSpaceProjector full(kN);
  ASSERT_TRUE(full.Update(p.J, p.llt, ProjectorType::kDynamicallyConsistent, 0.0));
  EXPECT_LT((dense(Vector12d::Ones()) - Dense(full)).norm(), 1e-9);

  Problem right_only = p;
  right_only.J.bottomRows<6>().setZero();
  TaskSpaceProjector right(kN);
  ASSERT_TRUE(right.Update(right_only.J, p.llt, ProjectorType::kDynamicallyConsistent, 0.0));
  Vector12d a = Vector12d::Ones();
  a.tail<6>().setZero();
  const Eigen::MatrixXd N_off = dense(a);
  EXPECT_LT((N_off - Dense(right)).norm(), 1e-9);

  // Continuous, with no jump anywhere in [0, 1]: the largest change between neighbouring
  // weights shrinks with the grid (a jump would not).
  const auto largest_step = [&](int steps) {
    double largest = 0.0;
    Vector12d w = a;
    Eigen::MatrixXd previous = N_off;
    for (int k = 1; k <= steps; ++k) {
      w.tail<6>().setConstant(static_cast<double>(k) / steps);
      const Eigen::MatrixXd N = dense(w);
      largest = std::max(largest, (N - previous).norm());
      previous = N;
    }
    EXPECT_LT((previous - Dense(full)).norm(), 1e-9);
    return largest;
  };
  const double coarse = largest_step(100);
  const double fine = largest_step(1000);
  EXPECT_GT(coarse, 0.0);
  EXPECT_LT(fine, 0.2 * coarse) << "coarse " << coarse << ", fine " << fine;

  a.tail<6>().setConstant(0.3);
  TaskSpaceProjector P(kN);
  ASSERT_TRUE(P.UpdateWithMinvJT(p.J, p.llt.solve(p.J.transpose()),
                                 ProjectorType::kDynamicallyConsistent, 0.0, a));
  const Eigen::MatrixXd N = Dense(P);
  Eigen::VectorXd v = Eigen::VectorXd::LinSpaced(kN, -1.0, 1.0);
  const Eigen::VectorXd expected = N.transpose() * v;
  P.ApplyTranspose(v);
  EXPECT_LT((v - expected).norm(), 1e-10);
}

// With the caller's G = J M̃⁻¹ Jᵀ the projector is the one it computes itself; for the static
// projector the caller's G is not J M̃⁻¹ Jᵀ and is ignored.
TEST(Projection, TheCallersProductsGiveTheSameProjector) {
  const Problem p = MakeProblem(9);
  Eigen::Matrix<double, kMaxTaskRows, 1> a = Eigen::Matrix<double, kMaxTaskRows, 1>::Ones();
  a.tail<6>().setConstant(0.4);
  const MatrixX12d Minv_JT = p.llt.solve(p.J.transpose());
  const Matrix12d G = p.J * Minv_JT;
  for (ProjectorType type : {ProjectorType::kDynamicallyConsistent, ProjectorType::kStatic}) {
    TaskSpaceProjector own(kN);
    TaskSpaceProjector given(kN);
    ASSERT_TRUE(own.UpdateWithMinvJT(p.J, Minv_JT, type, 1e-4, a));
    ASSERT_TRUE(given.UpdateWithProducts(p.J, Minv_JT, G, type, 1e-4, a));
    EXPECT_LT((Dense(own) - Dense(given)).norm(), 1e-12);
    EXPECT_LT((own.Lambda_inv() - given.Lambda_inv()).norm(), 1e-12);
  }
}

Eigen::MatrixXd DenseContinuous(ContinuousProjector& C) {
  Eigen::MatrixXd N = Eigen::MatrixXd::Identity(kN, kN);
  for (int c = 0; c < kN; ++c) {
    Eigen::VectorXd col = N.col(c);
    C.Apply(col);
    N.col(c) = col;
  }
  return N;
}

TEST(Projection, ContinuousProjectorIdentityFullAndContinuous) {
  const Problem p = MakeProblem(8);
  const int k = 4;
  const Eigen::MatrixXd JcT = p.J.topRows(k).transpose();
  const Eigen::MatrixXd Minv_JcT = p.llt.solve(JcT);
  ContinuousProjector C(kN, 8);

  // a = 0: identity.
  ASSERT_TRUE(C.Update(JcT, Minv_JcT, Eigen::VectorXd::Zero(k)));
  EXPECT_LT((DenseContinuous(C) - Eigen::MatrixXd::Identity(kN, kN)).norm(), 1e-14);

  // a = 1: the full dynamically consistent projector; no acceleration of the rows.
  ASSERT_TRUE(C.Update(JcT, Minv_JcT, Eigen::VectorXd::Ones(k)));
  const Eigen::MatrixXd N1 = DenseContinuous(C);
  const Eigen::MatrixXd full = Eigen::MatrixXd::Identity(kN, kN) -
                               JcT * (JcT.transpose() * Minv_JcT).inverse() * Minv_JcT.transpose();
  EXPECT_LT((N1 - full).norm(), 1e-9);
  EXPECT_LT((JcT.transpose() * p.llt.solve(N1)).norm(), 1e-9);

  // Continuous in a: small steps in one activation give small changes, across [0, 1].
  Eigen::VectorXd a = Eigen::VectorXd::Constant(k, 0.6);
  Eigen::MatrixXd previous;
  double max_jump = 0.0;
  for (int i = 0; i <= 1000; ++i) {
    a(2) = i / 1000.0;
    ASSERT_TRUE(C.Update(JcT, Minv_JcT, a));
    const Eigen::MatrixXd N = DenseContinuous(C);
    if (i > 0) max_jump = std::max(max_jump, (N - previous).norm());
    previous = N;
  }
  EXPECT_LT(max_jump, 0.05);

  // A row entering with a = 0 changes nothing (no jump when the active set grows).
  Eigen::VectorXd a3(3);
  a3 << 0.3, 0.8, 1.0;
  ASSERT_TRUE(C.Update(JcT.leftCols(3), Minv_JcT.leftCols(3), a3));
  const Eigen::MatrixXd without = DenseContinuous(C);
  Eigen::VectorXd a4(4);
  a4 << 0.3, 0.8, 1.0, 1e-12;
  ASSERT_TRUE(C.Update(JcT, Minv_JcT, a4));
  EXPECT_LT((DenseContinuous(C) - without).norm(), 1e-9);
}

TEST(Projection, ContinuousSingleRowMatchesClosedForm) {
  const Problem p = MakeProblem(9);
  const Eigen::MatrixXd jT = p.J.topRows(1).transpose();
  const Eigen::MatrixXd Minv_jT = p.llt.solve(jT);
  ContinuousProjector C(kN, 2);
  const double a = 0.4;
  Eigen::VectorXd av(1);
  av << a;
  ASSERT_TRUE(C.Update(jT, Minv_jT, av));
  const double abar = a * a / (a * a - a + 1.0);
  const Eigen::MatrixXd expected =
      Eigen::MatrixXd::Identity(kN, kN) -
      abar * jT * Minv_jT.transpose() / (jT.col(0).dot(Minv_jT.col(0)));
  EXPECT_LT((DenseContinuous(C) - expected).norm(), 1e-10);
}

// Row by row (end-stop and manipulability rows from different tasks) equals the block Update; a
// zero row (∇m at m = 0) is dropped instead of making B singular; scaling a row (∇m has units)
// leaves N_c unchanged.
TEST(Projection, ContinuousRowByRowMatchesBlockUpdate) {
  const Problem p = MakeProblem(11);
  const int k = 3;
  const Eigen::MatrixXd JcT = p.J.topRows(k).transpose();
  const Eigen::MatrixXd Minv_JcT = p.llt.solve(JcT);
  Eigen::VectorXd a(k);
  a << 0.2, 0.7, 1.0;
  ContinuousProjector block(kN, 8);
  ASSERT_TRUE(block.Update(JcT, Minv_JcT, a));
  const Eigen::MatrixXd expected = DenseContinuous(block);

  ContinuousProjector rows(kN, 8);
  rows.Clear();
  for (int i = 0; i < k; ++i) EXPECT_TRUE(rows.AddRow(JcT.col(i), Minv_JcT.col(i), a(i)));
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(kN);
  EXPECT_FALSE(rows.AddRow(zero, zero, 1.0));
  EXPECT_FALSE(rows.AddRow(JcT.col(0), Minv_JcT.col(0), 0.0));
  ASSERT_TRUE(rows.Factorize());
  EXPECT_EQ(rows.rows(), k);
  EXPECT_LT((DenseContinuous(rows) - expected).norm(), 1e-12);

  rows.Clear();
  for (int i = 0; i < k; ++i) {
    const double scale = i == 1 ? 1e-4 : 1.0;
    EXPECT_TRUE(rows.AddRow(scale * JcT.col(i), scale * Minv_JcT.col(i), a(i)));
  }
  ASSERT_TRUE(rows.Factorize());
  EXPECT_LT((DenseContinuous(rows) - expected).norm(), 1e-9);
}

}  // namespace
}  // namespace rwbc::core
