// Construction of the ODE backend, as named stages (PlantSim::PlantSim lists them in order):
// check the configuration, read the URDF, classify the joints, group links into bodies, build
// the ODE world, its bodies, joints and couplings, the world and link geometry, the collision
// filter, and the initial readout.
#include <tinyxml2.h>
#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include "link_groups.hpp"
#include "ode_plant.hpp"
#include "text.hpp"

namespace rwbc::plant_sim {
namespace detail {

// The parsed URDF while the plant is built.
struct UrdfRobot {
  urdf::ModelInterfaceSharedPtr model;
  std::vector<std::string> joint_text_order;    // every <joint> name, in URDF text order
  std::vector<urdf::LinkConstSharedPtr> links;  // depth first from the root, parents first
  std::vector<TreeLink> tree;                   // the same links, engine-independent
  LinkGroups groups;                            // rigid bodies of the tree
};

namespace {

Eigen::Isometry3d ToIsometry(const urdf::Pose& pose) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  const Eigen::Quaterniond quat(pose.rotation.w, pose.rotation.x, pose.rotation.y, pose.rotation.z);
  X.linear() = quat.normalized().toRotationMatrix();
  X.translation() = Eigen::Vector3d(pose.position.x, pose.position.y, pose.position.z);
  return X;
}

Eigen::Vector3d UnitAxis(const urdf::Vector3& axis) {
  return Eigen::Vector3d(axis.x, axis.y, axis.z).normalized();
}

void CheckConfig(const PlantConfig& cfg) {
  if (!(cfg.time_step_s > 0.0) || !std::isfinite(cfg.time_step_s)) {
    throw PlantError("time_step_s must be > 0, got " + Num(cfg.time_step_s));
  }
  if (cfg.quickstep_iterations < 1) {
    throw PlantError("quickstep_iterations must be >= 1, got " + Num(cfg.quickstep_iterations));
  }
  if (cfg.max_contacts_per_pair < 1) {
    throw PlantError("max_contacts_per_pair must be >= 1");
  }
}

// urdfdom keeps joints in a map sorted by name; the plant's joint order is the text order.
UrdfRobot ReadUrdf(const std::string& urdf_xml) {
  UrdfRobot robot;
  robot.model = urdf::parseURDF(urdf_xml);
  if (!robot.model || !robot.model->getRoot()) throw PlantError("URDF could not be parsed");
  tinyxml2::XMLDocument doc;
  if (doc.Parse(urdf_xml.c_str()) != tinyxml2::XML_SUCCESS) {
    throw PlantError("URDF is not valid XML");
  }
  const tinyxml2::XMLElement* root = doc.FirstChildElement("robot");
  for (const tinyxml2::XMLElement* e = root != nullptr ? root->FirstChildElement("joint") : nullptr;
       e != nullptr; e = e->NextSiblingElement("joint")) {
    const char* name = e->Attribute("name");
    if (name != nullptr) robot.joint_text_order.emplace_back(name);
  }
  return robot;
}

// A URDF <mimic> joint follows its source (q = offset + multiplier q_source), as the controller's
// model couples it (core::MimicMode::kCoupled): one coupling each, in URDF text order, unless the
// configuration couples that joint already (model.yaml's couplings win in both).
void AddMimicCouplings(const UrdfRobot& robot, PlantConfig& cfg) {
  for (const std::string& name : robot.joint_text_order) {
    const urdf::JointConstSharedPtr j = robot.model->getJoint(name);
    if (!j || !j->mimic) continue;
    const bool configured = std::any_of(cfg.couplings.begin(), cfg.couplings.end(),
                                        [&](const Coupling& c) { return c.joint == name; });
    if (configured) continue;
    cfg.couplings.push_back(
        {name, {{j->mimic->joint_name, j->mimic->multiplier}}, j->mimic->offset});
  }
}

std::optional<LinkInertial> ReadInertial(const urdf::Link& link) {
  const urdf::InertialSharedPtr in = link.inertial;
  if (!in || in->mass <= 0.0) return std::nullopt;
  LinkInertial out;
  out.mass = in->mass;
  out.X_LI = ToIsometry(in->origin);
  out.I << in->ixx, in->ixy, in->ixz, in->ixy, in->iyy, in->iyz, in->ixz, in->iyz, in->izz;
  return out;
}

bool IsBaseKind(JointKind kind) {
  return kind == JointKind::kBaseX || kind == JointKind::kBaseY || kind == JointKind::kBaseTheta;
}

}  // namespace
}  // namespace detail

