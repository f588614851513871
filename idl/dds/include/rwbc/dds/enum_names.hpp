#pragma once
/// \file
/// Printable names of the IDL's enums that the service and the clients both print (logs, status
/// reasons, JSON). One place, so a new enumerator is named the same everywhere.
#include <array>

#include "rwbc/dds/topics.hpp"

namespace rwbc::dds {

/// Every rwbc::CommandKind, in the IDL's order.
inline constexpr std::array kCommandKinds{rwbc::COMMAND_KIND_ACTIVATE,
                                          rwbc::COMMAND_KIND_DEACTIVATE,
                                          rwbc::COMMAND_KIND_GRAVITY_COMPENSATION,
                                          rwbc::COMMAND_KIND_HOLD,
                                          rwbc::COMMAND_KIND_ENABLE_TASK,
                                          rwbc::COMMAND_KIND_DISABLE_TASK,
                                          rwbc::COMMAND_KIND_CLEAR_FAULT};

/// \return "INACTIVE", "ACTIVE", "GRAVITY_COMPENSATION", "FAULT", or "UNKNOWN".
const char* ModeName(rwbc::ServiceMode mode);
/// \return "ACCEPTED", "REJECTED", "ACTIVE", "SUCCEEDED", "PREEMPTED", "ABORTED", or "UNKNOWN".
const char* GoalStateName(rwbc::GoalState state);
/// \return "ACTIVATE", "DEACTIVATE", "GRAVITY_COMPENSATION", "HOLD", "ENABLE_TASK",
///   "DISABLE_TASK", "CLEAR_FAULT", or "UNKNOWN".
const char* CommandName(rwbc::CommandKind command);

}  // namespace rwbc::dds
