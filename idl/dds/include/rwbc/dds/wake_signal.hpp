#pragma once

#include <chrono>
#include <condition_variable>
#include <mutex>

namespace rwbc::dds {

/// Wakes one waiting thread from others: a DDS callback has handed a sample over (LatestValue,
/// Mailbox) and the control thread waits for it.
///
/// Notifications coalesce: any number of Notify() calls before a wait make one wake, and the
/// waiter then takes whatever is newest. Neither side allocates, spins or yields: Notify() is an
/// uncontended lock and a futex wake; WaitFor() sleeps on the futex.
///
/// Why not std::counting_semaphore: in libstdc++ 12 a try_acquire() that finds the count at zero
/// spins 12 times and then calls sched_yield() 4 times before it returns false. The service drained
/// its semaphore with such calls after each wake, and on this 2-core host the failing call cost
/// 17 µs (median) on the path from sensor sample to command.
/// \warning One waiting thread.
class WakeSignal {
 public:
  WakeSignal() = default;
  WakeSignal(const WakeSignal&) = delete;
  WakeSignal& operator=(const WakeSignal&) = delete;
  WakeSignal(WakeSignal&&) = delete;
  WakeSignal& operator=(WakeSignal&&) = delete;
  ~WakeSignal() = default;

  /// Marks the signal and wakes the waiter (if one waits).
  void Notify() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      pending_ = true;
    }
    woken_.notify_one();
  }

  /// Waits until the signal is marked or \p timeout passes, and clears the mark.
  /// \return true if it was marked (before the call or during the wait).
  template <class Rep, class Period>
  bool WaitFor(std::chrono::duration<Rep, Period> timeout) {
    std::unique_lock<std::mutex> lock(mutex_);
    const bool marked = woken_.wait_for(lock, timeout, [this] { return pending_; });
    pending_ = false;
    return marked;
  }

 private:
  std::mutex mutex_;
  std::condition_variable woken_;
  bool pending_{false};
};

}  // namespace rwbc::dds
