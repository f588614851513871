#include "disturbance_schedule.hpp"

#include <algorithm>
#include <utility>

namespace rwbc::plant {

DisturbanceSchedule::DisturbanceSchedule(std::size_t capacity)
    : capacity_(capacity), inbox_(capacity) {
  waiting_.reserve(capacity_);
}

bool DisturbanceSchedule::Add(const plant_sim::Disturbance& disturbance, double start_time_s) {
  return inbox_.Push({disturbance, start_time_s});
}

void DisturbanceSchedule::TakeDue(double sim_time_s, double half_step_s, std::vector<Entry>& due) {
  Entry arrived;
  while (inbox_.TryPop(arrived)) {
    if (waiting_.size() >= capacity_) {
      ++dropped_waiting_;
      continue;
    }
    waiting_.push_back(std::move(arrived));
  }
  due.clear();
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

}  // namespace rwbc::plant
