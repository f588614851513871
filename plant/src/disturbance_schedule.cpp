#include "disturbance_schedule.hpp"

#include <algorithm>

namespace rwbc::plant {

DisturbanceSchedule::DisturbanceSchedule(std::size_t capacity) : capacity_(capacity) {
  waiting_.reserve(capacity_);
}

bool DisturbanceSchedule::Add(const plant_sim::Disturbance& disturbance, double start_time_s) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (waiting_.size() >= capacity_) {
    ++dropped_;
    return false;
  }
  waiting_.push_back({disturbance, start_time_s});
  return true;
}

void DisturbanceSchedule::TakeDue(double sim_time_s, double half_step_s, std::vector<Entry>& due) {
  due.clear();
  std::lock_guard<std::mutex> lock(mutex_);
  for (auto it = waiting_.begin(); it != waiting_.end();) {
    if (it->start_time_s <= sim_time_s + half_step_s) {
      due.push_back(std::move(*it));
      it = waiting_.erase(it);
    } else {
      ++it;
    }
  }
  std::stable_sort(due.begin(), due.end(),
                   [](const Entry& a, const Entry& b) { return a.start_time_s < b.start_time_s; });
}

std::uint64_t DisturbanceSchedule::dropped() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return dropped_;
}

std::size_t DisturbanceSchedule::waiting() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return waiting_.size();
}

}  // namespace rwbc::plant
