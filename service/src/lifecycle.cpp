#include "rwbc/service/lifecycle.hpp"

#include <array>

namespace rwbc::service {
namespace {

using E = LifecycleEffect;
using L = LinkCondition;
constexpr ModeSet kInactive = Modes(rwbc::SERVICE_MODE_INACTIVE);
constexpr ModeSet kActive = Modes(rwbc::SERVICE_MODE_ACTIVE);
constexpr ModeSet kGravity = Modes(rwbc::SERVICE_MODE_GRAVITY_COMPENSATION);
constexpr ModeSet kFault = Modes(rwbc::SERVICE_MODE_FAULT);
constexpr ModeSet kNotFault = kInactive | kActive | kGravity;
constexpr bool kAccept = true;
constexpr bool kReject = false;
constexpr bool kStay = true;
constexpr bool kMove = false;
constexpr auto kSame = rwbc::SERVICE_MODE_INACTIVE;  // ignored with kStay

// clang-format off
constexpr std::array kTable{
  // ACTIVATE
  LifecycleRule{rwbc::COMMAND_KIND_ACTIVATE, kFault, L::kAny, kReject, kStay, kSame, E::kNone,
                "ACTIVATE rejected: in FAULT ({fault}); CLEAR_FAULT first"},
  LifecycleRule{rwbc::COMMAND_KIND_ACTIVATE, kAllModes, L::kDown, kReject, kStay, kSame, E::kNone,
                "ACTIVATE rejected: no sensor data from the plant"},
  LifecycleRule{rwbc::COMMAND_KIND_ACTIVATE, kActive, L::kAny, kAccept, kStay, kSame, E::kNone,
                "ACTIVATE: already ACTIVE"},
  LifecycleRule{rwbc::COMMAND_KIND_ACTIVATE, kInactive, L::kAny, kAccept, kMove,
                rwbc::SERVICE_MODE_ACTIVE, E::kActivate,
                "ACTIVATE: desired poses latched to the measured ones (from INACTIVE)"},
  LifecycleRule{rwbc::COMMAND_KIND_ACTIVATE, kGravity, L::kAny, kAccept, kMove,
                rwbc::SERVICE_MODE_ACTIVE, E::kResume,
                "ACTIVATE: desired poses latched to the measured ones (from GRAVITY_COMPENSATION)"},
  // DEACTIVATE
  LifecycleRule{rwbc::COMMAND_KIND_DEACTIVATE, kFault, L::kAny, kReject, kStay, kSame, E::kNone,
                "DEACTIVATE rejected: in FAULT; CLEAR_FAULT first"},
  LifecycleRule{rwbc::COMMAND_KIND_DEACTIVATE, kNotFault, L::kAny, kAccept, kMove,
                rwbc::SERVICE_MODE_INACTIVE, E::kDeactivate,
                "DEACTIVATE: not commanding, the plant brakes"},
  // GRAVITY_COMPENSATION
  LifecycleRule{rwbc::COMMAND_KIND_GRAVITY_COMPENSATION, kFault, L::kAny, kReject, kStay, kSame,
                E::kNone, "GRAVITY_COMPENSATION rejected: in FAULT; CLEAR_FAULT first"},
  LifecycleRule{rwbc::COMMAND_KIND_GRAVITY_COMPENSATION, kAllModes, L::kDown, kReject, kStay,
                kSame, E::kNone, "GRAVITY_COMPENSATION rejected: no sensor data from the plant"},
  LifecycleRule{rwbc::COMMAND_KIND_GRAVITY_COMPENSATION, kGravity, L::kAny, kAccept, kStay, kSame,
                E::kNone, "GRAVITY_COMPENSATION: already in it"},
  LifecycleRule{rwbc::COMMAND_KIND_GRAVITY_COMPENSATION, kInactive, L::kAny, kAccept, kMove,
                rwbc::SERVICE_MODE_GRAVITY_COMPENSATION, E::kGravityFromRest,
                "GRAVITY_COMPENSATION: Cartesian and posture stiffness ramp to 0 in {ramp}, "
                "safety tasks on"},
  LifecycleRule{rwbc::COMMAND_KIND_GRAVITY_COMPENSATION, kActive, L::kAny, kAccept, kMove,
                rwbc::SERVICE_MODE_GRAVITY_COMPENSATION, E::kGravity,
                "GRAVITY_COMPENSATION: Cartesian and posture stiffness ramp to 0 in {ramp}, "
                "safety tasks on"},
  // HOLD
  LifecycleRule{rwbc::COMMAND_KIND_HOLD, kInactive | kFault, L::kAny, kReject, kStay, kSame,
                E::kNone, "HOLD rejected: the service is {mode}"},
  LifecycleRule{rwbc::COMMAND_KIND_HOLD, kActive | kGravity, L::kAny, kAccept, kStay, kSame,
                E::kHold, "HOLD: desired poses re-latched to the measured ones"},
  // ENABLE_TASK, DISABLE_TASK: in every mode (a task disabled in INACTIVE stays off on ACTIVATE)
  LifecycleRule{rwbc::COMMAND_KIND_ENABLE_TASK, kAllModes, L::kAny, kAccept, kStay, kSame,
                E::kSwitchTask, "ENABLE_TASK"},
  LifecycleRule{rwbc::COMMAND_KIND_DISABLE_TASK, kAllModes, L::kAny, kAccept, kStay, kSame,
                E::kSwitchTask, "DISABLE_TASK"},
  // CLEAR_FAULT
  LifecycleRule{rwbc::COMMAND_KIND_CLEAR_FAULT, kNotFault, L::kAny, kAccept, kStay, kSame,
                E::kNone, "CLEAR_FAULT: no fault"},
  LifecycleRule{rwbc::COMMAND_KIND_CLEAR_FAULT, kFault, L::kDown, kReject, kStay, kSame, E::kNone,
                "CLEAR_FAULT rejected: no sensor data from the plant"},
  LifecycleRule{rwbc::COMMAND_KIND_CLEAR_FAULT, kFault, L::kAny, kAccept, kMove,
                rwbc::SERVICE_MODE_INACTIVE, E::kClearFault,
                "CLEAR_FAULT: INACTIVE, send ACTIVATE"},
};
// clang-format on

}  // namespace

std::span<const LifecycleRule> LifecycleTable() { return kTable; }

const LifecycleRule* FindLifecycleRule(rwbc::CommandKind command, rwbc::ServiceMode mode,
                                       bool link_ok) {
  if (mode < rwbc::SERVICE_MODE_INACTIVE || mode > rwbc::SERVICE_MODE_FAULT) return nullptr;
  for (const LifecycleRule& rule : kTable) {
    if (rule.command != command || (rule.from & Modes(mode)) == 0) continue;
    if (rule.link == LinkCondition::kDown && link_ok) continue;
    return &rule;
  }
  return nullptr;
}

}  // namespace rwbc::service
