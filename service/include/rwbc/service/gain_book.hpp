#pragma once
/// \file
/// The gain book of the service core: the parameters in force (configured, then every accepted
/// GainUpdate), the tasks switched off by DISABLE_TASK, what each mode makes of them (gravity
/// compensation zeroes the task table's springs), and the answers to recent updates (a repeat
/// gets the first answer).

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "rwbc.h"  // generated from idl/rwbc.idl
#include "rwbc/core/common/params.hpp"
#include "rwbc/core/controller/task_table.hpp"

namespace rwbc::service {

class GainBook {
 public:
  /// The first answer to a gain update (re-sent for a repeat).
  struct Answer {
    std::uint64_t request_id{0};
    std::uint64_t key{0};  ///< RepeatKey of the update
    bool accepted{false};
    std::string reason;
  };
  /// The answer to ENABLE_TASK / DISABLE_TASK.
  struct SwitchAnswer {
    bool accepted{false};
    std::string reason;
  };

  explicit GainBook(core::ParameterSet configured);

  /// The parameters in force: configured, then every accepted update.
  [[nodiscard]] const core::ParameterSet& user() const noexcept { return user_; }
  void set_user(const core::ParameterSet& p) { user_ = p; }
  /// What the controller evaluates in \p mode: switched-off tasks at weight 0, and in gravity
  /// compensation every task spring of the task table at 0.
  [[nodiscard]] core::ParameterSet Effective(rwbc::ServiceMode mode) const;

  /// Switches \p task_name and every task sharing its weight parameter on or off (the caller
  /// ramps the effective set over \p ramp_s).
  SwitchAnswer Switch(std::string_view task_name, bool enable, double ramp_s);
  [[nodiscard]] bool disabled(core::TaskId id) const noexcept {
    return disabled_[static_cast<std::size_t>(id)];
  }

  /// The answer given to the update \p request_id with content \p key, or nullptr.
  [[nodiscard]] const Answer* FindAnswer(std::uint64_t request_id, std::uint64_t key) const;
  /// Remembers an answer (request id 0 is never a repeat: not remembered).
  void Remember(std::uint64_t request_id, std::uint64_t key, bool accepted,
                const std::string& reason);

 private:
  static constexpr std::size_t kAnswers = 16;

  core::ParameterSet user_;
  std::vector<core::ParamId> gravity_compensation_zero_;  ///< the task table's springs
  std::array<bool, core::kNumTasks> disabled_{};
  std::array<Answer, kAnswers> answers_{};
  std::size_t next_answer_{0};
};

}  // namespace rwbc::service
