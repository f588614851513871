// Consistency of the rigid-body algorithms: finite differences of every frame Jacobian and of
// J̇q̇, M symmetric positive definite, CRBA = RNEA unit-acceleration columns, g = ∇V,
// Ṁ − 2C skew-symmetric with C consistent with RNEA's C q̇, and no allocation on any of them.

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <random>

#include "alloc_guard.hpp"
#include "rwbc/core/model/algorithms.hpp"
#include "test_util.hpp"

namespace rwbc::core {
namespace {

using test::RandomConfiguration;
using test::RandomVector;

struct NamedModel {
  std::string label;
  std::string path;
  ModelOptions options;
  bool third_party{false};  ///< one of the shared models (skipped when absent)
};
void PrintTo(const NamedModel& m, std::ostream* os) { *os << m.label; }

std::vector<NamedModel> Models() {
  std::vector<NamedModel> out;
  out.push_back({"justin_controller", test::JustinUrdf(), test::JustinControllerOptions()});
  out.push_back({"justin_full", test::JustinUrdf(), {}});
  for (const std::string& f : test::SharedModelFiles()) {
    out.push_back({f, test::SharedModel(f), {}, true});
  }
  return out;
}

class Dynamics : public ::testing::TestWithParam<NamedModel> {
 protected:
  void SetUp() override {
    if (GetParam().third_party) RWBC_SKIP_WITHOUT_SHARED_MODELS();
    model_ = std::make_unique<Model>(Model::FromUrdfFile(GetParam().path, GetParam().options));
    ws_ = std::make_unique<Workspace>(*model_);
  }
  std::unique_ptr<Model> model_;
  std::unique_ptr<Workspace> ws_;
  std::mt19937 rng_{20261212};
};

Eigen::Vector3d RotationLog(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

TEST_P(Dynamics, FrameJacobiansMatchFiniteDifferences) {
  const Model& m = *model_;
  Workspace ws_plus(m), ws_minus(m);
  const double h = 1e-6;
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::VectorXd q = RandomConfiguration(m, rng_);
    ForwardKinematics(m, *ws_, q);
    ComputeAllFrameJacobians(m, *ws_);
    for (int k = 0; k < m.nv(); ++k) {
      Eigen::VectorXd qp = q, qm = q;
      qp(k) += h;
      qm(k) -= h;
      ForwardKinematics(m, ws_plus, qp);
      ForwardKinematics(m, ws_minus, qm);
      for (int f = 0; f < m.num_frames(); ++f) {
        const Eigen::Vector3d dp =
            (ws_plus.X_WF[f].translation() - ws_minus.X_WF[f].translation()) / (2 * h);
        const Eigen::Vector3d dw =
            RotationLog(ws_plus.X_WF[f].linear() * ws_minus.X_WF[f].linear().transpose()) / (2 * h);
        ASSERT_LT((ws_->J_WF[f].col(k).head<3>() - dp).norm(), 1e-6)
            << "frame " << m.frame(f).name << " coordinate " << m.coordinate_names()[k];
        ASSERT_LT((ws_->J_WF[f].col(k).tail<3>() - dw).norm(), 1e-6)
            << "frame " << m.frame(f).name << " coordinate " << m.coordinate_names()[k];
      }
    }
  }
}

TEST_P(Dynamics, JdotQdotMatchesFiniteDifferences) {
  const Model& m = *model_;
  Workspace ws_plus(m), ws_minus(m);
  Matrix6Xd Jp(6, m.nv()), Jm(6, m.nv());
  const double h = 1e-6;
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::VectorXd q = RandomConfiguration(m, rng_);
    const Eigen::VectorXd v = RandomVector(m.nv(), 1.0, rng_);
    ForwardKinematics(m, *ws_, q);
    ForwardVelocities(m, *ws_, v);
    ForwardKinematics(m, ws_plus, q + h * v);
    ForwardKinematics(m, ws_minus, q - h * v);
    for (int f = 0; f < m.num_frames(); ++f) {
      ComputeFrameJacobian(m, ws_plus, f, Jp);
      ComputeFrameJacobian(m, ws_minus, f, Jm);
      const Vector6d fd = (Jp - Jm) * v / (2 * h);
      const Vector6d jdqd = FrameJdotQdot(m, *ws_, f);
      ASSERT_LT((fd - jdqd).norm(), 1e-5 * std::max(1.0, fd.norm())) << "frame " << m.frame(f).name;
    }
  }
}

TEST_P(Dynamics, MassMatrixIsSymmetricPositiveDefiniteAndMatchesRneaColumns) {
  const Model& m = *model_;
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(m.nv());
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::VectorXd q = RandomConfiguration(m, rng_);
    const Eigen::MatrixXd M = Crba(m, *ws_, q);
    EXPECT_LT((M - M.transpose()).norm(), 1e-12 * M.norm());
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(M);
    EXPECT_GT(eig.eigenvalues().minCoeff(), 0.0);
    const Eigen::VectorXd g = Rnea(m, *ws_, q, zero, zero);
    for (int k = 0; k < m.nv(); ++k) {
      const Eigen::VectorXd col = Rnea(m, *ws_, q, zero, Eigen::VectorXd::Unit(m.nv(), k)) - g;
      ASSERT_LT((col - M.col(k)).cwiseAbs().maxCoeff(), 1e-10 * std::max(1.0, M.norm()))
          << "column " << m.coordinate_names()[k];
    }
  }
}

