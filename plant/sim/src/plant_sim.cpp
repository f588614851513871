// The ODE backend at run time: state access, and Step as named stages (PlantSim::Step lists
// them in order): check the command, drive the actuators (torque joints, position servos,
// couplings, wheel modules, platform), apply disturbances, find contacts, integrate, read the
// sensors, the odometry and the ground truth. Construction: ode_build.cpp.
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "command_check.hpp"
#include "ode_plant.hpp"
#include "steering.hpp"
#include "torque_sensor.hpp"

namespace rwbc::plant_sim {

using detail::FromOde;
using detail::FromOdeRotation;
using detail::kStaticBody;

namespace {

double WrapAngle(double a) { return std::remainder(a, 2.0 * detail::kPi); }

}  // namespace

// ------------------------------------------------------------------ state and ODE helpers

Eigen::Isometry3d PlantSim::Impl::BodyPose(int b) const {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  if (bodies[b].id == nullptr) return X;
  X.linear() = FromOdeRotation(dBodyGetRotation(bodies[b].id));
  X.translation() = FromOde(dBodyGetPosition(bodies[b].id));
  return X;
}

Eigen::Vector3d PlantSim::Impl::JointAxisW(const Joint& j) const {
  dVector3 a;
  if (j.prismatic) {
    dJointGetSliderAxis(j.id, a);
  } else {
    dJointGetHingeAxis(j.id, a);
  }
  return FromOde(a);
}

void PlantSim::Impl::SetMotor(Joint& j, double vel, double fmax) {
  j.motor_vel = vel;
  j.motor_fmax = fmax;
  if (j.prismatic) {
    dJointSetSliderParam(j.id, dParamVel, vel);
    dJointSetSliderParam(j.id, dParamFMax, fmax);
  } else {
    dJointSetHingeParam(j.id, dParamVel, vel);
    dJointSetHingeParam(j.id, dParamFMax, fmax);
  }
}

namespace {

// The rate of a slider's position q = a · (p1 − p2 − R2 r) (ODE's, a turning with body 1, r the
// offset in body 2): a · (v1 − v2 − ω2 × (p1 − p2 − a q)), the slider keeping p1 − p2 − R2 r along
// a. dJointGetSliderPositionRate returns a · (v1 − v2) only, which is wrong while the bodies
// turn (a finger on a turning hand, a leg on a turning platform). \param q ODE's position of it
double SliderRate(dJointID joint, double q) {
  dVector3 axis;
  dJointGetSliderAxis(joint, axis);
  const Eigen::Vector3d a = FromOde(axis);
  const dBodyID b1 = dJointGetBody(joint, 0);
  const dBodyID b2 = dJointGetBody(joint, 1);
  Eigen::Vector3d p1 = Eigen::Vector3d::Zero(), v1 = Eigen::Vector3d::Zero();
  if (b1 != nullptr) {
    p1 = FromOde(dBodyGetPosition(b1));
    v1 = FromOde(dBodyGetLinearVel(b1));
  }
  if (b2 == nullptr) return a.dot(v1);
  const Eigen::Vector3d p2 = FromOde(dBodyGetPosition(b2));
  const Eigen::Vector3d v2 = FromOde(dBodyGetLinearVel(b2));
  const Eigen::Vector3d w2 = FromOde(dBodyGetAngularVel(b2));
  return a.dot(v1 - v2 - w2.cross(p1 - p2 - a * q));
}

}  // namespace

// Joint positions (hinges unwrapped across ODE's ±π) and rates.
void PlantSim::Impl::ReadJoints() {
  for (Joint& j : joints) {
    if (j.prismatic) {
      const double raw = dJointGetSliderPosition(j.id);
      j.q = j.q0 + raw;
      j.qd = SliderRate(j.id, raw);
    } else {
      const double raw = dJointGetHingeAngle(j.id);
      j.unwrapped += WrapAngle(raw - j.raw_prev);
      j.raw_prev = raw;
      j.q = j.q0 + j.unwrapped;
      j.qd = dJointGetHingeAngleRate(j.id);
    }
  }
}

// Axial torque (force) the parent exerts on the child through the constraint rows of the
// joint (stops, motors), about the joint anchor. ODE reports the torque about body 1's com.
double PlantSim::Impl::ConstraintTorque(const Joint& j) const {
  const Eigen::Vector3d f1 = FromOde(j.feedback.f1);
  const Eigen::Vector3d t1 = FromOde(j.feedback.t1);
  const Eigen::Vector3d axis = JointAxisW(j);
  if (j.prismatic) return f1.dot(axis);
  dVector3 anchor;
  dJointGetHingeAnchor(j.id, anchor);
  const Eigen::Vector3d c1 = FromOde(dBodyGetPosition(bodies[j.child_body].id));
  const Eigen::Vector3d t_anchor = t1 + (c1 - FromOde(anchor)).cross(f1);
  return t_anchor.dot(axis);
}

// Refreshes each module's geometry (platform frame) and joint rates from the ODE state.
void PlantSim::Impl::UpdateModules() {
  if (modules.empty()) return;
  const Eigen::Isometry3d X_WP = LinkPose(platform_link);
  const Eigen::Matrix3d R_PW = X_WP.linear().transpose();
  for (Module& m : modules) {
    const Joint& wheel = joints[m.wheel];
    dVector3 anchor;
    dJointGetHingeAnchor(wheel.id, anchor);
    const Eigen::Vector3d p_P = X_WP.inverse() * FromOde(anchor);
    m.p = p_P.head<2>();
    const Eigen::Vector3d a_P = R_PW * JointAxisW(wheel);
    const Eigen::Vector3d d_P = a_P.cross(Eigen::Vector3d::UnitZ());
    m.heading = std::atan2(d_P.y(), d_P.x());
    const Eigen::Vector3d s_P = R_PW * JointAxisW(joints[m.steer]);
    m.steer_sign = s_P.z() >= 0.0 ? 1.0 : -1.0;
    m.wheel_rate = wheel.qd;
    if (m.leg >= 0) {
      m.leg_axis = (R_PW * JointAxisW(joints[m.leg])).head<2>();
      m.leg_rate = joints[m.leg].qd;
    }
  }
}

Eigen::Vector3d PlantSim::Impl::FitPlatformVelocity() const {
  detail::PlatformVelocityFit fit;
  for (const Module& m : modules) fit.Add(m);
  return fit.Solve();
}

// Kinematic platform: sets the velocities of the (kinematic) child bodies of the three
// virtual joints from the joint rates, walking the chain from the world outwards; ODE then
// moves them rigidly by these velocities during the step. The virtual joints stay as ODE
// joints between kinematic bodies: they belong to no island (no rows), but their getters
// still read positions and rates from the body states (ground truth).
void PlantSim::Impl::SetKinematicBaseVelocity(const Eigen::Vector3d& rates) {
  std::array<bool, 3> done{false, false, false};
  for (int pass = 0; pass < 3; ++pass) {
    for (int k = 0; k < 3; ++k) {
      if (done[k]) continue;
      const Joint& j = joints[base_joints[k]];
      Eigen::Vector3d v_parent = Eigen::Vector3d::Zero();
      Eigen::Vector3d w_parent = Eigen::Vector3d::Zero();
      Eigen::Vector3d c_parent = Eigen::Vector3d::Zero();
      if (j.parent_body != kStaticBody) {
        int parent_k = -1;
        for (int i = 0; i < 3; ++i) {
          if (joints[base_joints[i]].child_body == j.parent_body) parent_k = i;
        }
        if (parent_k < 0 || !done[parent_k]) continue;  // parent first
        const dBodyID p = bodies[j.parent_body].id;
        v_parent = FromOde(dBodyGetLinearVel(p));
        w_parent = FromOde(dBodyGetAngularVel(p));
        c_parent = FromOde(dBodyGetPosition(p));
      }
      const dBodyID c = bodies[j.child_body].id;
      const Eigen::Vector3d c_child = FromOde(dBodyGetPosition(c));
      const Eigen::Vector3d axis = JointAxisW(j);
      Eigen::Vector3d v = v_parent + w_parent.cross(c_child - c_parent);
      Eigen::Vector3d w = w_parent;
      if (j.prismatic) {
        v += axis * rates[k];
      } else {
        dVector3 a;
        dJointGetHingeAnchor(j.id, a);
        const Eigen::Vector3d anchor = FromOde(a);
        w += axis * rates[k];
        v = v_parent + w_parent.cross(anchor - c_parent) + w.cross(c_child - anchor);
      }
      dBodySetLinearVel(c, v.x(), v.y(), v.z());
      dBodySetAngularVel(c, w.x(), w.y(), w.z());
      done[k] = true;
    }
  }
}

// Copies pose and velocity of each mirrored body to its proxy.
void PlantSim::Impl::SyncProxies() {
  for (const Proxy& p : proxies) {
    const dBodyID m = bodies[p.mirror_body].id;
    const dReal* x = dBodyGetPosition(m);
    const dReal* v = dBodyGetLinearVel(m);
    const dReal* w = dBodyGetAngularVel(m);
    dBodySetPosition(p.id, x[0], x[1], x[2]);
    dBodySetQuaternion(p.id, dBodyGetQuaternion(m));
    dBodySetLinearVel(p.id, v[0], v[1], v[2]);
    dBodySetAngularVel(p.id, w[0], w[1], w[2]);
  }
}

// Decoupled subtrees: their weight rides on the parent at the reference pose; add the moment
// of the difference to the actual pose (the total force is the same).
void PlantSim::Impl::AddDecoupledGravityMoments() {
  for (const DecoupledBody& d : decoupled) {
    const dBodyID parent = bodies[d.parent_body].id;
    dVector3 ref;
    dBodyGetRelPointPos(parent, d.com_ref_B.x(), d.com_ref_B.y(), d.com_ref_B.z(), ref);
    const Eigen::Vector3d offset = FromOde(dBodyGetPosition(bodies[d.body].id)) - FromOde(ref);
    const Eigen::Vector3d torque = offset.cross(d.mass * gravity_W);
    dBodyAddTorque(parent, torque.x(), torque.y(), torque.z());
  }
}

void PlantSim::Impl::NearCallback(void* data, dGeomID o1, dGeomID o2) {
  static_cast<Impl*>(data)->Collide(o1, o2);
}

std::string PlantSim::Impl::GeomLabel(const Geom& g) const {
  if (g.link >= 0) return links[g.link].name;
  if (g.world_object >= 0) return "world:" + plant_config->world_objects[g.world_object].name;
  return "world:floor";
}

bool PlantSim::Impl::ShouldCollide(const Geom& a, const Geom& b) const {
  const bool a_world = a.link < 0;
  const bool b_world = b.link < 0;
  if (a_world && b_world) return false;
  if (a_world || b_world) {
    const Geom& robot = a_world ? b : a;
    const Geom& env = a_world ? a : b;
    if (robot.body == kStaticBody) return false;
    if (env.world_object < 0 && bodies[robot.body].no_floor) return false;
    return true;
  }
  if (!self_collision || a.body == b.body) return false;
  return excluded_pairs[a.body * bodies.size() + b.body] == 0;
}

void PlantSim::Impl::Collide(dGeomID o1, dGeomID o2) {
  const auto i1 = reinterpret_cast<std::uintptr_t>(dGeomGetData(o1));
  const auto i2 = reinterpret_cast<std::uintptr_t>(dGeomGetData(o2));
  const Geom& g1 = geoms[i1];
  const Geom& g2 = geoms[i2];
  if (!ShouldCollide(g1, g2)) return;
  const int n = dCollide(o1, o2, static_cast<int>(contact_buffer.size()), &contact_buffer[0].geom,
                         sizeof(dContact));
  for (int k = 0; k < n; ++k) {
    dContact& c = contact_buffer[k];
    c.surface.mode = dContactApprox1 | dContactSoftERP | dContactSoftCFM;
    c.surface.mu = contact_mu;
    c.surface.soft_erp = 0.2;
    c.surface.soft_cfm = 1e-6;
    const dJointID cj = dJointCreateContact(world, contact_group, &c);
    dJointAttach(cj, dGeomGetBody(o1), dGeomGetBody(o2));
    if (contacts_out != nullptr) {
      ContactInfo info;
      info.a = GeomLabel(g1);
      info.b = GeomLabel(g2);
      info.depth_m = c.geom.depth;
      info.position_W = FromOde(c.geom.pos);
      info.normal_W = FromOde(c.geom.normal);
      contacts_out->push_back(std::move(info));
    }
  }
}

// ----------------------------------------------------------------------- public interface

Eigen::Isometry3d PlantSim::LinkPose(std::string_view link) const {
  const auto it = impl_->link_index.find(link);
  if (it == impl_->link_index.end()) {
    throw PlantError("unknown link '" + std::string(link) + "'");
  }
  return impl_->LinkPose(it->second);
}

ActuatorInput PlantSim::ZeroInput() const {
  ActuatorInput input;
  input.tau = Eigen::VectorXd::Zero(num_joints());
  input.position.resize(static_cast<Eigen::Index>(impl_->servos.size()));
  for (std::size_t i = 0; i < impl_->servos.size(); ++i) {
    input.position[static_cast<Eigen::Index>(i)] = impl_->joints[impl_->servos[i].joint].q;
  }
  input.leg_velocity = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(impl_->modules.size()));
  return input;
}

