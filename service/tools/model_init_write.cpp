// rwbc-model init: the five YAML files of a starter package, each derived value with a comment
// saying how it was derived.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <regex>
#include <sstream>
#include <stdexcept>

#include "model_init.hpp"
#include "model_init_internal.hpp"
#include "rwbc/core/common/params.hpp"

namespace rwbc::tools {
namespace detail {

std::string Num(double v) {
  std::ostringstream out;
  out << std::setprecision(6) << (std::abs(v) < 1e-9 ? 0.0 : v);
  return out.str();
}

}  // namespace detail

namespace {

using detail::Num;

/// A name as a YAML scalar: plain when it is a simple word, else double-quoted.
std::string Q(const std::string& s) {
  static const std::regex plain("[A-Za-z_][A-Za-z0-9_./-]*");
  return std::regex_match(s, plain) ? s : "\"" + s + "\"";
}

std::string List(const std::vector<std::string>& names) {
  std::string out = "[";
  for (std::size_t i = 0; i < names.size(); ++i) out += (i > 0 ? ", " : "") + Q(names[i]);
  return out + "]";
}

std::string Vec(const Eigen::Vector3d& v) {
  return "[" + Num(v.x()) + ", " + Num(v.y()) + ", " + Num(v.z()) + "]";
}

void WriteFile(const std::string& dir, const std::string& name, const std::string& text) {
  const std::string path = dir + "/" + name;
  std::ofstream out(path);
  out << text;
  if (!out) throw std::runtime_error(path + ": cannot write");
}

std::string Header(const StarterPackage& p, const std::string& what) {
  return "# " + what + " of " + p.robot_name + " (" + p.urdf_as_given +
         "), written by rwbc-model init:\n# a starter to edit. Each derived value says how it " +
         "was derived (docs/robots.md, \"rwbc-model init\").\n";
}

std::string ServiceYaml(const StarterPackage& p) {
  std::string s = Header(p, "rwbc-service configuration");
  s += "urdf: " + Q(p.urdf_for_service) + "  # the URDF as given to init" +
       (p.urdf_for_service != p.urdf_as_given ? ", made absolute" : "") + "\n";
  s += "model: model.yaml\ncollision: collision.yaml\ncontroller: controller.yaml\n\ngoals:\n";
  s += "  # 1.2 x the longest chain from the root through the arm joints to a TCP at q = 0 (the\n"
       "  # sum of the joint-to-joint distances bounds the reach), rounded up to 0.1 m\n";
  s += "  max_distance_m: " + Num(p.reach_m) + "\n";
  return s;
}

std::string ArmsYaml(const StarterPackage& p) {
  std::string s =
      "\n# The TCPs, as given to init (--tcp NAME=FRAME; the controller's slots are "
      "right and left).\ntcp_frames: {";
  for (std::size_t i = 0; i < p.arms.size(); ++i) {
    s += (i > 0 ? ", " : "") + p.arms[i].name + ": " + Q(p.arms[i].frame);
  }
  s += "}\n\n# Each arm: the non-fixed joints from the first body above its TCP that has more "
       "than one child\n# (or the base) down to the TCP frame.\narm_joints:\n";
  for (const DerivedArm& a : p.arms) {
    s += "  # " + a.name + ": from " + a.branch_body + " to " + a.frame + ", " +
         std::to_string(a.joints.size()) + " joints\n";
    s += "  " + a.name + ": " + List(a.joints) + "\n";
  }
  std::vector<std::string> hands;
  std::string how;
  for (const DerivedArm& a : p.arms) {
    hands.insert(hands.end(), a.hand_joints.begin(), a.hand_joints.end());
    if (!a.hand_joints.empty()) {
      how += "# " + a.name + ": " + std::to_string(a.hand_joints.size()) + " joints, " +
             Num(a.hand_mass_kg) + " kg below " + a.frame + "'s body\n";
    }
  }
  if (!hands.empty()) {
    s += "\n# Hand joints: the joints below each arm's last joint, off the path to the TCP; they "
         "take the soft\n# finger posture (posture.hand_stiffness). The full names are written "
         "as prefixes: shorten them\n# to a common prefix if you like.\n" +
         how + "hand_joint_prefixes: " + List(hands) + "\n";
  }
  return s;
}

std::string MimicYaml(const StarterPackage& p) {
  if (p.mimic_joints.empty()) return "";
  std::string s =
      "\n# URDF <mimic> joints, coupled to their source by the controller's model "
      "and the plant from the\n# URDF itself (core::MimicMode::kCoupled): no "
      "couplings entry needed.\n";
  for (const auto& [joint, source] : p.mimic_joints) {
    s.append("#   ").append(joint).append(" mimics ").append(source).append("\n");
  }
  return s;
}

std::string WheelYaml(const DerivedWheelModule& m) {
  std::string s = "{name: " + Q(m.name) + ", leg_joint: " + Q(m.leg_joint) +
                  ", steer_joint: " + Q(m.steer_joint) + ", wheel_joint: " + Q(m.wheel_joints[0]) +
                  ", nominal_xy: [" + Num(m.nominal_xy.x()) + ", " + Num(m.nominal_xy.y()) +
                  "], wheel_radius: " + Num(m.wheel_radius) + "}";
  return s;
}

std::string BaseYaml(const StarterPackage& p) {
  std::string s;
  if (p.base_joints[0].empty()) {
    s += "\n# Fixed base: the URDF's root has no planar chain (prismatic x, prismatic y, "
         "rotation about z).\n";
  } else {
    s += "\n# The planar base: the root's chain of prismatic x, prismatic y and rotation about "
         "z (world axes\n# at q = 0), driven by the base admittance.\nbase_joints: " +
         List({p.base_joints.begin(), p.base_joints.end()}) + "\n";
  }
  if (p.wheels.empty()) return s;
  s += "\n# Wheel modules: a joint about the vertical (steer) whose child turns continuously "
       "about a\n# horizontal axis (drive); the leg is the prismatic joint carrying the steer "
       "body. nominal_xy:\n# the wheel centre in " +
       p.platform_body +
       " at q = 0 (forward kinematics). The controller's model locks\n# their joints (the base "
       "admittance drives them, as in the Justin package).\n";
  s += "controller_locked_joints:\n";
  for (const std::string& j : p.locked_joints) s += "  - {joint: " + Q(j) + ", position: 0.0}\n";
  std::string supported;
  std::string unsupported;
  for (const DerivedWheelModule& m : p.wheels) {
    if (m.Supported()) {
      supported +=
          "  # " + m.name + ": wheel_radius is " + m.radius_how + "\n  - " + WheelYaml(m) + "\n";
      continue;
    }
    unsupported += "#   " + m.name + ": steer " + m.steer_joint + ", leg " +
                   (m.leg_joint.empty() ? "none" : m.leg_joint) + ", " +
                   std::to_string(m.wheel_joints.size()) + " wheels " + List(m.wheel_joints) +
                   " at [" + Num(m.nominal_xy.x()) + ", " + Num(m.nominal_xy.y()) +
                   "] (their midpoint), radius " + Num(m.wheel_radius) + " (" + m.radius_how +
                   ")\n";
  }
  if (!supported.empty()) s += "base_wheels:\n" + supported;
  if (!unsupported.empty()) {
    s += "# Modules found that the controller does not support yet (it takes one wheel on a "
         "prismatic leg\n# per module), so not in base_wheels:\n" +
         unsupported;
  }
  return s;
}

std::string ModelYaml(const StarterPackage& p) {
  std::string s = Header(p, "Kinematic facts");
  s += "# Not derived, add them by hand if the robot has them: couplings beyond <mimic>, "
       "torso_frame,\n# position_controlled_joints (and service.yaml gaze), linear_limits.\n";
  return s + ArmsYaml(p) + MimicYaml(p) + BaseYaml(p);
}

std::string HullYaml(const DerivedHull& h) {
  static const char* kShape[] = {"point", "segment", "points"};
  std::string s = "  # " + h.how + "\n  - {name: " + Q(h.hull.name) + ", link: " + Q(h.hull.link) +
                  ", shape: " + kShape[static_cast<int>(h.hull.shape)];
  if (h.hull.shape == core::CollisionHull::Shape::kPoint) {
    s += ", point: " + Vec(h.hull.points_F[0]);
  } else {
    s += ", points: [";
    for (std::size_t i = 0; i < h.hull.points_F.size(); ++i) {
      s += (i > 0 ? ", " : "") + Vec(h.hull.points_F[i]);
    }
    s += "]";
  }
  return s + ", radius: " + Num(h.hull.radius) + "}\n";
}

std::string CollisionYaml(const StarterPackage& p) {
  std::string s = Header(p, "Self-collision model");
  s += "# A hull is a convex core swept by a sphere of `radius` (m), in the coordinates of link "
       "`link`:\n#   shape: point    point: [x, y, z]                 (a sphere)\n"
       "#   shape: segment  points: [[x, y, z], [x, y, z]]   (a capsule)\n"
       "#   shape: points   points: [[x, y, z], ...]         (the convex hull of the points)\n"
       "# One hull per URDF collision element (sphere: point; cylinder, capsule: segment along "
       "its axis;\n# box: its corners); a mesh, or a link with a mass and no collision "
       "element, gets a capsule\n# from its joint to its children's joints.\n";
  s += "activation_distance: " + Num(p.options.activation_distance) +
       "  # m, d0 of the sampling below (the controller takes controller.yaml's "
       "self_collision.activation_distance)\n\n";
  if (p.hulls.empty()) s += "hulls: []\n";
  if (!p.hulls.empty()) s += "hulls:\n";
  for (const DerivedHull& h : p.hulls) s += HullYaml(h);
  s += "\n# Excluded pairs, as MoveIt's setup assistant finds them: adjacent bodies (parent and "
       "child,\n# through bodies without hulls), pairs in contact at q = 0, pairs in contact in "
       "at least 95 % of\n# the random configurations and pairs never within the activation "
       "distance in them. The\n# configurations: " +
       std::to_string(p.options.samples) +
       ", every joint uniform within its limits ([-pi, pi] without), std::mt19937\n# seeded " +
       std::to_string(p.options.seed) +
       ". Pairs on one rigid body are excluded by the loader "
       "itself.\n";
  s += p.excluded.empty() ? "excluded_pairs: []\n" : "excluded_pairs:\n";
  for (const ExcludedPair& e : p.excluded) {
    s += "  - [" + Q(e.a) + ", " + Q(e.b) + "]  # " + e.why + "\n";
  }
  if (p.arm_hulls.empty() && p.base_hulls.empty()) return s;
  s += "\n# Repelled from external obstacles: the hulls on the arms and below them; the "
       "platform's.\nobstacle_hulls:\n";
  if (!p.base_hulls.empty()) s += "  base: " + List(p.base_hulls) + "\n";
  if (!p.arm_hulls.empty()) s += "  arms: " + List(p.arm_hulls) + "\n";
  return s;
}

std::string ControllerYaml(const StarterPackage& p) {
  std::string s = Header(p, "Controller gains");
  s += "# Every parameter not listed keeps the parameter table's default "
       "(service/core/include/rwbc/\n# core/common/params.hpp, docs/configuration.md): init "
       "has no better derivation for it.\n\ncartesian:\n";
  for (const DerivedArm& a : p.arms) {
    s += "  " + a.name + ":\n";
    s += "    # K = (2 pi f)^2 x the lightest reflected inertia at the TCP: the arm's joints only "
         "(the rest\n    # held) at the start pose, the smallest eigenvalue of (J M_arm^-1 "
         "J^T)^-1 for the translational\n    # rows, " +
         Num(a.reflected_mass_kg) + " kg, f = 2.5 Hz, and for the rotational rows, " +
         Num(a.reflected_inertia) +
         " kg m^2, f = 21 Hz:\n    # the frequencies of the paper's 500 N/m and 100 Nm/rad "
         "(the defaults) on the Justin package's\n    # arm (1.99 kg, 0.00555 kg m^2 by this "
         "rule); clamped to [50, 5000] N/m, [5, 500] Nm/rad.\n";
    s += "    stiffness_translational: " + Num(a.stiffness_translational) + "\n";
    s += "    stiffness_rotational: " + Num(a.stiffness_rotational) + "\n";
  }
  const double d0 = core::ParameterSet::Defaults()[core::ParamId::kSelfCollisionActivationDistance];
  if (p.options.activation_distance != d0) {
    s += "\nself_collision:\n  # as given to init (--activation-distance); the excluded pairs "
         "were sampled against it\n  activation_distance: " +
         Num(p.options.activation_distance) + "\n";
  }
  s +=
      "\njoint_limits:\n  # " + p.end_stop_how + "\n  max_torque: " + Num(p.end_stop_torque) + "\n";
  if (p.manipulability_threshold <= 0.0) {
    return s +
           "\n# No arm of 6 to 10 joints: no manipulability task, threshold left at its "
           "default.\n";
  }
  s += "\nmanipulability:\n  # m0: the smallest over the arms of the 15 % quantile of the "
       "arm's manipulability over\n  # " +
       std::to_string(p.options.samples) +
       " configurations, its joints uniform within their limits, the rest at q = 0, "
       "std::mt19937\n  # seeded " +
       std::to_string(p.options.seed + 1) +
       ", length_scale at its default (as tests/unit/controller/test_passivity.cpp\n  # does "
       "for Justin).";
  for (const DerivedArm& a : p.arms) {
    s += " " + a.name + ": 15 % " + Num(a.m_quantile15) + ", median " + Num(a.m_median) +
         ", start " + Num(a.m_start) + ".";
  }
  return s + "\n  threshold: " + Num(p.manipulability_threshold) + "\n";
}

std::string PlantYaml(const StarterPackage& p) {
  std::string s = Header(p, "rwbc-plant configuration");
  s += "robot_name: " + Q(p.robot_name) + "\ntime_step_s: 0.001\n";
  s += "solver: {type: worldstep, iterations: 50, erp: 0.2, cfm: 1.0e-10}\n";
  s += "gravity_m_per_s2: [0.0, 0.0, -9.81]\nseed: 1\n";
  s += "# " + p.floor_how + "\nfloor: " + (p.floor ? "true" : "false") + "\n";
  s += "contacts: {mu: 0.8, max_per_pair: 4, self_collision: true}\n";
  s += "# The start pose: q = 0 clamped into the URDF limits; an arm whose manipulability there "
       "is below\n# the median of its samples starts at the sample nearest q = 0 with at least "
       "the median, its\n# hulls 1 cm clear of each other (and of the floor). Joints not "
       "listed start at 0.\n";
  if (p.start.empty()) s += "initial_positions: {}\n";
  if (!p.start.empty()) s += "initial_positions:\n";
  for (const StartValue& v : p.start) {
    s += "  " + Q(v.joint) + ": " + Num(v.position) + "  # " + v.how + "\n";
  }
  return s + "brake: {torque_fraction: 1.0}\n";
}

}  // namespace

void WriteStarterPackage(const StarterPackage& package, const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw std::runtime_error(dir + ": cannot create: " + ec.message());
  WriteFile(dir, "service.yaml", ServiceYaml(package));
  WriteFile(dir, "model.yaml", ModelYaml(package));
  WriteFile(dir, "collision.yaml", CollisionYaml(package));
  WriteFile(dir, "controller.yaml", ControllerYaml(package));
  WriteFile(dir, "plant.yaml", PlantYaml(package));
}

std::string Summary(const StarterPackage& p) {
  std::ostringstream out;
  for (const DerivedArm& a : p.arms) {
    out << "arm " << a.name << ": " << a.joints.size() << " joints from " << a.branch_body << " to "
        << a.frame << ", " << a.hand_joints.size() << " hand joints\n";
  }
  out << "base: "
      << (p.base_joints[0].empty() ? "fixed"
                                   : "planar " + List({p.base_joints.begin(), p.base_joints.end()}))
      << ", " << p.wheels.size() << " wheel modules\n";
  for (const DerivedWheelModule& m : p.wheels) {
    out << "  module " << m.name << ": " << m.wheel_joints.size() << " wheel(s)"
        << (m.Supported() ? "" : " (not supported by the controller yet)") << "\n";
  }
  out << p.hulls.size() << " hulls, " << p.excluded.size() << " excluded pairs, m0 "
      << Num(p.manipulability_threshold) << ", floor " << (p.floor ? "true" : "false") << "\n";
  return out.str();
}

}  // namespace rwbc::tools