TEST_P(Dynamics, GravityIsTheGradientOfPotentialEnergyAndEqualsRneaAtRest) {
  const Model& m = *model_;
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(m.nv());
  const double h = 1e-6;
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::VectorXd q = RandomConfiguration(m, rng_);
    const Eigen::VectorXd g = Gravity(m, *ws_, q);
    const Eigen::VectorXd rnea = Rnea(m, *ws_, q, zero, zero);
    EXPECT_LT((g - rnea).norm(), 1e-10 * std::max(1.0, g.norm()));
    for (int k = 0; k < m.nv(); ++k) {
      Eigen::VectorXd qp = q, qm = q;
      qp(k) += h;
      qm(k) -= h;
      ForwardKinematics(m, *ws_, qp);
      const double Vp = PotentialEnergy(m, *ws_);
      ForwardKinematics(m, *ws_, qm);
      const double Vm = PotentialEnergy(m, *ws_);
      ASSERT_NEAR((Vp - Vm) / (2 * h), g(k), 1e-5 * std::max(1.0, std::abs(g(k))))
          << m.coordinate_names()[k];
    }
  }
}

// C from the Christoffel symbols of our CRBA by finite differences: C = ½(Ṁ + A − Aᵀ),
// A = ∂(M q̇)/∂q. Then Ṁ − 2C is skew by construction; the real check is that this C times
// q̇ equals RNEA's Coriolis/centrifugal term, an independent algorithm.
TEST_P(Dynamics, CoriolisFromChristoffelMatchesRneaAndMdotMinus2CIsSkew) {
  const Model& m = *model_;
  const int n = m.nv();
  const double h = 1e-6;
  for (int trial = 0; trial < 3; ++trial) {
    const Eigen::VectorXd q = RandomConfiguration(m, rng_);
    const Eigen::VectorXd v = RandomVector(n, 1.0, rng_);
    const Eigen::MatrixXd M_plus = Crba(m, *ws_, q + h * v);
    const Eigen::MatrixXd M_minus = Crba(m, *ws_, q - h * v);
    const Eigen::MatrixXd Mdot = (M_plus - M_minus) / (2 * h);
    Eigen::MatrixXd A(n, n);
    for (int k = 0; k < n; ++k) {
      Eigen::VectorXd qp = q, qm = q;
      qp(k) += h;
      qm(k) -= h;
      const Eigen::VectorXd Mvp = Crba(m, *ws_, qp) * v;
      const Eigen::VectorXd Mvm = Crba(m, *ws_, qm) * v;
      A.col(k) = (Mvp - Mvm) / (2 * h);
    }
    const Eigen::MatrixXd C = 0.5 * (Mdot + A - A.transpose());
    const Eigen::MatrixXd S = Mdot - 2 * C;
    EXPECT_LT((S + S.transpose()).norm(), 1e-6 * std::max(1.0, Mdot.norm()));
    const Eigen::VectorXd g = Gravity(m, *ws_, q);
    const Eigen::VectorXd Cv = NonlinearEffects(m, *ws_, q, v) - g;
    EXPECT_LT((C * v - Cv).norm(), 1e-5 * std::max(1.0, Cv.norm()));
  }
}

