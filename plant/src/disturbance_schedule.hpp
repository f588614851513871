#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "rwbc/dds/mailbox.hpp"
#include "rwbc/plant_sim/plant.hpp"

namespace rwbc::plant {

/// Disturbances from the DDS thread, held until the plant's sim time reaches their start.
///
/// rwbc/plant/disturbance samples carry a start time, so a client can write a push ahead of time
/// and it acts at that sim time, however late the client discovered the plant or however fast a
/// lock-step plant runs. The DDS side hands each one over through a Mailbox; the plant thread
/// moves them into its own list of waiting disturbances once per step and takes what is due.
/// At most `capacity` wait in each; one more is refused and counted.
class DisturbanceSchedule {
 public:
  struct Entry {
    plant_sim::Disturbance disturbance;
    double start_time_s{0.0};
  };

  explicit DisturbanceSchedule(std::size_t capacity = 16);

  /// DDS thread. \return false if the hand-off is full (this one is dropped).
  bool Add(const plant_sim::Disturbance& disturbance, double start_time_s);

  /// Plant thread: moves every disturbance whose start time is at or before \p sim_time_s
  /// (half a step early counts: \p half_step_s) into \p due, oldest start first. \p due is
  /// cleared first; its capacity is reused.
  void TakeDue(double sim_time_s, double half_step_s, std::vector<Entry>& due);

  /// Disturbances refused so far (the hand-off or the waiting list full). Plant thread.
  [[nodiscard]] std::uint64_t dropped() const { return inbox_.dropped() + dropped_waiting_; }
  /// Disturbances waiting for their start after the last TakeDue. Plant thread.
  [[nodiscard]] std::size_t waiting() const { return waiting_.size(); }
  [[nodiscard]] std::size_t capacity() const { return capacity_; }

 private:
  const std::size_t capacity_;
  dds::Mailbox<Entry> inbox_;
  std::vector<Entry> waiting_;  // plant thread only
  std::uint64_t dropped_waiting_{0};
};

}  // namespace rwbc::plant
