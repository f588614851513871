#pragma once
/// \file
/// A bounded FIFO from DDS listener threads (producers) to one consumer thread (the service's
/// control thread, the plant's loop).

#include <cstddef>
#include <cstdint>
#include <deque>
#include <mutex>
#include <utility>

namespace rwbc::dds {

/// Bounded queue of samples (goals, commands, gain updates, disturbances). Producers copy a sample
/// in under a short mutex; the consumer moves one out under the same mutex and works on it
/// unlocked, so no lock is ever held while the control thread computes. A full queue drops the new
/// sample and counts it (a client flooding the service cannot make it allocate without limit).
template <class T>
class Mailbox {
 public:
  explicit Mailbox(std::size_t capacity) : capacity_(capacity) {}
  Mailbox(const Mailbox&) = delete;
  Mailbox& operator=(const Mailbox&) = delete;
  Mailbox(Mailbox&&) = delete;
  Mailbox& operator=(Mailbox&&) = delete;
  ~Mailbox() = default;

  /// Producer side. \return false if the queue was full (the sample is dropped).
  bool Push(const T& sample) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (queue_.size() >= capacity_) {
      ++dropped_;
      return false;
    }
    queue_.push_back(sample);
    return true;
  }

  /// Consumer side: moves the oldest sample into \p out. \return false if empty.
  bool TryPop(T& out) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (queue_.empty()) return false;
    out = std::move(queue_.front());
    queue_.pop_front();
    return true;
  }

  /// Samples dropped so far because the queue was full.
  [[nodiscard]] std::uint64_t dropped() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return dropped_;
  }

 private:
  const std::size_t capacity_;
  mutable std::mutex mutex_;
  std::deque<T> queue_;
  std::uint64_t dropped_{0};
};

}  // namespace rwbc::dds
