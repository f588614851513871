#include "rwbc/plant_sim/plant_sim.hpp"

#include <ode/ode.h>
#include <tinyxml2.h>
#include <urdf_parser/urdf_parser.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "ode_library.hpp"

namespace rwbc::plant_sim {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kStaticBody = 0;  // body index 0 is the world-fixed root group

double WrapAngle(double a) { return std::remainder(a, 2.0 * kPi); }

Eigen::Isometry3d ToIsometry(const urdf::Pose& pose) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  const Eigen::Quaterniond quat(pose.rotation.w, pose.rotation.x, pose.rotation.y, pose.rotation.z);
  X.linear() = quat.normalized().toRotationMatrix();
  X.translation() = Eigen::Vector3d(pose.position.x, pose.position.y, pose.position.z);
  return X;
}

void ToOde(const Eigen::Matrix3d& R, dMatrix3 out) {
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      out[i * 4 + j] = R(i, j);
    }
    out[i * 4 + 3] = 0.0;
  }
}

Eigen::Matrix3d FromOdeRotation(const dReal* R) {
  Eigen::Matrix3d out;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      out(i, j) = R[i * 4 + j];
    }
  }
  return out;
}

Eigen::Vector3d FromOde(const dReal* v) { return {v[0], v[1], v[2]}; }

Eigen::Matrix3d SkewSquareTerm(const Eigen::Vector3d& d) {
  // Parallel-axis term: m (|d|² 1 − d dᵀ) without m.
  return d.squaredNorm() * Eigen::Matrix3d::Identity() - d * d.transpose();
}

std::string Num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

}  // namespace

struct PlantSim::Impl {
  struct Link {
    std::string name;
    int body{kStaticBody};
    Eigen::Isometry3d X_BL{Eigen::Isometry3d::Identity()};  // link frame in its body's frame
  };
  struct Body {
    dBodyID id{nullptr};
    int principal_link{-1};
    int parent_body{-1};
    double mass{0.0};
    Eigen::Vector3d com_P{Eigen::Vector3d::Zero()};      // in the principal link frame
    Eigen::Matrix3d inertia_P{Eigen::Matrix3d::Zero()};  // about com, principal axes
    bool no_floor{false};                                // platform, wheel modules, virtual chain
  };
  struct Joint {
    std::string name;
    JointKind kind{JointKind::kTorque};
    dJointID id{nullptr};
    bool prismatic{false};
    bool continuous{false};
    int child_body{-1};
    int parent_body{-1};
    int child_link{-1};
    double q0{0.0};
    double lower{-dInfinity};
    double upper{dInfinity};
    double effort{0.0};
    double velocity_limit{0.0};
    dJointFeedback feedback{};
    double raw_prev{0.0};
    double unwrapped{0.0};
    double q{0.0};
    double qd{0.0};
    double tau_applied{0.0};
    double stop_lo{-dInfinity};  // ODE stops, in ODE's (q − q0) coordinates
    double stop_hi{dInfinity};
    double motor_vel{0.0};
    double motor_fmax{0.0};
    double motor_direct{0.0};  // motor torque ODE applies outside the feedback (see Step)
  };
  struct Geom {
    dGeomID id{nullptr};
    int link{-1};          // robot link, or -1
    int world_object{-1};  // index into config.world_objects, or -1 (with link -1: floor)
    int body{kStaticBody};
  };
  struct CouplingMotor {
    dJointID id{nullptr};
    int joint{-1};
    std::vector<std::pair<int, double>> terms;
    double offset{0.0};
  };
  struct PositionServo {
    int joint{-1};
    double gain{0.0};
  };
  struct Module {
    int leg{-1};
    int steer{-1};
    int wheel{-1};
    double radius{0.06};
    double rate_limit{5.0};
    double speed_limit{2.0};
    double gain{30.0};
    double hysteresis{0.2};
    bool flipped{false};  // driving on the β + π branch
    // Geometry in the platform frame, refreshed by UpdateModules.
    Eigen::Vector2d p{Eigen::Vector2d::Zero()};
    Eigen::Vector2d leg_axis{Eigen::Vector2d::Zero()};
    double heading{0.0};
    double steer_sign{1.0};  // d heading / d q_steer
  };
  // A kinematic copy of a body (pose and velocity copied every step) that stands in for it as
  // the parent of one joint: the joint's subtree then forms its own ODE island (ODE joins
  // islands through kinematic bodies too), so dWorldStep factorises several small matrices
  // instead of one large one.
  struct Proxy {
    dBodyID id{nullptr};
    int mirror_body{-1};
  };
  // A subtree simulated on a proxy of its dynamic parent (PlantConfig::decoupled_joints): the
  // parent carries the subtree's mass rigidly at its initial pose; the gravity moment of the
  // subtree's actual pose replaces the reference one every step.
  struct DecoupledBody {
    int body{-1};                                        // a body of the subtree
    int parent_body{-1};                                 // the parent that carries its mass
    double mass{0.0};                                    // kg
    Eigen::Vector3d com_ref_B{Eigen::Vector3d::Zero()};  // its com in the parent's body frame
  };
  struct ActiveDisturbance {
    int link{-1};
    Eigen::Vector3d force_W{Eigen::Vector3d::Zero()};
    Eigen::Vector3d torque_W{Eigen::Vector3d::Zero()};
    Eigen::Vector3d point_L{Eigen::Vector3d::Zero()};
    std::int64_t steps_left{0};
  };

  detail::OdeLibrary ode;  // first member: outlives every ODE object below
  dWorldID world{nullptr};
  dSpaceID space{nullptr};
  dJointGroupID contact_group{nullptr};
  std::vector<Link> links;
  std::map<std::string, int, std::less<>> link_index;
  std::vector<Body> bodies;
  std::vector<Joint> joints;  // movable, URDF text order
  std::vector<Geom> geoms;
  std::vector<char> excluded_pairs;  // bodies × bodies
  std::vector<CouplingMotor> couplings;
  std::vector<PositionServo> servos;
  std::vector<Module> modules;
  std::vector<ActiveDisturbance> disturbances;
  std::vector<Proxy> proxies;
  std::vector<DecoupledBody> decoupled;
  Eigen::Vector3d gravity_W{Eigen::Vector3d::Zero()};
  std::array<int, 3> base_joints{-1, -1, -1};
  int platform_body{kStaticBody};
  int platform_link{0};
  std::vector<dContact> contact_buffer;
  std::vector<ContactInfo>* contacts_out{nullptr};
  double contact_mu{0.8};
  bool self_collision{true};
  Eigen::VectorXd position_cmd;
  Eigen::Vector3d odometry{Eigen::Vector3d::Zero()};
  Eigen::Vector3d base_velocity_truth{Eigen::Vector3d::Zero()};

  Impl() = default;
  ~Impl() {
    for (Geom& g : geoms) {
      dGeomDestroy(g.id);
    }
    if (contact_group != nullptr) dJointGroupDestroy(contact_group);
    if (space != nullptr) dSpaceDestroy(space);
    if (world != nullptr) dWorldDestroy(world);
  }
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;
  Impl(Impl&&) = delete;
  Impl& operator=(Impl&&) = delete;

  [[nodiscard]] Eigen::Isometry3d BodyPose(int b) const {
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    if (bodies[b].id == nullptr) return X;
    X.linear() = FromOdeRotation(dBodyGetRotation(bodies[b].id));
    X.translation() = FromOde(dBodyGetPosition(bodies[b].id));
    return X;
  }
  [[nodiscard]] Eigen::Isometry3d LinkPose(int l) const {
    return BodyPose(links[l].body) * links[l].X_BL;
  }
  [[nodiscard]] dBodyID BodyId(int b) const { return bodies[b].id; }