TEST_P(Dynamics, AlgorithmsAllocateNothing) {
  const Model& m = *model_;
  const Eigen::VectorXd q = RandomConfiguration(m, rng_);
  const Eigen::VectorXd v = RandomVector(m.nv(), 1.0, rng_);
  const Eigen::VectorXd a = RandomVector(m.nv(), 1.0, rng_);
  Eigen::MatrixXd B = Eigen::MatrixXd::Identity(m.nv(), 3);
  Matrix6Xd J(6, m.nv());
  Crba(m, *ws_, q);  // warm up
  test::CountAllocations guard;
  ForwardKinematics(m, *ws_, q);
  ForwardVelocities(m, *ws_, v);
  ComputeAllFrameJacobians(m, *ws_);
  ComputeFrameJacobian(m, *ws_, m.num_frames() - 1, J);
  const Vector6d jd = FrameJdotQdot(m, *ws_, m.num_frames() - 1);
  ComputeMassMatrix(m, *ws_);
  ComputeGravity(m, *ws_);
  Rnea(m, *ws_, q, v, a);
  NonlinearEffects(m, *ws_, q, v);
  Gravity(m, *ws_, q);
  Crba(m, *ws_, q);
  ASSERT_TRUE(FactorizeMassMatrix(m, *ws_));
  SolveMassMatrix(m, *ws_, B);
  const double V = PotentialEnergy(m, *ws_);
  EXPECT_EQ(guard.count(), 0u);
  EXPECT_TRUE(std::isfinite(V + jd.sum() + B.sum()));
}

TEST_P(Dynamics, CholeskySolvesWithM) {
  const Model& m = *model_;
  const Eigen::VectorXd q = RandomConfiguration(m, rng_);
  Crba(m, *ws_, q);
  ASSERT_TRUE(FactorizeMassMatrix(m, *ws_));
  Eigen::MatrixXd B = Eigen::MatrixXd::Identity(m.nv(), m.nv());
  SolveMassMatrix(m, *ws_, B);
  EXPECT_LT((ws_->M * B - Eigen::MatrixXd::Identity(m.nv(), m.nv())).norm(), 1e-8);
}

// M̃ = blkdiag(M_b, M_ub) with the decoupled coordinates' rows and columns zeroed: the pruned
// tree factorisation solves like a dense Cholesky of the same matrix, for a root coordinate and
// one inside the tree alike, and its chains are shorter.
TEST_P(Dynamics, DecoupledCoordinatesSolveLikeADenseFactor) {
  const Model& m = *model_;
  if (m.nv() < 2 || !m.has_tree_sparse_mass_matrix()) GTEST_SKIP() << "needs a tree-sparse M";
  const std::vector<int> decoupled{0, m.nv() / 2};
  Workspace ws(m);
  DecoupleCoordinates(m, ws, decoupled);
  EXPECT_LE(ws.factor_ancestors.size(), ws_->factor_ancestors.size());
  for (int k : decoupled) EXPECT_EQ(ws.factor_begin[k], ws.factor_begin[k + 1]);
  for (int trial = 0; trial < 3; ++trial) {
    Crba(m, ws, RandomConfiguration(m, rng_));
    for (int k : decoupled) {
      ws.M.row(k).setZero();
      ws.M.col(k).setZero();
      ws.M(k, k) = 2.0 + k;
    }
    ASSERT_TRUE(FactorizeMassMatrix(m, ws));
    Eigen::MatrixXd B = Eigen::MatrixXd::Identity(m.nv(), m.nv());
    SolveMassMatrix(m, ws, B);
    const Eigen::MatrixXd dense = ws.M.llt().solve(Eigen::MatrixXd::Identity(m.nv(), m.nv()));
    EXPECT_LT((B - dense).norm(), 1e-9 * dense.norm()) << "trial " << trial;
  }
}

