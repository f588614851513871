#include "rwbc/service/gain_book.hpp"

#include <cstdio>
#include <optional>
#include <utility>

#include "messages.hpp"

namespace rwbc::service {
using internal::Seconds;

GainBook::GainBook(core::ParameterSet configured) : user_(std::move(configured)) {
  for (const core::TaskInfo& task : core::TaskTable()) {
    for (const auto& spring : task.springs) {
      if (spring) gravity_compensation_zero_.push_back(*spring);
    }
  }
}

core::ParameterSet GainBook::Effective(rwbc::ServiceMode mode) const {
  core::ParameterSet p = user_;
  for (const core::TaskInfo& task : core::TaskTable()) {
    if (disabled(task.id) && task.weight) p[*task.weight] = 0.0;
  }
  if (mode == rwbc::SERVICE_MODE_GRAVITY_COMPENSATION) {
    for (core::ParamId id : gravity_compensation_zero_) p[id] = 0.0;
  }
  return p;
}

GainBook::SwitchAnswer GainBook::Switch(std::string_view task_name, bool enable, double ramp_s) {
  const std::optional<core::TaskId> found = core::FindTask(task_name);
  if (!found || !core::Info(*found).weight) {
    std::string known;
    for (const core::TaskInfo& task : core::TaskTable()) {
      if (task.weight) known += (known.empty() ? "" : ", ") + std::string(task.name);
    }
    return {false, "task_name = '" + std::string(task_name) +
                       "': " + (!found ? "unknown task" : "this task cannot be switched") +
                       " (switchable: " + known + ")"};
  }
  // Tasks that share one weight parameter (manipulability.right and .left share
  // manipulability.weight) are switched together, and the answer and rwbc/status say so.
  const core::ParamId weight = *core::Info(*found).weight;
  std::string also;
  for (const core::TaskInfo& task : core::TaskTable()) {
    if (task.weight != weight) continue;
    disabled_[static_cast<std::size_t>(task.id)] = !enable;
    if (task.id != *found) also += (also.empty() ? "" : ", ") + std::string(task.name);
  }
  std::string reason = std::string(enable ? "ENABLE_TASK " : "DISABLE_TASK ") +
                       std::string(task_name) + ": weight ramped over " + Seconds(ramp_s);
  if (!also.empty()) {
    reason += std::string("; ") + (enable ? "enabled" : "disabled") + " with it: " + also +
              " (they share " + std::string(core::Info(weight).name) + ")";
  }
  return {true, reason};
}

const GainBook::Answer* GainBook::FindAnswer(std::uint64_t request_id, std::uint64_t key) const {
  if (request_id == 0) return nullptr;
  for (const Answer& a : answers_) {
    if (a.request_id == request_id && a.key == key) return &a;
  }
  return nullptr;
}

void GainBook::Remember(std::uint64_t request_id, std::uint64_t key, bool accepted,
                        const std::string& reason) {
  if (request_id == 0) return;
  answers_[next_answer_] = {request_id, key, accepted, reason};
  next_answer_ = (next_answer_ + 1) % kAnswers;
}

}  // namespace rwbc::service
