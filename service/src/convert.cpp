#include "rwbc/service/convert.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <sstream>
#include <stdexcept>

namespace rwbc::service {
namespace {

std::string Num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

bool Finite(const rwbc::Vector3& v) {
  return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z());
}

std::string CheckVector(const rwbc::Vector3& v, const std::string& field) {
  if (Finite(v)) return "";
  return field + " = (" + Num(v.x()) + ", " + Num(v.y()) + ", " + Num(v.z()) +
         "): expected finite numbers";
}

std::string CheckDuration(double duration, rwbc::Interpolation interpolation,
                          const GoalLimits& limits) {
  if (interpolation == rwbc::INTERPOLATION_STREAMED) return "";
  if (interpolation != rwbc::INTERPOLATION_CUBIC && interpolation != rwbc::INTERPOLATION_QUINTIC) {
    return "interpolation = " + std::to_string(static_cast<int>(interpolation)) +
           ": expected CUBIC, QUINTIC or STREAMED";
  }
  if (!std::isfinite(duration) || duration <= 0.0) {
    return "duration_s = " + Num(duration) + ": expected a finite number > 0";
  }
  if (duration < limits.min_duration_s || duration > limits.max_duration_s) {
    return "duration_s = " + Num(duration) + ": expected in [" + Num(limits.min_duration_s) + ", " +
           Num(limits.max_duration_s) + "] s";
  }
  return "";
}

core::TimeLaw LawOf(rwbc::Interpolation interpolation) {
  return interpolation == rwbc::INTERPOLATION_QUINTIC ? core::TimeLaw::kQuintic
                                                      : core::TimeLaw::kCubic;
}

}  // namespace

// ------------------------------------------------------------------------------ joint mapping

JointMapping JointMapping::Resolve(const core::Model& model, const core::Controller& controller,
                                   const core::ControllerConfig& config,
                                   const std::vector<std::string>& names,
                                   const std::vector<rwbc::JointMode>& modes,
                                   std::size_t num_wheels) {
  if (names.size() != modes.size()) {
    throw std::invalid_argument("plant description: " + std::to_string(names.size()) +
                                " joint names but " + std::to_string(modes.size()) + " modes");
  }
  JointMapping map;
  map.plant_names = names;
  map.plant_modes = modes;
  map.num_wheels = num_wheels;
  for (int a = 0; a < 3; ++a) {
    if (!config.base_joints[static_cast<std::size_t>(a)].empty()) {
      map.base_coordinates[static_cast<std::size_t>(a)] =
          model.CoordinateIndex(config.base_joints[static_cast<std::size_t>(a)]);
    }
  }
  std::vector<bool> covered(static_cast<std::size_t>(model.nv()), false);
  for (int b : map.base_coordinates) {
    if (b >= 0) covered[static_cast<std::size_t>(b)] = true;
  }
  const std::vector<int>& pc = controller.position_controlled();
  for (std::size_t i = 0; i < names.size(); ++i) {
    const auto k = model.FindCoordinate(names[i]);
    if (!k) {
      throw std::invalid_argument("plant joint " + std::to_string(i) + " '" + names[i] +
                                  "' is not a coordinate of the controller's model");
    }
    if (covered[static_cast<std::size_t>(*k)]) {
      throw std::invalid_argument("plant joint '" + names[i] +
                                  "' appears twice or is a base joint");
    }
    covered[static_cast<std::size_t>(*k)] = true;
    int slot = -1;
    for (std::size_t j = 0; j < pc.size(); ++j) {
      if (pc[j] == *k) slot = static_cast<int>(j);
    }
    const bool plant_position = modes[i] == rwbc::JOINT_MODE_POSITION;
    if (plant_position != (slot >= 0)) {
      throw std::invalid_argument(
          "plant joint '" + names[i] + "' is " + (plant_position ? "position" : "torque") +
          "-controlled by the plant but " + (slot >= 0 ? "position" : "torque") +
          "-controlled by the controller (model.yaml)");
    }
    map.coordinate_of_plant.push_back(*k);
    map.position_slot_of_plant.push_back(slot);
  }
  for (int k = 0; k < model.nv(); ++k) {
    if (!covered[static_cast<std::size_t>(k)]) {
      throw std::invalid_argument("controller coordinate '" + model.coordinate_names()[k] +
                                  "' is not among the plant's joints");
    }
  }
  return map;
}