  [[nodiscard]] Eigen::Vector3d JointAxisW(const Joint& j) const {
    dVector3 a;
    if (j.prismatic) {
      dJointGetSliderAxis(j.id, a);
    } else {
      dJointGetHingeAxis(j.id, a);
    }
    return FromOde(a);
  }

  void SetMotor(Joint& j, double vel, double fmax) {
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

  void ReadJoints(double dt) {
    for (Joint& j : joints) {
      if (j.prismatic) {
        j.q = j.q0 + dJointGetSliderPosition(j.id);
        j.qd = dJointGetSliderPositionRate(j.id);
      } else {
        const double raw = dJointGetHingeAngle(j.id);
        j.unwrapped += WrapAngle(raw - j.raw_prev);
        j.raw_prev = raw;
        j.q = j.q0 + j.unwrapped;
        j.qd = dJointGetHingeAngleRate(j.id);
      }
    }
    (void)dt;
  }

  // Axial torque (force) the parent exerts on the child through the constraint rows of the
  // joint (stops, motors), about the joint anchor. ODE reports the torque about body 1's com.
  [[nodiscard]] double ConstraintTorque(const Joint& j) const {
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

  // Refreshes each module's geometry (platform frame) from the current ODE state.
  void UpdateModules() {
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
      if (m.leg >= 0) {
        m.leg_axis = (R_PW * JointAxisW(joints[m.leg])).head<2>();
      }
    }
  }

  // Least-squares rigid platform velocity (v_x, v_y, ω) that fits the actual wheel velocities.
  [[nodiscard]] Eigen::Vector3d FitPlatformVelocity() const {
    Eigen::Matrix3d AtA = Eigen::Matrix3d::Zero();
    Eigen::Vector3d Atb = Eigen::Vector3d::Zero();
    for (const Module& m : modules) {
      const double speed = m.radius * joints[m.wheel].qd;
      const Eigen::Vector2d u(speed * std::cos(m.heading), speed * std::sin(m.heading));
      const Eigen::Vector2d pd =
          m.leg >= 0 ? Eigen::Vector2d(m.leg_axis * joints[m.leg].qd) : Eigen::Vector2d::Zero();
      Eigen::Matrix<double, 2, 3> A;
      A << 1.0, 0.0, -m.p.y(), 0.0, 1.0, m.p.x();
      AtA += A.transpose() * A;
      Atb += A.transpose() * (u - pd);
    }
    if (std::abs(AtA.determinant()) < 1e-12) return Eigen::Vector3d::Zero();
    return AtA.ldlt().solve(Atb);
  }

  // Kinematic platform: sets the velocities of the (kinematic) child bodies of the three
  // virtual joints from the joint rates, walking the chain from the world outwards; ODE then
  // moves them rigidly by these velocities during the step. The virtual joints stay as ODE
  // joints between kinematic bodies: they belong to no island (no rows), but their getters
  // still read positions and rates from the body states (ground truth, as before).
  void SetKinematicBaseVelocity(const Eigen::Vector3d& rates) {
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
  void SyncProxies() {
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
  void AddDecoupledGravityMoments() {
    for (const DecoupledBody& d : decoupled) {
      const dBodyID parent = bodies[d.parent_body].id;
      dVector3 ref;
      dBodyGetRelPointPos(parent, d.com_ref_B.x(), d.com_ref_B.y(), d.com_ref_B.z(), ref);
      const Eigen::Vector3d offset = FromOde(dBodyGetPosition(bodies[d.body].id)) - FromOde(ref);
      const Eigen::Vector3d torque = offset.cross(d.mass * gravity_W);
      dBodyAddTorque(parent, torque.x(), torque.y(), torque.z());
    }
  }

  static void NearCallback(void* data, dGeomID o1, dGeomID o2) {
    static_cast<Impl*>(data)->Collide(o1, o2);
  }

  [[nodiscard]] std::string GeomLabel(const Geom& g, const PlantConfig& cfg) const {
    if (g.link >= 0) return links[g.link].name;
    if (g.world_object >= 0) return "world:" + cfg.world_objects[g.world_object].name;
    return "world:floor";
  }

  [[nodiscard]] bool ShouldCollide(const Geom& a, const Geom& b) const {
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

  const PlantConfig* plant_config{nullptr};

  void Collide(dGeomID o1, dGeomID o2) {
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
        info.a = GeomLabel(g1, *plant_config);
        info.b = GeomLabel(g2, *plant_config);
        info.depth_m = c.geom.depth;
        info.position_W = FromOde(c.geom.pos);
        info.normal_W = FromOde(c.geom.normal);
        contacts_out->push_back(std::move(info));
      }
    }
  }
};

std::unique_ptr<PlantSim> PlantSim::FromUrdfFile(const std::string& path,
                                                 const PlantConfig& config) {
  std::ifstream in(path);
  if (!in) throw PlantError("cannot read URDF file '" + path + "'");
  std::stringstream buffer;
  buffer << in.rdbuf();
  return std::make_unique<PlantSim>(buffer.str(), config);
}

PlantSim::~PlantSim() = default;

PlantSim::PlantSim(const std::string& urdf_xml, const PlantConfig& config)
    : impl_(std::make_unique<Impl>()), config_(config) {
  Impl& s = *impl_;
  s.plant_config = &config_;
  const PlantConfig& cfg = config_;
  if (!(cfg.time_step_s > 0.0) || !std::isfinite(cfg.time_step_s)) {
    throw PlantError("time_step_s must be > 0, got " + Num(cfg.time_step_s));
  }
  if (cfg.quickstep_iterations < 1) {
    throw PlantError("quickstep_iterations must be >= 1, got " + Num(cfg.quickstep_iterations));
  }
  if (cfg.max_contacts_per_pair < 1) {
    throw PlantError("max_contacts_per_pair must be >= 1");
  }

  const urdf::ModelInterfaceSharedPtr model = urdf::parseURDF(urdf_xml);
  if (!model || !model->getRoot()) throw PlantError("URDF could not be parsed");

  // Movable joints in text order (urdfdom keeps them in a map, sorted by name).
  std::vector<std::string> text_order;
  {
    tinyxml2::XMLDocument doc;
    if (doc.Parse(urdf_xml.c_str()) != tinyxml2::XML_SUCCESS) {
      throw PlantError("URDF is not valid XML");
    }
    const tinyxml2::XMLElement* robot = doc.FirstChildElement("robot");
    for (const tinyxml2::XMLElement* e = robot != nullptr ? robot->FirstChildElement("joint")
                                                          : nullptr;
         e != nullptr; e = e->NextSiblingElement("joint")) {
      const char* name = e->Attribute("name");
      if (name != nullptr) text_order.emplace_back(name);
    }
  }
  std::map<std::string, int, std::less<>> joint_index;
  for (const std::string& name : text_order) {
    const urdf::JointConstSharedPtr j = model->getJoint(name);
    if (!j) continue;
    if (j->type == urdf::Joint::FLOATING || j->type == urdf::Joint::PLANAR) {
      throw PlantError("joint '" + name + "': floating and planar joints are not supported");
    }
    if (j->type == urdf::Joint::UNKNOWN) throw PlantError("joint '" + name + "': unknown type");
    if (j->type == urdf::Joint::FIXED) continue;
    Impl::Joint info;
    info.name = name;
    info.prismatic = j->type == urdf::Joint::PRISMATIC;
    info.continuous = j->type == urdf::Joint::CONTINUOUS;
    if (j->limits) {
      if (!info.continuous) {
        info.lower = j->limits->lower;
        info.upper = j->limits->upper;
      }
      info.effort = j->limits->effort;
      info.velocity_limit = j->limits->velocity;
    }
    if (!(info.effort > 0.0)) info.effort = cfg.default_effort_limit;
    if (!(info.velocity_limit > 0.0)) info.velocity_limit = 10.0;
    joint_index[name] = static_cast<int>(s.joints.size());
    s.joints.push_back(info);
  }
  auto require_joint = [&](const std::string& name, const std::string& where) -> int {
    const auto it = joint_index.find(name);
    if (it == joint_index.end()) {
      throw PlantError(where + ": '" + name + "' is not a movable joint of the URDF");
    }
    return it->second;
  };
  for (const auto& [name, value] : cfg.initial_positions) {
    const int j = require_joint(name, "initial_positions");
    if (!std::isfinite(value)) throw PlantError("initial_positions." + name + " is not finite");
    s.joints[j].q0 = value;
  }

  // Joint kinds.
  auto set_kind = [&](int j, JointKind kind, const std::string& where) {
    if (s.joints[j].kind != JointKind::kTorque) {
      throw PlantError(where + ": joint '" + s.joints[j].name + "' is already assigned a role");
    }
    s.joints[j].kind = kind;
  };
  {
    const bool has_x = joint_index.count(cfg.base.x_joint) != 0;
    const bool has_y = joint_index.count(cfg.base.y_joint) != 0;
    const bool has_t = joint_index.count(cfg.base.theta_joint) != 0;
    if (has_x || has_y || has_t) {
      s.base_joints = {require_joint(cfg.base.x_joint, "base.x_joint"),
                       require_joint(cfg.base.y_joint, "base.y_joint"),
                       require_joint(cfg.base.theta_joint, "base.theta_joint")};
      set_kind(s.base_joints[0], JointKind::kBaseX, "base.x_joint");
      set_kind(s.base_joints[1], JointKind::kBaseY, "base.y_joint");
      set_kind(s.base_joints[2], JointKind::kBaseTheta, "base.theta_joint");
      if (!s.joints[s.base_joints[0]].prismatic || !s.joints[s.base_joints[1]].prismatic ||
          s.joints[s.base_joints[2]].prismatic) {
        throw PlantError("base joints must be slider, slider, hinge");
      }
    }
  }
  for (std::size_t i = 0; i < cfg.position_joints.size(); ++i) {
    const std::string where = "position_joints[" + std::to_string(i) + "]";
    const int j = require_joint(cfg.position_joints[i].joint, where);
    set_kind(j, JointKind::kPosition, where);
    s.servos.push_back({j, cfg.position_joints[i].servo_gain_per_s});
  }
  for (std::size_t i = 0; i < cfg.wheel_modules.size(); ++i) {
    const WheelModule& wm = cfg.wheel_modules[i];
    const std::string where = "wheel_modules[" + std::to_string(i) + "]";
    if (s.base_joints[0] < 0) throw PlantError(where + ": wheel modules need the base joints");
    Impl::Module m;
    if (!wm.leg_joint.empty()) {
      m.leg = require_joint(wm.leg_joint, where + ".leg_joint");
      set_kind(m.leg, JointKind::kLeg, where + ".leg_joint");
      if (!s.joints[m.leg].prismatic) throw PlantError(where + ".leg_joint must be prismatic");
    }
    m.steer = require_joint(wm.steer_joint, where + ".steer_joint");
    set_kind(m.steer, JointKind::kSteer, where + ".steer_joint");
    m.wheel = require_joint(wm.wheel_joint, where + ".wheel_joint");
    set_kind(m.wheel, JointKind::kWheel, where + ".wheel_joint");
    if (s.joints[m.steer].prismatic || s.joints[m.wheel].prismatic) {
      throw PlantError(where + ": steering and wheel joints must be revolute or continuous");
    }
    if (!(wm.wheel_radius_m > 0.0) || !(wm.steering_rate_limit_rad_per_s > 0.0) ||
        !(wm.wheel_speed_limit_m_per_s > 0.0)) {
      throw PlantError(where + ": radius and limits must be > 0");
    }
    m.radius = wm.wheel_radius_m;
    m.rate_limit = wm.steering_rate_limit_rad_per_s;
    m.speed_limit = wm.wheel_speed_limit_m_per_s;
    m.gain = wm.steering_gain_per_s;
    m.hysteresis = wm.steering_hysteresis_rad;
    s.modules.push_back(m);
  }
  for (std::size_t i = 0; i < cfg.couplings.size(); ++i) {
    const std::string where = "couplings[" + std::to_string(i) + "]";
    const int j = require_joint(cfg.couplings[i].joint, where + ".joint");
    set_kind(j, JointKind::kCoupled, where + ".joint");
  }

  // Links: index, forward kinematics at the initial positions, groups of rigidly attached links.
  std::vector<urdf::LinkConstSharedPtr> urdf_links;
  std::vector<Eigen::Isometry3d> X_WL;
  std::vector<int> link_parent_joint;  // index into s.joints, -1 for fixed or root
  std::vector<urdf::JointConstSharedPtr> link_urdf_joint;
  {
    std::vector<std::pair<urdf::LinkConstSharedPtr, int>> stack{{model->getRoot(), -1}};
    std::vector<Eigen::Isometry3d> X_parent_stack;
    // Iterative DFS; parents always precede children.
    while (!stack.empty()) {
      auto [link, parent] = stack.back();
      stack.pop_back();
      const int index = static_cast<int>(s.links.size());
      Impl::Link info;
      info.name = link->name;
      s.links.push_back(info);
      s.link_index[link->name] = index;
      urdf_links.push_back(link);
      const urdf::JointConstSharedPtr pj = link->parent_joint;
      link_urdf_joint.push_back(pj);
      Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
      int movable = -1;
      if (pj && parent >= 0) {
        const Eigen::Isometry3d X_PJ = ToIsometry(pj->parent_to_joint_origin_transform);
        Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
        if (pj->type != urdf::Joint::FIXED) {
          movable = joint_index.at(pj->name);
          const Eigen::Vector3d axis =
              Eigen::Vector3d(pj->axis.x, pj->axis.y, pj->axis.z).normalized();
          const double q0 = s.joints[movable].q0;
          if (pj->type == urdf::Joint::PRISMATIC) {
            motion.translation() = axis * q0;
          } else {
            motion.linear() = Eigen::AngleAxisd(q0, axis).toRotationMatrix();
          }
        }
        X = X_WL[parent] * X_PJ * motion;
      }
      X_WL.push_back(X);
      link_parent_joint.push_back(movable);
      // Push children in reverse so they are visited in urdfdom's order.
      for (auto it = link->child_links.rbegin(); it != link->child_links.rend(); ++it) {
        stack.emplace_back(*it, index);
      }
    }
  }
  // Bodies.
  std::vector<int> link_parent(s.links.size(), -1);
  for (std::size_t l = 0; l < s.links.size(); ++l) {
    const urdf::LinkConstSharedPtr parent = urdf_links[l]->getParent();
    if (parent) link_parent[l] = s.link_index.at(parent->name);
  }
  s.bodies.emplace_back();  // the static root group
  s.bodies[0].principal_link = 0;
  s.links[0].body = kStaticBody;
  for (std::size_t l = 1; l < s.links.size(); ++l) {
    if (link_parent_joint[l] < 0) {
      s.links[l].body = s.links[link_parent[l]].body;
    } else {
      Impl::Body body;
      body.principal_link = static_cast<int>(l);
      body.parent_body = s.links[link_parent[l]].body;
      s.links[l].body = static_cast<int>(s.bodies.size());
      s.bodies.push_back(body);
      Impl::Joint& joint = s.joints[link_parent_joint[l]];
      joint.child_body = s.links[l].body;
      joint.parent_body = body.parent_body;
      joint.child_link = static_cast<int>(l);
    }
  }
  // Merge inertias into the principal link frame of each body.
  for (std::size_t b = 1; b < s.bodies.size(); ++b) {
    Impl::Body& body = s.bodies[b];
    const Eigen::Isometry3d X_WP = X_WL[body.principal_link];
    double mass = 0.0;
    Eigen::Vector3d first_moment = Eigen::Vector3d::Zero();
    std::vector<std::tuple<double, Eigen::Vector3d, Eigen::Matrix3d>> parts;
    for (std::size_t l = 0; l < s.links.size(); ++l) {
      if (s.links[l].body != static_cast<int>(b)) continue;
      const urdf::InertialSharedPtr in = urdf_links[l]->inertial;
      if (!in || in->mass <= 0.0) continue;
      const Eigen::Isometry3d X_PI = X_WP.inverse() * X_WL[l] * ToIsometry(in->origin);
      Eigen::Matrix3d I;
      I << in->ixx, in->ixy, in->ixz, in->ixy, in->iyy, in->iyz, in->ixz, in->iyz, in->izz;
      const Eigen::Matrix3d I_P = X_PI.linear() * I * X_PI.linear().transpose();
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(I);
      const Eigen::Vector3d ev = eig.eigenvalues();
      if (ev.minCoeff() <= 0.0 || ev(0) + ev(1) < ev(2) * (1.0 - 1e-9)) {
        warnings_.push_back("link '" + urdf_links[l]->name +
                            "': inertia is not physical (non-positive or violates the "
                            "triangle inequality)");
      }
      parts.emplace_back(in->mass, X_PI.translation(), I_P);
      mass += in->mass;
      first_moment += in->mass * X_PI.translation();
    }
    if (mass < cfg.min_body_mass_kg) {
      if (mass > 0.0 || !parts.empty()) {
        warnings_.push_back("body of link '" + s.links[body.principal_link].name + "': mass " +
                            Num(mass) + " kg raised to " + Num(cfg.min_body_mass_kg) + " kg");
      }
      const Eigen::Vector3d com =
          mass > 0.0 ? Eigen::Vector3d(first_moment / mass) : Eigen::Vector3d::Zero();
      parts.clear();
      mass = cfg.min_body_mass_kg;
      parts.emplace_back(mass, com, Eigen::Matrix3d::Identity() * mass * 1e-3);
      first_moment = mass * com;
    }
    const Eigen::Vector3d com = first_moment / mass;
    Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();
    for (const auto& [m, c, I] : parts) {
      inertia += I + m * SkewSquareTerm(c - com);
    }
    // ODE rejects near-singular inertia (a point mass): keep the smallest principal moment
    // at a sane fraction of the largest.
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(inertia);
    const double floor_moment = std::max(1e-8, 1e-4 * eig.eigenvalues().maxCoeff());
    if (eig.eigenvalues().minCoeff() < floor_moment) {
      const Eigen::Vector3d ev = eig.eigenvalues().cwiseMax(floor_moment);
      inertia = eig.eigenvectors() * ev.asDiagonal() * eig.eigenvectors().transpose();
    }
    body.mass = mass;
    body.com_P = com;
    body.inertia_P = inertia;
  }
  // Decoupled subtrees: the parent body also carries each subtree's mass, rigidly at the
  // initial pose (the subtree's own bodies keep theirs for their own dynamics).
  std::vector<int> decoupled_root(s.bodies.size(), -1);  // body → joint whose subtree holds it
  std::vector<int> proxied_joints;                       // joints attached to a proxy
  for (const std::string& name : cfg.decoupled_joints) {
    const std::string where = "decoupled_joints";
    const int j = require_joint(name, where);
    const Impl::Joint& joint = s.joints[j];
    if (joint.kind != JointKind::kTorque && joint.kind != JointKind::kPosition) {
      throw PlantError(where + ": '" + name + "' must be a torque or position joint");
    }
    const int parent = joint.parent_body;
    if (parent == kStaticBody) {
      throw PlantError(where + ": '" + name + "' hangs on the world-fixed root: nothing to split");
    }
    for (std::size_t k = 0; k < s.joints.size(); ++k) {
      const JointKind kind = s.joints[k].kind;
      const bool base =
          kind == JointKind::kBaseX || kind == JointKind::kBaseY || kind == JointKind::kBaseTheta;
      if (base && s.joints[k].child_body == parent) {
        throw PlantError(where + ": '" + name + "' hangs on a base body (already split)");
      }
    }
    if (decoupled_root[parent] >= 0 || decoupled_root[joint.child_body] >= 0) {
      throw PlantError(where + ": '" + name + "' lies inside another decoupled subtree");
    }
    const Impl::Body& P = s.bodies[parent];
    const Eigen::Isometry3d X_WP = X_WL[P.principal_link];
    double mass = P.mass;
    Eigen::Vector3d first_moment = P.mass * P.com_P;
    std::vector<std::tuple<double, Eigen::Vector3d, Eigen::Matrix3d>> parts{
        {P.mass, P.com_P, P.inertia_P}};
    for (std::size_t b = 1; b < s.bodies.size(); ++b) {
      int a = static_cast<int>(b);
      while (a != kStaticBody && a != joint.child_body) a = s.bodies[a].parent_body;
      if (a != joint.child_body) continue;
      const Impl::Body& B = s.bodies[b];
      const Eigen::Isometry3d X_PB = X_WP.inverse() * X_WL[B.principal_link];
      const Eigen::Vector3d c_P = X_PB * B.com_P;
      parts.emplace_back(B.mass, c_P, X_PB.linear() * B.inertia_P * X_PB.linear().transpose());
      mass += B.mass;
      first_moment += B.mass * c_P;
      decoupled_root[b] = j;
      s.decoupled.push_back({static_cast<int>(b), parent, B.mass, c_P});  // com_ref: see below
    }
    const Eigen::Vector3d com = first_moment / mass;
    Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();
    for (const auto& [m, c, I] : parts) inertia += I + m * SkewSquareTerm(c - com);
    s.bodies[parent].mass = mass;
    s.bodies[parent].com_P = com;
    s.bodies[parent].inertia_P = inertia;
    proxied_joints.push_back(j);
  }
  for (Impl::DecoupledBody& d : s.decoupled) d.com_ref_B -= s.bodies[d.parent_body].com_P;
  for (std::size_t l = 0; l < s.links.size(); ++l) {
    const Impl::Body& body = s.bodies[s.links[l].body];
    const Eigen::Isometry3d X_WP = X_WL[body.principal_link];
    Eigen::Isometry3d X_WB = X_WP;
    if (s.links[l].body != kStaticBody) X_WB.translation() = X_WP * body.com_P;
    s.links[l].X_BL = X_WB.inverse() * X_WL[l];
  }

  // The ODE world.
  dRandSetSeed(cfg.seed);
  s.world = dWorldCreate();
  dWorldSetGravity(s.world, cfg.gravity_W.x(), cfg.gravity_W.y(), cfg.gravity_W.z());
  dWorldSetERP(s.world, cfg.erp);
  dWorldSetCFM(s.world, cfg.cfm);
  dWorldSetQuickStepNumIterations(s.world, cfg.quickstep_iterations);
  dWorldSetQuickStepW(s.world, cfg.quickstep_sor_w);
  dWorldSetContactSurfaceLayer(s.world, 0.0005);
  dWorldSetContactMaxCorrectingVel(s.world, 1.0);
  dWorldSetAutoDisableFlag(s.world, 0);
  s.space = dSimpleSpaceCreate(nullptr);
  s.contact_group = dJointGroupCreate(0);
  s.contact_mu = cfg.contact_mu;
  s.self_collision = cfg.self_collision;
  s.contact_buffer.resize(static_cast<std::size_t>(cfg.max_contacts_per_pair));

  for (std::size_t b = 1; b < s.bodies.size(); ++b) {
    Impl::Body& body = s.bodies[b];
    body.id = dBodyCreate(s.world);
    const Eigen::Isometry3d X_WP = X_WL[body.principal_link];
    const Eigen::Vector3d c_W = X_WP * body.com_P;
    dBodySetPosition(body.id, c_W.x(), c_W.y(), c_W.z());
    dMatrix3 R;
    ToOde(X_WP.linear(), R);
    dBodySetRotation(body.id, R);
    dMass m;
    const Eigen::Matrix3d& I = body.inertia_P;
    dMassSetParameters(&m, body.mass, 0.0, 0.0, 0.0, I(0, 0), I(1, 1), I(2, 2), I(0, 1), I(0, 2),
                       I(1, 2));
    if (dMassCheck(&m) == 0) {
      throw PlantError("body of link '" + s.links[body.principal_link].name +
                       "': ODE rejects its mass properties");
    }
    dBodySetMass(body.id, &m);
    dBodySetLinearVel(body.id, 0.0, 0.0, 0.0);
    dBodySetAngularVel(body.id, 0.0, 0.0, 0.0);
  }

  // Proxies: one per joint from the kinematic platform (each subtree hanging on it becomes its
  // own island) and per decoupled joint.
  const int kinematic_platform_body = s.base_joints[0] >= 0 && cfg.base.kinematic_platform
                                          ? s.joints[s.base_joints[2]].child_body
                                          : -1;
  if (kinematic_platform_body >= 0) {
    for (std::size_t k = 0; k < s.joints.size(); ++k) {
      if (s.joints[k].parent_body == kinematic_platform_body) {
        proxied_joints.push_back(static_cast<int>(k));
      }
    }
  }
  std::vector<dBodyID> joint_parent_id(s.joints.size(), nullptr);
  for (std::size_t k = 0; k < s.joints.size(); ++k) {
    joint_parent_id[k] = s.BodyId(s.joints[k].parent_body);
  }
  for (const int k : proxied_joints) {
    const int mirror = s.joints[k].parent_body;
    Impl::Proxy proxy;
    proxy.mirror_body = mirror;
    proxy.id = dBodyCreate(s.world);
    dMass m;
    dBodyGetMass(s.bodies[mirror].id, &m);
    dBodySetMass(proxy.id, &m);
    dBodySetKinematic(proxy.id);
    s.proxies.push_back(proxy);
    joint_parent_id[k] = proxy.id;
  }
  s.gravity_W = cfg.gravity_W;
  s.SyncProxies();

  // Joints.
  for (Impl::Joint& j : s.joints) {
    const urdf::JointConstSharedPtr uj = model->getJoint(j.name);
    const int parent_link = s.link_index.at(uj->parent_link_name);
    const Eigen::Isometry3d X_WJ =
        X_WL[parent_link] * ToIsometry(uj->parent_to_joint_origin_transform);
    const Eigen::Vector3d axis_W =
        X_WJ.linear() * Eigen::Vector3d(uj->axis.x, uj->axis.y, uj->axis.z).normalized();
    const dBodyID child = s.BodyId(j.child_body);
    const dBodyID parent = joint_parent_id[static_cast<std::size_t>(&j - s.joints.data())];
    if (j.prismatic) {
      j.id = dJointCreateSlider(s.world, nullptr);
      dJointAttach(j.id, child, parent);
      dJointSetSliderAxis(j.id, axis_W.x(), axis_W.y(), axis_W.z());
      if (std::isfinite(j.lower)) {
        j.stop_lo = j.lower - j.q0;
        dJointSetSliderParam(j.id, dParamLoStop, j.stop_lo);
      }
      if (std::isfinite(j.upper)) {
        j.stop_hi = j.upper - j.q0;
        dJointSetSliderParam(j.id, dParamHiStop, j.stop_hi);
      }
    } else {
      j.id = dJointCreateHinge(s.world, nullptr);
      dJointAttach(j.id, child, parent);
      const Eigen::Vector3d anchor = X_WJ.translation();
      dJointSetHingeAnchor(j.id, anchor.x(), anchor.y(), anchor.z());
      dJointSetHingeAxis(j.id, axis_W.x(), axis_W.y(), axis_W.z());
      if (!j.continuous && std::isfinite(j.lower) && std::isfinite(j.upper)) {
        const double lo = std::max(-kPi, j.lower - j.q0);
        const double hi = std::min(kPi, j.upper - j.q0);
        if (lo != j.lower - j.q0 || hi != j.upper - j.q0) {
          warnings_.push_back("joint '" + j.name +
                              "': range exceeds what ODE hinge stops represent; stops clipped");
        }
        j.stop_lo = lo;
        j.stop_hi = hi;
        dJointSetHingeParam(j.id, dParamLoStop, lo);
        dJointSetHingeParam(j.id, dParamHiStop, hi);
      }
    }
    dJointSetFeedback(j.id, &j.feedback);
  }

  // Couplings: parallel hinges in a chain, held by an angular motor across the chain.
  for (std::size_t i = 0; i < cfg.couplings.size(); ++i) {
    const Coupling& c = cfg.couplings[i];
    const std::string where = "couplings[" + std::to_string(i) + "]";
    Impl::CouplingMotor motor;
    motor.joint = joint_index.at(c.joint);
    motor.offset = c.offset;
    const Impl::Joint& cj = s.joints[motor.joint];
    if (cj.prismatic) throw PlantError(where + ": only hinge couplings are supported");
    const Eigen::Vector3d axis = s.JointAxisW(cj);
    std::set<int> sources;
    for (const auto& [name, multiplier] : c.terms) {
      const int k = require_joint(name, where + ".terms");
      const Impl::Joint& sj = s.joints[k];
      if (sj.prismatic || sj.kind == JointKind::kCoupled) {
        throw PlantError(where + ": source '" + name + "' must be an independent hinge");
      }
      const double dot = s.JointAxisW(sj).dot(axis);
      if (std::abs(std::abs(dot) - 1.0) > 1e-6 || std::abs(multiplier + dot) > 1e-9) {
        throw PlantError(where + ": source '" + name + "' must be parallel to '" + c.joint +
                         "' with multiplier " + Num(-dot) + " (got " + Num(multiplier) +
                         "); only rigid relative-rotation couplings are supported");
      }
      motor.terms.emplace_back(k, multiplier);
      sources.insert(k);
    }
    // Walk up from the coupled joint's child body across exactly the chain's joints.
    std::set<int> seen;
    int body = cj.child_body;
    while (seen.size() < sources.size() + 1) {
      int joint_of_body = -1;
      for (std::size_t k = 0; k < s.joints.size(); ++k) {
        if (s.joints[k].child_body == body) joint_of_body = static_cast<int>(k);
      }
      if (joint_of_body < 0 ||
          (joint_of_body != motor.joint && sources.count(joint_of_body) == 0)) {
        throw PlantError(where + ": '" + c.joint + "' and its sources must form a chain");
      }
      seen.insert(joint_of_body);
      body = s.joints[joint_of_body].parent_body;
    }
    motor.id = dJointCreateAMotor(s.world, nullptr);
    dJointAttach(motor.id, s.BodyId(cj.child_body), s.BodyId(body));
    dJointSetAMotorMode(motor.id, dAMotorUser);
    dJointSetAMotorNumAxes(motor.id, 1);
    dJointSetAMotorAxis(motor.id, 0, 1, axis.x(), axis.y(), axis.z());
    dJointSetAMotorParam(motor.id, dParamFMax, cfg.coupling_max_torque_nm);
    dJointSetAMotorParam(motor.id, dParamVel, 0.0);
    s.couplings.push_back(motor);
    const double err = cj.q0 - motor.offset - [&] {
      double sum = 0.0;
      for (const auto& [k, m] : motor.terms) sum += m * s.joints[k].q0;
      return sum;
    }();
    if (std::abs(err) > 1e-6) {
      warnings_.push_back(where + ": initial positions violate the coupling by " + Num(err) +
                          " rad; the plant pulls them together");
    }
  }

  // Base platform and wheel modules: bodies that never touch the floor.
  if (s.base_joints[0] >= 0) {
    const Impl::Joint& theta = s.joints[s.base_joints[2]];
    s.platform_body = theta.child_body;
    s.platform_link = theta.child_link;
    for (int k : s.base_joints) s.bodies[s.joints[k].child_body].no_floor = true;
    if (cfg.base.kinematic_platform) {
      // After dBodySetMass: kinematic bodies have infinite mass (ODE zeroes their inverse).
      for (int k : s.base_joints) dBodySetKinematic(s.bodies[s.joints[k].child_body].id);
    }
    for (const Impl::Module& m : s.modules) {
      for (int k : {m.leg, m.steer, m.wheel}) {
        if (k >= 0) s.bodies[s.joints[k].child_body].no_floor = true;
      }
    }
  }

  // Collision geometry.
  auto add_geom = [&](dGeomID id, int link, int world_object, int body,
                      const Eigen::Isometry3d& X) {
    Impl::Geom g;
    g.id = id;
    g.link = link;
    g.world_object = world_object;
    g.body = body;
    dGeomSetData(id, reinterpret_cast<void*>(static_cast<std::uintptr_t>(s.geoms.size())));
    dMatrix3 R;
    ToOde(X.linear(), R);
    if (link >= 0 && body != kStaticBody) {
      dGeomSetBody(id, s.bodies[body].id);
      dGeomSetOffsetPosition(id, X.translation().x(), X.translation().y(), X.translation().z());
      dGeomSetOffsetRotation(id, R);
    } else if (dGeomGetClass(id) != dPlaneClass) {
      dGeomSetPosition(id, X.translation().x(), X.translation().y(), X.translation().z());
      dGeomSetRotation(id, R);
    }
    s.geoms.push_back(g);
  };
  if (cfg.floor) {
    add_geom(dCreatePlane(s.space, 0.0, 0.0, 1.0, 0.0), -1, -1, kStaticBody,
             Eigen::Isometry3d::Identity());
  }
  for (std::size_t i = 0; i < cfg.world_objects.size(); ++i) {
    const WorldObject& o = cfg.world_objects[i];
    dGeomID id = nullptr;
    switch (o.shape) {
      case ShapeKind::kBox:
        id = dCreateBox(s.space, o.box_size_m.x(), o.box_size_m.y(), o.box_size_m.z());
        break;
      case ShapeKind::kSphere:
        id = dCreateSphere(s.space, o.radius_m);
        break;
      case ShapeKind::kCapsule:
        id = dCreateCapsule(s.space, o.radius_m, o.length_m);
        break;
    }
    add_geom(id, -1, static_cast<int>(i), kStaticBody, o.X_WO);
  }
  for (std::size_t l = 0; l < s.links.size(); ++l) {
    const int body = s.links[l].body;
    // X_B (body frame) for geoms: offsets relative to the body; static bodies use the world.
    const Eigen::Isometry3d X_BL = body == kStaticBody ? X_WL[l] : s.links[l].X_BL;
    int added = 0;
    for (const urdf::CollisionSharedPtr& col : urdf_links[l]->collision_array) {
      if (!col || !col->geometry) continue;
      const Eigen::Isometry3d X = X_BL * ToIsometry(col->origin);
      dGeomID id = nullptr;
      switch (col->geometry->type) {
        case urdf::Geometry::SPHERE:
          id =
              dCreateSphere(s.space, std::static_pointer_cast<urdf::Sphere>(col->geometry)->radius);
          break;
        case urdf::Geometry::BOX: {
          const urdf::Vector3& d = std::static_pointer_cast<urdf::Box>(col->geometry)->dim;
          id = dCreateBox(s.space, d.x, d.y, d.z);
          break;
        }
        case urdf::Geometry::CYLINDER: {
          const auto cyl = std::static_pointer_cast<urdf::Cylinder>(col->geometry);
          id = dCreateCylinder(s.space, cyl->radius, cyl->length);
          break;
        }
        default:
          break;
      }
      if (id == nullptr) continue;
      add_geom(id, static_cast<int>(l), -1, body, X);
      ++added;
    }
    const bool virtual_link = body != kStaticBody && s.base_joints[0] >= 0 &&
                              (s.joints[s.base_joints[0]].child_body == body ||
                               s.joints[s.base_joints[1]].child_body == body);
    if (added == 0 && !virtual_link && urdf_links[l]->child_joints.size() == 1) {
      const Eigen::Vector3d end =
          ToIsometry(urdf_links[l]->child_joints[0]->parent_to_joint_origin_transform)
              .translation();
      const double r = cfg.fallback_capsule_radius_m;
      if (r > 0.0 && end.norm() > 2.0 * r) {
        Eigen::Isometry3d X_LC = Eigen::Isometry3d::Identity();
        X_LC.translation() = 0.5 * end;
        X_LC.linear() =
            Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), end.normalized())
                .toRotationMatrix();
        add_geom(dCreateCapsule(s.space, r, end.norm()), static_cast<int>(l), -1, body,
                 X_BL * X_LC);
      }
    }
  }
  // Collision exclusions: adjacent bodies and pairs touching in the initial pose.
  const std::size_t nb = s.bodies.size();
  s.excluded_pairs.assign(nb * nb, 0);
  auto exclude = [&](int a, int b) {
    s.excluded_pairs[a * nb + b] = 1;
    s.excluded_pairs[b * nb + a] = 1;
  };
  for (const Impl::Joint& j : s.joints) exclude(j.child_body, j.parent_body);
  {
    dContactGeom probe[1];
    for (std::size_t a = 0; a < s.geoms.size(); ++a) {
      for (std::size_t b = a + 1; b < s.geoms.size(); ++b) {
        const Impl::Geom& ga = s.geoms[a];
        const Impl::Geom& gb = s.geoms[b];
        if (ga.link < 0 || gb.link < 0 || ga.body == gb.body) continue;
        if (s.excluded_pairs[ga.body * nb + gb.body] != 0) continue;
        if (dCollide(ga.id, gb.id, 1, probe, sizeof(dContactGeom)) > 0) {
          exclude(ga.body, gb.body);
          warnings_.push_back("collision pair '" + s.links[ga.link].name + "' / '" +
                              s.links[gb.link].name + "' touches in the initial pose: not checked");
        }
      }
    }
  }

