#include "bridge.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace rwbc::plant {
namespace {

using plant_sim::JointKind;

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%g", v);
  return buf;
}

std::string SizeError(const char* field, std::size_t got, std::size_t expected) {
  return std::string(field) + " has " + std::to_string(got) + " entries, expected " +
         std::to_string(expected);
}

std::string NotFinite(const char* field, std::size_t i, const std::string& name, double v) {
  return std::string(field) + "[" + std::to_string(i) + "]" +
         (name.empty() ? "" : " (" + name + ")") + " is " + Num(v);
}

void ToPose(const Eigen::Isometry3d& X, rwbc::Pose& out) {
  const Eigen::Quaterniond q(X.linear());
  out.position_m().x(X.translation().x());
  out.position_m().y(X.translation().y());
  out.position_m().z(X.translation().z());
  out.orientation().x(q.x());
  out.orientation().y(q.y());
  out.orientation().z(q.z());
  out.orientation().w(q.w());
}

void ToVector3(const Eigen::Vector3d& v, rwbc::Vector3& out) {
  out.x(v.x());
  out.y(v.y());
  out.z(v.z());
}

}  // namespace

JointMap JointMap::FromPlant(const plant_sim::Plant& sim) {
  JointMap map;
  const plant_sim::RobotConfig& config = sim.hardware();
  for (int j = 0; j < sim.num_joints(); ++j) {
    const JointKind kind = sim.joint_kind(j);
    if (kind != JointKind::kTorque && kind != JointKind::kPosition) continue;
    const std::string& name = sim.joint_names()[static_cast<std::size_t>(j)];
    if (name.size() > static_cast<std::size_t>(rwbc::MAX_NAME_LENGTH)) {
      throw std::runtime_error("joint name '" + name + "' is longer than MAX_NAME_LENGTH = " +
                               std::to_string(rwbc::MAX_NAME_LENGTH));
    }
    int servo = -1;
    for (std::size_t s = 0; s < config.position_joints.size(); ++s) {
      if (config.position_joints[s].joint == name) servo = static_cast<int>(s);
    }
    map.names.push_back(name);
    map.modes.push_back(kind == JointKind::kPosition ? rwbc::JOINT_MODE_POSITION
                                                     : rwbc::JOINT_MODE_TORQUE);
    map.plant_index.push_back(j);
    map.servo_index.push_back(servo);
  }
  if (map.names.size() > static_cast<std::size_t>(rwbc::MAX_JOINTS)) {
    throw std::runtime_error(
        "the robot has " + std::to_string(map.names.size()) +
        " actuated joints, more than MAX_JOINTS = " + std::to_string(rwbc::MAX_JOINTS));
  }
  if (config.wheel_modules.size() > static_cast<std::size_t>(rwbc::MAX_WHEELS)) {
    throw std::runtime_error(
        "the robot has " + std::to_string(config.wheel_modules.size()) +
        " wheel modules, more than MAX_WHEELS = " + std::to_string(rwbc::MAX_WHEELS));
  }
  for (const auto& m : config.wheel_modules) {
    const auto leg = sim.FindJoint(m.leg_joint);
    map.leg_plant_index.push_back(leg ? *leg : -1);
  }
  return map;
}

