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

}  // namespace rwbc::dds