using detail::FromOde;
using detail::kPi;
using detail::kStaticBody;
using detail::Num;
using detail::ToOde;

std::unique_ptr<PlantSim> PlantSim::FromUrdfFile(const std::string& path,
                                                 const PlantConfig& config) {
  std::ifstream in(path);
  if (!in) throw PlantError("cannot read URDF file '" + path + "'");
  std::stringstream buffer;
  buffer << in.rdbuf();
  return std::make_unique<PlantSim>(buffer.str(), config);
}

PlantSim::PlantSim(const std::string& urdf_xml, const PlantConfig& config)
    : impl_(std::make_unique<Impl>()), config_(config) {
  Impl& s = *impl_;
  const PlantConfig& cfg = config_;
  s.plant_config = &config_;
  detail::CheckConfig(cfg);
  detail::UrdfRobot robot = detail::ReadUrdf(urdf_xml);
  detail::AddMimicCouplings(robot, config_);
  // Joints and their roles.
  s.AddMovableJoints(robot, cfg);
  s.SetInitialPositions(cfg);
  s.AssignBaseJoints(cfg);
  s.AssignServos(cfg);
  s.AssignWheelModules(cfg);
  s.AssignCoupledJoints(cfg);
  // Links and rigid bodies.
  s.WalkLinks(robot);
  s.GroupBodies(robot, cfg, warnings_);
  std::vector<int> proxied_joints = s.DecoupleSubtrees(robot, cfg);
  s.FinishBodies(robot);
  // The ODE world.
  s.CreateWorld(cfg);
  s.CreateBodies(robot);
  const std::vector<dBodyID> joint_parents = s.CreateProxies(cfg, std::move(proxied_joints));
  s.CreateJoints(robot, joint_parents, warnings_);
  s.CreateCouplings(cfg, warnings_);
  s.MarkBaseBodies(cfg);
  // Collisions.
  s.AddWorldGeometry(cfg);
  s.AddLinkGeometry(robot, cfg);
  s.ExcludeCollisionPairs(warnings_);
  // Public tables, initial readout.
  for (const Impl::Joint& j : s.joints) {
    joint_names_.push_back(j.name);
    joint_kinds_.push_back(j.kind);
  }
  s.InitialReadout(sensors_, truth_);
}

PlantSim::~PlantSim() = default;

PlantSim::Impl::~Impl() {
  detail::ForgetStepContext(&step_context);
  for (Geom& g : geoms) {
    dGeomDestroy(g.id);
  }
  if (contact_group != nullptr) dJointGroupDestroy(contact_group);
  if (space != nullptr) dSpaceDestroy(space);
  if (world != nullptr) dWorldDestroy(world);
}

// ------------------------------------------------------------------------- joints and roles

void PlantSim::Impl::AddMovableJoints(const detail::UrdfRobot& robot, const PlantConfig& cfg) {
  for (const std::string& name : robot.joint_text_order) {
    const urdf::JointConstSharedPtr j = robot.model->getJoint(name);
    if (!j) continue;
    if (j->type == urdf::Joint::FLOATING || j->type == urdf::Joint::PLANAR) {
      throw PlantError("joint '" + name + "': floating and planar joints are not supported");
    }
    if (j->type == urdf::Joint::UNKNOWN) throw PlantError("joint '" + name + "': unknown type");
    if (j->type == urdf::Joint::FIXED) continue;
    Joint info;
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
    joint_index[name] = static_cast<int>(joints.size());
    joints.push_back(info);
  }
}

int PlantSim::Impl::RequireJoint(const std::string& name, const std::string& where) const {
  const auto it = joint_index.find(name);
  if (it == joint_index.end()) {
    throw PlantError(where + ": '" + name + "' is not a movable joint of the URDF");
  }
  return it->second;
}

void PlantSim::Impl::AssignRole(int j, JointKind kind, const std::string& where) {
  if (joints[j].kind != JointKind::kTorque) {
    throw PlantError(where + ": joint '" + joints[j].name + "' is already assigned a role");
  }
  joints[j].kind = kind;
}

void PlantSim::Impl::SetInitialPositions(const PlantConfig& cfg) {
  for (const auto& [name, value] : cfg.initial_positions) {
    const int j = RequireJoint(name, "initial_positions");
    if (!std::isfinite(value)) throw PlantError("initial_positions." + name + " is not finite");
    joints[j].q0 = value;
  }
}