std::string CommandToInput(const rwbc::ActuatorCommand& command, const JointMap& map,
                           plant_sim::ActuatorInput& input) {
  if (command.brake()) {
    input.brake = true;
    return {};
  }
  const std::size_t n = map.size();
  if (command.modes().size() != n) return SizeError("modes", command.modes().size(), n);
  if (command.torques_nm().size() != n) {
    return SizeError("torques_nm", command.torques_nm().size(), n);
  }
  if (command.positions_rad().size() != n) {
    return SizeError("positions_rad", command.positions_rad().size(), n);
  }
  const std::size_t n_wheels = map.leg_plant_index.size();
  if (command.leg_velocities_m_per_s().size() != n_wheels) {
    return SizeError("leg_velocities_m_per_s", command.leg_velocities_m_per_s().size(), n_wheels);
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (command.modes()[i] != map.modes[i]) {
      return "modes[" + std::to_string(i) + "] (" + map.names[i] + ") is " +
             (command.modes()[i] == rwbc::JOINT_MODE_POSITION ? "POSITION" : "TORQUE") +
             ", but the joint only has a " +
             (map.modes[i] == rwbc::JOINT_MODE_POSITION ? "position" : "torque") + " interface";
    }
    const double value = map.modes[i] == rwbc::JOINT_MODE_POSITION ? command.positions_rad()[i]
                                                                   : command.torques_nm()[i];
    if (!std::isfinite(value)) {
      return NotFinite(map.modes[i] == rwbc::JOINT_MODE_POSITION ? "positions_rad" : "torques_nm",
                       i, map.names[i], value);
    }
  }
  for (std::size_t m = 0; m < n_wheels; ++m) {
    if (!std::isfinite(command.leg_velocities_m_per_s()[m])) {
      return NotFinite("leg_velocities_m_per_s", m, "", command.leg_velocities_m_per_s()[m]);
    }
  }
  const rwbc::Twist2D& v = command.base_velocity();
  if (!std::isfinite(v.vx_m_per_s())) return "base_velocity.vx_m_per_s is " + Num(v.vx_m_per_s());
  if (!std::isfinite(v.vy_m_per_s())) return "base_velocity.vy_m_per_s is " + Num(v.vy_m_per_s());
  if (!std::isfinite(v.vtheta_rad_per_s())) {
    return "base_velocity.vtheta_rad_per_s is " + Num(v.vtheta_rad_per_s());
  }

  input.brake = false;
  for (std::size_t i = 0; i < n; ++i) {
    if (map.servo_index[i] >= 0) {
      input.position[map.servo_index[i]] = command.positions_rad()[i];
    } else {
      input.tau[map.plant_index[i]] = command.torques_nm()[i];
    }
  }
  for (std::size_t m = 0; m < n_wheels; ++m) {
    input.leg_velocity[static_cast<Eigen::Index>(m)] = command.leg_velocities_m_per_s()[m];
  }
  input.base_velocity = {v.vx_m_per_s(), v.vy_m_per_s(), v.vtheta_rad_per_s()};
  return {};
}

void FillSensorState(const plant_sim::Plant& sim, const JointMap& map, rwbc::SensorState& out) {
  const plant_sim::SensorReadout& s = sim.sensors();
  const std::size_t n = map.size();
  out.step(s.step);
  out.sim_time_s(s.time_s);
  out.positions_rad().resize(n);
  out.velocities_rad_per_s().resize(n);
  out.torques_nm().resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Index j = map.plant_index[i];
    out.positions_rad()[i] = s.q[j];
    out.velocities_rad_per_s()[i] = s.qd[j];
    out.torques_nm()[i] = s.tau[j];
  }
  out.base_odometry().x_m(s.odometry_pose.x());
  out.base_odometry().y_m(s.odometry_pose.y());
  out.base_odometry().theta_rad(s.odometry_pose.z());
  out.base_twist().vx_m_per_s(s.odometry_velocity.x());
  out.base_twist().vy_m_per_s(s.odometry_velocity.y());
  out.base_twist().vtheta_rad_per_s(s.odometry_velocity.z());
  const std::size_t w = map.leg_plant_index.size();
  out.steering_angles_rad().resize(w);
  out.steering_rates_rad_per_s().resize(w);
  out.wheel_speeds_rad_per_s().resize(w);
  out.leg_lengths_m().resize(w);
  out.leg_velocities_m_per_s().resize(w);
  for (std::size_t m = 0; m < w; ++m) {
    const auto e = static_cast<Eigen::Index>(m);
    out.steering_angles_rad()[m] = s.steering_angle[e];
    out.steering_rates_rad_per_s()[m] = s.steering_rate[e];
    out.wheel_speeds_rad_per_s()[m] = s.wheel_speed[e];
    out.leg_lengths_m()[m] = s.leg_length[e];
    const int leg = map.leg_plant_index[m];
    out.leg_velocities_m_per_s()[m] = leg >= 0 ? s.qd[leg] : 0.0;
  }
  out.braking(s.braking);
}

