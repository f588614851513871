// Rigid-body algorithms on Justin beside MuJoCo's equivalents, in one binary.
//
//   build/release/bin/bench_dynamics [--benchmark_filter=...]
//
// Each case times every call (steady clock) over seeded random states; at the end a table
// prints median and p99 per case and the ratio ours / MuJoCo for matching pairs. Both sides
// run on the same kinematic tree: Justin with the 12 wheel-module joints fixed (47 DOF, the
// coupled torso joint independent, since MuJoCo's URDF import has no coupling); our 46-DOF
// controller model (coupling on) is timed too, for information.

#include <benchmark/benchmark.h>
#include <mujoco/mujoco.h>
#include <tinyxml2.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "rwbc/core/model/algorithms.hpp"

namespace {

using rwbc::core::Model;
using rwbc::core::Workspace;

constexpr int kStates = 256;

std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Justin's URDF with the wheel modules fixed and visual/collision elements removed.
std::string JustinFixedWheels() {
  tinyxml2::XMLDocument doc;
  const std::string xml = ReadFile(std::string(RWBC_CONFIG_DIR) + "/robots/justin/justin.urdf");
  doc.Parse(xml.c_str(), xml.size());
  tinyxml2::XMLElement* robot = doc.FirstChildElement("robot");
  for (auto* j = robot->FirstChildElement("joint"); j != nullptr;
       j = j->NextSiblingElement("joint")) {
    const std::string name = j->Attribute("name");
    if (name.rfind("leg_", 0) == 0 || name.rfind("steer_", 0) == 0 ||
        name.rfind("wheel_", 0) == 0) {
      j->SetAttribute("type", "fixed");
    }
  }
  for (auto* l = robot->FirstChildElement("link"); l != nullptr;
       l = l->NextSiblingElement("link")) {
    while (auto* v = l->FirstChildElement("visual")) l->DeleteChild(v);
    while (auto* c = l->FirstChildElement("collision")) l->DeleteChild(c);
  }
  tinyxml2::XMLPrinter printer;
  doc.Print(&printer);
  return printer.CStr();
}

rwbc::core::ModelOptions ControllerOptions() {
  rwbc::core::ModelOptions o;
  o.couplings.push_back({"torso_joint_4", {{"torso_joint_2", -1.0}, {"torso_joint_3", -1.0}}, 0.0});
  for (const char* s : {"fl", "fr", "rl", "rr"}) {
    for (const char* j : {"leg", "steer", "wheel"}) {
      o.locked_joints.push_back({std::string(j) + "_" + s + "_joint", 0.0});
    }
  }
  return o;
}

struct Fixture {
  Fixture()
      : urdf(JustinFixedWheels()),
        model(Model::FromUrdfString(urdf)),
        controller_model(Model::FromUrdfFile(
            std::string(RWBC_CONFIG_DIR) + "/robots/justin/justin.urdf", ControllerOptions())),
        ws(model),
        cws(controller_model) {
    char path[] = "/tmp/rwbc_bench_XXXXXX.urdf";
    const int fd = mkstemps(path, 5);
    FILE* f = fdopen(fd, "w");
    std::fwrite(urdf.data(), 1, urdf.size(), f);
    std::fclose(f);
    char err[1000] = "";
    mj = mj_loadXML(path, nullptr, err, sizeof(err));
    std::remove(path);
    if (mj == nullptr) {
      std::fprintf(stderr, "MuJoCo rejected the model: %s\n", err);
      std::exit(1);
    }
    mj->opt.disableflags |= mjDSBL_CONTACT;
    md = mj_makeData(mj);
    for (int k = 0; k < model.nv(); ++k) {
      const int jid = mj_name2id(mj, mjOBJ_JOINT, model.coordinate_names()[k].c_str());
      qpos_adr.push_back(mj->jnt_qposadr[jid]);
      dof_adr.push_back(mj->jnt_dofadr[jid]);
    }
    std::mt19937 rng(42);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (int s = 0; s < kStates; ++s) {
      Eigen::VectorXd q(model.nv()), v(model.nv());
      for (int k = 0; k < model.nv(); ++k) {
        q(k) = u(rng);
        v(k) = u(rng);
      }
      qs.push_back(q);
      vs.push_back(v);
      cqs.push_back(q.head(controller_model.nv()));
    }
  }
  ~Fixture() {
    mj_deleteData(md);
    mj_deleteModel(mj);
  }
  void SetMujocoState(int s) {
    for (int k = 0; k < model.nv(); ++k) {
      md->qpos[qpos_adr[k]] = qs[s](k);
      md->qvel[dof_adr[k]] = vs[s](k);
    }
  }