JointMapping JointMapping::FromModel(const core::Model& model, const core::Controller& controller,
                                     const core::ControllerConfig& config, std::size_t num_wheels) {
  std::vector<std::string> names;
  std::vector<rwbc::JointMode> modes;
  for (int k = 0; k < model.nv(); ++k) {
    const std::string& name = model.coordinate_names()[k];
    bool is_base = false;
    for (const std::string& b : config.base_joints) is_base = is_base || b == name;
    if (is_base) continue;
    bool position = false;
    for (int p : controller.position_controlled()) position = position || p == k;
    names.push_back(name);
    modes.push_back(position ? rwbc::JOINT_MODE_POSITION : rwbc::JOINT_MODE_TORQUE);
  }
  return Resolve(model, controller, config, names, modes, num_wheels);
}

// ------------------------------------------------------------------------------ sensors, command

void OdometryToBase(const rwbc::Pose2D& odometry, const rwbc::Twist2D& twist_B,
                    const std::array<int, 3>& base, core::RobotState& state) noexcept {
  const double c = std::cos(odometry.theta_rad());
  const double s = std::sin(odometry.theta_rad());
  if (base[0] >= 0) {
    state.q(base[0]) = odometry.x_m();
    state.v(base[0]) = c * twist_B.vx_m_per_s() - s * twist_B.vy_m_per_s();
  }
  if (base[1] >= 0) {
    state.q(base[1]) = odometry.y_m();
    state.v(base[1]) = s * twist_B.vx_m_per_s() + c * twist_B.vy_m_per_s();
  }
  if (base[2] >= 0) {
    state.q(base[2]) = odometry.theta_rad();
    state.v(base[2]) = twist_B.vtheta_rad_per_s();
  }
}

std::string SensorsToState(const rwbc::SensorState& sensors, const JointMapping& map,
                           core::RobotState& state) {
  const std::size_t n = map.size();
  if (sensors.positions_rad().size() != n) {
    return "positions_rad has " + std::to_string(sensors.positions_rad().size()) +
           " entries, expected " + std::to_string(n);
  }
  if (sensors.velocities_rad_per_s().size() != n) {
    return "velocities_rad_per_s has " + std::to_string(sensors.velocities_rad_per_s().size()) +
           " entries, expected " + std::to_string(n);
  }
  if (!std::isfinite(sensors.sim_time_s())) return "sim_time_s is " + Num(sensors.sim_time_s());
  for (std::size_t i = 0; i < n; ++i) {
    const double q = sensors.positions_rad()[i];
    const double v = sensors.velocities_rad_per_s()[i];
    if (!std::isfinite(q)) {
      return "positions_rad[" + std::to_string(i) + "] (" + map.plant_names[i] + ") is " + Num(q);
    }
    if (!std::isfinite(v)) {
      return "velocities_rad_per_s[" + std::to_string(i) + "] (" + map.plant_names[i] + ") is " +
             Num(v);
    }
  }
  const auto& o = sensors.base_odometry();
  const auto& t = sensors.base_twist();
  for (double x :
       {o.x_m(), o.y_m(), o.theta_rad(), t.vx_m_per_s(), t.vy_m_per_s(), t.vtheta_rad_per_s()}) {
    if (!std::isfinite(x)) return "base_odometry / base_twist holds " + Num(x);
  }
  // Leg lengths: one per wheel module, or none (a plant that does not measure them: the leg
  // admittance then runs on its own desired lengths).
  const auto& legs = sensors.leg_lengths_m();
  if (!legs.empty() && legs.size() != map.num_wheels) {
    return "leg_lengths_m has " + std::to_string(legs.size()) + " entries, expected 0 or " +
           std::to_string(map.num_wheels);
  }
  for (std::size_t i = 0; i < legs.size(); ++i) {
    if (!std::isfinite(legs[i]))
      return "leg_lengths_m[" + std::to_string(i) + "] is " + Num(legs[i]);
  }
  // Only a sample found whole is written: a rejected one leaves `state` as it was.
  for (Eigen::Index i = 0; i < state.leg_length.size(); ++i) {
    const auto k = static_cast<std::size_t>(i);
    state.leg_length(i) = k < legs.size() ? legs[k] : std::numeric_limits<double>::quiet_NaN();
  }
  for (std::size_t i = 0; i < n; ++i) {
    state.q(map.coordinate_of_plant[i]) = sensors.positions_rad()[i];
    state.v(map.coordinate_of_plant[i]) = sensors.velocities_rad_per_s()[i];
  }
  OdometryToBase(o, t, map.base_coordinates, state);
  state.time = sensors.sim_time_s();
  return "";
}

