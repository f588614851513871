#include "e2e/evaluate.hpp"

#include <algorithm>
#include <fstream>
#include <functional>
#include <map>
#include <utility>

namespace rwbc::bench::e2e {

namespace {

/// Compute times (s) of the diagnostics samples whose step satisfies \p in.
std::vector<double> ComputeTimes(const LoopRun& run, const std::function<bool(std::uint64_t)>& in) {
  std::vector<double> v;
  for (const auto& d : run.diagnostics) {
    if (in(d.step)) v.push_back(d.compute_s);
  }
  return v;
}

/// Steps named in the plant log's lock-step timeout warnings ("no command for step k").
std::vector<std::uint64_t> TimedOutSteps(const std::string& log) {
  std::vector<std::uint64_t> steps;
  std::ifstream in(log);
  const std::string key = "no command for step ";
  for (std::string line; std::getline(in, line);) {
    const auto at = line.find(key);
    if (at != std::string::npos) steps.push_back(std::stoull(line.substr(at + key.size())));
  }
  return steps;
}

/// Compute times of the ACTIVE steps that the tap saw answered with torques, paired with the
/// service side (sensor write -> command write) of the same step.
std::vector<std::pair<double, double>> ActiveComputeAndServiceSide(const LoopRun& run) {
  std::vector<std::pair<double, double>> pairs;
  for (const auto& d : run.diagnostics) {
    if (d.step >= run.steps.size()) continue;
    const StepRecord& r = run.steps[d.step];
    if (r.commands == 0 || r.sensor_written_ns == 0 || r.command_brake) continue;
    pairs.emplace_back(d.compute_s,
                       1e-9 * static_cast<double>(r.command_written_ns - r.sensor_written_ns));
  }
  return pairs;
}

}  // namespace

EchoLoad LoopLoad(const LoopRun& run) {
  EchoLoad load;
  const auto& s = run.plant_stats;
  load.ping_gap_s = std::max(0.0, Stat(s, "apply_median_s")) +
                    std::max(0.0, Stat(s, "step_wall_median_s")) +
                    std::max(0.0, Stat(s, "publish_median_s"));
  std::vector<double> compute;
  for (const auto& [c, side] : ActiveComputeAndServiceSide(run)) compute.push_back(c);
  load.echo_work_s = Percentiles(compute).median;
  return load;
}

Figures PlantLoop(const LoopRun& run) {
  const auto& s = run.plant_stats;
  return {static_cast<std::size_t>(std::max(0.0, Stat(s, "round_trip_samples"))),
          Stat(s, "round_trip_median_s"), Stat(s, "round_trip_p99_s"),
          Stat(s, "round_trip_p999_s")};
}

void CheckLockstepRun(const LoopRun& run, std::uint64_t steps, const std::string& what,
                      Checks& checks) {
  const auto& s = run.plant_stats;
  // Step 0 may time out: the plant starts once its endpoints matched the service's, and the
  // service's reader can match a moment later (plant_node.hpp, "Lock-step start").
  const std::vector<std::uint64_t> timed_out = TimedOutSteps(run.plant_log);
  const bool only_step0 =
      std::all_of(timed_out.begin(), timed_out.end(), [](std::uint64_t k) { return k == 0; });
  const double timeouts = Stat(s, "lockstep_timeouts");
  checks.Expect(run.plant_exit == 0 && Stat(s, "steps") == static_cast<double>(steps),
                what + ": the plant ran all " + std::to_string(steps) + " steps and exited 0");
  checks.Expect(timeouts >= 0.0 && timeouts <= 1.0 && only_step0 &&
                    static_cast<double>(timed_out.size()) == timeouts &&
                    Stat(s, "rejected_commands") == 0.0,
                what + ": every step after step 0 answered (no timeout, no rejected command)");
  checks.Expect(Stat(s, "round_trip_samples") == static_cast<double>(steps) - timeouts,
                what + ": the plant timed every answered step");
  const auto last = LastStatusIn(run.statuses, rwbc::SERVICE_MODE_ACTIVE, 0);
  checks.Expect(last && last->loop().steps() > 0 && last->loop().sensor_samples_missed() == 0,
                what + ": the service computed steps and missed no sensor sample");
  checks.Expect(CountFaults(run.statuses, run.active_ns, run.end_ns) == 0,
                what + ": the service stayed ACTIVE (no FAULT) until the plant finished");
}

LockstepSteps EvaluateLockstepSteps(const LoopRun& run) {
  std::vector<double> tap_active;
  std::vector<double> service_side;  // sensor write -> command write (source timestamps)
  std::map<std::uint64_t, double> service_side_of_step;
  std::uint64_t sensors_seen = 0;
  std::uint64_t braking_answers = 0;
  std::uint64_t torque_answers = 0;
  std::uint64_t duplicates = 0;
  for (std::size_t k = 0; k < run.steps.size(); ++k) {
    const StepRecord& r = run.steps[k];
    if (r.sensor_written_ns != 0) ++sensors_seen;
    if (r.commands > 1) duplicates += r.commands - 1U;
    if (r.commands == 0 || r.sensor_written_ns == 0) continue;
    if (r.command_brake) {
      ++braking_answers;
      continue;
    }
    ++torque_answers;
    tap_active.push_back(1e-9 * static_cast<double>(r.command_seen_ns - r.sensor_written_ns));
    const double w = 1e-9 * static_cast<double>(r.command_written_ns - r.sensor_written_ns);
    service_side.push_back(w);
    service_side_of_step[k] = w;
  }
  std::vector<double> compute;
  std::vector<double> service_minus_compute;
  for (const auto& d : run.diagnostics) {
    const auto it = service_side_of_step.find(d.step);
    if (it == service_side_of_step.end()) continue;
    compute.push_back(d.compute_s);
    service_minus_compute.push_back(it->second - d.compute_s);
  }
  return {.tap_active = std::move(tap_active),
          .service_side = std::move(service_side),
          .compute = std::move(compute),
          .service_minus_compute = std::move(service_minus_compute),
          .sensors_seen = sensors_seen,
          .braking_answers = braking_answers,
          .torque_answers = torque_answers,
          .duplicates = duplicates};
}

RealtimeSteps EvaluateRealtimeSteps(const LoopRun& run) {
  // Steps whose sensor sample the plant wrote inside the window.
  std::uint64_t first = 0;
  std::uint64_t last = 0;
  bool any = false;
  for (std::size_t k = 0; k < run.steps.size(); ++k) {
    const std::int64_t w = run.steps[k].sensor_written_ns;
    if (w >= run.window_begin_ns && w <= run.window_end_ns && w != 0) {
      if (!any) first = k;
      last = k;
      any = true;
    }
  }
  std::uint64_t in_time = 0;
  std::uint64_t written_in_time = 0;  // written (not yet delivered) before sensors k+1
  std::uint64_t late = 0;
  std::uint64_t missed = 0;
  std::uint64_t unknown = 0;  // sensors k+1 not seen: cannot judge
  std::uint64_t braking = 0;
  std::uint64_t braking_answers = 0;
  std::uint64_t sensors_seen = 0;
  std::vector<double> answer_s;   // sensor write -> command arrival
  std::vector<double> service_s;  // sensor write -> command write
  for (std::uint64_t k = first; any && k <= last; ++k) {
    const StepRecord& r = run.steps[k];
    if (r.sensor_written_ns != 0) ++sensors_seen;
    if (r.sensor_braking) ++braking;
    if (r.commands == 0) {
      ++missed;
      continue;
    }
    if (r.command_brake) ++braking_answers;
    if (r.sensor_written_ns != 0) {
      answer_s.push_back(1e-9 * static_cast<double>(r.command_seen_ns - r.sensor_written_ns));
      service_s.push_back(1e-9 * static_cast<double>(r.command_written_ns - r.sensor_written_ns));
    }
    const std::int64_t next =
        k + 1 < run.steps.size() ? run.steps[k + 1].sensor_written_ns : std::int64_t{0};
    if (next == 0) {
      ++unknown;
    } else if (r.command_seen_ns <= next) {
      ++in_time;
    } else {
      ++late;
    }
    if (next != 0 && r.command_written_ns <= next) ++written_in_time;
  }
  const std::uint64_t plant_steps = any ? last - first + 1 : 0;
  const auto in_window = [&](std::uint64_t step) { return any && step >= first && step <= last; };
  return {.first = first,
          .last = last,
          .any = any,
          .plant_steps = plant_steps,
          .in_time = in_time,
          .written_in_time = written_in_time,
          .late = late,
          .missed = missed,
          .unknown = unknown,
          .braking = braking,
          .braking_answers = braking_answers,
          .sensors_seen = sensors_seen,
          .answer_s = std::move(answer_s),
          .service_s = std::move(service_s),
          .compute = ComputeTimes(run, in_window)};
}

}  // namespace rwbc::bench::e2e
