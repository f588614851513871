#include "rwbc/service/sensor_link.hpp"

#include <cstdio>

namespace rwbc::service {

void SensorLink::Start(Clock::time_point now) {
  last_use_ = now;
  lost_ = now;
}

SensorLink::Sample SensorLink::Use(std::uint64_t step, Clock::time_point now) {
  Sample sample;
  last_use_ = now;
  rejected_at_last_use_ = rejected_;
  if (have_step_ && step > last_step_ + 1) missed_ += step - last_step_ - 1;
  if (have_step_ && step < last_step_) {
    sample.restarted = true;
    sample.previous_step = last_step_;
  }
  last_step_ = step;
  have_step_ = true;
  return sample;
}

void SensorLink::Down(Clock::time_point now) {
  ok_ = false;
  lost_ = now;
}

std::optional<std::string> SensorLink::Check(Clock::time_point now, double limit_s) {
  // Only a sample that was used moves last_use_, so rejected samples (or samples before the
  // joint order is known) count as missing and a stream of them trips the watchdog as silence
  // does.
  if (!ok_ || now - last_use_ <= watchdog_) return std::nullopt;
  Down(now);
  const double ms = std::chrono::duration<double, std::milli>(now - last_use_).count();
  const std::uint64_t rejected = rejected_ - rejected_at_last_use_;
  char text[200];
  if (rejected > 0) {
    std::snprintf(text, sizeof text,
                  "watchdog: no valid sensor sample for %.1f ms (limit %.1f ms; %llu rejected "
                  "meanwhile)",
                  ms, limit_s * 1e3, static_cast<unsigned long long>(rejected));
  } else {
    std::snprintf(text, sizeof text, "watchdog: no sensor sample for %.1f ms (limit %.1f ms)", ms,
                  limit_s * 1e3);
  }
  return std::string(text);
}

double SensorLink::down_ms(Clock::time_point now) const {
  return std::chrono::duration<double, std::milli>(now - lost_).count();
}

double SensorLink::sensor_age_s(Clock::time_point now) const {
  return std::chrono::duration<double>(now - last_use_).count();
}

}  // namespace rwbc::service