  // Public tables, initial readout.
  for (const Impl::Joint& j : s.joints) {
    joint_names_.push_back(j.name);
    joint_kinds_.push_back(j.kind);
  }
  if (s.base_joints[0] >= 0) {
    s.odometry = {s.joints[s.base_joints[0]].q0, s.joints[s.base_joints[1]].q0,
                  s.joints[s.base_joints[2]].q0};
  }
  s.position_cmd.resize(static_cast<Eigen::Index>(s.servos.size()));
  for (std::size_t i = 0; i < s.servos.size(); ++i) {
    s.position_cmd[static_cast<Eigen::Index>(i)] = s.joints[s.servos[i].joint].q0;
  }
  const auto n = static_cast<Eigen::Index>(s.joints.size());
  const auto nm = static_cast<Eigen::Index>(s.modules.size());
  sensors_.q = Eigen::VectorXd::Zero(n);
  sensors_.qd = Eigen::VectorXd::Zero(n);
  sensors_.tau = Eigen::VectorXd::Zero(n);
  sensors_.steering_angle = Eigen::VectorXd::Zero(nm);
  sensors_.steering_rate = Eigen::VectorXd::Zero(nm);
  sensors_.wheel_speed = Eigen::VectorXd::Zero(nm);
  sensors_.leg_length = Eigen::VectorXd::Zero(nm);
  s.ReadJoints(cfg.time_step_s);
  s.UpdateModules();
  for (Impl::Module& m : s.modules) m.flipped = false;
  // Fill the readout and ground truth as after a step.
  {
    for (Eigen::Index j = 0; j < n; ++j) {
      sensors_.q[j] = s.joints[j].q;
    }
    if (s.base_joints[0] >= 0) {
      for (int k = 0; k < 3; ++k) sensors_.q[s.base_joints[k]] = s.odometry[k];
      sensors_.odometry_pose = s.odometry;
      truth_.base_pose = s.odometry;
    }
    for (Eigen::Index i = 0; i < nm; ++i) {
      const Impl::Module& m = s.modules[i];
      sensors_.steering_angle[i] = m.heading;
      sensors_.leg_length[i] = m.leg >= 0 ? s.joints[m.leg].q : 0.0;
    }
    truth_.X_W_platform = s.LinkPose(s.platform_link);
  }
}

