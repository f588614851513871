// Our M(q) and bias forces C(q, q̇) q̇ + g(q) against MuJoCo (an independent implementation)
// on Justin and on every shared URDF MuJoCo accepts, at 100 seeded random states each.

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <fstream>
#include <random>
#include <regex>
#include <sstream>

#include "mujoco_urdf.hpp"
#include "rwbc/core/model/algorithms.hpp"
#include "test_util.hpp"

namespace rwbc::core {
namespace {

struct OracleCase {
  std::string label;
  std::string path;
  bool third_party{false};  ///< one of the shared models (skipped when absent)
};

std::vector<OracleCase> Cases() {
  std::vector<OracleCase> out = {{"justin", test::JustinUrdf()}};
  for (const std::string& f : test::SharedModelFiles()) {
    out.push_back({f, test::SharedModel(f), true});
  }
  return out;
}

void PrintTo(const OracleCase& c, std::ostream* os) { *os << c.label; }

class MujocoOracle : public ::testing::TestWithParam<OracleCase> {};

TEST_P(MujocoOracle, MassMatrixAndBiasForcesAgreeAt100RandomStates) {
  if (GetParam().third_party) RWBC_SKIP_WITHOUT_SHARED_MODELS();
  test::MujocoModel mj(GetParam().path);
  if (!mj.ok()) {
    ASSERT_NE(GetParam().label, "justin") << "MuJoCo must accept our own model: " << mj.error();
    // MuJoCo refusing a file is reported, not hidden: only files MuJoCo accepts are compared.
    GTEST_SKIP() << "MuJoCo rejects " << GetParam().path << ": " << mj.error();
  }
  ModelOptions options;
  options.mimic = MimicMode::kIndependent;  // as MuJoCo treats mimic joints
  const Model model = Model::FromUrdfString(mj.urdf_text(), options);
  ASSERT_EQ(model.nv(), mj.model()->nv);
  // Coordinate k of ours is MuJoCo dof perm[k].
  std::vector<int> perm(model.nv());
  for (int k = 0; k < model.nv(); ++k) {
    const int jid = mj_name2id(mj.model(), mjOBJ_JOINT, model.coordinate_names()[k].c_str());
    ASSERT_GE(jid, 0) << model.coordinate_names()[k];
    perm[k] = mj.model()->jnt_dofadr[jid];
  }
  Workspace ws(model);
  std::mt19937 rng(1234);
  Eigen::MatrixXd M_mj(model.nv(), model.nv());
  double worst_M = 0.0, worst_bias = 0.0;
  for (int trial = 0; trial < 100; ++trial) {
    const Eigen::VectorXd q = test::RandomConfiguration(model, rng);
    const Eigen::VectorXd v = test::RandomVector(model.nv(), 2.0, rng);
    for (int k = 0; k < model.nv(); ++k) {
      const int jid = mj_name2id(mj.model(), mjOBJ_JOINT, model.coordinate_names()[k].c_str());
      mj.data()->qpos[mj.model()->jnt_qposadr[jid]] = q(k);
      mj.data()->qvel[perm[k]] = v(k);
    }
    mj_forward(mj.model(), mj.data());
    std::vector<mjtNum> dense(static_cast<std::size_t>(model.nv() * model.nv()));
    mj_fullM(mj.model(), dense.data(), mj.data()->qM);
    Eigen::VectorXd bias_mj(model.nv());
    for (int i = 0; i < model.nv(); ++i) {
      bias_mj(i) = mj.data()->qfrc_bias[perm[i]];
      for (int j = 0; j < model.nv(); ++j) M_mj(i, j) = dense[perm[i] * model.nv() + perm[j]];
    }
    const Eigen::MatrixXd& M = Crba(model, ws, q);
    const double err_M = (M - M_mj).norm() / M_mj.norm();
    const Eigen::VectorXd& bias = NonlinearEffects(model, ws, q, v);
    const double err_b = (bias - bias_mj).norm() / std::max(1.0, bias_mj.norm());
    worst_M = std::max(worst_M, err_M);
    worst_bias = std::max(worst_bias, err_b);
    ASSERT_LT(err_M, 1e-8) << "trial " << trial;
    ASSERT_LT(err_b, 1e-8) << "trial " << trial;
  }
  RecordProperty("worst_relative_error_M", std::to_string(worst_M));
  RecordProperty("worst_relative_error_bias", std::to_string(worst_bias));
  std::printf("[ oracle ] %s: worst relative error M %.2e, bias %.2e over 100 states\n",
              GetParam().label.c_str(), worst_M, worst_bias);
}

INSTANTIATE_TEST_SUITE_P(Models, MujocoOracle, ::testing::ValuesIn(Cases()),
                         [](const ::testing::TestParamInfo<OracleCase>& param_info) {
                           std::string s = param_info.param.label;
                           for (char& c : s) {
                             if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           }
                           return s;
                         });

}  // namespace
}  // namespace rwbc::core
