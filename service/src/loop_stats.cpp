#include "rwbc/service/loop_stats.hpp"

#include <algorithm>

namespace rwbc::service {

void LoopStats::RecordCompute(double compute_s) noexcept {
  compute_s_ = compute_s;
  ring_[steps_ % kWindow] = compute_s;
  ++steps_;
  since_.compute_max_s = std::max(since_.compute_max_s, compute_s);
}

void LoopStats::RecordPower(double t, double excess_power, double tank_blend) noexcept {
  since_.excess_power_max_w = steps_since_diagnostics_++ == 0
                                  ? excess_power
                                  : std::max(since_.excess_power_max_w, excess_power);
  since_.tank_blend_max = std::max(since_.tank_blend_max, tank_blend);
  const double dt = t - last_step_time_;
  if (last_power_ > 0.0 && dt > 0.0 && dt <= kMaxObserverStep)
    since_.injected_j += last_power_ * dt;
  last_power_ = excess_power;
  last_step_time_ = t;
}

LoopStats::SinceDiagnostics LoopStats::TakeSinceDiagnostics() noexcept {
  const SinceDiagnostics out = since_;
  since_ = SinceDiagnostics{};
  steps_since_diagnostics_ = 0;
  return out;
}

void LoopStats::Fill(rwbc::LoopStatistics& loop) noexcept {
  loop.steps(steps_);
  const std::size_t n = static_cast<std::size_t>(std::min<std::uint64_t>(steps_, kWindow));
  if (n == 0) return;
  std::copy_n(ring_.begin(), n, scratch_.begin());
  double* b = scratch_.data();
  std::nth_element(b, b + n / 2, b + n);
  loop.compute_time_median_s(b[n / 2]);
  const std::size_t p99 = std::min(n - 1, (n * 99) / 100);
  std::nth_element(b, b + p99, b + n);
  loop.compute_time_p99_s(b[p99]);
  loop.compute_time_max_s(*std::max_element(b, b + n));
}

}  // namespace rwbc::service