void PlantSim::ApplyDisturbance(const Disturbance& d) {
  const auto it = impl_->link_index.find(d.link);
  if (it == impl_->link_index.end()) {
    throw PlantError("disturbance: unknown link '" + d.link + "'");
  }
  if (!d.force_W.allFinite() || !d.torque_W.allFinite() || !d.point_L.allFinite() ||
      !std::isfinite(d.duration_s) || d.duration_s < 0.0) {
    throw PlantError("disturbance on '" + d.link + "': non-finite numbers or negative duration");
  }
  if (impl_->links[it->second].body == kStaticBody) {
    throw PlantError("disturbance: link '" + d.link + "' is welded to the world");
  }
  Impl::ActiveDisturbance a;
  a.link = it->second;
  a.force_W = d.force_W;
  a.torque_W = d.torque_W;
  a.point_L = d.point_L;
  a.steps_left = std::max<std::int64_t>(
      1, static_cast<std::int64_t>(std::llround(d.duration_s / config_.time_step_s)));
  impl_->disturbances.push_back(a);
}

std::vector<Obstacle> PlantSim::ObstaclesInRange(double range_m) const {
  const Eigen::Vector3d origin = impl_->LinkPose(impl_->platform_link).translation();
  return ObjectsInRange(config_.world_objects, origin, range_m);
}