void PlantSim::Impl::AssignBaseJoints(const PlantConfig& cfg) {
  const bool has_x = joint_index.count(cfg.base.x_joint) != 0;
  const bool has_y = joint_index.count(cfg.base.y_joint) != 0;
  const bool has_t = joint_index.count(cfg.base.theta_joint) != 0;
  if (!has_x && !has_y && !has_t) return;
  base_joints = {RequireJoint(cfg.base.x_joint, "base.x_joint"),
                 RequireJoint(cfg.base.y_joint, "base.y_joint"),
                 RequireJoint(cfg.base.theta_joint, "base.theta_joint")};
  AssignRole(base_joints[0], JointKind::kBaseX, "base.x_joint");
  AssignRole(base_joints[1], JointKind::kBaseY, "base.y_joint");
  AssignRole(base_joints[2], JointKind::kBaseTheta, "base.theta_joint");
  if (!joints[base_joints[0]].prismatic || !joints[base_joints[1]].prismatic ||
      joints[base_joints[2]].prismatic) {
    throw PlantError("base joints must be slider, slider, hinge");
  }
}

void PlantSim::Impl::AssignServos(const PlantConfig& cfg) {
  for (std::size_t i = 0; i < cfg.position_joints.size(); ++i) {
    const std::string where = "position_joints[" + std::to_string(i) + "]";
    const int j = RequireJoint(cfg.position_joints[i].joint, where);
    AssignRole(j, JointKind::kPosition, where);
    servos.push_back({j, cfg.position_joints[i].servo_gain_per_s});
  }
}

