#pragma once
// The joint torque sensor of the plant (engine-independent): what a torque sensor between
// actuator and link measures, from the parts a backend knows.
#include "rwbc/plant_sim/plant.hpp"

namespace rwbc::plant_sim::detail {

// Torque (force) of a velocity motor with fmax \p motor_fmax and target \p motor_vel that the
// constraint solver does not report because the joint sits on a stop: a powered joint at
// \p raw (stop coordinates) on its lower (raw <= stop_lo) or upper (raw >= stop_hi) stop lets
// the stop row carry the constraint and applies the motor's full fmax to the bodies, in the
// direction of motor_vel (into the stop it sits on when motor_vel is 0). 0 when unpowered, off
// the stops, or stop_lo == stop_hi.
double MotorTorqueOnStop(double raw, double stop_lo, double stop_hi, double motor_vel,
                         double motor_fmax);

// The measured torque of a joint of \p kind: the actuator's torque \p applied plus the axial
// torque the actuator side transmits through the joint's constraints (\p motor_on_stop, then
// \p constraint: stops, brake, servo motors, about the joint anchor). 0 for the virtual base
// joints, which have no sensor.
double SensedJointTorque(JointKind kind, double applied, double motor_on_stop, double constraint);

}  // namespace rwbc::plant_sim::detail
