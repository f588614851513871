// rwbc-model init: the kinematic analysis (TCP options, arm chains, hand joints, the planar base,
// wheel modules) and the order of the steps.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <set>
#include <sstream>
#include <stdexcept>

#include "model_init.hpp"
#include "model_init_internal.hpp"
#include "rwbc/core/controller/controller.hpp"

namespace rwbc::tools {
namespace {

using core::JointType;
using core::Model;

bool IsRotary(JointType t) { return t == JointType::kRevolute || t == JointType::kContinuous; }

std::vector<int> ChildCounts(const Model& model) {
  std::vector<int> n(static_cast<std::size_t>(model.num_bodies()), 0);
  for (int b = 1; b < model.num_bodies(); ++b) ++n[static_cast<std::size_t>(model.parent(b))];
  return n;
}

/// The root's planar chain: three single-child bodies below the root, moved by prismatic x,
/// prismatic y and a rotation about z (world axes at q = 0), each its own coordinate.
/// \return the joint names x, y, θ and the platform body (the last of the three), or body -1.
std::pair<std::array<std::string, 3>, int> FindPlanarBase(const Model& model,
                                                          const core::Workspace& ws,
                                                          const std::vector<int>& children) {
  std::array<std::string, 3> names{};
  int b = 0;
  for (int step = 0; step < 3; ++step) {
    if (children[static_cast<std::size_t>(b)] != 1) return {{}, -1};
    int next = -1;
    for (int c = b + 1; c < model.num_bodies() && next < 0; ++c) {
      if (model.parent(c) == b) next = c;
    }
    b = next;
    if (model.tree_coordinate(b) < 0) return {{}, -1};
    const Eigen::Vector3d& a = ws.z_W[static_cast<std::size_t>(b)];
    const JointType t = model.tree_joint_type(b);
    const std::string& name = model.tree_joint_name(b);
    if (t == JointType::kPrismatic && std::abs(a.x()) > 0.999 && names[0].empty()) {
      names[0] = name;
    } else if (t == JointType::kPrismatic && std::abs(a.y()) > 0.999 && names[1].empty()) {
      names[1] = name;
    } else if (IsRotary(t) && std::abs(a.z()) > 0.999 && names[2].empty()) {
      names[2] = name;
    } else {
      return {{}, -1};
    }
  }
  return {names, b};
}

double WheelRadius(const Model& model, const core::Workspace& ws, const UrdfGeometry& urdf,
                   int wheel_body, std::string& how) {
  for (const auto& [name, link] : urdf.links) {
    const auto f = model.FindFrame(name);
    if (!f || model.frame(*f).body != wheel_body) continue;
    for (const UrdfCollision& c : link.collisions) {
      if (c.kind == UrdfCollision::Kind::kCylinder || c.kind == UrdfCollision::Kind::kSphere) {
        how = std::string("the radius of ") + name + "'s collision " +
              (c.kind == UrdfCollision::Kind::kCylinder ? "cylinder" : "sphere");
        return c.radius;
      }
    }
  }
  how = "no collision cylinder on the wheel: the height of its axis above z = 0 at q = 0; CHECK";
  return std::max(ws.p_WB[static_cast<std::size_t>(wheel_body)].z(), 0.01);
}

/// Module names: the steer joints' names without the '_'-separated words they all share.
void NameModules(std::vector<DerivedWheelModule>& wheels) {
  auto words = [](const std::string& s) {
    std::vector<std::string> w;
    std::stringstream in(s);
    for (std::string t; std::getline(in, t, '_');) w.push_back(t);
    return w;
  };
  std::set<std::string> names;
  for (DerivedWheelModule& m : wheels) {
    std::string name;
    for (const std::string& w : words(m.steer_joint)) {
      const bool shared = std::all_of(wheels.begin(), wheels.end(), [&](const auto& o) {
        const auto ow = words(o.steer_joint);
        return std::find(ow.begin(), ow.end(), w) != ow.end();
      });
      if (!shared) name += (name.empty() ? "" : "_") + w;
    }
    m.name = (name.empty() || wheels.size() == 1) ? m.steer_joint : name;
    if (!names.insert(m.name).second) m.name = m.steer_joint;
  }
}

/// Steer/drive pairs: a rotation about the vertical whose child bodies turn continuously about
/// a horizontal axis; the leg is the prismatic joint that carries the steering body.
std::vector<DerivedWheelModule> FindWheelModules(const Model& model, const core::Workspace& ws,
                                                 const UrdfGeometry& urdf, int platform) {
  std::vector<DerivedWheelModule> out;
  const int frame_body = platform < 0 ? 0 : platform;
  const Eigen::Matrix3d& R_WP = ws.R_WB[static_cast<std::size_t>(frame_body)];
  const Eigen::Vector3d& p_WP = ws.p_WB[static_cast<std::size_t>(frame_body)];
  for (int s = 1; s < model.num_bodies(); ++s) {
    if (s == platform || !IsRotary(model.tree_joint_type(s)) ||
        std::abs(ws.z_W[static_cast<std::size_t>(s)].z()) < 0.999) {
      continue;
    }
    DerivedWheelModule m;
    m.steer_joint = model.tree_joint_name(s);
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();
    for (int w = s + 1; w < model.num_bodies(); ++w) {
      if (model.parent(w) != s || model.tree_joint_type(w) != JointType::kContinuous ||
          std::abs(ws.z_W[static_cast<std::size_t>(w)].z()) > 1e-3) {
        continue;
      }
      m.wheel_joints.push_back(model.tree_joint_name(w));
      centre += ws.p_WB[static_cast<std::size_t>(w)];
      m.wheel_radius = WheelRadius(model, ws, urdf, w, m.radius_how);
    }
    if (m.wheel_joints.empty()) continue;
    centre /= static_cast<double>(m.wheel_joints.size());
    m.nominal_xy = (R_WP.transpose() * (centre - p_WP)).head<2>();
    const int leg = model.parent(s);
    if (leg > frame_body && model.tree_joint_type(leg) == JointType::kPrismatic) {
      m.leg_joint = model.tree_joint_name(leg);
    }
    out.push_back(m);
  }
  NameModules(out);
  return out;
}

}  // namespace

std::string ParseTcpOption(const std::string& text, InitTcp& out) {
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0 || eq + 1 == text.size()) {
    return "--tcp '" + text + "': expected NAME=FRAME";
  }
  out = InitTcp{text.substr(0, eq), text.substr(eq + 1)};
  return "";
}

