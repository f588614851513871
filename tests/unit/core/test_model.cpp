// Model loading: joint types, merged fixed links, frames, couplings, locking, and the errors
// for what cannot be modelled.

#include <gtest/gtest.h>

#include <random>

#include "rwbc/core/model/algorithms.hpp"
#include "rwbc/core/model/model.hpp"
#include "test_util.hpp"

namespace rwbc::core {
namespace {

std::string BadUrdf(const std::string& name) {
  return std::string(RWBC_TEST_DATA_DIR) + "/urdf/" + name;
}

void ExpectModelError(const std::string& path, const std::vector<std::string>& fragments) {
  try {
    (void)Model::FromUrdfFile(path);
    FAIL() << path << " loaded, expected a ModelError";
  } catch (const ModelError& e) {
    for (const std::string& f : fragments) {
      EXPECT_NE(std::string(e.what()).find(f), std::string::npos)
          << "message '" << e.what() << "' lacks '" << f << "'";
    }
  }
}

TEST(ModelErrors, FloatingJoint) { ExpectModelError(BadUrdf("floating_joint.urdf"), {"floating"}); }
TEST(ModelErrors, PlanarJoint) { ExpectModelError(BadUrdf("planar_joint.urdf"), {"planar"}); }
TEST(ModelErrors, TwoRoots) { ExpectModelError(BadUrdf("two_roots.urdf"), {"two root links"}); }
TEST(ModelErrors, Loop) { ExpectModelError(BadUrdf("loop.urdf"), {"child of two joints", "loop"}); }
TEST(ModelErrors, MissingLimits) {
  ExpectModelError(BadUrdf("missing_limits.urdf"), {"no <limit>"});
}
TEST(ModelErrors, NonPositiveMass) {
  ExpectModelError(BadUrdf("nonpositive_mass.urdf"), {"mass", "expected a finite mass > 0"});
}
TEST(ModelErrors, InertiaNotPositiveDefinite) {
  ExpectModelError(BadUrdf("inertia_not_pd.urdf"), {"not positive definite"});
}
TEST(ModelErrors, MissingFile) {
  ExpectModelError(BadUrdf("does_not_exist.urdf"), {"cannot open"});
}
TEST(ModelErrors, NotXml) {
  EXPECT_THROW((void)Model::FromUrdfString("<robot name='x'><link name="), ModelError);
}

TEST(ModelWarnings, TriangleInequalityViolationIsAWarningNamingTheLink) {
  const Model m = Model::FromUrdfFile(BadUrdf("triangle_violation.urdf"));
  ASSERT_EQ(m.warnings().size(), 1u);
  EXPECT_NE(m.warnings()[0].find("triangle inequality"), std::string::npos);
}

TEST(ModelErrors, UnknownCouplingSourceAndLockedJointAreNamed) {
  ModelOptions o;
  o.couplings.push_back(JointCoupling{"torso_joint_4", {{"no_such_joint", -1.0}}, 0.0});
  try {
    (void)Model::FromUrdfFile(test::JustinUrdf(), o);
    FAIL();
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("no_such_joint"), std::string::npos) << e.what();
  }
  ModelOptions l;
  l.locked_joints.push_back(LockedJoint{"ghost_joint", 0.0});
  EXPECT_THROW((void)Model::FromUrdfFile(test::JustinUrdf(), l), ModelError);
}

TEST(JustinModel, ControllerModelHas46CoordinatesAndNamedFrames) {
  const Model m = Model::FromUrdfFile(test::JustinUrdf(), test::JustinControllerOptions());
  EXPECT_EQ(m.nv(), 46);
  EXPECT_EQ(m.coordinate_names()[0], "base_x_joint");
  EXPECT_EQ(m.coordinate_names()[1], "base_y_joint");
  EXPECT_EQ(m.coordinate_names()[2], "base_theta_joint");
  EXPECT_FALSE(m.FindCoordinate("torso_joint_4").has_value());   // coupled
  EXPECT_FALSE(m.FindCoordinate("wheel_fl_joint").has_value());  // locked
  for (const char* f : {"right_tcp", "left_tcp", "torso_frame", "head_link", "base_link"}) {
    EXPECT_TRUE(m.FindFrame(f).has_value()) << f;
  }
  EXPECT_TRUE(m.warnings().empty());
  const Model full = Model::FromUrdfFile(test::JustinUrdf());
  EXPECT_EQ(full.nv(), 59);
  EXPECT_NEAR(full.total_mass(), m.total_mass(), 1e-9);  // locking keeps every mass
}

// The coupled model equals the full model with the coupling eliminated: q_full = C q + c,
// M = Cᵀ M_full C, τ = Cᵀ τ_full, frame Jacobians J = J_full C.
TEST(JustinModel, CouplingEqualsEliminationFromTheFullModel) {
  ModelOptions coupled_options;
  coupled_options.couplings.push_back(
      JointCoupling{"torso_joint_4", {{"torso_joint_2", -1.0}, {"torso_joint_3", -1.0}}, 0.1});
  const Model coupled = Model::FromUrdfFile(test::JustinUrdf(), coupled_options);
  const Model full = Model::FromUrdfFile(test::JustinUrdf());
  ASSERT_EQ(coupled.nv() + 1, full.nv());
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(full.nv(), coupled.nv());
  Eigen::VectorXd c = Eigen::VectorXd::Zero(full.nv());
  for (int k = 0; k < full.nv(); ++k) {
    const std::string& name = full.coordinate_names()[k];
    if (name == "torso_joint_4") {
      C(k, coupled.CoordinateIndex("torso_joint_2")) = -1.0;
      C(k, coupled.CoordinateIndex("torso_joint_3")) = -1.0;
      c(k) = 0.1;
    } else {
      C(k, coupled.CoordinateIndex(name)) = 1.0;
    }
  }
  Workspace wc(coupled), wf(full);
  std::mt19937 rng(7);
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::VectorXd q = test::RandomConfiguration(coupled, rng);
    const Eigen::VectorXd v = test::RandomVector(coupled.nv(), 1.0, rng);
    const Eigen::VectorXd qf = C * q + c;
    const Eigen::VectorXd vf = C * v;
    EXPECT_LT((Crba(coupled, wc, q) - C.transpose() * Crba(full, wf, qf) * C).norm(), 1e-9);
    EXPECT_LT(
        (NonlinearEffects(coupled, wc, q, v) - C.transpose() * NonlinearEffects(full, wf, qf, vf))
            .norm(),
        1e-9);
    ForwardKinematics(coupled, wc, q);
    ForwardKinematics(full, wf, qf);
    const int f = coupled.FrameIndex("right_tcp");
    Matrix6Xd Jc(6, coupled.nv()), Jf(6, full.nv());
    ComputeFrameJacobian(coupled, wc, f, Jc);
    ComputeFrameJacobian(full, wf, full.FrameIndex("right_tcp"), Jf);
    EXPECT_LT((Jc - Jf * C).norm(), 1e-12);
    EXPECT_LT((wc.X_WF[f].matrix() - wf.X_WF[full.FrameIndex("right_tcp")].matrix()).norm(), 1e-12);
  }
}