StepStatus PlantSim::Step(const ActuatorInput& input) {
  Impl& s = *impl_;
  const double dt = config_.time_step_s;
  StepStatus status;
  status.reason =
      detail::CheckCommand(input, joint_names_, static_cast<Eigen::Index>(s.servos.size()),
                           static_cast<Eigen::Index>(s.modules.size()));
  status.ok = status.reason.empty();
  const bool brake = !status.ok || input.brake;
  const Eigen::Vector3d nu_cmd = brake ? Eigen::Vector3d::Zero() : input.base_velocity;

  s.ActuateTorqueJoints(input, brake, config_.brake_torque_fraction);
  s.ServoPositionJoints(input, brake);
  s.HoldCouplings(config_.coupling_gain_per_s, config_.coupling_max_torque_nm);
  s.DriveWheelModules(input, nu_cmd, brake);
  s.DrivePlatform(nu_cmd, brake, config_);
  s.ApplyDisturbances();
  s.FindContacts(truth_.contacts);
  s.RecordMotorsOnStops();
  s.step_context = {sensors_.step + 1, sensors_.time_s, static_cast<int>(s.bodies.size()),
                    &truth_.contacts};
  detail::SetStepContext(&s.step_context);  // what an ODE message during this step is about
  s.Integrate(config_);
  s.ReadSensors(sensors_, brake, dt);
  s.ReadOdometry(sensors_, nu_cmd, dt);
  s.ReadGroundTruth(truth_);
  return status;
}