void CommandToActuator(const core::Command& command, const JointMapping& map, std::uint64_t step,
                       rwbc::ActuatorCommand& out) {
  const std::size_t n = map.size();
  out.step(step);
  out.brake(false);
  out.modes().resize(n);
  out.torques_nm().resize(n);
  out.positions_rad().resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    out.modes()[i] = map.plant_modes[i];
    const int slot = map.position_slot_of_plant[i];
    if (slot >= 0) {
      out.torques_nm()[i] = 0.0;
      out.positions_rad()[i] = command.position(slot);
    } else {
      out.torques_nm()[i] = command.tau(map.coordinate_of_plant[i]);
      out.positions_rad()[i] = 0.0;
    }
  }
  out.base_velocity().vx_m_per_s(command.base_velocity_P.x());
  out.base_velocity().vy_m_per_s(command.base_velocity_P.y());
  out.base_velocity().vtheta_rad_per_s(command.base_velocity_P.z());
  // The leg admittance's velocities (leg repulsion, Fig. 13), one per wheel module.
  out.leg_velocities_m_per_s().resize(map.num_wheels);
  for (std::size_t i = 0; i < map.num_wheels; ++i) {
    const auto k = static_cast<Eigen::Index>(i);
    out.leg_velocities_m_per_s()[i] =
        k < command.leg_velocity.size() ? command.leg_velocity(k) : 0.0;
  }
}

void BrakeActuator(const JointMapping& map, std::uint64_t step, rwbc::ActuatorCommand& out) {
  const std::size_t n = map.size();
  out.step(step);
  out.brake(true);
  out.modes().resize(n);
  for (std::size_t i = 0; i < n; ++i) out.modes()[i] = map.plant_modes[i];
  out.torques_nm().assign(n, 0.0);
  out.positions_rad().assign(n, 0.0);
  out.base_velocity(rwbc::Twist2D{});
  out.leg_velocities_m_per_s().assign(map.num_wheels, 0.0);
}

// ------------------------------------------------------------------------------ poses

core::Pose ToCorePose(const rwbc::Pose& pose) {
  core::Pose p;
  p.p_W = {pose.position_m().x(), pose.position_m().y(), pose.position_m().z()};
  const auto& q = pose.orientation();
  p.q_WF = Eigen::Quaterniond(q.w(), q.x(), q.y(), q.z()).normalized();
  return p;
}

rwbc::Pose ToMsgPose(const core::Pose& pose) {
  rwbc::Pose p;
  p.position_m().x(pose.p_W.x());
  p.position_m().y(pose.p_W.y());
  p.position_m().z(pose.p_W.z());
  p.orientation().x(pose.q_WF.x());
  p.orientation().y(pose.q_WF.y());
  p.orientation().z(pose.q_WF.z());
  p.orientation().w(pose.q_WF.w());
  return p;
}