// The packed factor's invariant holds on every model's pattern, full and pruned.
TEST_P(Dynamics, FactorPatternsKeepThePackedInvariant) {
  const Model& m = *model_;
  EXPECT_EQ(CheckFactorPattern(m.nv(), ws_->factor_begin, ws_->factor_ancestors), "");
  if (m.nv() < 2) return;
  Workspace ws(m);
  DecoupleCoordinates(m, ws, {0, m.nv() / 2, m.nv() - 1});
  EXPECT_EQ(CheckFactorPattern(m.nv(), ws.factor_begin, ws.factor_ancestors), "");
}

// The chain 0 ← 1 ← 2 and each way a pattern can break the packed indexing, named.
TEST(FactorPattern, EachViolationIsNamed) {
  const std::vector<int> begin{0, 0, 1, 3};
  const std::vector<int> chain{0, 1, 0};
  EXPECT_EQ(CheckFactorPattern(3, begin, chain), "");
  const auto violation = [](const std::vector<int>& b, const std::vector<int>& a) {
    return CheckFactorPattern(3, b, a);
  };
  EXPECT_NE(violation({0, 0, 1}, chain).find("expected nv + 1 = 4"), std::string::npos);
  EXPECT_NE(violation({1, 1, 1, 3}, chain).find("factor_begin[0] is 1"), std::string::npos);
  EXPECT_NE(violation({0, 0, 1, 2}, chain).find("expected the 3 entries"), std::string::npos);
  EXPECT_NE(violation({0, 2, 1, 3}, chain).find("decreases at coordinate 1"), std::string::npos);
  // Coordinate 1 names itself, or a later coordinate, as its ancestor.
  EXPECT_NE(violation(begin, {1, 1, 0}).find("coordinate 1 lists ancestor 1"), std::string::npos);
  EXPECT_NE(violation(begin, {2, 1, 0}).find("coordinate 1 lists ancestor 2"), std::string::npos);
  // Coordinate 2 skips 0 after 1, though 1's chain holds 0.
  EXPECT_NE(violation({0, 0, 1, 2}, {0, 1}).find("ancestor 1 of coordinate 2 has 1 ancestors"),
            std::string::npos);
  // Equal lengths, different entries: 2 lists 1 then 1 again, where 1's chain is 0.
  EXPECT_NE(violation(begin, {0, 1, 1}).find("the ancestors of 1 differ"), std::string::npos);
}

// The two shortcuts of the collision tasks: nᵀ Jᵥ without the 6 × nv Jacobian, and jᵀ M⁻¹ j
// from half a solve (tree factor, or the dense Cholesky of models with couplings).
TEST_P(Dynamics, ProjectedJacobianAndInverseQuadraticFormMatchTheFullOnes) {
  const Model& m = *model_;
  Matrix6Xd J(6, m.nv());
  Eigen::VectorXd j(m.nv()), y(m.nv()), x(m.nv());
  for (int trial = 0; trial < 5; ++trial) {
    Crba(m, *ws_, RandomConfiguration(m, rng_));
    ASSERT_TRUE(FactorizeMassMatrix(m, *ws_));
    const int body = 1 + trial * (m.num_bodies() - 2) / 4;
    const Eigen::Vector3d p = ws_->p_WB[body] + Eigen::Vector3d(RandomVector(3, 0.2, rng_));
    const Eigen::Vector3d n = Eigen::Vector3d(RandomVector(3, 1.0, rng_)).normalized();
    ComputePointJacobian(m, *ws_, body, p, J);
    j = Eigen::VectorXd::Constant(m.nv(), 0.5);
    AddProjectedPointJacobian(m, *ws_, body, p, n, -2.0, j);
    const Eigen::VectorXd expected =
        Eigen::VectorXd::Constant(m.nv(), 0.5) - 2.0 * J.topRows<3>().transpose() * n;
    EXPECT_LT((j - expected).norm(), 1e-12 * (1.0 + expected.norm())) << "body " << body;

    x = j;
    SolveMassMatrix(m, *ws_, x);
    const double full = j.dot(x);
    EXPECT_NEAR(InverseQuadraticForm(m, *ws_, j, y), full, 1e-10 * full);
  }
}

INSTANTIATE_TEST_SUITE_P(Models, Dynamics, ::testing::ValuesIn(Models()),
                         [](const ::testing::TestParamInfo<NamedModel>& param_info) {
                           std::string s = param_info.param.label;
                           for (char& c : s) {
                             if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           }
                           return s;
                         });

}  // namespace
}  // namespace rwbc::core
