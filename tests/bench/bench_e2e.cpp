// bench_e2e: the whole loop with the real processes (issue 6): rwbc-plant publishes sensors k,
// rwbc-service computes, rwbc-plant receives the command answering k.
//
//  1. Lock-step (--steps N): rwbc-plant --lockstep and rwbc-service as children, the service
//     ACTIVE. The loop is the plant's own figure (its --stats-file: sensors k written until
//     command k is in the plant thread's hand, every step; the few braking answers before
//     ACTIVATE are counted and printed), beside a bare Fast DDS echo (bare_echo.hpp: this process
//     <-> a child) of samples of the same types and sizes, measured the same way, before and after
//     (back to back) and once more with the loop's work around the same DDS path (the pinger busy
//     between pings for the plant's median apply + step + publish, the echo busy for the
//     service's median compute before it answers), and with the plant's work alone (the echo
//     answering at once: the part of the ratio no change in the service can remove); ratios to
//     each, target <= 1.2. The headline run has no third reader, so each writer has one reader,
//     as in the echo; a second run with the tap follows (a tap makes each writer send every
//     sample twice). Where the time goes comes from that tap in this process (best-effort
//     readers of rwbc/plant/sensors and rwbc/plant/command, so no writer waits for it): the
//     writers' DDS source timestamps (CLOCK_REALTIME, one host) give sensors written -> command
//     written per ACTIVE step; rwbc/diagnostics names the CPU time of every 100th step (paired
//     per step) and rwbc/status the median and p99 of the last 1024.
//  2. Real time (--realtime S): rwbc-plant at 1 kHz wall clock + rwbc-service, S seconds after
//     ACTIVE, twice: first without the tap, judged by the plant's own count (its --stats-file:
//     steps whose newest command, taken right after sensors k were written, answers k - 1), then
//     with it. Per plant step k: in time if command k was there before the plant wrote sensors k+1
//     (right after that write it takes the newest command), bounded below by the tap's arrival
//     (a third process) and above by the service's write; missed if no command answers k (the
//     service answers the newest sample only). Plant braking steps (SensorState.braking), compute
//     time, the plant's overruns.
// Median, p99 (p99.9 for information). DDS on loopback (config/dds/loopback.xml) on one domain
// (--domain, default 8, used by no test); a guard participant reports foreign participants on it.
// Children get SIGTERM then SIGKILL on every exit path (and PR_SET_PDEATHSIG if this process
// dies); shared memory of killed children is cleaned with `fastdds shm clean`.
// --check makes behaviour (never timing) a pass/fail exit code, for the ctest smoke run.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <set>
#include <stdexcept>
#include <string>
#include <thread>

#include "bare_echo.hpp"
#include "e2e/evaluate.hpp"
#include "e2e/observe.hpp"
#include "e2e/report.hpp"
#include "e2e/run.hpp"
#include "test_domain_block.hpp"