// ----------------------------------------------------------------------------- step stages

// Torque joints: the command clipped to the effort limit, or the brake (a velocity motor
// holding the joint with brake_fraction of the limit).
void PlantSim::Impl::ActuateTorqueJoints(const ActuatorInput& input, bool brake,
                                         double brake_fraction) {
  for (std::size_t k = 0; k < joints.size(); ++k) {
    Joint& j = joints[k];
    j.tau_applied = 0.0;
    if (j.kind != JointKind::kTorque) continue;
    if (brake) {
      SetMotor(j, 0.0, brake_fraction * j.effort);
      continue;
    }
    SetMotor(j, 0.0, 0.0);
    j.tau_applied = std::clamp(input.tau[static_cast<Eigen::Index>(k)], -j.effort, j.effort);
    if (j.prismatic) {
      dJointAddSliderForce(j.id, j.tau_applied);
    } else {
      dJointAddHingeTorque(j.id, j.tau_applied);
    }
  }
}

// Position joints: a velocity servo toward the (clipped) command; braked, toward standstill.
void PlantSim::Impl::ServoPositionJoints(const ActuatorInput& input, bool brake) {
  for (std::size_t i = 0; i < servos.size(); ++i) {
    const auto e = static_cast<Eigen::Index>(i);
    Joint& j = joints[servos[i].joint];
    if (!brake) {
      position_cmd[e] = std::clamp(input.position[e], std::isfinite(j.lower) ? j.lower : -dInfinity,
                                   std::isfinite(j.upper) ? j.upper : dInfinity);
    }
    const double vel = brake ? 0.0
                             : std::clamp(servos[i].gain * (position_cmd[e] - j.q),
                                          -j.velocity_limit, j.velocity_limit);
    SetMotor(j, vel, j.effort);
  }
}