void PlantSim::Impl::AssignWheelModules(const PlantConfig& cfg) {
  for (std::size_t i = 0; i < cfg.wheel_modules.size(); ++i) {
    const WheelModule& wm = cfg.wheel_modules[i];
    const std::string where = "wheel_modules[" + std::to_string(i) + "]";
    if (!has_base()) throw PlantError(where + ": wheel modules need the base joints");
    Module m;
    if (!wm.leg_joint.empty()) {
      m.leg = RequireJoint(wm.leg_joint, where + ".leg_joint");
      AssignRole(m.leg, JointKind::kLeg, where + ".leg_joint");
      if (!joints[m.leg].prismatic) throw PlantError(where + ".leg_joint must be prismatic");
      m.has_leg = true;
    }
    m.steer = RequireJoint(wm.steer_joint, where + ".steer_joint");
    AssignRole(m.steer, JointKind::kSteer, where + ".steer_joint");
    m.wheel = RequireJoint(wm.wheel_joint, where + ".wheel_joint");
    AssignRole(m.wheel, JointKind::kWheel, where + ".wheel_joint");
    if (joints[m.steer].prismatic || joints[m.wheel].prismatic) {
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
    modules.push_back(m);
  }
}

void PlantSim::Impl::AssignCoupledJoints(const PlantConfig& cfg) {
  for (std::size_t i = 0; i < cfg.couplings.size(); ++i) {
    const std::string where = "couplings[" + std::to_string(i) + "]";
    const int j = RequireJoint(cfg.couplings[i].joint, where + ".joint");
    AssignRole(j, JointKind::kCoupled, where + ".joint");
  }
}

// ------------------------------------------------------------------------ links and bodies

// Index, forward kinematics at the initial positions; an iterative depth-first walk that
// visits children in urdfdom's order.
void PlantSim::Impl::WalkLinks(detail::UrdfRobot& robot) {
  std::vector<std::pair<urdf::LinkConstSharedPtr, int>> stack{{robot.model->getRoot(), -1}};
  while (!stack.empty()) {
    auto [link, parent] = stack.back();
    stack.pop_back();
    const int index = static_cast<int>(links.size());
    links.push_back({link->name, kStaticBody, Eigen::Isometry3d::Identity()});
    link_index[link->name] = index;
    robot.links.push_back(link);
    detail::TreeLink node;
    node.name = link->name;
    node.parent = parent;
    node.inertial = detail::ReadInertial(*link);
    const urdf::JointConstSharedPtr pj = link->parent_joint;
    if (pj && parent >= 0) {
      const Eigen::Isometry3d X_PJ = detail::ToIsometry(pj->parent_to_joint_origin_transform);
      Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
      if (pj->type != urdf::Joint::FIXED) {
        node.joint = joint_index.at(pj->name);
        const Eigen::Vector3d axis = detail::UnitAxis(pj->axis);
        const double q0 = joints[node.joint].q0;
        if (pj->type == urdf::Joint::PRISMATIC) {
          motion.translation() = axis * q0;
        } else {
          motion.linear() = Eigen::AngleAxisd(q0, axis).toRotationMatrix();
        }
      }
      node.X_WL = robot.tree[static_cast<std::size_t>(parent)].X_WL * X_PJ * motion;
    }
    robot.tree.push_back(node);
    for (auto it = link->child_links.rbegin(); it != link->child_links.rend(); ++it) {
      stack.emplace_back(*it, index);
    }
  }
}

void PlantSim::Impl::GroupBodies(detail::UrdfRobot& robot, const PlantConfig& cfg,
                                 std::vector<std::string>& warnings) {
  robot.groups = detail::GroupLinks(robot.tree);
  for (std::size_t l = 0; l < links.size(); ++l) {
    links[l].body = robot.groups.link_body[l];
    const int j = robot.tree[l].joint;
    if (l == 0 || j < 0) continue;
    joints[j].child_body = links[l].body;
    joints[j].parent_body =
        robot.groups.bodies[static_cast<std::size_t>(links[l].body)].parent_body;
    joints[j].child_link = static_cast<int>(l);
  }
  detail::MergeInertias(robot.tree, cfg.min_body_mass_kg, robot.groups, warnings);
}

// Decoupled subtrees: the parent body also carries each subtree's mass, rigidly at the initial
// pose (the subtree's own bodies keep theirs for their own dynamics). \return the joints that
// hang on a proxy of their parent
std::vector<int> PlantSim::Impl::DecoupleSubtrees(detail::UrdfRobot& robot,
                                                  const PlantConfig& cfg) {
  const std::string where = "decoupled_joints";
  std::vector<int> decoupled_root(robot.groups.bodies.size(), -1);  // body → its subtree's joint
  std::vector<int> proxied_joints;
  for (const std::string& name : cfg.decoupled_joints) {
    const int j = RequireJoint(name, where);
    const Joint& joint = joints[j];
    if (joint.kind != JointKind::kTorque && joint.kind != JointKind::kPosition) {
      throw PlantError(where + ": '" + name + "' must be a torque or position joint");
    }
    const int parent = joint.parent_body;
    if (parent == kStaticBody) {
      throw PlantError(where + ": '" + name + "' hangs on the world-fixed root: nothing to split");
    }
    for (const Joint& other : joints) {
      if (detail::IsBaseKind(other.kind) && other.child_body == parent) {
        throw PlantError(where + ": '" + name + "' hangs on a base body (already split)");
      }
    }
    if (decoupled_root[parent] >= 0 || decoupled_root[joint.child_body] >= 0) {
      throw PlantError(where + ": '" + name + "' lies inside another decoupled subtree");
    }
    for (const detail::CarriedBody& c :
         detail::CarrySubtree(robot.tree, joint.child_body, robot.groups)) {
      decoupled_root[c.body] = j;
      decoupled.push_back({c.body, c.parent_body, c.mass, c.com_ref_P});  // com_ref: see below
    }
    proxied_joints.push_back(j);
  }
  return proxied_joints;
}

// Copies the bodies' mass properties and the links' frames in their bodies.
void PlantSim::Impl::FinishBodies(const detail::UrdfRobot& robot) {
  bodies.resize(robot.groups.bodies.size());
  for (std::size_t b = 0; b < bodies.size(); ++b) {
    static_cast<detail::RigidBody&>(bodies[b]) = robot.groups.bodies[b];
  }
  for (DecoupledBody& d : decoupled) d.com_ref_B -= bodies[d.parent_body].com_P;
  const std::vector<Eigen::Isometry3d> X_BL = detail::LinkFramesInBodies(robot.tree, robot.groups);
  for (std::size_t l = 0; l < links.size(); ++l) links[l].X_BL = X_BL[l];
}

// ------------------------------------------------------------------------------ ODE world

void PlantSim::Impl::CreateWorld(const PlantConfig& cfg) {
  dRandSetSeed(cfg.seed);
  world = dWorldCreate();
  dWorldSetGravity(world, cfg.gravity_W.x(), cfg.gravity_W.y(), cfg.gravity_W.z());
  dWorldSetERP(world, cfg.erp);
  dWorldSetCFM(world, cfg.cfm);
  dWorldSetQuickStepNumIterations(world, cfg.quickstep_iterations);
  dWorldSetQuickStepW(world, cfg.quickstep_sor_w);
  dWorldSetContactSurfaceLayer(world, 0.0005);
  dWorldSetContactMaxCorrectingVel(world, 1.0);
  dWorldSetAutoDisableFlag(world, 0);
  space = dSimpleSpaceCreate(nullptr);
  contact_group = dJointGroupCreate(0);
  contact_mu = cfg.contact_mu;
  self_collision = cfg.self_collision;
  contact_buffer.resize(static_cast<std::size_t>(cfg.max_contacts_per_pair));
  gravity_W = cfg.gravity_W;
}

void PlantSim::Impl::CreateBodies(const detail::UrdfRobot& robot) {
  for (std::size_t b = 1; b < bodies.size(); ++b) {
    Body& body = bodies[b];
    body.id = dBodyCreate(world);
    const Eigen::Isometry3d X_WP = robot.tree[static_cast<std::size_t>(body.principal_link)].X_WL;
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
      throw PlantError("body of link '" + links[body.principal_link].name +
                       "': ODE rejects its mass properties");
    }
    dBodySetMass(body.id, &m);
    dBodySetLinearVel(body.id, 0.0, 0.0, 0.0);
    dBodySetAngularVel(body.id, 0.0, 0.0, 0.0);
  }
}

