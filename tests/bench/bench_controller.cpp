// The whole-body controller's Step on Justin beside MuJoCo's mj_forward, in one binary.
//
//   build/<dir>/bin/bench_controller [steps]
//
// Thread-CPU time (CLOCK_THREAD_CPUTIME_ID) of every call over a seeded sequence of ≥ 20,000
// states: random configurations around a bent working pose (±0.5 rad, clipped into the joint
// limits, so end stops and manipulability are sometimes active), random velocities, and TCP
// goals on cubic trajectories. Pass 1 times the whole Step with the stage timer detached; pass 2
// attaches it for the per-stage breakdown (its own clock reads add ~0.5 µs). mj_forward runs on
// the same kinematic tree (wheel modules fixed, contacts off), as in bench_dynamics.

#include <mujoco/mujoco.h>
#include <time.h>
#include <tinyxml2.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "rwbc/config/robot_config.hpp"
#include "rwbc/core/controller/controller.hpp"
#include "rwbc/core/model/algorithms.hpp"
#include "rwbc/core/model/model.hpp"

namespace {

namespace core = rwbc::core;
namespace config = rwbc::config;

double ThreadNs() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return 1e9 * static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec);
}

struct Stats {
  double median{0.0};
  double p99{0.0};
  double mean{0.0};
};