std::optional<int> PlantSim::FindJoint(std::string_view name) const {
  for (std::size_t j = 0; j < joint_names_.size(); ++j) {
    if (joint_names_[j] == name) return static_cast<int>(j);
  }
  return std::nullopt;
}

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
  std::vector<Obstacle> out;
  const Eigen::Vector3d origin = impl_->LinkPose(impl_->platform_link).translation();
  for (const WorldObject& o : config_.world_objects) {
    double bound = 0.0;
    switch (o.shape) {
      case ShapeKind::kBox:
        bound = 0.5 * o.box_size_m.norm();
        break;
      case ShapeKind::kSphere:
        bound = o.radius_m;
        break;
      case ShapeKind::kCapsule:
        bound = o.radius_m + 0.5 * o.length_m;
        break;
    }
    const double distance = std::max(0.0, (o.X_WO.translation() - origin).norm() - bound);
    if (distance <= range_m) out.push_back({o, distance});
  }
  return out;
}

namespace {

// Names the first problem of a command, or returns an empty string.
std::string Validate(const ActuatorInput& in, const std::vector<std::string>& names,
                     Eigen::Index n_pos, Eigen::Index n_leg) {
  const auto n = static_cast<Eigen::Index>(names.size());
  auto size_error = [](const char* field, Eigen::Index got, Eigen::Index expected) {
    return std::string(field) + " has size " + std::to_string(got) + ", expected " +
           std::to_string(expected);
  };
  if (in.tau.size() != n) return size_error("tau", in.tau.size(), n);
  if (in.position.size() != n_pos) return size_error("position", in.position.size(), n_pos);
  if (in.leg_velocity.size() != n_leg) {
    return size_error("leg_velocity", in.leg_velocity.size(), n_leg);
  }
  for (Eigen::Index i = 0; i < n; ++i) {
    if (!std::isfinite(in.tau[i])) {
      return "tau[" + std::to_string(i) + "] (" + names[i] + ") is " + Num(in.tau[i]);
    }
  }
  for (Eigen::Index i = 0; i < n_pos; ++i) {
    if (!std::isfinite(in.position[i])) {
      return "position[" + std::to_string(i) + "] is " + Num(in.position[i]);
    }
  }
  for (Eigen::Index i = 0; i < n_leg; ++i) {
    if (!std::isfinite(in.leg_velocity[i])) {
      return "leg_velocity[" + std::to_string(i) + "] is " + Num(in.leg_velocity[i]);
    }
  }
  for (int i = 0; i < 3; ++i) {
    if (!std::isfinite(in.base_velocity[i])) {
      return "base_velocity[" + std::to_string(i) + "] is " + Num(in.base_velocity[i]);
    }
  }
  return {};
}

}  // namespace

