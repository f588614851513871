#pragma once
/// \file
/// The service's lifecycle as a transition table: which command is accepted in which mode, the
/// mode it leads to and what else it does. The service core looks a command up here and carries
/// out the effect; nothing else decides a transition (the watchdog's FAULT and its recovery are
/// the sensor link's, see service_core.hpp).

#include <cstdint>
#include <span>
#include <string_view>

#include "rwbc.h"  // generated from idl/rwbc.idl

namespace rwbc::service {

/// What a command does besides setting the mode. Effects that latch the references can fail
/// (no valid state): the core then rejects the command and goes to FAULT.
enum class LifecycleEffect : std::uint8_t {
  kNone,             ///< answered only
  kActivate,         ///< parameters start at ACTIVE's values; references latched
  kResume,           ///< stiffness ramps up from gravity compensation; references latched
  kDeactivate,       ///< goals aborted; the plant brakes
  kGravityFromRest,  ///< references latched, goals aborted, stiffness ramps to 0
  kGravity,          ///< goals aborted, stiffness ramps to 0
  kHold,             ///< goals aborted, references re-latched
  kSwitchTask,       ///< a task's weight ramps to 1 or 0 (the core checks the task name)
  kClearFault,       ///< the fault is forgotten
};

/// Whether a rule asks for sensor data (the plant's joint order known and samples arriving).
enum class LinkCondition : std::uint8_t { kAny, kDown };

/// A set of modes, one bit per rwbc::ServiceMode.
using ModeSet = std::uint8_t;
constexpr ModeSet Modes(rwbc::ServiceMode m) { return static_cast<ModeSet>(1u << m); }
constexpr ModeSet kAllModes = 0x0F;

/// One row of the table. The first row that matches (command, mode, link) decides.
struct LifecycleRule {
  rwbc::CommandKind command;
  ModeSet from;
  LinkCondition link;
  bool accepted;
  bool keep_mode;          ///< true: the mode stays (then `next` is ignored)
  rwbc::ServiceMode next;  ///< the mode after an accepted command
  LifecycleEffect effect;
  /// The answer. Placeholders: {fault} the fault's reason, {mode} the mode now, {ramp} the
  /// mode ramp time ("0.5 s").
  std::string_view reason;
};

/// Every rule, in lookup order.
std::span<const LifecycleRule> LifecycleTable();

/// The rule for \p command in \p mode with the sensor link \p link_ok, or nullptr for a command
/// the table does not know (every rwbc::CommandKind has a rule in every mode).
const LifecycleRule* FindLifecycleRule(rwbc::CommandKind command, rwbc::ServiceMode mode,
                                       bool link_ok);

}  // namespace rwbc::service