void PlantSim::Impl::HoldCouplings(double gain_per_s, double max_torque) {
  for (const CouplingMotor& c : couplings) {
    Joint& j = joints[c.joint];
    double target = c.offset;
    double rate = 0.0;  // Σ m q̇_source
    for (const auto& [k, m] : c.terms) {
      target += m * joints[k].q;
      rate += m * joints[k].qd;
    }
    if (c.id != nullptr) {
      dJointSetAMotorParam(c.id, dParamVel, -gain_per_s * (j.q - target));
      continue;
    }
    // A follower: its own motor, at most its effort limit (or the coupling's, if lower), towards
    // the target inside its limits (a motor pressing into a stop kicks the joint off it).
    const double inside = std::clamp(target, j.lower, j.upper);
    if (inside != target) rate = 0.0;
    const double fmax = j.effort > 0.0 ? std::min(max_torque, j.effort) : max_torque;
    SetMotor(j, rate - gain_per_s * (j.q - inside), fmax);
  }
}

// Wheel modules: legs at the commanded rate, steering toward the angle each wheel needs, drive
// at the speed it needs.
void PlantSim::Impl::DriveWheelModules(const ActuatorInput& input, const Eigen::Vector3d& nu_cmd,
                                       bool brake) {
  for (std::size_t i = 0; i < modules.size(); ++i) {
    Module& m = modules[i];
    double leg_rate = 0.0;
    if (m.leg >= 0) {
      Joint& leg = joints[m.leg];
      leg_rate = brake ? 0.0
                       : std::clamp(input.leg_velocity[static_cast<Eigen::Index>(i)],
                                    -leg.velocity_limit, leg.velocity_limit);
      SetMotor(leg, leg_rate, leg.effort);
    }
    const detail::ModuleDrive drive = detail::SteerModule(m, nu_cmd, leg_rate);
    SetMotor(joints[m.steer], m.steer_sign * drive.steer_rate, joints[m.steer].effort);
    SetMotor(joints[m.wheel], drive.drive, joints[m.wheel].effort);
  }
}