StepStatus PlantSim::Step(const ActuatorInput& input) {
  Impl& s = *impl_;
  const double dt = config_.time_step_s;
  StepStatus status;
  status.reason = Validate(input, joint_names_, static_cast<Eigen::Index>(s.servos.size()),
                           static_cast<Eigen::Index>(s.modules.size()));
  status.ok = status.reason.empty();
  const bool brake = !status.ok || input.brake;

  // Joint actuators.
  for (std::size_t k = 0; k < s.joints.size(); ++k) {
    Impl::Joint& j = s.joints[k];
    j.tau_applied = 0.0;
    if (j.kind != JointKind::kTorque) continue;
    if (brake) {
      s.SetMotor(j, 0.0, config_.brake_torque_fraction * j.effort);
      continue;
    }
    s.SetMotor(j, 0.0, 0.0);
    j.tau_applied = std::clamp(input.tau[static_cast<Eigen::Index>(k)], -j.effort, j.effort);
    if (j.prismatic) {
      dJointAddSliderForce(j.id, j.tau_applied);
    } else {
      dJointAddHingeTorque(j.id, j.tau_applied);
    }
  }
  for (std::size_t i = 0; i < s.servos.size(); ++i) {
    Impl::Joint& j = s.joints[s.servos[i].joint];
    if (!brake) {
      s.position_cmd[static_cast<Eigen::Index>(i)] =
          std::clamp(input.position[static_cast<Eigen::Index>(i)],
                     std::isfinite(j.lower) ? j.lower : -dInfinity,
                     std::isfinite(j.upper) ? j.upper : dInfinity);
    }
    const double vel =
        brake ? 0.0
              : std::clamp(s.servos[i].gain * (s.position_cmd[static_cast<Eigen::Index>(i)] - j.q),
                           -j.velocity_limit, j.velocity_limit);
    s.SetMotor(j, vel, j.effort);
  }
  for (const Impl::CouplingMotor& c : s.couplings) {
    double err = s.joints[c.joint].q - c.offset;
    for (const auto& [k, m] : c.terms) err -= m * s.joints[k].q;
    dJointSetAMotorParam(c.id, dParamVel, -config_.coupling_gain_per_s * err);
  }

  // Wheel modules: steering toward the angle each wheel needs, drive at the speed it needs.
  const Eigen::Vector3d nu_cmd = brake ? Eigen::Vector3d::Zero() : input.base_velocity;
  for (std::size_t i = 0; i < s.modules.size(); ++i) {
    Impl::Module& m = s.modules[i];
    double leg_rate = 0.0;
    if (m.leg >= 0) {
      Impl::Joint& leg = s.joints[m.leg];
      leg_rate = brake ? 0.0
                       : std::clamp(input.leg_velocity[static_cast<Eigen::Index>(i)],
                                    -leg.velocity_limit, leg.velocity_limit);
      s.SetMotor(leg, leg_rate, leg.effort);
    }
    const Eigen::Vector2d pd = m.leg_axis * leg_rate;
    const Eigen::Vector2d v(nu_cmd.x() - nu_cmd.z() * m.p.y() + pd.x(),
                            nu_cmd.y() + nu_cmd.z() * m.p.x() + pd.y());
    const double speed = v.norm();
    double steer_rate = 0.0;
    double drive = 0.0;
    if (speed > 1e-6) {
      const double beta = std::atan2(v.y(), v.x());
      const double err_direct = WrapAngle(beta - m.heading);
      const double err_flipped = WrapAngle(beta + kPi - m.heading);
      const double err_current = m.flipped ? err_flipped : err_direct;
      const double err_other = m.flipped ? err_direct : err_flipped;
      if (std::abs(err_other) + m.hysteresis < std::abs(err_current)) m.flipped = !m.flipped;
      const double err = m.flipped ? err_flipped : err_direct;
      steer_rate = std::clamp(m.gain * err, -m.rate_limit, m.rate_limit);
      drive = (m.flipped ? -1.0 : 1.0) * std::min(speed, m.speed_limit) / m.radius;
    }
    s.SetMotor(s.joints[m.steer], m.steer_sign * steer_rate, s.joints[m.steer].effort);
    s.SetMotor(s.joints[m.wheel], drive, s.joints[m.wheel].effort);
  }

  // Platform: the rigid velocity that fits the actual wheels (or the command, if no wheels).
  if (s.base_joints[0] >= 0) {
    Eigen::Vector3d nu = s.modules.empty() ? nu_cmd : s.FitPlatformVelocity();
    if (brake) nu.setZero();
    const Eigen::Isometry3d X_WP = s.LinkPose(s.platform_link);
    Impl::Joint& jx = s.joints[s.base_joints[0]];
    Impl::Joint& jy = s.joints[s.base_joints[1]];
    Impl::Joint& jt = s.joints[s.base_joints[2]];
    const Eigen::Vector3d axis_t = s.JointAxisW(jt);
    const double sign_t = axis_t.z() >= 0.0 ? 1.0 : -1.0;
    dVector3 anchor;
    dJointGetHingeAnchor(jt.id, anchor);
    // Velocity of the θ hinge anchor = velocity of the platform origin − ω × (origin − anchor).
    const Eigen::Vector3d omega_W = Eigen::Vector3d::UnitZ() * nu.z();
    const Eigen::Vector3d v_origin_W = X_WP.linear() * Eigen::Vector3d(nu.x(), nu.y(), 0.0);
    const Eigen::Vector3d v_anchor_W =
        v_origin_W - omega_W.cross(X_WP.translation() - FromOde(anchor));
    Eigen::Matrix2d A;
    A.col(0) = s.JointAxisW(jx).head<2>();
    A.col(1) = s.JointAxisW(jy).head<2>();
    const Eigen::Vector2d rates = A.colPivHouseholderQr().solve(v_anchor_W.head<2>());
    if (config_.base.kinematic_platform) {
      s.SetKinematicBaseVelocity({rates.x(), rates.y(), sign_t * nu.z()});
    } else {
      const double fmax = config_.base.max_force_n;
      s.SetMotor(jx, rates.x(), fmax);
      s.SetMotor(jy, rates.y(), fmax);
      s.SetMotor(jt, sign_t * nu.z(), fmax);
    }
  }

  // Disturbances.
  for (Impl::ActiveDisturbance& d : s.disturbances) {
    const dBodyID body = s.bodies[s.links[d.link].body].id;
    const Eigen::Vector3d p_W = s.LinkPose(d.link) * d.point_L;
    dBodyAddForceAtPos(body, d.force_W.x(), d.force_W.y(), d.force_W.z(), p_W.x(), p_W.y(),
                       p_W.z());
    dBodyAddTorque(body, d.torque_W.x(), d.torque_W.y(), d.torque_W.z());
    --d.steps_left;
  }
  std::erase_if(s.disturbances, [](const Impl::ActiveDisturbance& d) { return d.steps_left <= 0; });

  // Collisions and integration.
  truth_.contacts.clear();
  s.contacts_out = &truth_.contacts;
  dSpaceCollide(s.space, &s, &Impl::NearCallback);
  s.contacts_out = nullptr;
  // A powered joint sitting on a stop: ODE then lets the stop row carry the constraint and
  // adds the motor's fmax directly to the bodies (joint.cpp, addLimot), which the feedback
  // misses. Record it so the torque sensor sees the full axial torque.
  for (Impl::Joint& j : s.joints) {
    j.motor_direct = 0.0;
    if (j.motor_fmax <= 0.0) continue;
    const double raw = j.prismatic ? dJointGetSliderPosition(j.id) : dJointGetHingeAngle(j.id);
    const int limit = raw <= j.stop_lo ? 1 : (raw >= j.stop_hi ? 2 : 0);
    if (limit == 0 || j.stop_lo == j.stop_hi) continue;
    double fm = j.motor_fmax;
    if (j.motor_vel > 0.0 || (j.motor_vel == 0.0 && limit == 2)) fm = -fm;
    j.motor_direct = -fm;
  }
  s.SyncProxies();  // the platform's new velocity, the parents' velocities after the last step
  s.AddDecoupledGravityMoments();
  if (config_.solver == Solver::kWorldStep) {
    dWorldStep(s.world, dt);
  } else {
    dWorldQuickStep(s.world, dt);
  }
  dJointGroupEmpty(s.contact_group);
  s.SyncProxies();  // joints read their parent's state, not the proxy's one-step-old velocity

  // Sensors.
  s.ReadJoints(dt);
  s.UpdateModules();
  sensors_.step += 1;
  sensors_.time_s = static_cast<double>(sensors_.step) * dt;
  sensors_.braking = brake;
  for (std::size_t k = 0; k < s.joints.size(); ++k) {
    const Impl::Joint& j = s.joints[k];
    const auto e = static_cast<Eigen::Index>(k);
    sensors_.q[e] = j.q;
    sensors_.qd[e] = j.qd;
    const bool is_base = j.kind == JointKind::kBaseX || j.kind == JointKind::kBaseY ||
                         j.kind == JointKind::kBaseTheta;
    sensors_.tau[e] = is_base ? 0.0 : j.tau_applied + j.motor_direct + s.ConstraintTorque(j);
  }
  for (std::size_t i = 0; i < s.modules.size(); ++i) {
    const Impl::Module& m = s.modules[i];
    const auto e = static_cast<Eigen::Index>(i);
    sensors_.steering_angle[e] = m.heading;
    sensors_.steering_rate[e] = m.steer_sign * s.joints[m.steer].qd;
    sensors_.wheel_speed[e] = s.joints[m.wheel].qd;
    sensors_.leg_length[e] = m.leg >= 0 ? s.joints[m.leg].q : 0.0;
  }
  if (s.base_joints[0] >= 0) {
    const Eigen::Vector3d nu = s.modules.empty() ? nu_cmd : s.FitPlatformVelocity();
    const double theta_mid = s.odometry.z() + 0.5 * nu.z() * dt;
    const double c = std::cos(theta_mid);
    const double sn = std::sin(theta_mid);
    const Eigen::Vector3d rate_W(c * nu.x() - sn * nu.y(), sn * nu.x() + c * nu.y(), nu.z());
    s.odometry += rate_W * dt;
    sensors_.odometry_pose = s.odometry;
    sensors_.odometry_velocity = nu;
    for (int k = 0; k < 3; ++k) {
      const auto e = static_cast<Eigen::Index>(s.base_joints[k]);
      sensors_.q[e] = s.odometry[k];
      sensors_.qd[e] = rate_W[k];
    }
    truth_.base_pose = {s.joints[s.base_joints[0]].q, s.joints[s.base_joints[1]].q,
                        s.joints[s.base_joints[2]].q};
    const double ct = std::cos(truth_.base_pose.z());
    const double st = std::sin(truth_.base_pose.z());
    const double vx = s.joints[s.base_joints[0]].qd;
    const double vy = s.joints[s.base_joints[1]].qd;
    truth_.base_velocity = {ct * vx + st * vy, -st * vx + ct * vy, s.joints[s.base_joints[2]].qd};
  }
  truth_.X_W_platform = s.LinkPose(s.platform_link);
  return status;
}

}  // namespace rwbc::plant_sim
