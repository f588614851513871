#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <mutex>
#include <optional>
#include <utility>

namespace rwbc::dds {

/// Latest-value hand-off from DDS threads (producers) to one real-time consumer (triple buffer).
///
/// The consumer never waits: TryTake() is two atomic operations and a copy-assignment. Producers
/// serialise among themselves on a mutex the consumer never touches (Fast DDS may deliver one
/// reader's samples from its shared-memory and its UDP receive thread). Three slots of T are
/// constructed once; copy-assignment into a slot reuses its capacity, so with samples of a steady
/// size neither side allocates after the first few samples.
/// \warning One consumer thread only.
template <class T>
class LatestValue {
 public:
  LatestValue() = default;
  LatestValue(const LatestValue&) = delete;
  LatestValue& operator=(const LatestValue&) = delete;
  LatestValue(LatestValue&&) = delete;
  LatestValue& operator=(LatestValue&&) = delete;
  ~LatestValue() = default;

  /// Publishes a copy of \p value; replaces a value the consumer has not taken yet.
  void Publish(const T& value) {
    std::lock_guard<std::mutex> lock(producer_mutex_);
    slots_[back_] = value;
    PublishBackLocked();
  }

  /// Publishes \p value by move.
  void Publish(T&& value) {
    std::lock_guard<std::mutex> lock(producer_mutex_);
    slots_[back_] = std::move(value);
    PublishBackLocked();
  }

  /// Copies the newest value into \p out if one was published since the last take.
  /// \return true if \p out was written; never blocks.
  bool TryTake(T& out) {
    if (!TakeNewSlot()) {
      return false;
    }
    out = slots_[front_];
    return true;
  }

  /// Like TryTake(), returning a copy (allocates for types holding sequences).
  std::optional<T> TakeIfNew() {
    if (!TakeNewSlot()) {
      return std::nullopt;
    }
    return slots_[front_];
  }

  /// Number of values published so far (producer side; any thread).
  [[nodiscard]] std::uint64_t published_count() const {
    return published_count_.load(std::memory_order_acquire);
  }

  /// Publication number (1, 2, ...) of the value most recently taken, 0 before the first take.
  /// Gaps between two takes tell the consumer how many values it skipped. Consumer thread only.
  [[nodiscard]] std::uint64_t taken_sequence() const { return taken_sequence_; }

 private:
  static constexpr std::uint8_t kIndexMask = 0x3;
  static constexpr std::uint8_t kNewFlag = 0x4;

  void PublishBackLocked() {
    const std::uint64_t sequence = published_count_.load(std::memory_order_relaxed) + 1;
    sequence_of_slot_[back_] = sequence;
    const std::uint8_t old =
        middle_.exchange(static_cast<std::uint8_t>(back_ | kNewFlag), std::memory_order_acq_rel);
    back_ = static_cast<std::uint8_t>(old & kIndexMask);
    published_count_.store(sequence, std::memory_order_release);
  }

  bool TakeNewSlot() {
    if ((middle_.load(std::memory_order_acquire) & kNewFlag) == 0) {
      return false;
    }
    const std::uint8_t old = middle_.exchange(front_, std::memory_order_acq_rel);
    front_ = static_cast<std::uint8_t>(old & kIndexMask);
    taken_sequence_ = sequence_of_slot_[front_];
    return true;
  }

  std::array<T, 3> slots_{};
  std::array<std::uint64_t, 3> sequence_of_slot_{};
  std::atomic<std::uint8_t> middle_{1};  // slot index exchanged between the sides, plus kNewFlag
  std::uint8_t back_{0};                 // owned by the producers (under producer_mutex_)
  std::uint8_t front_{2};                // owned by the consumer
  std::uint64_t taken_sequence_{0};      // owned by the consumer
  std::atomic<std::uint64_t> published_count_{0};
  std::mutex producer_mutex_;
};

}  // namespace rwbc::dds
