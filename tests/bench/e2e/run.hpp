#pragma once
/// \file
/// Starting the processes and recording a run: the command-line Options, one run of the loop
/// (RunLoop: rwbc-service and rwbc-plant as children, the service ACTIVE, what the tap and the
/// service client saw, the plant's --stats-file) as a LoopRun, and figures from that stats file
/// (Stat, StepCpu).
#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "bare_echo.hpp"
#include "e2e/observe.hpp"

namespace rwbc::bench::e2e {

struct Options {
  std::uint64_t steps{20000};
  double realtime_s{60.0};
  int echo_samples{10000};
  std::uint32_t domain{8};
  bool auto_domain{false};
  double watchdog_ms{500.0};
  bool check{false};
  bool keep_logs{false};
};

// --------------------------------------------------------------------------- plant statistics

/// The value of \p key in the plant's stats \p s (its --stats-file), -1 if it is not there.
double Stat(const std::map<std::string, double>& s, const std::string& key);

/// The plant's step CPU time (median, p99, p99.9 of every step) from its stats \p s.
Figures StepCpu(const std::map<std::string, double>& s);

// --------------------------------------------------------------------------- the runs

struct LoopRun {
  bool ok{false};
  // Fast DDS files in /dev/shm (fastrtps_*, fast_datasharing_*) the service and the plant mapped
  // once ACTIVE, read from /proc/<pid>/maps; -1 if that could not be read.
  int service_shm_maps{-1};
  int plant_shm_maps{-1};
  std::string failure;
  std::vector<StepRecord> steps;
  std::vector<ServiceClient::Diag> diagnostics;
  std::vector<ServiceClient::Status> statuses;
  std::map<std::string, double> plant_stats;
  std::string plant_log;
  int plant_exit{-1};
  int service_exit{-1};
  std::int64_t active_ns{0};        ///< ACTIVE confirmed
  std::int64_t window_begin_ns{0};  ///< real time: measured window
  std::int64_t window_end_ns{0};
  std::int64_t end_ns{0};  ///< lock-step: the plant finished; real time: the window ended
  std::size_t reactivations{0};
  rwbc::SensorState sensor_sample;
  rwbc::ActuatorCommand command_sample;
  bool have_samples{false};
};

/// Starts the service and the plant (lock-step with \p plant_steps, or real time), activates the
/// service, and records the loop: until the plant stops (lock-step) or for \p realtime_s seconds.
/// With \p tapped false there is no tap: the plant's and the service's writers then have one
/// reader each, as the bare echo's writers do (run.steps stays empty, no samples).
LoopRun RunLoop(const Options& o, const std::string& dir, bool lockstep, std::uint64_t plant_steps,
                double realtime_s, bool tapped = true);

}  // namespace rwbc::bench::e2e
