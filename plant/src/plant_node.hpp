#pragma once
/// \file
/// The rwbc-plant process loop: a Plant + DDS, real-time or lock-step clock.
///
/// Topics (all prefixed by the robot namespace, see rwbc::dds::TopicName):
///  - writes `rwbc/plant/sensors` (SensorState, one per step k; SensorQos(true) in both clocks:
///    reliable keep-last 1, so best-effort and reliable readers both match),
///    `rwbc/plant/description` (RobotDescription, latched: URDF, joint names and modes in the
///    order of every joint sequence, wheel module names),
///    `rwbc/plant/obstacles` (ObstacleArray, reliable keep-last, decimated),
///    `rwbc/plant/ground_truth` (PlantGroundTruth, best-effort, decimated, debug),
///    `rwbc/plant/contacts` (ContactArray, best-effort, decimated, debug);
///  - reads `rwbc/plant/command` (ActuatorCommand; SensorQos(lock_step)) and
///    `rwbc/plant/disturbance` (Disturbance, reliable).
///
/// Lock-step start: the plant takes step 0 only when its sensor writer has matched a reader and
/// its command reader a writer, and then waits for the command answering each published step.
/// A commander should create its command writer after its sensor reader has matched the plant's
/// sensor writer (else sample 0 may be dropped by the not-yet-matched reader and the run starts
/// with one lock-step timeout). While waiting for a command the plant thread polls for
/// lockstep_spin_us (plant.yaml lockstep.spin_us), then blocks. Real-time: a command "answers step
/// k"; once the newest command answers a step more than command_max_age_s of plant time ago, the
/// plant brakes.
///
/// Before the first valid command, and whenever the commands stop, are late or are malformed,
/// the plant brakes (joints held by damping motors, base stopped) and keeps stepping and
/// publishing, so a controller can take over or recover at any step.

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "plant_yaml.hpp"
#include "rwbc/plant_sim/plant.hpp"

namespace rwbc::plant {

/// Options of one run (the command line).
struct NodeOptions {
  std::uint32_t domain_id{0};
  std::string robot_namespace;
  bool lockstep{false};
  std::int64_t lockstep_timeout_ms{100};
  std::uint64_t max_steps{0};  ///< stop after this many steps; 0 = until stopped
  std::string urdf_text;       ///< published on plant/description
};

/// Figures of a finished run.
struct RunStats {
  std::uint64_t steps{0};
  double sim_time_s{0.0};
  double wall_time_s{0.0};
  std::uint64_t braked_steps{0};
  std::uint64_t rejected_commands{0};
  /// Samples on the plant's input topics (commands, disturbances) that did not decode.
  std::uint64_t undecodable_samples{0};
  std::uint64_t lockstep_timeouts{0};
  std::uint64_t realtime_overruns{0};  ///< real-time ticks skipped after a stall
  /// Real time: steps k ≥ 1 once a first command has arrived, and of those the steps whose
  /// newest command, taken right after sensors k were written, answered sensors k − 1 (or k):
  /// answered in time.
  std::uint64_t realtime_judged_steps{0};
  std::uint64_t realtime_in_time_steps{0};
  /// Lock-step: wall time from writing sensors k to holding command k, s (the DDS round trip
  /// plant → commander → plant, commander's work included). At most the last 2^20 samples.
  std::vector<double> round_trip_s;
  /// Thread CPU time of one Plant::Step, s. At most the last 2^20 samples.
  std::vector<double> step_cpu_s;
  /// Wall time of the stages of one cycle, s (at most the last 2^20 samples each): publishing
  /// (debug topics, sensor conversion and write), applying the command (conversion,
  /// disturbances), and Plant::Step.
  std::vector<double> publish_wall_s;
  std::vector<double> apply_wall_s;
  std::vector<double> step_wall_s;
};

/// Runs the plant until \p stop is set or NodeOptions::max_steps steps are taken.
/// \throws std::runtime_error if DDS entities cannot be created.
RunStats RunPlant(plant_sim::Plant& sim, const PlantProcessConfig& config,
                  const NodeOptions& options, const std::atomic<bool>& stop);

}  // namespace rwbc::plant