namespace {

void CheckTcps(const InitOptions& o) {
  if (o.tcps.empty() || o.tcps.size() > static_cast<std::size_t>(core::kNumSides)) {
    throw std::runtime_error("rwbc-model init: " + std::to_string(o.tcps.size()) +
                             " TCPs given; the controller takes 1 to " +
                             std::to_string(core::kNumSides) + " (--tcp right=FRAME [--tcp " +
                             "left=FRAME])");
  }
  std::set<std::string> seen;
  for (const InitTcp& t : o.tcps) {
    if (t.name != "right" && t.name != "left") {
      throw std::runtime_error("--tcp " + t.name + "=" + t.frame + ": the controller has two " +
                               "TCP slots, named right and left; '" + t.name + "' is neither");
    }
    if (!seen.insert(t.name).second) {
      throw std::runtime_error("--tcp " + t.name + " given twice");
    }
  }
}

DerivedArm FindArm(const detail::DeriveContext& c, const InitTcp& tcp) {
  const Model& model = c.model;
  DerivedArm arm;
  arm.name = tcp.name;
  arm.frame = tcp.frame;
  const int tb = model.frame(model.FrameIndex(tcp.frame)).body;
  int b = tb;
  while (b > 0) {
    const int p = model.parent(b);
    if (p == 0 || c.base_body[static_cast<std::size_t>(p)] ||
        c.children[static_cast<std::size_t>(p)] > 1) {
      break;
    }
    b = p;
  }
  if (b <= 0)
    throw std::runtime_error("--tcp " + tcp.name + "=" + tcp.frame +
                             ": the frame is on the root body, no joint moves it");
  arm.branch_body = model.body_name(model.parent(b));
  // A coupled (mimic) tree joint is no coordinate of its own: only the bodies coordinates move.
  std::vector<int> coordinate_of(static_cast<std::size_t>(model.num_bodies()), -1);
  for (int k = 0; k < model.nv(); ++k) {
    coordinate_of[static_cast<std::size_t>(model.coordinate_body(k))] = k;
  }
  for (int bb = tb; bb >= b; bb = model.parent(bb)) {
    if (const int k = coordinate_of[static_cast<std::size_t>(bb)]; k >= 0) {
      arm.joints.insert(arm.joints.begin(), model.coordinate_names()[k]);
    }
  }
  for (int bb = tb + 1; bb < model.num_bodies(); ++bb) {
    if (!model.IsAncestor(tb, bb)) continue;
    arm.hand_mass_kg += model.body_inertia(bb).mass;
    if (const int k = coordinate_of[static_cast<std::size_t>(bb)]; k >= 0) {
      arm.hand_joints.push_back(model.coordinate_names()[k]);
    }
  }
  if (arm.joints.empty()) {
    throw std::runtime_error("--tcp " + tcp.name + "=" + tcp.frame + ": no movable joint between " +
                             arm.branch_body + " and the frame");
  }
  return arm;
}

/// \p path with every `${NAME}` replaced by the environment variable NAME (unset: an error).
std::string ExpandEnvironment(const std::string& path) {
  std::string out;
  std::size_t at = 0;
  for (std::size_t open = path.find("${"); open != std::string::npos; open = path.find("${", at)) {
    const std::size_t close = path.find('}', open);
    if (close == std::string::npos) throw std::runtime_error(path + ": unclosed ${");
    const std::string name = path.substr(open + 2, close - open - 2);
    const char* value = std::getenv(name.c_str());
    if (value == nullptr) throw std::runtime_error(path + ": ${" + name + "} is not set");
    out += path.substr(at, open - at);
    out += value;
    at = close + 1;
  }
  return out + path.substr(at);
}

std::string ServicePath(const std::string& urdf) {
  if (urdf.find("${") != std::string::npos) return urdf;
  return std::filesystem::absolute(urdf).lexically_normal().string();
}

Eigen::VectorXd ZeroClamped(const Model& model) {
  Eigen::VectorXd q = Eigen::VectorXd::Zero(model.nv());
  return q.cwiseMax(model.lower_limits()).cwiseMin(model.upper_limits());
}

}  // namespace