  std::string urdf;
  Model model;
  Model controller_model;
  Workspace ws;
  Workspace cws;
  mjModel* mj{nullptr};
  mjData* md{nullptr};
  std::vector<Eigen::VectorXd> qs, vs, cqs;
  std::vector<int> qpos_adr, dof_adr;
};

Fixture& F() {
  static Fixture f;
  return f;
}

std::map<std::string, std::vector<double>>& Samples() {
  static std::map<std::string, std::vector<double>> s;
  return s;
}

// Times `body(state)` per call and reports it as the iteration time.
template <typename Body>
void Timed(benchmark::State& state, const std::string& name, Body&& body) {
  std::vector<double>& samples = Samples()[name];
  int s = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    body(s);
    const auto t1 = std::chrono::steady_clock::now();
    const double ns = std::chrono::duration<double, std::nano>(t1 - t0).count();
    samples.push_back(ns);
    state.SetIterationTime(ns * 1e-9);
    s = (s + 1) % kStates;
  }
}

void OursCrba(benchmark::State& st) {
  Fixture& f = F();
  Timed(st, "crba_incl_fk/ours", [&](int s) {
    rwbc::core::Crba(f.model, f.ws, f.qs[s]);
    benchmark::DoNotOptimize(f.ws.M.data());
  });
}
void MujocoCrba(benchmark::State& st) {
  Fixture& f = F();
  Timed(st, "crba_incl_fk/mujoco", [&](int s) {
    f.SetMujocoState(s);
    mj_kinematics(f.mj, f.md);
    mj_comPos(f.mj, f.md);
    mj_crb(f.mj, f.md);
    benchmark::DoNotOptimize(f.md->qM);
  });
}
void OursRnea(benchmark::State& st) {
  Fixture& f = F();
  Timed(st, "rnea_incl_fk/ours", [&](int s) {
    rwbc::core::Rnea(f.model, f.ws, f.qs[s], f.vs[s], f.vs[(s + 1) % kStates]);
    benchmark::DoNotOptimize(f.ws.tau.data());
  });
}
void MujocoRnea(benchmark::State& st) {
  Fixture& f = F();
  Timed(st, "rnea_incl_fk/mujoco", [&](int s) {
    f.SetMujocoState(s);
    for (int k = 0; k < f.model.nv(); ++k) f.md->qacc[f.dof_adr[k]] = f.vs[(s + 1) % kStates](k);
    mj_kinematics(f.mj, f.md);
    mj_comPos(f.mj, f.md);
    mj_comVel(f.mj, f.md);
    mj_rne(f.mj, f.md, 1, f.md->qfrc_inverse);
    benchmark::DoNotOptimize(f.md->qfrc_inverse);
  });
}
void OursGravity(benchmark::State& st) {
  Fixture& f = F();
  Timed(st, "gravity_incl_fk/ours", [&](int s) {
    rwbc::core::Gravity(f.model, f.ws, f.qs[s]);
    benchmark::DoNotOptimize(f.ws.g.data());
  });
}
void MujocoGravity(benchmark::State& st) {
  Fixture& f = F();
  Timed(st, "gravity_incl_fk/mujoco", [&](int s) {
    f.SetMujocoState(s);
    for (int k = 0; k < f.model.nv(); ++k) f.md->qvel[k] = 0.0;
    mj_kinematics(f.mj, f.md);
    mj_comPos(f.mj, f.md);
    mj_comVel(f.mj, f.md);
    mj_rne(f.mj, f.md, 0, f.md->qfrc_bias);
    benchmark::DoNotOptimize(f.md->qfrc_bias);
  });
}
void OursFkJacobians(benchmark::State& st) {
  Fixture& f = F();
  Timed(st, "fk_all_frame_jacobians/ours", [&](int s) {
    rwbc::core::ForwardKinematics(f.model, f.ws, f.qs[s]);
    rwbc::core::ComputeAllFrameJacobians(f.model, f.ws);
    benchmark::DoNotOptimize(f.ws.J_WF.back().data());
  });
}
void MujocoFkJacobians(benchmark::State& st) {
  Fixture& f = F();
  std::vector<mjtNum> jacp(static_cast<std::size_t>(3 * f.mj->nv)),
      jacr(static_cast<std::size_t>(3 * f.mj->nv));
  Timed(st, "fk_all_frame_jacobians/mujoco", [&](int s) {
    f.SetMujocoState(s);
    mj_kinematics(f.mj, f.md);
    mj_comPos(f.mj, f.md);
    for (int b = 1; b < f.mj->nbody; ++b) mj_jacBody(f.mj, f.md, jacp.data(), jacr.data(), b);
    benchmark::DoNotOptimize(jacp.data());
  });
}
void OursCholesky(benchmark::State& st) {
  Fixture& f = F();
  rwbc::core::Crba(f.model, f.ws, f.qs[0]);
  Timed(st, "cholesky/ours", [&](int) {
    rwbc::core::FactorizeMassMatrix(f.model, f.ws);
    benchmark::DoNotOptimize(f.ws.factor_l.data());
  });
}
void MujocoCholesky(benchmark::State& st) {
  Fixture& f = F();
  f.SetMujocoState(0);
  mj_kinematics(f.mj, f.md);
  mj_comPos(f.mj, f.md);
  mj_crb(f.mj, f.md);
  Timed(st, "cholesky/mujoco", [&](int) {
    mj_factorM(f.mj, f.md);
    benchmark::DoNotOptimize(f.md->qLD);
  });
}
void OursControllerModelCrba(benchmark::State& st) {
  Fixture& f = F();
  Timed(st, "crba_incl_fk_46dof_coupled/ours", [&](int s) {
    rwbc::core::Crba(f.controller_model, f.cws, f.cqs[s]);
    benchmark::DoNotOptimize(f.cws.M.data());
  });
}