// Platform: the rigid velocity that fits the actual wheels (or the command, if no wheels), as
// rates of the three virtual joints.
void PlantSim::Impl::DrivePlatform(const Eigen::Vector3d& nu_cmd, bool brake,
                                   const OdeConfig& ode_config) {
  if (!has_base()) return;
  Eigen::Vector3d nu = modules.empty() ? nu_cmd : FitPlatformVelocity();
  if (brake) nu.setZero();
  const Eigen::Isometry3d X_WP = LinkPose(platform_link);
  Joint& jx = joints[base_joints[0]];
  Joint& jy = joints[base_joints[1]];
  Joint& jt = joints[base_joints[2]];
  const Eigen::Vector3d axis_t = JointAxisW(jt);
  const double sign_t = axis_t.z() >= 0.0 ? 1.0 : -1.0;
  dVector3 anchor;
  dJointGetHingeAnchor(jt.id, anchor);
  // Velocity of the θ hinge anchor = velocity of the platform origin − ω × (origin − anchor).
  const Eigen::Vector3d omega_W = Eigen::Vector3d::UnitZ() * nu.z();
  const Eigen::Vector3d v_origin_W = X_WP.linear() * Eigen::Vector3d(nu.x(), nu.y(), 0.0);
  const Eigen::Vector3d v_anchor_W =
      v_origin_W - omega_W.cross(X_WP.translation() - FromOde(anchor));
  Eigen::Matrix2d A;
  A.col(0) = JointAxisW(jx).head<2>();
  A.col(1) = JointAxisW(jy).head<2>();
  const Eigen::Vector2d rates = A.colPivHouseholderQr().solve(v_anchor_W.head<2>());
  if (ode_config.kinematic_platform) {
    SetKinematicBaseVelocity({rates.x(), rates.y(), sign_t * nu.z()});
  } else {
    const double fmax = ode_config.base_max_force_n;
    SetMotor(jx, rates.x(), fmax);
    SetMotor(jy, rates.y(), fmax);
    SetMotor(jt, sign_t * nu.z(), fmax);
  }
}

void PlantSim::Impl::ApplyDisturbances() {
  for (ActiveDisturbance& d : disturbances) {
    const dBodyID body = bodies[links[d.link].body].id;
    const Eigen::Vector3d p_W = LinkPose(d.link) * d.point_L;
    dBodyAddForceAtPos(body, d.force_W.x(), d.force_W.y(), d.force_W.z(), p_W.x(), p_W.y(),
                       p_W.z());
    dBodyAddTorque(body, d.torque_W.x(), d.torque_W.y(), d.torque_W.z());
    --d.steps_left;
  }
  std::erase_if(disturbances, [](const ActiveDisturbance& d) { return d.steps_left <= 0; });
}

// Contact joints for this step; \p contacts lists them.
void PlantSim::Impl::FindContacts(std::vector<ContactInfo>& contacts) {
  contacts.clear();
  contacts_out = &contacts;
  dSpaceCollide(space, this, &Impl::NearCallback);
  contacts_out = nullptr;
}

