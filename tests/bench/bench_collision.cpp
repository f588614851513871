// Self-collision stage on Justin (control law §5; issue 5 benchmark): HullSet::Update +
// SelfCollisionTask::Compute (culling, distances, distance Jacobians, effective masses,
// damping, torques) over random configurations inside the joint limits, beside a brute-force FCL
// sweep (distance of every non-excluded pair, tolerance 1e-9, GST_LIBCCD) of the same
// configurations in the same run. Thread-CPU time (CLOCK_THREAD_CPUTIME_ID); median, p99, p99.9.
#include <time.h>

#include <algorithm>
#include <cstdio>
#include <random>
#include <vector>

#include "../unit/collision/justin_collision.hpp"
#include "fcl_reference.hpp"
#include "rwbc/core/collision/collision.hpp"
#include "rwbc/core/common/params.hpp"
#include "rwbc/core/model/algorithms.hpp"
#include "rwbc/core/tasks/tasks.hpp"

namespace {

double ThreadSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

struct Stats {
  double median{0.0};
  double p99{0.0};
  double p999{0.0};
};

Stats Summarise(std::vector<double> t) {
  std::sort(t.begin(), t.end());
  auto at = [&t](double f) {
    return t[static_cast<std::size_t>(f * static_cast<double>(t.size() - 1))];
  };
  return {at(0.5), at(0.99), at(0.999)};
}

}  // namespace

int main(int argc, char** argv) {
  const int configurations = argc > 1 ? std::atoi(argv[1]) : 20000;
  rwbc::test::JustinCollision j;
  namespace core = rwbc::core;
  core::Workspace ws(j.model);
  const int n = j.model.nv();
  core::SelfCollisionTask task(j.model, j.collision);
  const rwbc_test::FclDistanceReference fcl(j.hulls, 1e-9);
  const core::ParameterSet p = core::ParameterSet::Defaults();
  const core::CollisionGains gains{};
  std::mt19937_64 rng(2012);
  std::normal_distribution<double> g(0.0, 0.5);
  Eigen::MatrixXd M(n, n);
  core::Workspace ws_m(j.model);  // holds M̃'s factor, as in the controller
  core::MassMatrixFactor llt;
  Eigen::VectorXd v(n);
  std::vector<double> t_stage;
  std::vector<double> t_fcl;
  t_stage.reserve(static_cast<std::size_t>(configurations));
  t_fcl.reserve(static_cast<std::size_t>(configurations));
  long active = 0;
  long computed = 0;
  double sink = 0.0;
  for (int c = 0; c < configurations; ++c) {
    const Eigen::VectorXd q = j.RandomConfiguration(rng);
    for (int k = 0; k < n; ++k) v(k) = g(rng);
    core::ForwardKinematics(j.model, ws, q);
    core::ComputeMassMatrix(j.model, ws);
    M = ws.M + Eigen::MatrixXd::Identity(n, n);  // stands in for M̃ (its factor is the controller's)
    ws_m.M = M;
    core::FactorizeMassMatrix(j.model, ws_m);
    llt.Bind(j.model, ws_m);
    const core::TaskContext ctx{j.model, ws, M, llt, q, v, p, 1e-3};
    const double t0 = ThreadSeconds();
    j.hulls.Update(ws);
    task.Compute(ctx, j.hulls, gains);
    const double t1 = ThreadSeconds();
    double fcl_min = 1e9;
    for (const auto& [a, b] : task.pairs())
      fcl_min = std::min(fcl_min, fcl.Distance(j.hulls, a, b));
    const double t2 = ThreadSeconds();
    t_stage.push_back(t1 - t0);
    t_fcl.push_back(t2 - t1);
    active += task.diagnostics().active_pairs;
    computed += task.diagnostics().computed_pairs;
    sink += fcl_min + task.torque()(0);
  }
  const Stats s = Summarise(t_stage);
  const Stats f = Summarise(t_fcl);
  std::printf(
      "bench_collision: %d random configurations, %zu candidate pairs; per configuration "
      "%.1f pairs past culling, %.2f active (d < d0)\n",
      configurations, task.pairs().size(), static_cast<double>(computed) / configurations,
      static_cast<double>(active) / configurations);
  std::printf("  self-collision stage : median %7.2f us  p99 %7.2f us  p99.9 %7.2f us\n",
              1e6 * s.median, 1e6 * s.p99, 1e6 * s.p999);
  std::printf("  FCL brute-force sweep: median %7.2f us  p99 %7.2f us  p99.9 %7.2f us\n",
              1e6 * f.median, 1e6 * f.p99, 1e6 * f.p999);
  std::printf("  ratio sweep / stage (median): %.1f; target median <= 30 us: %s\n",
              f.median / s.median, s.median <= 30e-6 ? "met" : "MISSED");
  return sink == 12345.678 ? 1 : 0;
}