constexpr int kIterations = 20000;
BENCHMARK(OursCrba)->UseManualTime()->Iterations(kIterations);
BENCHMARK(MujocoCrba)->UseManualTime()->Iterations(kIterations);
BENCHMARK(OursRnea)->UseManualTime()->Iterations(kIterations);
BENCHMARK(MujocoRnea)->UseManualTime()->Iterations(kIterations);
BENCHMARK(OursGravity)->UseManualTime()->Iterations(kIterations);
BENCHMARK(MujocoGravity)->UseManualTime()->Iterations(kIterations);
BENCHMARK(OursFkJacobians)->UseManualTime()->Iterations(kIterations);
BENCHMARK(MujocoFkJacobians)->UseManualTime()->Iterations(kIterations);
BENCHMARK(OursCholesky)->UseManualTime()->Iterations(kIterations);
BENCHMARK(MujocoCholesky)->UseManualTime()->Iterations(kIterations);
BENCHMARK(OursControllerModelCrba)->UseManualTime()->Iterations(kIterations);

double Quantile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(p * static_cast<double>(v.size() - 1))];
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  std::printf("\nJustin, %d DOF (wheel modules fixed) | per-call time, ns\n", F().model.nv());
  std::printf("%-34s %10s %10s %10s\n", "case", "median", "p99", "p99.9");
  for (const auto& [name, samples] : Samples()) {
    std::printf("%-34s %10.0f %10.0f %10.0f\n", name.c_str(), Quantile(samples, 0.5),
                Quantile(samples, 0.99), Quantile(samples, 0.999));
  }
  std::printf("\nratio ours / MuJoCo (median; < 1 means ours is faster)\n");
  for (const auto& [name, samples] : Samples()) {
    const auto slash = name.rfind("/ours");
    if (slash == std::string::npos) continue;
    const std::string base = name.substr(0, slash);
    const auto mj = Samples().find(base + "/mujoco");
    if (mj == Samples().end()) continue;
    std::printf("%-34s %10.2f   (p99 %.2f)\n", base.c_str(),
                Quantile(samples, 0.5) / Quantile(mj->second, 0.5),
                Quantile(samples, 0.99) / Quantile(mj->second, 0.99));
  }
  return 0;
}