namespace {

/// On the plain model (mimic joints coupled as the controller does): the TCP frames checked, the
/// base and the wheel modules found, the mimic joints listed.
void LoadPlainModel(const InitOptions& options, StarterPackage& p, const UrdfGeometry& urdf) {
  const Model plain = Model::FromUrdfFile(options.urdf);
  for (const InitTcp& t : options.tcps) {
    if (!plain.FindFrame(t.frame)) {
      throw std::runtime_error("--tcp " + t.name + "=" + t.frame + ": no link '" + t.frame +
                               "' in " + options.urdf);
    }
  }
  core::Workspace ws(plain);
  ForwardKinematics(plain, ws, ZeroClamped(plain));
  const auto [base, platform] = FindPlanarBase(plain, ws, ChildCounts(plain));
  p.base_joints = base;
  p.platform_body = plain.body_name(platform < 0 ? 0 : platform);
  p.wheels = FindWheelModules(plain, ws, urdf, platform);
  for (const DerivedWheelModule& m : p.wheels) {
    if (!m.leg_joint.empty()) p.locked_joints.push_back(m.leg_joint);
    p.locked_joints.push_back(m.steer_joint);
    for (const std::string& w : m.wheel_joints) p.locked_joints.push_back(w);
  }
  for (const UrdfJoint& j : urdf.joints) {
    if (!j.mimic_source.empty()) p.mimic_joints.emplace_back(j.name, j.mimic_source);
  }
}

std::vector<bool> BaseBodies(const Model& model, const std::array<std::string, 3>& base) {
  std::vector<bool> out(static_cast<std::size_t>(model.num_bodies()), false);
  out[0] = true;
  for (int b = 1; b < model.num_bodies(); ++b) {
    const std::string& j = model.tree_joint_name(b);
    out[static_cast<std::size_t>(b)] =
        !j.empty() && std::find(base.begin(), base.end(), j) != base.end();
  }
  return out;
}

/// Obstacle hull groups: the arms' (on an arm body or below it) and, for a mobile base, the
/// platform's and its wheel modules'.
void GroupHulls(const detail::DeriveContext& c, StarterPackage& p) {
  std::vector<int> arm_roots;
  for (const DerivedArm& a : p.arms) {
    arm_roots.push_back(c.model.coordinate_body(c.model.CoordinateIndex(a.joints[0])));
  }
  const auto platform = c.model.FindFrame(p.platform_body);
  const int pb = platform ? c.model.frame(*platform).body : 0;
  for (const DerivedHull& h : p.hulls) {
    const int b = detail::HullBody(c.model, h.hull);
    const bool on_arm = std::any_of(arm_roots.begin(), arm_roots.end(),
                                    [&](int r) { return c.model.IsAncestor(r, b); });
    if (on_arm) {
      p.arm_hulls.push_back(h.hull.name);
    } else if (!p.base_joints[0].empty() && b == pb) {
      p.base_hulls.push_back(h.hull.name);
    }
  }
}

}  // namespace

StarterPackage DeriveStarterPackage(const InitOptions& given) {
  CheckTcps(given);
  InitOptions options = given;
  options.urdf = ExpandEnvironment(given.urdf);
  if (!std::filesystem::is_regular_file(options.urdf)) {
    throw std::runtime_error(options.urdf + ": no such file");
  }
  StarterPackage p;
  p.options = options;
  p.urdf_as_given = given.urdf;
  p.urdf_for_service = ServicePath(given.urdf);
  const UrdfGeometry urdf = ReadUrdfGeometry(options.urdf);
  p.robot_name = urdf.robot_name;
  LoadPlainModel(options, p, urdf);
  core::ModelOptions mo;
  for (const std::string& j : p.locked_joints) mo.locked_joints.push_back({j, 0.0});
  const Model model = Model::FromUrdfFile(options.urdf, mo);
  detail::DeriveContext c{options,
                          urdf,
                          model,
                          ChildCounts(model),
                          BaseBodies(model, p.base_joints),
                          ZeroClamped(model),
                          {}};
  for (const std::string& j : p.base_joints) {
    if (!j.empty()) c.base_coords.push_back(model.CoordinateIndex(j));
  }
  if (!p.base_joints[2].empty()) c.platform = model.coordinate_body(c.base_coords[2]);
  for (const InitTcp& t : options.tcps) p.arms.push_back(FindArm(c, t));
  p.hulls = detail::MakeHulls(c);
  p.excluded = detail::ExcludePairs(c, p.hulls);
  GroupHulls(c, p);
  detail::DeriveArmsAndStart(c, p);
  return p;
}

}  // namespace rwbc::tools