// Proxies: one per joint from the kinematic platform (each subtree hanging on it becomes its
// own island) and per decoupled joint. \return each joint's parent ODE body
std::vector<dBodyID> PlantSim::Impl::CreateProxies(const PlantConfig& cfg,
                                                   std::vector<int> proxied_joints) {
  const int kinematic_platform_body =
      has_base() && cfg.kinematic_platform ? joints[base_joints[2]].child_body : -1;
  if (kinematic_platform_body >= 0) {
    for (std::size_t k = 0; k < joints.size(); ++k) {
      if (joints[k].parent_body == kinematic_platform_body) {
        proxied_joints.push_back(static_cast<int>(k));
      }
    }
  }
  std::vector<dBodyID> joint_parent_id(joints.size(), nullptr);
  for (std::size_t k = 0; k < joints.size(); ++k) {
    joint_parent_id[k] = BodyId(joints[k].parent_body);
  }
  for (const int k : proxied_joints) {
    const int mirror = joints[k].parent_body;
    Proxy proxy;
    proxy.mirror_body = mirror;
    proxy.id = dBodyCreate(world);
    dMass m;
    dBodyGetMass(bodies[mirror].id, &m);
    dBodySetMass(proxy.id, &m);
    dBodySetKinematic(proxy.id);
    proxies.push_back(proxy);
    joint_parent_id[k] = proxy.id;
  }
  SyncProxies();
  return joint_parent_id;
}

void PlantSim::Impl::CreateJoints(const detail::UrdfRobot& robot,
                                  const std::vector<dBodyID>& parent_ids,
                                  std::vector<std::string>& warnings) {
  for (std::size_t k = 0; k < joints.size(); ++k) {
    Joint& j = joints[k];
    const urdf::JointConstSharedPtr uj = robot.model->getJoint(j.name);
    const int parent_link = link_index.at(uj->parent_link_name);
    const Eigen::Isometry3d X_WJ = robot.tree[static_cast<std::size_t>(parent_link)].X_WL *
                                   detail::ToIsometry(uj->parent_to_joint_origin_transform);
    const Eigen::Vector3d axis_W = X_WJ.linear() * detail::UnitAxis(uj->axis);
    CreateJoint(j, X_WJ, axis_W, parent_ids[k], warnings);
  }
}

