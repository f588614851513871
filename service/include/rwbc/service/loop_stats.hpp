#pragma once
/// \file
/// The loop statistics of the service core: the compute time of every control step (median, p99
/// and max over the last window for rwbc/status; the latest and the max since the last
/// diagnostics sample) and the passivity observer's sums between diagnostics samples. Fixed
/// size: recording allocates nothing.

#include <array>
#include <cstddef>
#include <cstdint>

#include "rwbc.h"  // generated from idl/rwbc.idl

namespace rwbc::service {

class LoopStats {
 public:
  /// Steps the status's median and p99 are taken over.
  static constexpr std::size_t kWindow = 1024;
  /// Passivity observer: a step longer than this (a gap) is not integrated.
  static constexpr double kMaxObserverStep = 0.05;  // s

  /// What the diagnostics report of the steps since the previous diagnostics sample.
  struct SinceDiagnostics {
    double compute_max_s{0.0};
    double excess_power_max_w{0.0};  ///< largest Π (control law §13)
    double injected_j{0.0};          ///< ∫ Π⁺ dt
    double tank_blend_max{0.0};
  };

  /// A control step that took \p compute_s of thread CPU time.
  void RecordCompute(double compute_s) noexcept;
  /// The passivity observer of a successful step at sensor time \p t: Π acts over the step that
  /// follows, so the previous step's Π⁺ is integrated over the time since it.
  void RecordPower(double t, double excess_power, double tank_blend) noexcept;
  /// The sums since the previous call, reset.
  SinceDiagnostics TakeSinceDiagnostics() noexcept;
  /// Fills steps and the compute-time median, p99 and max of the window.
  void Fill(rwbc::LoopStatistics& loop) noexcept;

  [[nodiscard]] std::uint64_t steps() const noexcept { return steps_; }
  [[nodiscard]] double last_compute_s() const noexcept { return compute_s_; }

 private:
  std::array<double, kWindow> ring_{};
  std::array<double, kWindow> scratch_{};
  std::uint64_t steps_{0};
  double compute_s_{0.0};
  SinceDiagnostics since_;
  std::uint64_t steps_since_diagnostics_{0};
  double last_power_{0.0};       ///< Π of the last successful step, W
  double last_step_time_{-1.0};  ///< sensor time of the last successful step, s
};

}  // namespace rwbc::service