std::string CheckQuaternion(const rwbc::Quaternion& q, const std::string& field) {
  const double values[4] = {q.x(), q.y(), q.z(), q.w()};
  for (double v : values) {
    if (!std::isfinite(v)) {
      return field + " = (" + Num(q.x()) + ", " + Num(q.y()) + ", " + Num(q.z()) + ", " +
             Num(q.w()) + "): expected finite numbers";
    }
  }
  const double norm = std::sqrt(q.x() * q.x() + q.y() * q.y() + q.z() * q.z() + q.w() * q.w());
  if (std::abs(norm - 1.0) > 1e-3) {
    return field + " has norm " + Num(norm) + ": expected a unit quaternion (|norm - 1| <= 0.001)";
  }
  return "";
}

// ------------------------------------------------------------------------------ goals

std::optional<std::string> ToTcpTarget(const rwbc::TcpGoal& goal, const TcpGoalContext& context,
                                       TcpTarget& out) {
  if (goal.goal_id() == 0) return "goal_id = 0: expected > 0";
  const std::string tcp_name = goal.tcp_name().to_string();
  int side = -1;
  std::string known;
  for (int s = 0; s < core::kNumSides; ++s) {
    const std::string& name = context.tcp_names[static_cast<std::size_t>(s)];
    const std::string& frame = context.tcp_frames[static_cast<std::size_t>(s)];
    if (name.empty() && frame.empty()) continue;
    known += (known.empty() ? "" : ", ") + name + " (" + frame + ")";
    if (tcp_name == name || tcp_name == frame) side = s;
  }
  if (side < 0) return "tcp_name = '" + tcp_name + "': unknown TCP (known: " + known + ")";
  if (auto why = CheckVector(goal.target_pose().position_m(), "target_pose.position_m");
      !why.empty()) {
    return why;
  }
  if (auto why = CheckQuaternion(goal.target_pose().orientation(), "target_pose.orientation");
      !why.empty()) {
    return why;
  }
  if (auto why = CheckDuration(goal.duration_s(), goal.interpolation(), context.limits);
      !why.empty()) {
    return why;
  }
  Eigen::Isometry3d X_WR = Eigen::Isometry3d::Identity();
  const std::string frame = goal.reference_frame().to_string();
  if (frame != "world" && !frame.empty()) {
    const auto f = context.model->FindFrame(frame);
    if (!f) return "reference_frame = '" + frame + "': expected \"world\" or a frame of the model";
    X_WR = (*context.X_WF)[static_cast<std::size_t>(*f)];
  }
  const core::Pose in_frame = ToCorePose(goal.target_pose());
  core::Pose target;
  target.p_W = X_WR * in_frame.p_W;
  target.q_WF = Eigen::Quaterniond(X_WR.linear()) * in_frame.q_WF;
  target.q_WF.normalize();
  if (context.reach_frame >= 0) {
    const Eigen::Vector3d origin =
        (*context.X_WF)[static_cast<std::size_t>(context.reach_frame)].translation();
    const double distance = (target.p_W - origin).norm();
    if (distance > context.limits.max_distance_m) {
      return "target_pose.position_m is " + Num(distance) + " m from the robot (" +
             context.model->frame(context.reach_frame).name +
             "): outside the workspace, expected <= " + Num(context.limits.max_distance_m) + " m";
    }
  }
  out.side = static_cast<core::Side>(side);
  out.X_W = target;
  out.streamed = goal.interpolation() == rwbc::INTERPOLATION_STREAMED;
  out.duration_s = out.streamed ? 0.0 : goal.duration_s();
  out.law = LawOf(goal.interpolation());
  return std::nullopt;
}