// A slider or hinge with the URDF limits as stops (ODE's coordinates start at q0).
void PlantSim::Impl::CreateJoint(Joint& j, const Eigen::Isometry3d& X_WJ,
                                 const Eigen::Vector3d& axis_W, dBodyID parent,
                                 std::vector<std::string>& warnings) {
  const dBodyID child = BodyId(j.child_body);
  if (j.prismatic) {
    j.id = dJointCreateSlider(world, nullptr);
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
    j.id = dJointCreateHinge(world, nullptr);
    dJointAttach(j.id, child, parent);
    const Eigen::Vector3d anchor = X_WJ.translation();
    dJointSetHingeAnchor(j.id, anchor.x(), anchor.y(), anchor.z());
    dJointSetHingeAxis(j.id, axis_W.x(), axis_W.y(), axis_W.z());
    if (!j.continuous && std::isfinite(j.lower) && std::isfinite(j.upper)) {
      const double lo = std::max(-kPi, j.lower - j.q0);
      const double hi = std::min(kPi, j.upper - j.q0);
      if (lo != j.lower - j.q0 || hi != j.upper - j.q0) {
        warnings.push_back("joint '" + j.name +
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

// ------------------------------------------------------------------------------- couplings

// The coupling's joint and terms, checked: every source an independent joint.
PlantSim::Impl::CouplingMotor PlantSim::Impl::CheckCoupling(const Coupling& c,
                                                            const std::string& where) const {
  CouplingMotor motor;
  motor.joint = joint_index.at(c.joint);
  motor.offset = c.offset;
  if (c.terms.empty()) throw PlantError(where + ": no terms");
  for (const auto& [name, multiplier] : c.terms) {
    const int k = RequireJoint(name, where + ".terms");
    if (joints[k].kind == JointKind::kCoupled) {
      throw PlantError(where + ": source '" + name + "' is coupled itself");
    }
    if (!std::isfinite(multiplier)) {
      throw PlantError(where + ": multiplier of '" + name + "' is not finite");
    }
    motor.terms.emplace_back(k, multiplier);
  }
  return motor;
}

// True if the coupling is a rigid relative rotation: hinges parallel to the coupled one, each
// with multiplier −(axis · axis), forming one chain with it.
bool PlantSim::Impl::RigidRotation(const CouplingMotor& motor) const {
  const Joint& cj = joints[motor.joint];
  if (cj.prismatic) return false;
  const Eigen::Vector3d axis = JointAxisW(cj);
  for (const auto& [k, multiplier] : motor.terms) {
    const Joint& sj = joints[k];
    if (sj.prismatic) return false;
    const double dot = JointAxisW(sj).dot(axis);
    if (std::abs(std::abs(dot) - 1.0) > 1e-6 || std::abs(multiplier + dot) > 1e-9) return false;
  }
  return CouplingChainTop(motor) >= 0;
}

// Walks up from the coupled joint's child body across exactly the chain's joints. \return the
// body above the chain, or -1 if the coupled joint and its sources are not one chain
int PlantSim::Impl::CouplingChainTop(const CouplingMotor& motor) const {
  std::set<int> sources;
  for (const auto& term : motor.terms) sources.insert(term.first);
  std::set<int> seen;
  int body = joints[motor.joint].child_body;
  while (seen.size() < sources.size() + 1) {
    int joint_of_body = -1;
    for (std::size_t k = 0; k < joints.size(); ++k) {
      if (joints[k].child_body == body) joint_of_body = static_cast<int>(k);
    }
    if (joint_of_body < 0 || (joint_of_body != motor.joint && sources.count(joint_of_body) == 0)) {
      return -1;
    }
    seen.insert(joint_of_body);
    body = joints[joint_of_body].parent_body;
  }
  return body;
}

// Couplings: a rigid relative rotation held by an angular motor across its chain, any other
// coupling by the coupled joint's own motor (HoldCouplings).
void PlantSim::Impl::CreateCouplings(const PlantConfig& cfg, std::vector<std::string>& warnings) {
  for (std::size_t i = 0; i < cfg.couplings.size(); ++i) {
    const std::string where = "couplings[" + std::to_string(i) + "]";
    CouplingMotor motor = CheckCoupling(cfg.couplings[i], where);
    const Joint& cj = joints[motor.joint];
    if (RigidRotation(motor)) {
      const Eigen::Vector3d axis = JointAxisW(cj);
      motor.id = dJointCreateAMotor(world, nullptr);
      dJointAttach(motor.id, BodyId(cj.child_body), BodyId(CouplingChainTop(motor)));
      dJointSetAMotorMode(motor.id, dAMotorUser);
      dJointSetAMotorNumAxes(motor.id, 1);
      dJointSetAMotorAxis(motor.id, 0, 1, axis.x(), axis.y(), axis.z());
      dJointSetAMotorParam(motor.id, dParamFMax, cfg.coupling_max_torque_nm);
      dJointSetAMotorParam(motor.id, dParamVel, 0.0);
    }
    couplings.push_back(motor);
    double sum = 0.0;
    for (const auto& [k, m] : motor.terms) sum += m * joints[k].q0;
    const double err = cj.q0 - motor.offset - sum;
    if (std::abs(err) > 1e-6) {
      warnings.push_back(where + ": initial positions violate the coupling by " + Num(err) +
                         " (rad or m); the plant pulls them together");
    }
  }
}

// Base platform and wheel modules: bodies that never touch the floor; with a kinematic
// platform, the platform and the virtual links become kinematic bodies.
void PlantSim::Impl::MarkBaseBodies(const PlantConfig& cfg) {
  if (!has_base()) return;
  const Joint& theta = joints[base_joints[2]];
  platform_body = theta.child_body;
  platform_link = theta.child_link;
  for (int k : base_joints) bodies[joints[k].child_body].no_floor = true;
  if (cfg.kinematic_platform) {
    // After dBodySetMass: kinematic bodies have infinite mass (ODE zeroes their inverse).
    for (int k : base_joints) dBodySetKinematic(bodies[joints[k].child_body].id);
  }
  for (const Module& m : modules) {
    for (int k : {m.leg, m.steer, m.wheel}) {
      if (k >= 0) bodies[joints[k].child_body].no_floor = true;
    }
  }
}

// ---------------------------------------------------------------------------- collisions

void PlantSim::Impl::AddGeom(dGeomID id, int link, int world_object, int body,
                             const Eigen::Isometry3d& X) {
  Geom g;
  g.id = id;
  g.link = link;
  g.world_object = world_object;
  g.body = body;
  dGeomSetData(id, reinterpret_cast<void*>(static_cast<std::uintptr_t>(geoms.size())));
  dMatrix3 R;
  ToOde(X.linear(), R);
  if (link >= 0 && body != kStaticBody) {
    dGeomSetBody(id, bodies[body].id);
    dGeomSetOffsetPosition(id, X.translation().x(), X.translation().y(), X.translation().z());
    dGeomSetOffsetRotation(id, R);
  } else if (dGeomGetClass(id) != dPlaneClass) {
    dGeomSetPosition(id, X.translation().x(), X.translation().y(), X.translation().z());
    dGeomSetRotation(id, R);
  }
  geoms.push_back(g);
}

void PlantSim::Impl::AddWorldGeometry(const PlantConfig& cfg) {
  if (cfg.floor) {
    AddGeom(dCreatePlane(space, 0.0, 0.0, 1.0, 0.0), -1, -1, kStaticBody,
            Eigen::Isometry3d::Identity());
  }
  for (std::size_t i = 0; i < cfg.world_objects.size(); ++i) {
    const WorldObject& o = cfg.world_objects[i];
    dGeomID id = nullptr;
    switch (o.shape) {
      case ShapeKind::kBox:
        id = dCreateBox(space, o.box_size_m.x(), o.box_size_m.y(), o.box_size_m.z());
        break;
      case ShapeKind::kSphere:
        id = dCreateSphere(space, o.radius_m);
        break;
      case ShapeKind::kCapsule:
        id = dCreateCapsule(space, o.radius_m, o.length_m);
        break;
    }
    AddGeom(id, -1, static_cast<int>(i), kStaticBody, o.X_WO);
  }
}

namespace {

// An ODE geom for a URDF box, sphere or cylinder; nullptr for other shapes (meshes).
dGeomID CreateUrdfGeom(dSpaceID space, const urdf::Geometry& geometry) {
  switch (geometry.type) {
    case urdf::Geometry::SPHERE:
      return dCreateSphere(space, static_cast<const urdf::Sphere&>(geometry).radius);
    case urdf::Geometry::BOX: {
      const urdf::Vector3& d = static_cast<const urdf::Box&>(geometry).dim;
      return dCreateBox(space, d.x, d.y, d.z);
    }
    case urdf::Geometry::CYLINDER: {
      const auto& cyl = static_cast<const urdf::Cylinder&>(geometry);
      return dCreateCylinder(space, cyl.radius, cyl.length);
    }
    default:
      return nullptr;
  }
}

}  // namespace

void PlantSim::Impl::AddLinkGeometry(const detail::UrdfRobot& robot, const PlantConfig& cfg) {
  for (std::size_t l = 0; l < links.size(); ++l) {
    const int body = links[l].body;
    // Geoms are placed relative to their body; on the static root group, in the world.
    const Eigen::Isometry3d X_BL = body == kStaticBody ? robot.tree[l].X_WL : links[l].X_BL;
    int added = 0;
    for (const urdf::CollisionSharedPtr& col : robot.links[l]->collision_array) {
      if (!col || !col->geometry) continue;
      const dGeomID id = CreateUrdfGeom(space, *col->geometry);
      if (id == nullptr) continue;
      AddGeom(id, static_cast<int>(l), -1, body, X_BL * detail::ToIsometry(col->origin));
      ++added;
    }
    const bool virtual_link =
        body != kStaticBody && has_base() &&
        (joints[base_joints[0]].child_body == body || joints[base_joints[1]].child_body == body);
    if (added == 0 && !virtual_link) AddFallbackCapsule(robot, static_cast<int>(l), cfg);
  }
}

// A capsule from the link origin to its only child joint, if that is far enough away.
void PlantSim::Impl::AddFallbackCapsule(const detail::UrdfRobot& robot, int l,
                                        const PlantConfig& cfg) {
  const urdf::Link& link = *robot.links[static_cast<std::size_t>(l)];
  if (link.child_joints.size() != 1) return;
  const int body = links[l].body;
  const Eigen::Isometry3d X_BL =
      body == kStaticBody ? robot.tree[static_cast<std::size_t>(l)].X_WL : links[l].X_BL;
  const Eigen::Vector3d end =
      detail::ToIsometry(link.child_joints[0]->parent_to_joint_origin_transform).translation();
  const double r = cfg.fallback_capsule_radius_m;
  if (!(r > 0.0 && end.norm() > 2.0 * r)) return;
  Eigen::Isometry3d X_LC = Eigen::Isometry3d::Identity();
  X_LC.translation() = 0.5 * end;
  X_LC.linear() = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), end.normalized())
                      .toRotationMatrix();
  AddGeom(dCreateCapsule(space, r, end.norm()), l, -1, body, X_BL * X_LC);
}

// Collision exclusions: adjacent bodies and pairs touching in the initial pose.
void PlantSim::Impl::ExcludeCollisionPairs(std::vector<std::string>& warnings) {
  const std::size_t nb = bodies.size();
  excluded_pairs.assign(nb * nb, 0);
  auto exclude = [&](int a, int b) {
    excluded_pairs[a * nb + b] = 1;
    excluded_pairs[b * nb + a] = 1;
  };
  for (const Joint& j : joints) exclude(j.child_body, j.parent_body);
  dContactGeom probe[1];
  for (std::size_t a = 0; a < geoms.size(); ++a) {
    for (std::size_t b = a + 1; b < geoms.size(); ++b) {
      const Geom& ga = geoms[a];
      const Geom& gb = geoms[b];
      if (ga.link < 0 || gb.link < 0 || ga.body == gb.body) continue;
      if (excluded_pairs[ga.body * nb + gb.body] != 0) continue;
      if (dCollide(ga.id, gb.id, 1, probe, sizeof(dContactGeom)) > 0) {
        exclude(ga.body, gb.body);
        warnings.push_back("collision pair '" + links[ga.link].name + "' / '" +
                           links[gb.link].name + "' touches in the initial pose: not checked");
      }
    }
  }
}

// ------------------------------------------------------------------------ initial readout

// Odometry, position commands and the readout and ground truth as after a step.
void PlantSim::Impl::InitialReadout(SensorReadout& sensors, GroundTruth& truth) {
  if (has_base()) {
    odometry = {joints[base_joints[0]].q0, joints[base_joints[1]].q0, joints[base_joints[2]].q0};
  }
  position_cmd.resize(static_cast<Eigen::Index>(servos.size()));
  for (std::size_t i = 0; i < servos.size(); ++i) {
    position_cmd[static_cast<Eigen::Index>(i)] = joints[servos[i].joint].q0;
  }
  const auto n = static_cast<Eigen::Index>(joints.size());
  const auto nm = static_cast<Eigen::Index>(modules.size());
  sensors.q = Eigen::VectorXd::Zero(n);
  sensors.qd = Eigen::VectorXd::Zero(n);
  sensors.tau = Eigen::VectorXd::Zero(n);
  sensors.steering_angle = Eigen::VectorXd::Zero(nm);
  sensors.steering_rate = Eigen::VectorXd::Zero(nm);
  sensors.wheel_speed = Eigen::VectorXd::Zero(nm);
  sensors.leg_length = Eigen::VectorXd::Zero(nm);
  ReadJoints();
  UpdateModules();
  for (Module& m : modules) m.flipped = false;
  for (Eigen::Index j = 0; j < n; ++j) sensors.q[j] = joints[static_cast<std::size_t>(j)].q;
  if (has_base()) {
    for (int k = 0; k < 3; ++k) sensors.q[base_joints[k]] = odometry[k];
    sensors.odometry_pose = odometry;
    truth.base_pose = odometry;
  }
  for (Eigen::Index i = 0; i < nm; ++i) {
    const Module& m = modules[static_cast<std::size_t>(i)];
    sensors.steering_angle[i] = m.heading;
    sensors.leg_length[i] = m.leg >= 0 ? joints[m.leg].q : 0.0;
  }
  truth.X_W_platform = LinkPose(platform_link);
}

}  // namespace rwbc::plant_sim