Stats Summarise(std::vector<double> ns) {
  std::sort(ns.begin(), ns.end());
  Stats s;
  s.median = ns[ns.size() / 2] * 1e-3;
  s.p99 = ns[ns.size() * 99 / 100] * 1e-3;
  double sum = 0.0;
  for (double v : ns) sum += v;
  s.mean = sum / static_cast<double>(ns.size()) * 1e-3;
  return s;
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

const std::string kUrdfPath = std::string(RWBC_CONFIG_DIR) + "/robots/justin/justin.urdf";

// Justin's URDF with the wheel modules fixed and visual/collision elements removed.
std::string JustinFixedWheels() {
  tinyxml2::XMLDocument doc;
  const std::string xml = ReadFile(kUrdfPath);
  doc.Parse(xml.c_str(), xml.size());
  tinyxml2::XMLElement* robot = doc.FirstChildElement("robot");
  for (auto* j = robot->FirstChildElement("joint"); j != nullptr;
       j = j->NextSiblingElement("joint")) {
    const std::string name = j->Attribute("name");
    if (name.starts_with("leg_") || name.starts_with("steer_") || name.starts_with("wheel_")) {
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

core::ModelOptions ControllerOptions() {
  core::ModelOptions o;
  o.couplings.push_back({"torso_joint_4", {{"torso_joint_2", -1.0}, {"torso_joint_3", -1.0}}, 0.0});
  for (const char* s : {"fl", "fr", "rl", "rr"}) {
    for (const char* j : {"leg", "steer", "wheel"}) {
      o.locked_joints.push_back({std::string(j) + "_" + s + "_joint", 0.0});
    }
  }
  return o;
}

Eigen::VectorXd BentPose(const core::Model& model) {
  Eigen::VectorXd q = Eigen::VectorXd::Zero(model.nv());
  const auto set = [&](const std::string& name, double value) {
    q(model.CoordinateIndex(name)) = value;
  };
  set("torso_joint_2", 0.2);
  set("torso_joint_3", 0.6);
  for (const std::string side : {"right", "left"}) {
    const double sign = side == "right" ? 1.0 : -1.0;
    const double arm[7] = {0.3 * sign, 0.6, 0.2 * sign, 1.3, 0.3, 0.4, 0.3};
    for (int i = 0; i < 7; ++i) set(side + "_arm_joint_" + std::to_string(i + 1), arm[i]);
  }
  for (int k = 0; k < model.nv(); ++k) {
    const double lo = model.lower_limits()(k);
    const double hi = model.upper_limits()(k);
    if (std::isfinite(lo) && std::isfinite(hi) && (q(k) < lo + 0.3 || q(k) > hi - 0.3)) {
      q(k) = 0.5 * (lo + hi);
    }
  }
  return q;
}

}  // namespace

int main(int argc, char** argv) {
  const int steps = argc > 1 ? std::max(1000, std::atoi(argv[1])) : 20000;
  const core::Model model = core::Model::FromUrdfFile(kUrdfPath, ControllerOptions());
  core::Workspace ws(model);
  // The complete controller as rwbc-service runs it: with Justin's 28 collision hulls
  // (self-collision and obstacle avoidance on). `--no-collision` times part 1 alone.
  core::ControllerConfig config =
      config::ControllerStructure(config::LoadRobotDescriptionConfig(std::string(RWBC_CONFIG_DIR) +
                                                                     "/robots/justin/model.yaml"),
                                  model);
  const bool with_collision = !(argc > 2 && std::string(argv[2]) == "--no-collision");
  if (with_collision) {
    config.collision = config::LoadCollisionModel(
        std::string(RWBC_CONFIG_DIR) + "/robots/justin/collision.yaml", model);
  }
  std::printf("controller: %s\n", with_collision ? "complete (28 collision hulls)"
                                                 : "part 1 only (no collision hulls)");
  core::Controller controller = core::Controller::Configure(model, config);
  core::RampedParameters params;
  core::RobotState state = controller.MakeState();
  core::References refs = controller.MakeReferences();
  core::Command command = controller.MakeCommand();
  const int n = model.nv();

  // The state sequence (seeded).
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Eigen::VectorXd q0 = BentPose(model);
  std::vector<Eigen::VectorXd> qs;
  std::vector<Eigen::VectorXd> vs;
  for (int s = 0; s < steps; ++s) {
    Eigen::VectorXd q = q0;
    Eigen::VectorXd v(n);
    for (int k = 0; k < n; ++k) {
      q(k) += 0.5 * u(rng);
      const double lo = model.lower_limits()(k);
      const double hi = model.upper_limits()(k);
      if (std::isfinite(lo) && std::isfinite(hi)) q(k) = std::clamp(q(k), lo, hi);
      v(k) = 0.5 * u(rng);
    }
    qs.push_back(q);
    vs.push_back(v);
  }
  state.q = q0;
  if (controller.Activate(model, state, params, ws, refs) != core::Status::kOk) return 1;
  const core::Pose right = refs.tcp[0].target();
  const core::Pose left = refs.tcp[1].target();

  std::vector<double> total(static_cast<std::size_t>(steps));
  std::vector<double> total_timed(static_cast<std::size_t>(steps));
  std::vector<std::vector<double>> stage(core::kNumStages,
                                         std::vector<double>(static_cast<std::size_t>(steps)));
  core::StageTimer timer;
  int active_limits = 0;
  int active_manip = 0;
  for (int pass = 0; pass < 2; ++pass) {
    controller.SetStageTimer(pass == 1 ? &timer : nullptr);
    for (int s = 0; s < steps; ++s) {
      state.time = 1e-3 * (s + 1) + 100.0 * pass;
      if (s % 2000 == 0) {  // a new 1 s cubic goal for both TCPs every 2 s
        core::Pose r = right;
        core::Pose l = left;
        r.p_W += 0.1 * Eigen::Vector3d(u(rng), u(rng), u(rng));
        l.p_W += 0.1 * Eigen::Vector3d(u(rng), u(rng), u(rng));
        refs.tcp[0].Start(right, r, state.time, 1.0, core::TimeLaw::kCubic);
        refs.tcp[1].Start(left, l, state.time, 1.0, core::TimeLaw::kCubic);
      }
      state.q = qs[static_cast<std::size_t>(s)];
      state.v = vs[static_cast<std::size_t>(s)];
      const double t0 = ThreadNs();
      const core::Status status = controller.Step(model, state, refs, params, ws, command);
      const double t1 = ThreadNs();
      if (status != core::Status::kOk) {
        std::fprintf(stderr, "Step failed: %s\n", core::ToString(status));
        return 1;
      }
      (pass == 0 ? total : total_timed)[static_cast<std::size_t>(s)] = t1 - t0;
      if (pass == 1) {
        for (int k = 0; k < core::kNumStages; ++k) {
          stage[k][static_cast<std::size_t>(s)] = timer.ns[static_cast<std::size_t>(k)];
        }
        const auto& d = command.diagnostics;
        active_limits += d.tasks[static_cast<std::size_t>(core::TaskId::kJointLimits)].active;
        active_manip +=
            d.tasks[static_cast<std::size_t>(core::TaskId::kManipulabilityRight)].active;
      }
    }
  }

  // MuJoCo on the same tree.
  const std::string urdf = JustinFixedWheels();
  char path[] = "/tmp/rwbc_bench_ctrl_XXXXXX.urdf";
  const int fd = mkstemps(path, 5);
  FILE* f = fdopen(fd, "w");
  std::fwrite(urdf.data(), 1, urdf.size(), f);
  std::fclose(f);
  char err[1000] = "";
  mjModel* mj = mj_loadXML(path, nullptr, err, sizeof(err));
  std::remove(path);
  if (mj == nullptr) {
    std::fprintf(stderr, "MuJoCo rejected the model: %s\n", err);
    return 1;
  }
  mj->opt.disableflags |= mjDSBL_CONTACT;
  mjData* md = mj_makeData(mj);
  std::vector<int> qpos_adr;
  std::vector<int> dof_adr;
  for (int k = 0; k < n; ++k) {
    const int jid = mj_name2id(mj, mjOBJ_JOINT, model.coordinate_names()[k].c_str());
    qpos_adr.push_back(jid >= 0 ? mj->jnt_qposadr[jid] : -1);
    dof_adr.push_back(jid >= 0 ? mj->jnt_dofadr[jid] : -1);
  }
  std::vector<double> mujoco(static_cast<std::size_t>(steps));
  for (int s = 0; s < steps; ++s) {
    for (int k = 0; k < n; ++k) {
      if (qpos_adr[k] < 0) continue;
      md->qpos[qpos_adr[k]] = qs[static_cast<std::size_t>(s)](k);
      md->qvel[dof_adr[k]] = vs[static_cast<std::size_t>(s)](k);
    }
    const double t0 = ThreadNs();
    mj_forward(mj, md);
    const double t1 = ThreadNs();
    mujoco[static_cast<std::size_t>(s)] = t1 - t0;
  }
  const int mj_nv = mj->nv;
  mj_deleteData(md);
  mj_deleteModel(mj);

  const Stats st = Summarise(total);
  const Stats stt = Summarise(total_timed);
  const Stats sm = Summarise(mujoco);
  std::printf("bench_controller: %d steps, Justin nv = %d (MuJoCo nv = %d)\n", steps, n, mj_nv);
  std::printf("%-28s %10s %10s %10s\n", "thread-CPU time [us]", "median", "p99", "mean");
  std::printf("%-28s %10.2f %10.2f %10.2f\n", "Controller::Step", st.median, st.p99, st.mean);
  std::printf("%-28s %10.2f %10.2f %10.2f\n", "  (with stage timer)", stt.median, stt.p99,
              stt.mean);
  for (int k = 0; k < core::kNumStages; ++k) {
    const Stats s = Summarise(stage[k]);
    std::printf("  %-26s %10.2f %10.2f %10.2f\n", core::StageName(static_cast<core::Stage>(k)),
                s.median, s.p99, s.mean);
  }
  std::printf("%-28s %10.2f %10.2f %10.2f\n", "mj_forward", sm.median, sm.p99, sm.mean);
  std::printf("ratio Step / mj_forward: median %.2f, p99 %.2f\n", st.median / sm.median,
              st.p99 / sm.p99);
  std::printf("targets: median <= 60 us (%s), p99 <= 150 us (%s)\n",
              st.median <= 60.0 ? "met" : "NOT met", st.p99 <= 150.0 ? "met" : "NOT met");
  std::printf("end stops active in %.1f %% of the steps, right manipulability in %.1f %%\n",
              100.0 * active_limits / steps, 100.0 * active_manip / steps);
  return 0;
}
