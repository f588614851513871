#pragma once

// One filled sample of every top-level IDL type, every sequence and string non-empty, for the
// serialization tests and the tests that spoil samples on the wire.
#include <cstdint>
#include <string>
#include <vector>

#include "rwbc.h"  // generated from idl/rwbc.idl

namespace rwbc::test::samples {

inline rwbc::Header MakeHeader(std::uint64_t seq) {
  rwbc::Header h;
  h.stamp_ns(1'234'567'890'123ULL + seq);
  h.seq(seq);
  return h;
}

inline std::vector<double> Ramp(std::size_t n, double start) {
  std::vector<double> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = start + 0.25 * static_cast<double>(i);
  return v;
}

inline rwbc::Vector3 V(double x, double y, double z) {
  rwbc::Vector3 v;
  v.x(x);
  v.y(y);
  v.z(z);
  return v;
}

inline rwbc::Pose P(double x, double y, double z) {
  rwbc::Pose p;
  p.position_m(V(x, y, z));
  rwbc::Quaternion q;
  q.x(0.5);
  q.y(-0.5);
  q.z(0.5);
  q.w(0.5);
  p.orientation(q);
  return p;
}

inline rwbc::Parameter MakeParameter(const char* name, std::size_t n) {
  rwbc::Parameter p;
  p.name(name);
  p.values(Ramp(n, 100.0));
  return p;
}

inline rwbc::SensorState MakeSensorState(std::size_t joints, std::size_t wheels) {
  rwbc::SensorState s;
  s.header(MakeHeader(7));
  s.step(42);
  s.sim_time_s(0.042);
  s.positions_rad(Ramp(joints, 0.1));
  s.velocities_rad_per_s(Ramp(joints, -1.0));
  s.torques_nm(Ramp(joints, 3.0));
  s.base_odometry().x_m(1.5);
  s.base_odometry().y_m(-0.5);
  s.base_odometry().theta_rad(0.3);
  s.base_twist().vx_m_per_s(0.2);
  s.base_twist().vy_m_per_s(0.1);
  s.base_twist().vtheta_rad_per_s(-0.05);
  s.steering_angles_rad(Ramp(wheels, 0.0));
  s.steering_rates_rad_per_s(Ramp(wheels, 0.5));
  s.wheel_speeds_rad_per_s(Ramp(wheels, 2.0));
  s.leg_lengths_m(Ramp(wheels, 0.3));
  s.leg_velocities_m_per_s(Ramp(wheels, -0.01));
  s.braking(true);
  return s;
}

/// A filled sample of \p T (one specialisation per top-level type below).
template <class T>
T Sample();

template <>
inline rwbc::SensorState Sample() {
  return MakeSensorState(43, 4);
}

template <>
inline rwbc::ActuatorCommand Sample() {
  rwbc::ActuatorCommand c;
  c.header(MakeHeader(3));
  c.step(42);
  c.modes({rwbc::JOINT_MODE_TORQUE, rwbc::JOINT_MODE_POSITION, rwbc::JOINT_MODE_TORQUE});
  c.torques_nm({1.0, 0.0, -2.5});
  c.positions_rad({0.0, 0.7, 0.0});
  c.base_velocity().vx_m_per_s(0.3);
  c.base_velocity().vy_m_per_s(-0.1);
  c.base_velocity().vtheta_rad_per_s(0.2);
  c.leg_velocities_m_per_s(Ramp(4, 0.01));
  c.brake(true);
  return c;
}

template <>
inline rwbc::Disturbance Sample() {
  rwbc::Disturbance d;
  d.header(MakeHeader(1));
  d.link_name("arm_right_link7");
  d.wrench_world().force_n(V(10.0, -20.0, 5.0));
  d.wrench_world().torque_nm(V(0.1, 0.2, 0.3));
  d.point_on_link_m(V(0.0, 0.0, 0.12));
  d.duration_s(0.5);
  d.start_time_s(12.25);
  return d;
}

template <>
inline rwbc::ObstacleArray Sample() {
  rwbc::ObstacleArray a;
  a.header(MakeHeader(9));
  a.frame_name("world");
  for (std::uint32_t i = 0; i < 3; ++i) {
    rwbc::Obstacle o;
    o.id(100 + i);
    o.kind(i == 0 ? rwbc::OBSTACLE_KIND_SPHERE
                  : (i == 1 ? rwbc::OBSTACLE_KIND_BOX : rwbc::OBSTACLE_KIND_CAPSULE));
    o.pose(P(1.0 + i, 0.5, 0.8));
    o.dimensions_m(V(0.1, 0.2, 0.3));
    a.obstacles().push_back(o);
  }
  return a;
}

template <>
inline rwbc::RobotState Sample() {
  rwbc::RobotState s;
  s.header(MakeHeader(11));
  s.step(1000);
  s.mode(rwbc::SERVICE_MODE_GRAVITY_COMPENSATION);
  s.positions_rad(Ramp(43, 0.0));
  s.velocities_rad_per_s(Ramp(43, 1.0));
  s.measured_torques_nm(Ramp(43, 2.0));
  s.commanded_torques_nm(Ramp(43, 3.0));
  s.base_pose().x_m(2.0);
  s.base_twist().vtheta_rad_per_s(0.1);
  for (const char* name : {"tcp_left", "tcp_right"}) {
    rwbc::TcpState t;
    t.name(name);
    t.actual_pose(P(0.5, 0.3, 1.0));
    t.desired_pose(P(0.55, 0.3, 1.0));
    t.position_error_m(V(0.05, 0.0, 0.0));
    t.orientation_error_rad(V(0.0, 0.01, 0.0));
    t.goal_id(17);
    s.tcps().push_back(t);
  }
  return s;
}

template <>
inline rwbc::Diagnostics Sample() {
  rwbc::Diagnostics d;
  d.header(MakeHeader(12));
  d.step(2000);
  rwbc::TaskDiagnostics task;
  task.name("self_collision");
  task.priority_level(1);
  task.torque_norm_nm(4.5);
  task.active(true);
  task.enabled(true);
  d.tasks().push_back(task);
  d.min_self_collision_distance_m(0.04);
  rwbc::CollisionPair pair;
  pair.link_a("arm_left_link6");
  pair.link_b("torso_link3");
  pair.distance_m(0.04);
  d.active_collision_pairs().push_back(pair);
  d.min_obstacle_distance_m(0.4);
  d.icr_sphere(V(0.0, 0.0, 1.0));
  d.icr_singularity_distance(0.8);
  d.steering_rates_rad_per_s(Ramp(4, 0.1));
  d.manipulability({0.05, 0.07});
  d.compute_time_s(0.0002);
  d.compute_time_max_s(0.0009);
  d.excess_power_max_w(0.0044);
  d.injected_energy_j(1.36e-3);
  d.tank_energy_j(0.5);
  d.tank_blend_max(0.25);
  d.potential_energy_j(1.25);
  d.collision_potential_energy_j(0.0625);
  return d;
}

/// A description with \p urdf_bytes bytes of URDF text (at least its two tags).
inline rwbc::RobotDescription MakeRobotDescription(std::size_t urdf_bytes) {
  rwbc::RobotDescription r;
  r.header(MakeHeader(0));
  r.robot_name("justin");
  r.robot_namespace("lab_a");
  std::string urdf = "<robot name=\"justin\">";
  while (urdf.size() < urdf_bytes) urdf += "<link name=\"l" + std::to_string(urdf.size()) + "\"/>";
  urdf += "</robot>";
  r.urdf_utf8(std::vector<std::uint8_t>(urdf.begin(), urdf.end()));
  for (int i = 0; i < 43; ++i) {
    r.joint_names().emplace_back(("joint_" + std::to_string(i)).c_str());
    r.joint_modes().push_back(i < 41 ? rwbc::JOINT_MODE_TORQUE : rwbc::JOINT_MODE_POSITION);
  }
  r.wheel_module_names({"wheel_fl", "wheel_fr", "wheel_rl", "wheel_rr"});
  r.tcp_names({"tcp_left", "tcp_right"});
  r.task_names({"self_collision", "tcp_impedance"});
  r.frame_names({"world", "base_link", "torso_link1"});
  return r;
}

template <>
inline rwbc::RobotDescription Sample() {
  return MakeRobotDescription(200);
}

template <>
inline rwbc::TcpGoal Sample() {
  rwbc::TcpGoal g;
  g.header(MakeHeader(5));
  g.goal_id(77);
  g.tcp_name("tcp_right");
  g.target_pose(P(0.6, -0.3, 1.1));
  g.reference_frame("world");
  g.duration_s(2.5);
  g.interpolation(rwbc::INTERPOLATION_QUINTIC);
  return g;
}

template <>
inline rwbc::PostureGoal Sample() {
  rwbc::PostureGoal g;
  g.header(MakeHeader(6));
  g.goal_id(78);
  g.use_torso_pose(true);
  g.torso_pose(P(0.0, 0.0, 0.9));
  g.use_base_pose(true);
  g.base_pose().x_m(1.0);
  g.base_pose().theta_rad(1.57);
  g.joint_names({"neck_pan", "neck_tilt"});
  g.joint_positions_rad({0.1, -0.2});
  g.use_gaze_point(true);
  g.gaze_point_m(V(1.0, 0.0, 0.8));
  g.duration_s(3.0);
  g.interpolation(rwbc::INTERPOLATION_CUBIC);
  return g;
}

template <>
inline rwbc::GoalStatus Sample() {
  rwbc::GoalStatus s;
  s.header(MakeHeader(8));
  s.goal_id(77);
  s.kind(rwbc::GOAL_KIND_TCP);
  s.status(rwbc::GOAL_STATE_REJECTED);
  s.reason("target_pose.orientation: quaternion norm 1.3, expected 1 +- 1e-6");
  s.progress(0.0);
  s.position_error_m(0.1);
  s.orientation_error_rad(0.2);
  s.preempted_by(0);
  return s;
}

template <>
inline rwbc::GainUpdate Sample() {
  rwbc::GainUpdate u;
  u.header(MakeHeader(13));
  u.request_id(5);
  u.parameters().push_back(MakeParameter("tcp_left.stiffness_translation_n_per_m", 3));
  u.parameters().push_back(MakeParameter("nullspace.damping_ratio", 1));
  u.ramp_time_s(1.0);
  return u;
}

template <>
inline rwbc::GainStatus Sample() {
  rwbc::GainStatus s;
  s.header(MakeHeader(14));
  s.request_id(5);
  s.accepted(false);
  s.reason("tcp_left.stiffness_translation_n_per_m[2] = -1: must be >= 0");
  s.parameters().push_back(MakeParameter("tcp_left.stiffness_translation_n_per_m", 16));
  return s;
}

template <>
inline rwbc::ServiceCommand Sample() {
  rwbc::ServiceCommand c;
  c.header(MakeHeader(15));
  c.request_id(9);
  c.command(rwbc::COMMAND_KIND_DISABLE_TASK);
  c.task_name("manipulability");
  return c;
}

template <>
inline rwbc::ServiceStatus Sample() {
  rwbc::ServiceStatus s;
  s.header(MakeHeader(16));
  s.mode(rwbc::SERVICE_MODE_FAULT);
  s.fault_reason("no sensor sample for 0.105 s (limit 0.1 s)");
  s.last_request_id(9);
  s.last_command_result(rwbc::COMMAND_RESULT_ACCEPTED);
  s.last_command_reason("activated");
  s.plant_link_ok(false);
  s.loop().steps(123456);
  s.loop().sensor_samples_missed(3);
  s.loop().compute_time_median_s(0.0002);
  s.loop().compute_time_p99_s(0.0004);
  s.loop().compute_time_max_s(0.002);
  s.loop().sensor_age_s(0.105);
  s.disabled_tasks({"manipulability"});
  s.undecodable_samples(4);
  return s;
}

template <>
inline rwbc::PlantGroundTruth Sample() {
  rwbc::PlantGroundTruth g;
  g.header(MakeHeader(17));
  g.step(55);
  g.sim_time_s(0.055);
  g.base_pose(P(1.0, 2.0, 0.0));
  g.base_twist().linear_m_per_s(V(0.1, 0.0, 0.0));
  rwbc::NamedPose link;
  link.name("tcp_left");
  link.pose(P(0.4, 0.3, 1.0));
  g.links().push_back(link);
  return g;
}

template <>
inline rwbc::ContactArray Sample() {
  rwbc::ContactArray a;
  a.header(MakeHeader(18));
  a.step(55);
  rwbc::Contact c;
  c.link_a("wheel_fl");
  c.link_b("world");
  c.position_m(V(0.3, 0.3, 0.0));
  c.normal(V(0.0, 0.0, 1.0));
  c.depth_m(0.001);
  c.wrench_on_a().force_n(V(0.0, 0.0, 450.0));
  a.contacts().push_back(c);
  return a;
}

}  // namespace rwbc::test::samples
