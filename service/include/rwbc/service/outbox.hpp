#pragma once
/// \file
/// Where the service core's messages go. The DDS shell writes each to its topic; a test records
/// them.

#include "rwbc.h"  // generated from idl/rwbc.idl

namespace rwbc::service {

/// Called on the thread that calls the core; a message is valid only during the call.
class Outbox {
 public:
  virtual ~Outbox() = default;
  virtual void Actuator(const rwbc::ActuatorCommand& m) = 0;
  virtual void State(const rwbc::RobotState& m) = 0;
  virtual void Diagnostics(const rwbc::Diagnostics& m) = 0;
  virtual void GoalStatus(const rwbc::GoalStatus& m) = 0;
  /// Non-const: the shell adds what only it knows (undecodable samples).
  virtual void Status(rwbc::ServiceStatus& m) = 0;
  virtual void GainStatus(const rwbc::GainStatus& m) = 0;
  virtual void Description(const rwbc::RobotDescription& m) = 0;
};

}  // namespace rwbc::service