namespace {

// The torso part of a posture goal into t; "" or the reason it is refused.
std::string ReadTorsoGoal(const rwbc::PostureGoal& goal, bool has_torso, const GoalLimits& limits,
                          const PostureReach* reach, PostureTarget& t) {
  if (!goal.use_torso_pose()) return "";
  if (!has_torso) return "use_torso_pose: this robot has no torso task";
  if (auto why = CheckVector(goal.torso_pose().position_m(), "torso_pose.position_m");
      !why.empty()) {
    return why;
  }
  if (auto why = CheckQuaternion(goal.torso_pose().orientation(), "torso_pose.orientation");
      !why.empty()) {
    return why;
  }
  t.use_torso = true;
  t.torso_W = ToCorePose(goal.torso_pose());
  if (reach != nullptr) {
    const double distance = (t.torso_W.p_W - reach->reach_origin_W).stableNorm();
    if (!(distance <= limits.max_distance_m)) {
      return "torso_pose.position_m is " + Num(distance) + " m from the robot (" +
             limits.reach_frame +
             "): outside the workspace, expected <= " + Num(limits.max_distance_m) + " m";
    }
  }
  return "";
}

// The base part of a posture goal into t; "" or the reason it is refused.
std::string ReadBaseGoal(const rwbc::PostureGoal& goal, const std::array<int, 3>& base,
                         const GoalLimits& limits, const PostureReach* reach, PostureTarget& t) {
  if (!goal.use_base_pose()) return "";
  if (base[0] < 0) return "use_base_pose: this robot has no mobile base";
  const auto& b = goal.base_pose();
  if (!std::isfinite(b.x_m()) || !std::isfinite(b.y_m()) || !std::isfinite(b.theta_rad())) {
    return "base_pose = (" + Num(b.x_m()) + ", " + Num(b.y_m()) + ", " + Num(b.theta_rad()) +
           "): expected finite numbers";
  }
  if (reach != nullptr) {
    const double distance = (Eigen::Vector2d(b.x_m(), b.y_m()) - reach->base_xy_W).norm();
    if (!(distance <= limits.max_base_distance_m)) {
      return "base_pose is " + Num(distance) +
             " m from where the base is: expected <= " + Num(limits.max_base_distance_m) +
             " m (goals.max_base_distance_m)";
    }
  }
  t.use_base = true;
  t.base_W = {b.x_m(), b.y_m(), b.theta_rad()};
  return "";
}

// The joint part of a posture goal into t (after the gaze part); "" or the reason it is refused.
std::string ReadJointGoal(const rwbc::PostureGoal& goal, const core::Model& model,
                          const std::array<int, 3>& base,
                          const std::array<int, 2>* gaze_coordinates, PostureTarget& t) {
  const auto& names = goal.joint_names();
  const auto& values = goal.joint_positions_rad();
  if (names.size() > static_cast<std::size_t>(rwbc::MAX_JOINTS)) {
    return "joint_names has " + std::to_string(names.size()) + " entries, at most " +
           std::to_string(rwbc::MAX_JOINTS);
  }
  if (names.size() != values.size()) {
    return "joint_positions_rad has " + std::to_string(values.size()) +
           " entries, expected one per joint_names entry (" + std::to_string(names.size()) + ")";
  }
  std::set<std::string> seen;
  for (std::size_t i = 0; i < names.size(); ++i) {
    const std::string field = "joint_names[" + std::to_string(i) + "]";
    const std::string name = names[i].to_string();
    const auto k = model.FindCoordinate(name);
    bool is_base = false;
    for (int b : base) is_base = is_base || (k && b == *k);
    if (!k || is_base) return field + " = '" + name + "': not a controlled joint";
    if (!seen.insert(name).second) return field + " = '" + name + "': repeated";
    if (t.use_gaze && (*k == (*gaze_coordinates)[0] || *k == (*gaze_coordinates)[1])) {
      return field + " = '" + name + "': the gaze point aims this joint (use one or the other)";
    }
    const double v = values[i];
    const double lo = model.lower_limits()(*k);
    const double hi = model.upper_limits()(*k);
    if (!std::isfinite(v) || v < lo || v > hi) {
      return "joint_positions_rad[" + std::to_string(i) + "] (" + name + ") = " + Num(v) +
             ": expected in [" + Num(lo) + ", " + Num(hi) + "]";
    }
    t.coordinates.push_back(*k);
    t.positions.push_back(v);
  }
  return "";
}

}  // namespace

