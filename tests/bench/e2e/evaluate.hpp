#pragma once
/// \file
/// Turning a LoopRun into figures and pass/fail checks: compute times, the plant's loop figure,
/// the loop's work for the loaded echo, what the tap saw of each lock-step and real-time step,
/// and the checks every lock-step run must pass (Checks collects them for --check).
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "bare_echo.hpp"
#include "e2e/run.hpp"

namespace rwbc::bench::e2e {

struct Checks {
  std::vector<std::string> failed;
  void Expect(bool ok, const std::string& what) {
    std::printf("  [%s] %s\n", ok ? "ok" : "FAILED", what.c_str());
    if (!ok) failed.push_back(what);
  }
};

/// The loop's work for the loaded echo: the plant's median apply + step + publish between pings,
/// the service's median compute of ACTIVE steps before the echo answers.
EchoLoad LoopLoad(const LoopRun& run);

/// The loop's figures from the plant's stats file (every step of the run).
Figures PlantLoop(const LoopRun& run);

/// What must hold for any lock-step run, from the plant's and the service's own reports.
void CheckLockstepRun(const LoopRun& run, std::uint64_t steps, const std::string& what,
                      Checks& checks);

/// What the tap saw of a lock-step run, step by step (times in s).
struct LockstepSteps {
  std::vector<double> tap_active;    ///< sensor write -> command arrival at the tap, torque answers
  std::vector<double> service_side;  ///< sensor write -> command write (source timestamps)
  std::vector<double> compute;       ///< compute of the diagnostics steps among those
  std::vector<double> service_minus_compute;  ///< service side minus compute, same step
  std::uint64_t sensors_seen{0};
  std::uint64_t braking_answers{0};
  std::uint64_t torque_answers{0};
  std::uint64_t duplicates{0};
};

LockstepSteps EvaluateLockstepSteps(const LoopRun& run);

/// What the tap saw of the real-time window: the plant steps whose sensors were written in it
/// (first..last, none unless \p any), each judged in time, late or missed.
struct RealtimeSteps {
  std::uint64_t first{0};
  std::uint64_t last{0};
  bool any{false};
  std::uint64_t plant_steps{0};  ///< last - first + 1
  std::uint64_t in_time{0};
  std::uint64_t written_in_time{0};  ///< written (not yet delivered) before sensors k+1
  std::uint64_t late{0};
  std::uint64_t missed{0};
  std::uint64_t unknown{0};  ///< sensors k+1 not seen: cannot judge
  std::uint64_t braking{0};
  std::uint64_t braking_answers{0};
  std::uint64_t sensors_seen{0};
  std::vector<double> answer_s;   ///< sensor write -> command arrival
  std::vector<double> service_s;  ///< sensor write -> command write
  std::vector<double> compute;    ///< diagnostics of the steps in the window
};

RealtimeSteps EvaluateRealtimeSteps(const LoopRun& run);

}  // namespace rwbc::bench::e2e
