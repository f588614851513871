#pragma once
/// \file
/// The sensor link of the service core: is the plant's stream alive (the watchdog), did the plant
/// restart (its step went back), how many samples were missed or rejected. It decides nothing
/// about modes: it tells the core what happened, and the core acts (FAULT, re-latch).

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>

namespace rwbc::service {

class SensorLink {
 public:
  using Clock = std::chrono::steady_clock;

  /// What a used sample showed.
  struct Sample {
    bool restarted{false};           ///< the plant's step went back: a restarted plant
    std::uint64_t previous_step{0};  ///< the step before it (for the message)
  };

  SensorLink() = default;
  explicit SensorLink(Clock::duration watchdog) : watchdog_(watchdog) {}

  /// The link starts down at \p now; the watchdog counts from here.
  void Start(Clock::time_point now);
  /// A sample that could not be used (counts as missing: the watchdog decides). \return how many
  /// were rejected so far.
  std::uint64_t Reject() { return ++rejected_; }
  /// A sample that is used: missed steps, a restart. The link stays as it was: the core calls
  /// Up() once it has dealt with the sample (re-latched after a loss).
  Sample Use(std::uint64_t step, Clock::time_point now);
  void Up() { ok_ = true; }
  /// Takes the link down at \p now (a restart handled as a broken link).
  void Down(Clock::time_point now);
  /// The watchdog: if the link is up and no used sample came within the limit, takes it down and
  /// \return the reason; nullopt otherwise.
  std::optional<std::string> Check(Clock::time_point now, double limit_s);

  [[nodiscard]] bool ok() const noexcept { return ok_; }
  /// A sample was used at least once (a state exists to latch to).
  [[nodiscard]] bool have_state() const noexcept { return have_step_; }
  [[nodiscard]] std::uint64_t last_step() const noexcept { return last_step_; }
  [[nodiscard]] std::uint64_t missed() const noexcept { return missed_; }
  [[nodiscard]] std::uint64_t rejected() const noexcept { return rejected_; }
  /// How long the link has been down at \p now, ms.
  [[nodiscard]] double down_ms(Clock::time_point now) const;
  /// Seconds since the last used sample at \p now.
  [[nodiscard]] double sensor_age_s(Clock::time_point now) const;

 private:
  Clock::duration watchdog_{};
  bool ok_{false};
  bool have_step_{false};
  std::uint64_t last_step_{0};
  std::uint64_t missed_{0};
  std::uint64_t rejected_{0};
  std::uint64_t rejected_at_last_use_{0};
  Clock::time_point last_use_{};
  Clock::time_point lost_{};
};

}  // namespace rwbc::service