std::optional<std::string> ToPostureTarget(const rwbc::PostureGoal& goal, const core::Model& model,
                                           const std::array<int, 3>& base, bool has_torso,
                                           const GoalLimits& limits, PostureTarget& out,
                                           const std::array<int, 2>* gaze_coordinates,
                                           const PostureReach* reach) {
  if (goal.goal_id() == 0) return "goal_id = 0: expected > 0";
  PostureTarget t;
  if (auto why = ReadTorsoGoal(goal, has_torso, limits, reach, t); !why.empty()) return why;
  if (auto why = ReadBaseGoal(goal, base, limits, reach, t); !why.empty()) return why;
  if (goal.use_gaze_point()) {
    if (gaze_coordinates == nullptr) return "use_gaze_point: this robot has no gaze configuration";
    if (auto why = CheckVector(goal.gaze_point_m(), "gaze_point_m"); !why.empty()) return why;
    t.use_gaze = true;
    t.gaze_W = {goal.gaze_point_m().x(), goal.gaze_point_m().y(), goal.gaze_point_m().z()};
  }
  if (auto why = ReadJointGoal(goal, model, base, gaze_coordinates, t); !why.empty()) return why;
  if (!t.use_torso && !t.use_base && !t.use_gaze && t.coordinates.empty()) {
    return "goal is empty: set use_torso_pose, use_base_pose, use_gaze_point or joint_names";
  }
  if (auto why = CheckDuration(goal.duration_s(), goal.interpolation(), limits); !why.empty()) {
    return why;
  }
  t.streamed = goal.interpolation() == rwbc::INTERPOLATION_STREAMED;
  t.duration_s = t.streamed ? 0.0 : goal.duration_s();
  t.law = LawOf(goal.interpolation());
  out = std::move(t);
  return std::nullopt;
}

// ------------------------------------------------------------------------------ obstacles

namespace {

// "" if obstacle i of a message is well formed, else the field and the reason.
std::string CheckObstacle(const rwbc::Obstacle& o, std::size_t i) {
  const auto field = [i](const char* rest) {
    return "obstacles[" + std::to_string(i) + "]" + rest;
  };
  const int kind = static_cast<int>(o.kind());
  if (kind != rwbc::OBSTACLE_KIND_SPHERE && kind != rwbc::OBSTACLE_KIND_BOX &&
      kind != rwbc::OBSTACLE_KIND_CAPSULE) {
    return field(".kind = ") + std::to_string(kind) +
           ": unknown kind (expected SPHERE 0, BOX 1 or CAPSULE 2)";
  }
  if (!Finite(o.pose().position_m())) {
    return CheckVector(o.pose().position_m(), field(".pose.position_m"));
  }
  const rwbc::Quaternion& q = o.pose().orientation();
  const double qn = std::sqrt(q.x() * q.x() + q.y() * q.y() + q.z() * q.z() + q.w() * q.w());
  if (!(std::abs(qn - 1.0) <= 1e-3)) {
    return CheckQuaternion(q, field(".pose.orientation"));
  }
  const rwbc::Vector3& d = o.dimensions_m();
  const auto positive = [&](double v, const char* axis, const char* what) -> std::string {
    if (std::isfinite(v) && v > 0.0) return "";
    return field(".dimensions_m.") + axis + " = " + Num(v) + ": " + what +
           ", expected a finite number > 0";
  };
  std::string why;
  switch (o.kind()) {
    case rwbc::OBSTACLE_KIND_SPHERE:
      why = positive(d.x(), "x", "sphere radius");
      break;
    case rwbc::OBSTACLE_KIND_BOX:
      why = positive(d.x(), "x", "box edge length");
      if (why.empty()) why = positive(d.y(), "y", "box edge length");
      if (why.empty()) why = positive(d.z(), "z", "box edge length");
      break;
    case rwbc::OBSTACLE_KIND_CAPSULE:
      why = positive(d.x(), "x", "capsule radius");
      if (why.empty() && !(std::isfinite(d.z()) && d.z() >= 0.0)) {
        why = field(".dimensions_m.z = ") + Num(d.z()) +
              ": capsule cap distance, expected a finite number >= 0";
      }
      break;
  }
  return why;
}

// Obstacle o, given in the frame X_WR, as a shape in the world.
core::ObstacleShape ToShape(const rwbc::Obstacle& o, const Eigen::Isometry3d& X_WR) {
  core::ObstacleShape shape{};
  const rwbc::Vector3& d = o.dimensions_m();
  const rwbc::Vector3& p = o.pose().position_m();
  const rwbc::Quaternion& q = o.pose().orientation();
  Eigen::Isometry3d X_RO = Eigen::Isometry3d::Identity();
  X_RO.linear() = Eigen::Quaterniond(q.w(), q.x(), q.y(), q.z()).normalized().toRotationMatrix();
  X_RO.translation() = Eigen::Vector3d(p.x(), p.y(), p.z());
  shape.X_WO = X_WR * X_RO;
  switch (o.kind()) {
    case rwbc::OBSTACLE_KIND_SPHERE:
      shape.type = core::ObstacleShape::Type::kSphere;
      shape.radius = d.x();
      break;
    case rwbc::OBSTACLE_KIND_BOX:
      shape.type = core::ObstacleShape::Type::kBox;
      shape.half_extents = 0.5 * Eigen::Vector3d(d.x(), d.y(), d.z());
      break;
    case rwbc::OBSTACLE_KIND_CAPSULE:
      shape.type = core::ObstacleShape::Type::kCapsule;
      shape.radius = d.x();
      shape.half_length = 0.5 * d.z();
      break;
  }
  return shape;
}

}  // namespace

