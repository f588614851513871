#include "rwbc/dds/enum_names.hpp"

namespace rwbc::dds {

const char* ModeName(rwbc::ServiceMode mode) {
  switch (mode) {
    case rwbc::SERVICE_MODE_INACTIVE:
      return "INACTIVE";
    case rwbc::SERVICE_MODE_ACTIVE:
      return "ACTIVE";
    case rwbc::SERVICE_MODE_GRAVITY_COMPENSATION:
      return "GRAVITY_COMPENSATION";
    case rwbc::SERVICE_MODE_FAULT:
      return "FAULT";
  }
  return "UNKNOWN";
}

const char* GoalStateName(rwbc::GoalState state) {
  switch (state) {
    case rwbc::GOAL_STATE_ACCEPTED:
      return "ACCEPTED";
    case rwbc::GOAL_STATE_REJECTED:
      return "REJECTED";
    case rwbc::GOAL_STATE_ACTIVE:
      return "ACTIVE";
    case rwbc::GOAL_STATE_SUCCEEDED:
      return "SUCCEEDED";
    case rwbc::GOAL_STATE_PREEMPTED:
      return "PREEMPTED";
    case rwbc::GOAL_STATE_ABORTED:
      return "ABORTED";
  }
  return "UNKNOWN";
}

const char* CommandName(rwbc::CommandKind command) {
  switch (command) {
    case rwbc::COMMAND_KIND_ACTIVATE:
      return "ACTIVATE";
    case rwbc::COMMAND_KIND_DEACTIVATE:
      return "DEACTIVATE";
    case rwbc::COMMAND_KIND_GRAVITY_COMPENSATION:
      return "GRAVITY_COMPENSATION";
    case rwbc::COMMAND_KIND_HOLD:
      return "HOLD";
    case rwbc::COMMAND_KIND_ENABLE_TASK:
      return "ENABLE_TASK";
    case rwbc::COMMAND_KIND_DISABLE_TASK:
      return "DISABLE_TASK";
    case rwbc::COMMAND_KIND_CLEAR_FAULT:
      return "CLEAR_FAULT";
  }
  return "UNKNOWN";
}

}  // namespace rwbc::dds