// A powered joint sitting on a stop: ODE then lets the stop row carry the constraint and adds
// the motor's fmax directly to the bodies (joint.cpp, addLimot), which the feedback misses.
// Record it so the torque sensor sees the full axial torque.
void PlantSim::Impl::RecordMotorsOnStops() {
  for (Joint& j : joints) {
    j.motor_direct = 0.0;
    if (j.motor_fmax <= 0.0) continue;
    const double raw = j.prismatic ? dJointGetSliderPosition(j.id) : dJointGetHingeAngle(j.id);
    j.motor_direct =
        detail::MotorTorqueOnStop(raw, j.stop_lo, j.stop_hi, j.motor_vel, j.motor_fmax);
  }
}

void PlantSim::Impl::Integrate(const PlantConfig& cfg) {
  SyncProxies();  // the platform's new velocity, the parents' velocities after the last step
  AddDecoupledGravityMoments();
  if (cfg.solver == Solver::kWorldStep) {
    dWorldStep(world, cfg.time_step_s);
  } else {
    dWorldQuickStep(world, cfg.time_step_s);
  }
  dJointGroupEmpty(contact_group);
  SyncProxies();  // joints read their parent's state, not the proxy's one-step-old velocity
}

// Joint encoders, torque sensors and wheel-module sensors.
void PlantSim::Impl::ReadSensors(SensorReadout& sensors, bool brake, double dt) {
  ReadJoints();
  UpdateModules();
  sensors.step += 1;
  sensors.time_s = static_cast<double>(sensors.step) * dt;
  sensors.braking = brake;
  for (std::size_t k = 0; k < joints.size(); ++k) {
    const Joint& j = joints[k];
    const auto e = static_cast<Eigen::Index>(k);
    sensors.q[e] = j.q;
    sensors.qd[e] = j.qd;
    sensors.tau[e] =
        detail::SensedJointTorque(j.kind, j.tau_applied, j.motor_direct, ConstraintTorque(j));
  }
  for (std::size_t i = 0; i < modules.size(); ++i) {
    const Module& m = modules[i];
    const auto e = static_cast<Eigen::Index>(i);
    sensors.steering_angle[e] = m.heading;
    sensors.steering_rate[e] = m.steer_sign * joints[m.steer].qd;
    sensors.wheel_speed[e] = joints[m.wheel].qd;
    sensors.leg_length[e] = m.leg >= 0 ? joints[m.leg].q : 0.0;
  }
}

// The base's odometry from the wheels (or the command, without wheels): pose and rates on the
// virtual joints.
void PlantSim::Impl::ReadOdometry(SensorReadout& sensors, const Eigen::Vector3d& nu_cmd,
                                  double dt) {
  if (!has_base()) return;
  const Eigen::Vector3d nu = modules.empty() ? nu_cmd : FitPlatformVelocity();
  const Eigen::Vector3d rate_W = detail::IntegrateOdometry(odometry, nu, dt);
  sensors.odometry_pose = odometry;
  sensors.odometry_velocity = nu;
  for (int k = 0; k < 3; ++k) {
    const auto e = static_cast<Eigen::Index>(base_joints[k]);
    sensors.q[e] = odometry[k];
    sensors.qd[e] = rate_W[k];
  }
}

void PlantSim::Impl::ReadGroundTruth(GroundTruth& truth) const {
  if (has_base()) {
    const Joint& jx = joints[base_joints[0]];
    const Joint& jy = joints[base_joints[1]];
    const Joint& jt = joints[base_joints[2]];
    truth.base_pose = {jx.q, jy.q, jt.q};
    const double ct = std::cos(truth.base_pose.z());
    const double st = std::sin(truth.base_pose.z());
    truth.base_velocity = {ct * jx.qd + st * jy.qd, -st * jx.qd + ct * jy.qd, jt.qd};
  }
  truth.X_W_platform = LinkPose(platform_link);
}

}  // namespace rwbc::plant_sim