std::optional<std::string> ToObstacleSet(const rwbc::ObstacleArray& msg, const core::Model& model,
                                         const std::vector<Eigen::Isometry3d>* X_WF,
                                         ObstacleSet& out) {
  Eigen::Isometry3d X_WR = Eigen::Isometry3d::Identity();  // the message's frame in world
  const std::string_view frame(msg.frame_name().c_str());
  if (frame != "world") {
    const auto f = model.FindFrame(frame);
    if (!f) {
      return "frame_name = '" + std::string(frame) +
             "': expected 'world' or a frame of the robot model";
    }
    if (X_WF == nullptr || static_cast<std::size_t>(*f) >= X_WF->size()) {
      return "frame_name = '" + std::string(frame) +
             "': no robot state yet to place a robot frame in the world";
    }
    X_WR = (*X_WF)[static_cast<std::size_t>(*f)];
  }
  const auto& items = msg.obstacles();
  if (items.size() > out.shapes.size()) {
    return "obstacles has " + std::to_string(items.size()) + " entries, at most " +
           std::to_string(out.shapes.size());
  }
  // Validate everything first: a rejected sample leaves out untouched.
  for (std::size_t i = 0; i < items.size(); ++i) {
    if (auto why = CheckObstacle(items[i], i); !why.empty()) return why;
  }
  for (std::size_t i = 0; i < items.size(); ++i) {
    out.shapes[i] = ToShape(items[i], X_WR);
    out.ids[i] = items[i].id();
  }
  out.count = static_cast<int>(items.size());
  return std::nullopt;
}

namespace {
double BoundingRadius(const core::ObstacleShape& s) {
  switch (s.type) {
    case core::ObstacleShape::Type::kSphere:
      return s.radius;
    case core::ObstacleShape::Type::kBox:
      return s.half_extents.norm();
    case core::ObstacleShape::Type::kCapsule:
      return s.radius + s.half_length;
  }
  return 0.0;
}
}  // namespace