namespace {

using namespace rwbc::bench;
using namespace rwbc::bench::e2e;
using namespace std::chrono_literals;

constexpr const char* kEchoTopics = "bench_e2e";

void Usage() {
  std::fprintf(stderr,
               "usage: bench_e2e [--steps N] [--realtime S] [--echo-samples N] [--domain D]\n"
               "                 [--watchdog-ms MS] [--shm] [--check] [--keep-logs]\n"
               "  --steps N         lock-step plant steps (default 20000; 0: no lock-step run)\n"
               "  --realtime S      real-time run, seconds after ACTIVE (default 60; 0: none)\n"
               "  --echo-samples N  bare echo round trips before and after (default 10000)\n"
               "  --domain D|auto   DDS domain (default 8, which no test uses; auto, for ctest:\n"
               "                    one in a block of test domains this run holds alone, else a\n"
               "                    free one of 1..6)\n"
               "  --watchdog-ms MS  the service's sensor watchdog (default 500: host stalls of\n"
               "                    20-160 ms would trip the shipped 30 ms)\n"
               "  --shm             everything on config/dds/loopback-shm.xml (shared memory and\n"
               "                    data sharing) instead of the default loopback.xml (UDP)\n"
               "  --check           exit 1 unless the behaviour checks pass (never timing)\n"
               "  --keep-logs       keep the children's logs\n");
}

/// The command line into \p o (--shm selects the shared-memory profile at once).
/// \return false, after the usage, on an unknown option or a value out of range.
bool ParseOptions(int argc, char** argv, Options& o) {
  try {
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      const auto value = [&]() -> std::string {
        if (i + 1 >= argc) throw std::invalid_argument(a + " needs a value");
        return argv[++i];
      };
      if (a == "--steps") {
        o.steps = std::stoull(value());
      } else if (a == "--realtime") {
        o.realtime_s = std::stod(value());
      } else if (a == "--echo-samples") {
        o.echo_samples = std::stoi(value());
      } else if (a == "--domain") {
        const std::string d = value();
        o.auto_domain = d == "auto";
        if (!o.auto_domain) o.domain = static_cast<std::uint32_t>(std::stoul(d));
      } else if (a == "--watchdog-ms") {
        o.watchdog_ms = std::stod(value());
      } else if (a == "--shm") {
        ::setenv(kShmProfileVariable, "1", 1);  // before any participant or child exists
      } else if (a == "--check") {
        o.check = true;
      } else if (a == "--keep-logs") {
        o.keep_logs = true;
      } else {
        throw std::invalid_argument("unknown option " + a);
      }
    }
    if (o.domain > 232 || o.realtime_s < 0 || o.realtime_s > 3600 || o.echo_samples < 1 ||
        o.watchdog_ms < 1) {
      throw std::invalid_argument("an option is out of range");
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_e2e: %s\n", e.what());
    Usage();
    return false;
  }
  return true;
}

/// A domain with no other participant on it, watched by the returned guard (null: none free).
std::unique_ptr<DomainGuard> ClaimDomain(Options& o) {
  // --domain auto: first the bench's id in a block of test domains that this process holds
  // alone (the lock files of tests/support/test_domain_block.hpp: no test on the host takes it
  // while the bench runs), then ids 1..6, which no test uses, from pid % 6.
  std::unique_ptr<DomainGuard> guard;
  const int tries = o.auto_domain ? 1 + 6 : 1;
  for (int t = 0; t < tries && !guard && !StopFlag().load(); ++t) {
    if (o.auto_domain) {
      const auto pid = static_cast<std::uint32_t>(::getpid());
      const auto u = static_cast<std::uint32_t>(t);
      o.domain = t == 0 ? rwbc::test::TestDomain(8) : 1U + (pid + u) % 6U;
    }
    auto candidate = std::make_unique<DomainGuard>(o.domain);
    std::this_thread::sleep_for(1500ms);  // discovery of anything already on the domain
    if (candidate->foreign().empty()) {
      candidate->ExpectOurs();
      guard = std::move(candidate);
    } else {
      std::fprintf(stderr, "bench_e2e: domain %u is in use (%s)\n", o.domain,
                   candidate->foreign().begin()->c_str());
    }
  }
  return guard;
}

/// Part 1 (the file comment): the lock-step loop without and with the tap between bare echoes.
/// \return false if a run failed.
bool BenchLockstep(const Options& o, const std::string& self, const std::string& dir,
                   Checks& checks) {
  constexpr std::size_t kJoints = kJustinJoints;
  constexpr std::size_t kWheels = kJustinWheels;
  const EchoRun before =
      BareEchoRun(o.domain, self, dir + "/echo_before.log", kEchoTopics,
                  MakeSensors(kJoints, kWheels), kJoints, kWheels, o.echo_samples);
  const LoopRun untapped = RunLoop(o, dir, /*lockstep=*/true, o.steps, 0.0, /*tapped=*/false);
  const LoopRun run = RunLoop(o, dir, /*lockstep=*/true, o.steps, 0.0);
  if (!before.ok || !untapped.ok || !run.ok) {
    std::fprintf(stderr, "bench_e2e: lock-step run failed: %s\n",
                 !before.ok     ? "bare echo (before)"
                 : !untapped.ok ? untapped.failure.c_str()
                                : run.failure.c_str());
    return false;
  }
  // The second echo with the plant's own sample and the service's command sizes.
  rwbc::SensorState ping = run.sensor_sample;
  rwbc::ActuatorCommand answer = run.command_sample;
  const std::size_t joints = run.have_samples ? answer.torques_nm().size() : kJoints;
  const std::size_t wheels = run.have_samples ? answer.leg_velocities_m_per_s().size() : kWheels;
  if (!run.have_samples) ping = MakeSensors(kJoints, kWheels);
  const EchoRun after = BareEchoRun(o.domain, self, dir + "/echo_after.log", kEchoTopics, ping,
                                    joints, wheels, o.echo_samples);
  // Once more with the loop's work around the same DDS path: the pinger busy between pings
  // as long as the plant's median apply + step + publish, the echo busy as long as the
  // service's median compute of ACTIVE steps before it answers.
  const EchoLoad load = LoopLoad(run);
  const EchoRun loaded = BareEchoRun(o.domain, self, dir + "/echo_loaded.log", kEchoTopics, ping,
                                     joints, wheels, o.echo_samples, load);
  // And with the plant's work alone (the echo answers at once).
  const EchoRun plant_only =
      BareEchoRun(o.domain, self, dir + "/echo_plant_only.log", kEchoTopics, ping, joints, wheels,
                  o.echo_samples, EchoLoad{load.ping_gap_s, 0.0});
  if (!after.ok || !loaded.ok || !plant_only.ok) {
    std::fprintf(stderr,
                 "bench_e2e: bare echo (after, with the loop's work or the plant's) failed\n");
    return false;
  }
  rwbc::SensorState synthetic_s = MakeSensors(kJoints, kWheels);
  rwbc::ActuatorCommand synthetic_c = MakeCommand(joints, wheels);
  rwbc::ActuatorCommand synthetic_before = MakeCommand(kJoints, kWheels);
  std::printf(
      "\nsamples: SensorState %u B (plant) / %u B (echo before), ActuatorCommand %u B "
      "(service) / %u B (echo after) / %u B (echo before)\n",
      Bytes(ping), Bytes(synthetic_s), Bytes(answer), Bytes(synthetic_c), Bytes(synthetic_before));
  ReportLockstep(untapped, run, before, after, loaded, plant_only, load, o.steps, checks);
  checks.Expect(run.have_samples && Bytes(ping) == Bytes(synthetic_s) &&
                    Bytes(answer) == Bytes(synthetic_before),
                "the echo's samples have the sizes of the plant's and the service's");
  return true;
}

/// Part 2 (the file comment): the real-time loop without, then with the tap.
/// \return false if a run failed.
bool BenchRealtime(const Options& o, const std::string& dir, Checks& checks) {
  const auto plant_steps = static_cast<std::uint64_t>((o.realtime_s + 120.0) * 1000.0);
  const LoopRun untapped =
      RunLoop(o, dir, /*lockstep=*/false, plant_steps, o.realtime_s, /*tapped=*/false);
  if (!untapped.ok) {
    std::fprintf(stderr, "bench_e2e: real-time run failed: %s\n", untapped.failure.c_str());
    return false;
  }
  ReportRealtimeUntapped(untapped, o.realtime_s, checks);
  const LoopRun run = RunLoop(o, dir, /*lockstep=*/false, plant_steps, o.realtime_s);
  if (!run.ok) {
    std::fprintf(stderr, "bench_e2e: real-time run failed: %s\n", run.failure.c_str());
    return false;
  }
  ReportRealtime(run, o.realtime_s, checks);
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // progress and errors interleave in order
  InstallStopHandler();
  if (IsEchoChild(argc, argv)) return EchoChildMain(argv);
  Options o;
  if (!ParseOptions(argc, argv, o)) return 2;
  ::setenv("FASTRTPS_DEFAULT_PROFILES_FILE", Profile().c_str(), 1);
  const std::string self = std::filesystem::read_symlink("/proc/self/exe").string();
  char pattern[] = "/tmp/bench_e2e_XXXXXX";
  if (::mkdtemp(pattern) == nullptr) return 1;
  const std::string dir = pattern;

  const std::unique_ptr<DomainGuard> guard = ClaimDomain(o);
  if (!guard) {
    std::fprintf(stderr, "bench_e2e: no free domain; pick one with --domain\n");
    return 1;
  }
  std::printf("bench_e2e: rwbc-plant + rwbc-service, DDS domain %u (%s), logs in %s\n", o.domain,
              ProfileLabel().c_str(), dir.c_str());
  Checks checks;
  int rc = 0;
  if (o.steps > 0 && !BenchLockstep(o, self, dir, checks)) return 1;
  if (o.realtime_s > 0 && !BenchRealtime(o, dir, checks)) return 1;
  const std::set<std::string> foreign = guard->foreign();
  checks.Expect(foreign.empty(), "no foreign participant on the domain during the run");
  for (const std::string& f : foreign) std::printf("    foreign participant: %s\n", f.c_str());
  std::printf("\nThe machine is shared: compare ratios within one run, not absolute times.\n");
  if (o.check && !checks.failed.empty()) {
    std::fflush(stdout);
    std::fprintf(stderr, "bench_e2e: %zu check(s) failed\n", checks.failed.size());
    rc = 1;
  }
  if (!o.keep_logs && rc == 0) {
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);
  }
  return rc;
}