void FillGroundTruth(const plant_sim::Plant& sim, const std::vector<std::string>& links,
                     rwbc::PlantGroundTruth& out) {
  const plant_sim::GroundTruth& t = sim.ground_truth();
  out.step(sim.sensors().step);
  out.sim_time_s(sim.sensors().time_s);
  ToPose(t.X_W_platform, out.base_pose());
  // base_velocity is (v_x, v_y, ω) in the platform frame; the message wants the world frame.
  const double c = std::cos(t.base_pose.z());
  const double s = std::sin(t.base_pose.z());
  const Eigen::Vector3d v = t.base_velocity;
  ToVector3({c * v.x() - s * v.y(), s * v.x() + c * v.y(), 0.0}, out.base_twist().linear_m_per_s());
  ToVector3({0.0, 0.0, v.z()}, out.base_twist().angular_rad_per_s());
  out.links().resize(links.size());
  for (std::size_t i = 0; i < links.size(); ++i) {
    out.links()[i].name(links[i]);
    ToPose(sim.LinkPose(links[i]), out.links()[i].pose());
  }
}

void FillContacts(const plant_sim::Plant& sim, rwbc::ContactArray& out) {
  const auto& contacts = sim.ground_truth().contacts;
  const std::size_t n = std::min(contacts.size(), static_cast<std::size_t>(rwbc::MAX_CONTACTS));
  out.step(sim.sensors().step);
  out.contacts().resize(n);
  auto name = [](const std::string& link) {
    return link.rfind("world", 0) == 0 ? std::string("world") : link;
  };
  for (std::size_t i = 0; i < n; ++i) {
    const plant_sim::ContactInfo& c = contacts[i];
    rwbc::Contact& m = out.contacts()[i];
    m.link_a(name(c.a));
    m.link_b(name(c.b));
    ToVector3(c.position_W, m.position_m());
    ToVector3(c.normal_W, m.normal());
    m.depth_m(c.depth_m);
    m.wrench_on_a(rwbc::Wrench{});
  }
}

void FillObstacles(const plant_sim::Plant& sim, double range_m, rwbc::ObstacleArray& out) {
  const auto in_range = sim.ObstaclesInRange(range_m);
  const auto& all = sim.world().world_objects;
  out.frame_name("world");
  out.obstacles().clear();
  for (const plant_sim::Obstacle& o : in_range) {
    if (out.obstacles().size() >= static_cast<std::size_t>(rwbc::MAX_OBSTACLES)) break;
    rwbc::Obstacle m;
    for (std::size_t k = 0; k < all.size(); ++k) {
      if (all[k].name == o.object.name) m.id(static_cast<std::uint32_t>(k));
    }
    switch (o.object.shape) {
      case plant_sim::ShapeKind::kBox:
        m.kind(rwbc::OBSTACLE_KIND_BOX);
        ToVector3(o.object.box_size_m, m.dimensions_m());
        break;
      case plant_sim::ShapeKind::kSphere:
        m.kind(rwbc::OBSTACLE_KIND_SPHERE);
        ToVector3({o.object.radius_m, 0.0, 0.0}, m.dimensions_m());
        break;
      case plant_sim::ShapeKind::kCapsule:
        m.kind(rwbc::OBSTACLE_KIND_CAPSULE);
        ToVector3({o.object.radius_m, 0.0, o.object.length_m}, m.dimensions_m());
        break;
    }
    ToPose(o.object.X_WO, m.pose());
    out.obstacles().push_back(m);
  }
}

std::string ToSimDisturbance(const rwbc::Disturbance& msg, plant_sim::Disturbance& out) {
  out.link = msg.link_name().to_string();
  const auto& f = msg.wrench_world().force_n();
  const auto& t = msg.wrench_world().torque_nm();
  const auto& p = msg.point_on_link_m();
  out.force_W = {f.x(), f.y(), f.z()};
  out.torque_W = {t.x(), t.y(), t.z()};
  out.point_L = {p.x(), p.y(), p.z()};
  out.duration_s = msg.duration_s();
  if (!out.force_W.allFinite() || !out.torque_W.allFinite() || !out.point_L.allFinite()) {
    return "disturbance on '" + out.link + "': non-finite wrench or point";
  }
  if (!std::isfinite(out.duration_s) || out.duration_s < 0.0 || out.duration_s > 3600.0) {
    return "disturbance on '" + out.link + "': duration_s = " + Num(out.duration_s) +
           ", expected 0..3600";
  }
  if (!std::isfinite(msg.start_time_s()) || msg.start_time_s() < 0.0) {
    return "disturbance on '" + out.link + "': start_time_s = " + Num(msg.start_time_s()) +
           ", expected a finite sim time >= 0";
  }
  return {};
}

}  // namespace rwbc::plant