int MergeObstacles(const std::array<const ObstacleSet*, 2>& sets, const Eigen::Vector3d& p_W,
                   core::Obstacles& out,
                   std::array<ObstacleOrigin, core::Obstacles::kCapacity>& origin) {
  struct Candidate {
    double distance{0.0};
    int source{0};
    int index{0};
  };
  std::array<Candidate, 2 * static_cast<std::size_t>(rwbc::MAX_OBSTACLES)> candidates{};
  std::size_t n = 0;
  for (int s = 0; s < 2; ++s) {
    const ObstacleSet* set = sets[static_cast<std::size_t>(s)];
    if (set == nullptr) continue;
    for (int i = 0; i < set->count; ++i) {
      const core::ObstacleShape& shape = set->shapes[static_cast<std::size_t>(i)];
      candidates[n++] = {(shape.X_WO.translation() - p_W).norm() - BoundingRadius(shape), s, i};
    }
  }
  const std::size_t keep = std::min<std::size_t>(n, core::Obstacles::kCapacity);
  if (n > keep) {
    std::partial_sort(
        candidates.begin(), candidates.begin() + static_cast<std::ptrdiff_t>(keep),
        candidates.begin() + static_cast<std::ptrdiff_t>(n),
        [](const Candidate& a, const Candidate& b) { return a.distance < b.distance; });
  }
  for (std::size_t k = 0; k < keep; ++k) {
    const Candidate& c = candidates[k];
    const ObstacleSet& set = *sets[static_cast<std::size_t>(c.source)];
    out.items[k] = set.shapes[static_cast<std::size_t>(c.index)];
    origin[k] = {c.source, set.ids[static_cast<std::size_t>(c.index)]};
  }
  out.count = static_cast<int>(keep);
  return static_cast<int>(n - keep);
}

// ------------------------------------------------------------------------------ gains

std::optional<std::string> ToParameterSet(const rwbc::GainUpdate& update,
                                          const core::ParameterSet& current, double max_ramp_s,
                                          core::ParameterSet& out) {
  const auto& params = update.parameters();
  if (params.empty()) return "parameters is empty";
  if (params.size() > static_cast<std::size_t>(rwbc::MAX_PARAMS)) {
    return "parameters has " + std::to_string(params.size()) + " entries, at most " +
           std::to_string(rwbc::MAX_PARAMS);
  }
  if (!std::isfinite(update.ramp_time_s()) || update.ramp_time_s() < 0.0 ||
      update.ramp_time_s() > max_ramp_s) {
    return "ramp_time_s = " + Num(update.ramp_time_s()) + ": expected in [0, " + Num(max_ramp_s) +
           "] s";
  }
  core::ParameterSet next = current;
  std::set<std::string> seen;
  for (std::size_t i = 0; i < params.size(); ++i) {
    const std::string name = params[i].name().to_string();
    const std::string field = "parameters[" + std::to_string(i) + "] (" + name + ")";
    if (!core::FindParameter(name)) {
      return "parameters[" + std::to_string(i) + "].name = '" + name + "': unknown parameter";
    }
    if (!seen.insert(name).second) return field + ": repeated";
    if (params[i].values().size() != 1) {
      return field + ": " + std::to_string(params[i].values().size()) + " values, expected 1";
    }
    const double v = params[i].values()[0];
    if (!std::isfinite(v)) return field + " = " + Num(v) + ": expected a finite number";
    if (const auto error = core::SetByName(next, name, v)) return field + ": " + error->reason;
  }
  if (const auto error = core::Validate(next)) return error->field + ": " + error->reason;
  out = next;
  return std::nullopt;
}

std::vector<rwbc::Parameter> ToMsgParameters(const core::ParameterSet& set) {
  std::vector<rwbc::Parameter> out;
  for (const core::ParamInfo& info : core::ParameterTable()) {
    if (out.size() >= static_cast<std::size_t>(rwbc::MAX_PARAMS)) break;
    rwbc::Parameter p;
    p.name(std::string(info.name));
    p.values({set[info.id]});
    out.push_back(std::move(p));
  }
  return out;
}

}  // namespace rwbc::service