TEST(SharedModels, LoadWithTheirJointCounts) {
  RWBC_SKIP_WITHOUT_SHARED_MODELS();
  struct Expect {
    std::string file;
    int independent_joints;  // mimic joints coupled
    int all_joints;          // mimic joints independent
  };
  // Movable joint counts from the models folder's SOURCES.md (RWBC_SHARED_DIR/models); PR2's
  // l/r_gripper_joint move no mass (no <inertial> below them), so the loader locks them with a
  // warning: 45 − 2.
  const std::vector<Expect> expected = {{"drake_iiwa14_spheres_collision.urdf", 7, 7},
                                        {"erd_panda_collision.urdf", 8, 9},
                                        {"erd_baxter.urdf", 17, 19},
                                        {"pr2_common_pr2.urdf", 37, 43}};
  for (const Expect& e : expected) {
    const Model coupled = Model::FromUrdfFile(test::SharedModel(e.file));
    ModelOptions independent;
    independent.mimic = MimicMode::kIndependent;
    const Model all = Model::FromUrdfFile(test::SharedModel(e.file), independent);
    EXPECT_EQ(coupled.nv(), e.independent_joints) << e.file;
    EXPECT_EQ(all.nv(), e.all_joints) << e.file;
    EXPECT_GT(all.total_mass(), 0.0);
  }
}

TEST(ModelConventions, PendulumGravityAndJacobianByHand) {
  // One revolute joint about y at the origin; a 2 kg point-like bob 0.5 m along x.
  const std::string urdf = R"(<robot name="pendulum">
    <link name="world"/>
    <link name="bob"><inertial><origin xyz="0.5 0 0"/><mass value="2"/>
      <inertia ixx="1e-4" iyy="1e-4" izz="1e-4" ixy="0" ixz="0" iyz="0"/></inertial></link>
    <link name="tip"/>
    <joint name="hinge" type="continuous"><parent link="world"/><child link="bob"/>
      <axis xyz="0 1 0"/></joint>
    <joint name="tip_joint" type="fixed"><parent link="bob"/><child link="tip"/>
      <origin xyz="0.5 0 0"/></joint>
  </robot>)";
  const Model m = Model::FromUrdfString(urdf);
  ASSERT_EQ(m.nv(), 1);
  Workspace ws(m);
  const Eigen::VectorXd q = Eigen::VectorXd::Zero(1);
  // Gravity's moment about +y of a bob at +x is +m g l; holding it needs −m g l.
  EXPECT_NEAR(Gravity(m, ws, q)(0), -2.0 * 9.81 * 0.5, 1e-12);
  ForwardKinematics(m, ws, q);
  ComputeAllFrameJacobians(m, ws);
  const Matrix6Xd& J = ws.J_WF[m.FrameIndex("tip")];
  // Rotating about +y moves a point at +x towards −z.
  EXPECT_NEAR(J(2, 0), -0.5, 1e-12);
  EXPECT_NEAR(J(4, 0), 1.0, 1e-12);
  EXPECT_NEAR(Crba(m, ws, q)(0, 0), 2.0 * 0.25 + 1e-4, 1e-12);
}

}  // namespace
}  // namespace rwbc::core
