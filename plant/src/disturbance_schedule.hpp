#pragma once

#include <cstddef>
#include <cstdint>
#include <mutex>
#include <string>
#include <vector>

#include "rwbc/plant_sim/plant_sim.hpp"

namespace rwbc::plant {

/// Disturbances from the DDS thread, held until the plant's sim time reaches their start.
///
/// rwbc/plant/disturbance samples carry a start time, so a client can write a push ahead of time
/// and it acts at that sim time, however late the client discovered the plant or however fast a
/// lock-step plant runs. The DDS side appends under a mutex; the plant thread takes what is due
/// once per step. Both sides work in storage reserved at construction: at most `capacity`
/// disturbances wait at once, and one more is refused (counted, reported once by the caller).
class DisturbanceSchedule {
 public:
  struct Entry {
    plant_sim::Disturbance disturbance;
    double start_time_s{0.0};
  };

  explicit DisturbanceSchedule(std::size_t capacity = 16);

  /// DDS thread. \return false if `capacity` disturbances already wait (this one is dropped).
  bool Add(const plant_sim::Disturbance& disturbance, double start_time_s);

  /// Plant thread: moves every waiting disturbance whose start time is at or before
  /// \p sim_time_s (half a step early counts: \p half_step_s) into \p due, oldest start first.
  /// \p due is cleared first; its capacity is reused.
  void TakeDue(double sim_time_s, double half_step_s, std::vector<Entry>& due);

  /// Disturbances refused because the schedule was full (any thread).
  [[nodiscard]] std::uint64_t dropped() const;
  [[nodiscard]] std::size_t waiting() const;
  [[nodiscard]] std::size_t capacity() const { return capacity_; }

 private:
  const std::size_t capacity_;
  mutable std::mutex mutex_;
  std::vector<Entry> waiting_;
  std::uint64_t dropped_{0};
};

}  // namespace rwbc::plant
