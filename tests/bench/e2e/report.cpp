#include "e2e/report.hpp"

#include <algorithm>
#include <cstdio>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "e2e/observe.hpp"

namespace rwbc::bench::e2e {

namespace {

void Row(const char* name, const Figures& f) {
  std::printf("  %-50s %9.1f us %9.1f us %9.1f us  (n = %zu)\n", name, 1e6 * f.median, 1e6 * f.p99,
              1e6 * f.p999, f.n);
}

void Header() { std::printf("  %-50s %12s %12s %12s\n", "", "median", "p99", "p99.9"); }

double Ratio(double a, double b) { return b > 0.0 ? a / b : 0.0; }

void PrintStatusWindow(const char* what, const std::optional<rwbc::ServiceStatus>& s) {
  if (!s) {
    std::printf("  %-50s (no status)\n", what);
    return;
  }
  const rwbc::LoopStatistics& l = s->loop();
  std::printf("  %-50s %9.1f us %9.1f us   max %.1f us  (last 1024 of %llu steps, %llu missed)\n",
              what, 1e6 * l.compute_time_median_s(), 1e6 * l.compute_time_p99_s(),
              1e6 * l.compute_time_max_s(), static_cast<unsigned long long>(l.steps()),
              static_cast<unsigned long long>(l.sensor_samples_missed()));
}

// --------------------------------------------------------------------------- lock-step

/// ReportLockstep's headline: the loop without the tap beside the bare echo, back to back.
void PrintLoopAndEcho(const Figures& loop, const EchoRun& before, const EchoRun& after,
                      const Figures& bare, const std::vector<double>& compute,
                      std::uint64_t steps) {
  std::printf("\n== lock-step: %llu plant steps, service ACTIVE ==\n",
              static_cast<unsigned long long>(steps));
  std::printf("  round trip = sensors k written until command k is in the waiting thread's hand\n");
  Header();
  Row("loop plant->service->plant (the plant's figure)", loop);
  Row("bare Fast DDS echo, same types (before)", Percentiles(before.woken_s));
  Row("bare Fast DDS echo, same types (after)", Percentiles(after.woken_s));
  Row("bare Fast DDS echo, both", bare);
  std::printf("  %-50s %12.2f %12.2f   target <= 1.2\n", "ratio loop / bare echo",
              Ratio(loop.median, bare.median), Ratio(loop.p99, bare.p99));
  // The loop is an echo's two hops with the control step in between, so its ratio to the echo
  // is at least about 1 + compute / echo, whatever the service's own overhead (medians of
  // separate samples: an estimate).
  if (!compute.empty()) {
    const double compute_median = Percentiles(compute).median;
    std::printf("  %-50s %12.2f %12s   (compute median %.1f us, run with the tap)\n",
                "floor of that ratio: (echo + compute) / echo",
                Ratio(bare.median + compute_median, bare.median), "", 1e6 * compute_median);
  }
}

/// ReportLockstep: the loop beside the echo with the loop's work and with the plant's alone.
void PrintLoopAndLoadedEchoes(const LoopRun& untapped, const Figures& loop, const Figures& bare,
                              const EchoRun& loaded, const EchoRun& plant_only,
                              const EchoLoad& load) {
  const double braked = Stat(untapped.plant_stats, "braked_steps");
  const Figures bare_loaded = Percentiles(loaded.woken_s);
  std::printf(
      "  the echo with the loop's work (pinger busy %.1f us between pings, echo busy %.1f us\n"
      "  before answering: the plant's median apply + step + publish, the service's median\n"
      "  compute, both from the run with the tap):\n",
      1e6 * load.ping_gap_s, 1e6 * load.echo_work_s);
  Row("bare Fast DDS echo with the loop's work", bare_loaded);
  std::printf("  %-50s %12.2f %12.2f   target <= 1.2\n", "ratio loop / that echo",
              Ratio(loop.median, bare_loaded.median), Ratio(loop.p99, bare_loaded.p99));
  // The plant's half of that work alone: what no change in the service can take off the loop.
  // loop / bare echo = (this echo / bare echo) x (loop / this echo); the second factor is the
  // service's share (its compute and its own path).
  const Figures bare_plant_only = Percentiles(plant_only.woken_s);
  std::printf(
      "  the echo with the plant's work only (pinger busy %.1f us, the echo answers at once):\n",
      1e6 * load.ping_gap_s);
  Row("bare Fast DDS echo with the plant's work", bare_plant_only);
  std::printf("  %-50s %12.2f %12.2f   (the plant's duty cycle alone)\n",
              "ratio echo with the plant's work / bare echo",
              Ratio(bare_plant_only.median, bare.median), Ratio(bare_plant_only.p99, bare.p99));
  std::printf("  %-50s %12.2f %12.2f   (the service's share)\n",
              "ratio loop / echo with the plant's work", Ratio(loop.median, bare_plant_only.median),
              Ratio(loop.p99, bare_plant_only.p99));
  std::printf(
      "  (the plant's figure covers every step: %.0f braked steps before ACTIVE, %.2f %%)\n",
      braked, 100.0 * braked / std::max(1.0, Stat(untapped.plant_stats, "steps")));
}

/// ReportLockstep: the run with the tap and where its time goes.
void PrintTappedLockstep(const LoopRun& run, const LockstepSteps& t, const Figures& bare,
                         const std::vector<double>& bare_listener, std::uint64_t steps) {
  const auto& s = run.plant_stats;
  const Figures loop_tapped = PlantLoop(run);
  std::printf(
      "  the same run again with the tap, a third process reading both topics (each writer\n"
      "  then sends every sample twice; the rows below come from this run):\n");
  Row("loop with the tap (the plant's figure)", loop_tapped);
  std::printf("  %-50s %12.2f %12.2f\n", "ratio loop with the tap / bare echo",
              Ratio(loop_tapped.median, bare.median), Ratio(loop_tapped.p99, bare.p99));
  std::printf("  where the time goes, ACTIVE steps (writers' source timestamps):\n");
  Row("sensor write -> command write (service side)", Percentiles(t.service_side));
  Row("  minus compute, same step (diagnostics steps)", Percentiles(t.service_minus_compute));
  Row("compute, diagnostics of ACTIVE steps", Percentiles(t.compute));
  PrintStatusWindow("compute, rwbc/status window",
                    LastStatusIn(run.statuses, rwbc::SERVICE_MODE_ACTIVE, 0));
  Row("plant step CPU time", StepCpu(s));
  std::printf("  seen from a third process (tap arrival minus the plant's write):\n");
  Row("loop, ACTIVE steps, tap", Percentiles(t.tap_active));
  Row("bare Fast DDS echo, listener arrival, both", Percentiles(bare_listener));
  std::printf(
      "  plant: %g steps in %.2f s wall (real-time factor %.2f), %g lock-step timeouts, "
      "%g commands rejected, %g braked steps (the run with the tap)\n",
      Stat(s, "steps"), Stat(s, "wall_time_s"), Stat(s, "real_time_factor"),
      Stat(s, "lockstep_timeouts"), Stat(s, "rejected_commands"), Stat(s, "braked_steps"));
  std::printf(
      "  tap: %llu of %llu sensor samples seen; answers seen: %llu braking (before "
      "ACTIVE), %llu torque, %llu duplicates\n",
      static_cast<unsigned long long>(t.sensors_seen), static_cast<unsigned long long>(steps),
      static_cast<unsigned long long>(t.braking_answers),
      static_cast<unsigned long long>(t.torque_answers),
      static_cast<unsigned long long>(t.duplicates));
}

/// ReportLockstep's checks: both runs complete, the tap's view, shared memory as the profile says.
void ExpectLockstep(const LoopRun& untapped, const LoopRun& run, const LockstepSteps& t,
                    std::uint64_t steps, Checks& checks) {
  CheckLockstepRun(untapped, steps, "lock-step", checks);
  CheckLockstepRun(run, steps, "lock-step with the tap", checks);
  checks.Expect(t.torque_answers > steps / 2,
                "lock-step with the tap: the tap saw torque commands for most steps");
  checks.Expect(!t.compute.empty(), "lock-step with the tap: diagnostics named ACTIVE steps");
  const bool shm = ShmProfileSelected();
  for (const auto& [r, what] : {std::pair<const LoopRun*, const char*>{&untapped, "lock-step"},
                                {&run, "lock-step with the tap"}}) {
    std::printf("  %s: Fast DDS files in /dev/shm mapped once ACTIVE: service %d, plant %d (%s)\n",
                what, r->service_shm_maps, r->plant_shm_maps, ProfileLabel().c_str());
    checks.Expect(r->service_shm_maps >= 0 && r->plant_shm_maps >= 0 &&
                      (r->service_shm_maps > 0) == shm && (r->plant_shm_maps > 0) == shm,
                  std::string(what) +
                      (shm ? ": service and plant used shared memory (loopback-shm.xml)"
                           : ": service and plant mapped nothing from /dev/shm (loopback.xml)"));
  }
}

// --------------------------------------------------------------------------- real time

/// The plant's own count of steps answered in time (real time, whole run).
void PrintPlantInTime(const std::map<std::string, double>& s) {
  const double judged = Stat(s, "realtime_judged_steps");
  const double in_time = Stat(s, "realtime_in_time_steps");
  std::printf(
      "  the plant's own count (whole run from the first command, start and stop included):\n"
      "  command k-1 in hand when the plant wrote sensors k:  %8.0f of %.0f  %6.2f %%\n",
      in_time, judged, judged > 0 ? 100.0 * in_time / judged : 0.0);
}

/// ReportRealtime: the plant steps of the window as the tap judged them.
void PrintRealtimeSteps(const LoopRun& run, const RealtimeSteps& t, double seconds) {
  const auto pct = [&](std::uint64_t n) {
    return t.plant_steps > 0 ? 100.0 * static_cast<double>(n) / static_cast<double>(t.plant_steps)
                             : 0.0;
  };
  std::printf("\n== real time: plant at 1 kHz wall clock, %.0f s measured after ACTIVE ==\n",
              seconds);
  std::printf(
      "  plant steps in the window: %llu (%.0f per wall second); tap saw %llu sensor samples\n",
      static_cast<unsigned long long>(t.plant_steps),
      static_cast<double>(t.plant_steps) /
          std::max(1e-9, 1e-9 * static_cast<double>(run.window_end_ns - run.window_begin_ns)),
      static_cast<unsigned long long>(t.sensors_seen));
  std::printf(
      "  in time = command k in hand before the plant writes sensors k+1 and takes the\n"
      "  newest command; judged by the tap's arrival (a lower bound: the tap, a third\n"
      "  process, reads no earlier than the plant) and by the service's write (an upper\n"
      "  bound: delivery takes time)\n");
  std::printf("  command k seen by the tap before sensors k+1:    %8llu  %6.2f %%\n",
              static_cast<unsigned long long>(t.in_time), pct(t.in_time));
  std::printf("  command k written before sensors k+1:            %8llu  %6.2f %%\n",
              static_cast<unsigned long long>(t.written_in_time), pct(t.written_in_time));
  std::printf("  command k seen by the tap later (late):          %8llu  %6.2f %%\n",
              static_cast<unsigned long long>(t.late), pct(t.late));
  std::printf("  no command answering k (missed):                 %8llu  %6.2f %%\n",
              static_cast<unsigned long long>(t.missed), pct(t.missed));
  if (t.unknown > 0) {
    std::printf("  answered, sensors k+1 not seen (not judged):     %8llu  %6.2f %%\n",
                static_cast<unsigned long long>(t.unknown), pct(t.unknown));
  }
  std::printf(
      "  plant braking steps (stale command, > %s):        %8llu  %6.2f %%; braking answers %llu\n",
      "20 ms", static_cast<unsigned long long>(t.braking), pct(t.braking),
      static_cast<unsigned long long>(t.braking_answers));
}

}  // namespace

void ReportLockstep(const LoopRun& untapped, const LoopRun& run, const EchoRun& before,
                    const EchoRun& after, const EchoRun& loaded, const EchoRun& plant_only,
                    const EchoLoad& load, std::uint64_t steps, Checks& checks) {
  const LockstepSteps t = EvaluateLockstepSteps(run);
  std::vector<double> bare_listener = before.listener_s;
  bare_listener.insert(bare_listener.end(), after.listener_s.begin(), after.listener_s.end());
  std::vector<double> bare_woken = before.woken_s;
  bare_woken.insert(bare_woken.end(), after.woken_s.begin(), after.woken_s.end());
  const Figures loop = PlantLoop(untapped);
  const Figures bare = Percentiles(bare_woken);

  PrintLoopAndEcho(loop, before, after, bare, t.compute, steps);
  PrintLoopAndLoadedEchoes(untapped, loop, bare, loaded, plant_only, load);
  PrintTappedLockstep(run, t, bare, bare_listener, steps);
  ExpectLockstep(untapped, run, t, steps, checks);
}

void ReportRealtimeUntapped(const LoopRun& run, double seconds, Checks& checks) {
  const auto& s = run.plant_stats;
  std::printf("\n== real time without the tap: plant at 1 kHz wall clock, %.0f s after ACTIVE ==\n",
              seconds);
  PrintPlantInTime(s);
  PrintStatusWindow("compute, rwbc/status window at the end",
                    LastStatusIn(run.statuses, rwbc::SERVICE_MODE_ACTIVE, 0));
  std::printf(
      "  watchdog FAULTs after ACTIVE: %zu, re-activations: %zu; plant: %g braked steps, %g "
      "real-time overruns (stalls > 20 ms), %g rejected\n",
      CountFaults(run.statuses, run.active_ns, run.end_ns), run.reactivations,
      Stat(s, "braked_steps"), Stat(s, "realtime_overruns"), Stat(s, "rejected_commands"));
  checks.Expect(run.plant_exit == 0,
                "real time without the tap: the plant stopped cleanly on SIGTERM");
  checks.Expect(Stat(s, "realtime_judged_steps") > 0.0,
                "real time without the tap: the plant received commands and judged steps");
  checks.Expect(Stat(s, "rejected_commands") == 0.0,
                "real time without the tap: the plant rejected no command");
}

void ReportRealtime(const LoopRun& run, double seconds, Checks& checks) {
  const RealtimeSteps t = EvaluateRealtimeSteps(run);
  const std::vector<double>& compute = t.compute;
  const auto at_begin = LastStatusIn(run.statuses, rwbc::SERVICE_MODE_ACTIVE, run.window_begin_ns);
  const auto at_end = LastStatusIn(run.statuses, rwbc::SERVICE_MODE_ACTIVE, run.window_end_ns);
  const auto& s = run.plant_stats;

  PrintRealtimeSteps(run, t, seconds);
  std::optional<unsigned long long> window_steps;  // the service's, from rwbc/status
  if (at_begin && at_end) {
    const auto d_steps = at_end->loop().steps() - at_begin->loop().steps();
    window_steps = d_steps;
    const auto d_missed =
        at_end->loop().sensor_samples_missed() - at_begin->loop().sensor_samples_missed();
    std::printf(
        "  service (rwbc/status, between the window's ends, 0.5 s resolution): %llu steps "
        "computed, %llu sensor samples skipped\n",
        static_cast<unsigned long long>(d_steps), static_cast<unsigned long long>(d_missed));
  }
  std::printf("  watchdog FAULTs in the window: %zu, re-activations: %zu\n",
              CountFaults(run.statuses, run.window_begin_ns, run.window_end_ns), run.reactivations);
  Header();
  Row("sensor write -> command arrival (tap)", Percentiles(t.answer_s));
  Row("sensor write -> command write", Percentiles(t.service_s));
  Row("compute, diagnostics in the window", Percentiles(compute));
  PrintStatusWindow("compute, rwbc/status window at the end", at_end);
  Row("plant step CPU time", StepCpu(s));
  std::printf(
      "  plant (whole run, start and stop included): %g steps in %.2f s wall (x%.3f), %g "
      "braked, %g real-time overruns (stalls > 20 ms), %g rejected\n",
      Stat(s, "steps"), Stat(s, "wall_time_s"), Stat(s, "real_time_factor"),
      Stat(s, "braked_steps"), Stat(s, "realtime_overruns"), Stat(s, "rejected_commands"));
  PrintPlantInTime(s);
  checks.Expect(run.plant_exit == 0, "real time: the plant stopped cleanly on SIGTERM");
  checks.Expect(t.plant_steps > 0 && t.sensors_seen > 0,
                "real time: the plant stepped and published");
  checks.Expect(t.in_time + t.late > 0 && t.braking_answers < t.in_time + t.late,
                "real time: the service answered with torque commands");
  checks.Expect(Stat(s, "rejected_commands") == 0.0, "real time: the plant rejected no command");
  // rwbc/diagnostics comes every 100th step (10 Hz): a service the host starved of CPU (a CI
  // run with a container build beside it computed 73 steps in a 3 s window) may publish none
  // in the window. That is reported above, not a broken diagnostics path.
  const bool starved = window_steps && *window_steps < 200;
  if (compute.empty() && starved) {
    std::printf("  [note] no diagnostics in the window: the service computed %llu steps in it\n",
                *window_steps);
  }
  checks.Expect(!compute.empty() || starved, "real time: diagnostics named steps of the window");
}

}  // namespace rwbc::bench::e2e
