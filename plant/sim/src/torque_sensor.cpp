#include "torque_sensor.hpp"

namespace rwbc::plant_sim::detail {

double MotorTorqueOnStop(double raw, double stop_lo, double stop_hi, double motor_vel,
                         double motor_fmax) {
  if (motor_fmax <= 0.0) return 0.0;
  const int limit = raw <= stop_lo ? 1 : (raw >= stop_hi ? 2 : 0);
  if (limit == 0 || stop_lo == stop_hi) return 0.0;
  double fm = motor_fmax;
  if (motor_vel > 0.0 || (motor_vel == 0.0 && limit == 2)) fm = -fm;
  return -fm;
}

double SensedJointTorque(JointKind kind, double applied, double motor_on_stop, double constraint) {
  const bool is_base =
      kind == JointKind::kBaseX || kind == JointKind::kBaseY || kind == JointKind::kBaseTheta;
  return is_base ? 0.0 : applied + motor_on_stop + constraint;
}

}  // namespace rwbc::plant_sim::detail
