#include "rwbc/config/robot_config.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <string_view>
#include <utility>

#include "rwbc/config/yaml_node.hpp"

namespace rwbc::config {
namespace {

// ----------------------------------------------------------------------------- YAML helpers

using yaml::ExpectMap;
using yaml::ExpectSequence;
using yaml::Fail;
using yaml::FailAt;
using yaml::LoadDocument;
using yaml::Node;
using yaml::Number;
using yaml::ReadFile;
using yaml::Required;
using yaml::String;

Eigen::Vector3d Vector3(const Node& n) {
  if (!n.node.IsSequence() || n.node.size() != 3) {
    Fail(n, "expected a sequence of 3 numbers [x, y, z]");
  }
  Eigen::Vector3d v;
  for (std::size_t i = 0; i < 3; ++i) {
    v[static_cast<Eigen::Index>(i)] = Number(n.Index(i));
  }
  return v;
}

// ----------------------------------------------------------------------------- model.yaml

// ----------------------------------------------------------------------------- collision.yaml

core::CollisionHull::Shape ParseShape(const Node& n) {
  const std::string s = n.node.IsScalar() ? n.node.Scalar() : "";
  if (s == "point") {
    return core::CollisionHull::Shape::kPoint;
  }
  if (s == "segment") {
    return core::CollisionHull::Shape::kSegment;
  }
  if (s == "points") {
    return core::CollisionHull::Shape::kConvex;
  }
  Fail(n, "expected one of point, segment, points");
}

core::CollisionHull ParseHull(const Node& h, const core::Model& model) {
  ExpectMap(h, {"name", "link", "shape", "point", "points", "radius"});
  core::CollisionHull hull;
  hull.name = String(Required(h, "name"));
  const Node link = Required(h, "link");
  hull.link = String(link);
  const auto frame = model.FindFrame(hull.link);
  if (!frame) {
    Fail(link, "unknown link (not a link of robot \"" + model.robot_name() + "\")");
  }
  hull.frame = *frame;
  const Node shape = Required(h, "shape");
  hull.shape = ParseShape(shape);
  const Node radius = Required(h, "radius");
  hull.radius = Number(radius, "expected a number >= 0");
  if (hull.radius < 0.0) {
    Fail(radius, "expected a number >= 0");
  }
  if (hull.shape == core::CollisionHull::Shape::kPoint) {
    if (h.Has("points")) {
      FailAt(h, "shape point takes key \"point: [x, y, z]\", not \"points\"");
    }
    hull.points_F.push_back(Vector3(Required(h, "point")));
    return hull;
  }
  if (h.Has("point")) {
    FailAt(h, "shape " + shape.node.Scalar() + " takes key \"points\", not \"point\"");
  }
  const Node points = Required(h, "points");
  if (!points.node.IsSequence()) {
    Fail(points, "expected a sequence of points [x, y, z]");
  }
  if (points.node.size() == 0) {
    Fail(points, "expected at least one point (an empty hull)");
  }
  if (hull.shape == core::CollisionHull::Shape::kSegment && points.node.size() != 2) {
    Fail(points, "expected exactly 2 points for a segment");
  }
  for (std::size_t k = 0; k < points.node.size(); ++k) {
    hull.points_F.push_back(Vector3(points.Index(k)));
  }
  return hull;
}

}  // namespace

namespace {

/// A sequence of strings (`[a, b]`).
std::vector<std::string> Strings(const Node& list) {
  ExpectSequence(list);
  std::vector<std::string> out;
  for (std::size_t i = 0; i < list.node.size(); ++i) out.push_back(String(list.Index(i)));
  return out;
}

core::JointCoupling Coupling(const Node& c) {
  ExpectMap(c, {"joint", "offset", "terms"});
  core::JointCoupling coupling;
  coupling.joint = String(Required(c, "joint"));
  if (c.Has("offset")) coupling.offset = Number(c.Key("offset"));
  const Node terms = Required(c, "terms");
  if (!terms.node.IsSequence() || terms.node.size() == 0) {
    Fail(terms, "expected a non-empty sequence of {source, multiplier}");
  }
  for (std::size_t k = 0; k < terms.node.size(); ++k) {
    const Node t = terms.Index(k);
    ExpectMap(t, {"source", "multiplier"});
    core::CouplingTerm term;
    term.source = String(Required(t, "source"));
    if (term.source == coupling.joint) {
      Fail(t.Key("source"), "expected a joint other than the coupled joint itself");
    }
    term.multiplier = Number(Required(t, "multiplier"));
    coupling.terms.push_back(term);
  }
  return coupling;
}

std::vector<core::JointCoupling> Couplings(const Node& list) {
  ExpectSequence(list);
  std::vector<core::JointCoupling> out;
  std::set<std::string> joints;
  for (std::size_t i = 0; i < list.node.size(); ++i) {
    out.push_back(Coupling(list.Index(i)));
    if (!joints.insert(out.back().joint).second) {
      Fail(list.Index(i).Key("joint"), "expected each joint to be coupled once");
    }
  }
  return out;
}

std::vector<core::LockedJoint> LockedJoints(const Node& list) {
  ExpectSequence(list);
  std::vector<core::LockedJoint> out;
  std::set<std::string> joints;
  for (std::size_t i = 0; i < list.node.size(); ++i) {
    const Node l = list.Index(i);
    ExpectMap(l, {"joint", "position"});
    core::LockedJoint locked;
    locked.joint = String(Required(l, "joint"));
    if (!joints.insert(locked.joint).second) {
      Fail(l.Key("joint"), "expected each joint to be locked once");
    }
    if (l.Has("position")) locked.position = Number(l.Key("position"));
    out.push_back(std::move(locked));
  }
  return out;
}

std::vector<core::LinearLimitConfig> LinearLimits(const Node& list) {
  ExpectSequence(list);
  std::vector<core::LinearLimitConfig> out;
  for (std::size_t i = 0; i < list.node.size(); ++i) {
    const Node l = list.Index(i);
    ExpectMap(l, {"terms", "lower", "upper"});
    core::LinearLimitConfig limit;
    const Node terms = Required(l, "terms");
    ExpectSequence(terms);
    for (std::size_t k = 0; k < terms.node.size(); ++k) {
      const Node t = terms.Index(k);
      ExpectMap(t, {"joint", "coefficient"});
      limit.terms.emplace_back(String(Required(t, "joint")), Number(Required(t, "coefficient")));
    }
    limit.lower = Number(Required(l, "lower"));
    limit.upper = Number(Required(l, "upper"));
    if (!(limit.lower <= limit.upper)) Fail(l.Key("upper"), "expected upper >= lower");
    out.push_back(std::move(limit));
  }
  return out;
}

WheelModuleConfig Wheel(const Node& w) {
  ExpectMap(w, {"name", "leg_joint", "steer_joint", "wheel_joint", "nominal_xy", "wheel_radius"});
  WheelModuleConfig wheel;
  wheel.name = String(Required(w, "name"));
  wheel.leg_joint = String(Required(w, "leg_joint"));
  wheel.steer_joint = String(Required(w, "steer_joint"));
  wheel.wheel_joint = String(Required(w, "wheel_joint"));
  const Node xy = Required(w, "nominal_xy");
  if (!xy.node.IsSequence() || xy.node.size() != 2) {
    Fail(xy, "expected a sequence of 2 numbers [x, y]");
  }
  wheel.nominal_xy_B = {Number(xy.Index(0)), Number(xy.Index(1))};
  const Node radius = Required(w, "wheel_radius");
  wheel.wheel_radius = Number(radius, "expected a number > 0");
  if (wheel.wheel_radius <= 0.0) Fail(radius, "expected a number > 0");
  return wheel;
}

/// The robot's structure: frames, joint groups, limits and wheels.
void ParseDescription(const Node& root, RobotDescriptionConfig& d) {
  if (root.Has("position_controlled_joints")) {
    d.position_controlled_joints = Strings(root.Key("position_controlled_joints"));
  }
  if (root.Has("tcp_frames")) {
    const Node map = root.Key("tcp_frames");
    if (!map.node.IsMap()) Fail(map, "expected a map {tcp name: frame}");
    for (const auto& kv : map.node) {
      const std::string name = kv.first.as<std::string>();
      d.tcp_frames.push_back({name, String(map.Key(name))});
    }
  }
  if (root.Has("torso_frame")) d.torso_frame = String(root.Key("torso_frame"));
  if (root.Has("base_joints")) {
    const Node list = root.Key("base_joints");
    if (!list.node.IsSequence() || list.node.size() != 3) {
      Fail(list, "expected a sequence of 3 joint names [x, y, theta]");
    }
    for (std::size_t i = 0; i < 3; ++i) d.base_joints[i] = String(list.Index(i));
  }
  if (root.Has("arm_joints")) {
    const Node map = root.Key("arm_joints");
    if (!map.node.IsMap()) Fail(map, "expected a map {tcp name: [joints shoulder to wrist]}");
    for (const auto& kv : map.node) {
      ArmJointsConfig arm;
      arm.name = kv.first.as<std::string>();
      arm.joints = Strings(map.Key(arm.name));
      d.arm_joints.push_back(std::move(arm));
    }
  }
  if (root.Has("hand_joint_prefixes")) {
    d.hand_joint_prefixes = Strings(root.Key("hand_joint_prefixes"));
  }
  if (root.Has("linear_limits")) d.linear_limits = LinearLimits(root.Key("linear_limits"));
  if (root.Has("base_wheels")) {
    const Node list = root.Key("base_wheels");
    ExpectSequence(list);
    for (std::size_t i = 0; i < list.node.size(); ++i) {
      d.base_wheels.push_back(Wheel(list.Index(i)));
    }
  }
}

}  // namespace

ModelYaml ParseModelYaml(const std::string& text, const std::string& source) {
  Node root = LoadDocument(text, source);
  root.file = &source;
  ExpectMap(root, {"couplings", "controller_locked_joints", "position_controlled_joints",
                   "tcp_frames", "torso_frame", "base_wheels", "base_joints", "arm_joints",
                   "hand_joint_prefixes", "linear_limits"});
  ModelYaml result;
  if (root.Has("couplings")) result.couplings = Couplings(root.Key("couplings"));
  if (root.Has("controller_locked_joints")) {
    result.locked = LockedJoints(root.Key("controller_locked_joints"));
  }
  ParseDescription(root, result.description);
  return result;
}

core::ModelOptions LoadModelOptions(const std::string& model_yaml_path, bool for_controller) {
  ModelYaml parsed = ParseModelYaml(ReadFile(model_yaml_path), model_yaml_path);
  core::ModelOptions options;
  options.couplings = std::move(parsed.couplings);
  if (for_controller) {
    options.locked_joints = std::move(parsed.locked);
  }
  return options;
}

RobotDescriptionConfig LoadRobotDescriptionConfig(const std::string& model_yaml_path) {
  return ParseModelYaml(ReadFile(model_yaml_path), model_yaml_path).description;
}

void ValidateRobotDescription(const RobotDescriptionConfig& description, const core::Model& model,
                              const std::string& source) {
  const auto frame = [&](const std::string& key, const std::string& name) {
    if (!model.FindFrame(name)) {
      throw ConfigError(source + ": " + key + " = \"" + name + "\": unknown frame of robot \"" +
                        model.robot_name() + "\"");
    }
  };
  for (const TcpFrameConfig& tcp : description.tcp_frames) {
    frame("tcp_frames." + tcp.name, tcp.frame);
  }
  if (!description.torso_frame.empty()) {
    frame("torso_frame", description.torso_frame);
  }
  for (std::size_t i = 0; i < description.position_controlled_joints.size(); ++i) {
    const std::string& joint = description.position_controlled_joints[i];
    if (!model.FindCoordinate(joint)) {
      throw ConfigError(source + ": position_controlled_joints[" + std::to_string(i) + "] = \"" +
                        joint + "\": not an independent joint of the model");
    }
  }
}

namespace {

using HullsByName = std::map<std::string, int>;
using HullsByLink = std::map<std::string, std::vector<int>>;

/// obstacle_hulls: {base: [hull, ...], arms: [...], torso: [...]}, names of this file's hulls.
void ParseObstacleHulls(const Node& groups, const HullsByName& by_name,
                        core::CollisionModel& collision) {
  ExpectMap(groups, {"base", "arms", "torso"});
  const auto names = [&](const char* key, std::vector<std::string>& out) {
    if (!groups.Has(key)) return;
    const Node list = groups.Key(key);
    ExpectSequence(list);
    for (std::size_t i = 0; i < list.node.size(); ++i) {
      const Node entry = list.Index(i);
      const std::string name = String(entry);
      if (by_name.count(name) == 0) Fail(entry, "expected the name of a hull of this file");
      out.push_back(name);
    }
  };
  names("base", collision.obstacle_base_hulls);
  names("arms", collision.obstacle_arm_hulls);
  names("torso", collision.obstacle_torso_hulls);
}

/// excluded_pairs: [[hull or link, hull or link], ...]; a link stands for all its hulls.
void ParseExcludedPairs(const Node& pairs, const HullsByName& by_name, const HullsByLink& by_link,
                        core::CollisionModel& collision) {
  ExpectSequence(pairs);
  for (std::size_t i = 0; i < pairs.node.size(); ++i) {
    const Node p = pairs.Index(i);
    if (!p.node.IsSequence() || p.node.size() != 2) {
      Fail(p, "expected a pair [hull or link, hull or link]");
    }
    std::vector<int> sides[2];
    for (std::size_t k = 0; k < 2; ++k) {
      const Node entry = p.Index(k);
      const std::string name = String(entry);
      if (const auto hull = by_name.find(name); hull != by_name.end()) {
        sides[k] = {hull->second};
      } else if (const auto link = by_link.find(name); link != by_link.end()) {
        sides[k] = link->second;
      } else {
        Fail(entry, "expected a hull name or a link that carries hulls");
      }
    }
    for (const int a : sides[0]) {
      for (const int b : sides[1]) {
        if (a != b) collision.excluded.emplace_back(a, b);
      }
    }
  }
}

}  // namespace

core::CollisionModel ParseCollisionModel(const std::string& yaml_text, const std::string& source,
                                         const core::Model& model) {
  Node root = LoadDocument(yaml_text, source);
  root.file = &source;
  ExpectMap(root, {"activation_distance", "hulls", "excluded_pairs", "obstacle_hulls"});
  core::CollisionModel collision;
  if (root.Has("activation_distance")) {
    const Node d0 = root.Key("activation_distance");
    collision.activation_distance = Number(d0, "expected a number > 0");
    if (collision.activation_distance <= 0.0) {
      Fail(d0, "expected a number > 0");
    }
  }
  const Node hulls = Required(root, "hulls");
  ExpectSequence(hulls);
  HullsByName by_name;
  HullsByLink by_link;
  for (std::size_t i = 0; i < hulls.node.size(); ++i) {
    const Node h = hulls.Index(i);
    core::CollisionHull hull = ParseHull(h, model);
    const int index = static_cast<int>(i);
    if (!by_name.emplace(hull.name, index).second) {
      Fail(h.Key("name"), "expected a unique hull name");
    }
    by_link[hull.link].push_back(index);
    collision.hulls.push_back(std::move(hull));
  }
  for (const auto& [name, index] : by_name) {
    const auto link = by_link.find(name);
    if (link != by_link.end() && !(link->second.size() == 1 && link->second[0] == index)) {
      FailAt(hulls.Index(static_cast<std::size_t>(index)),
             "hull name \"" + name +
                 "\" is also a link carrying other hulls: ambiguous in "
                 "excluded_pairs");
    }
  }

  if (root.Has("obstacle_hulls")) {
    ParseObstacleHulls(root.Key("obstacle_hulls"), by_name, collision);
  }
  if (root.Has("excluded_pairs")) {
    ParseExcludedPairs(root.Key("excluded_pairs"), by_name, by_link, collision);
  }

  try {
    core::ValidateCollisionModel(model, collision);
  } catch (const std::invalid_argument& e) {
    throw ConfigError(source + ": " + e.what());
  }
  return collision;
}

core::CollisionModel LoadCollisionModel(const std::string& path, const core::Model& model) {
  return ParseCollisionModel(ReadFile(path), path, model);
}

core::ControllerConfig ControllerStructure(const RobotDescriptionConfig& description,
                                           const core::Model& model, const std::string& source) {
  core::ControllerConfig c;
  c.tcp_frames = {"", ""};
  for (const TcpFrameConfig& tcp : description.tcp_frames) {
    if (tcp.name == "right") {
      c.tcp_frames[static_cast<std::size_t>(core::Side::kRight)] = tcp.frame;
    } else if (tcp.name == "left") {
      c.tcp_frames[static_cast<std::size_t>(core::Side::kLeft)] = tcp.frame;
    } else {
      throw ConfigError(source + ": tcp_frames." + tcp.name +
                        ": expected the TCP names right and left (the controller has two arms)");
    }
  }
  c.torso_frame = description.torso_frame;
  c.base_joints = description.base_joints;
  c.position_controlled_joints = description.position_controlled_joints;
  c.arm_joints = {};
  for (const ArmJointsConfig& arm : description.arm_joints) {
    if (arm.name != "right" && arm.name != "left") {
      throw ConfigError(source + ": arm_joints." + arm.name +
                        ": expected the arm names right and left (as tcp_frames)");
    }
    c.arm_joints[static_cast<std::size_t>(arm.name == "right" ? core::Side::kRight
                                                              : core::Side::kLeft)] = arm.joints;
  }
  c.hand_joint_prefixes = description.hand_joint_prefixes;
  c.linear_limits = description.linear_limits;
  for (std::size_t i = 0; i < description.base_wheels.size(); ++i) {
    const WheelModuleConfig& w = description.base_wheels[i];
    core::WheelConfig wheel;
    wheel.name = w.name;
    wheel.nominal_xy_P = w.nominal_xy_B;
    wheel.wheel_radius = w.wheel_radius;
    // The leg joint is locked in the controller's model (the plant moves it) or a coordinate.
    std::optional<std::pair<double, double>> stroke = model.LockedJointLimits(w.leg_joint);
    if (const auto k = model.FindCoordinate(w.leg_joint)) {
      stroke = {model.lower_limits()(*k), model.upper_limits()(*k)};
    }
    if (!stroke || !std::isfinite(stroke->first) || !std::isfinite(stroke->second)) {
      throw ConfigError(source + ": base_wheels[" + std::to_string(i) +
                        "].leg_joint = " + w.leg_joint +
                        ": expected a joint of the URDF with finite limits (the leg stroke)");
    }
    wheel.leg_lower = stroke->first;
    wheel.leg_upper = stroke->second;
    c.wheels.push_back(std::move(wheel));
  }
  return c;
}

RobotPackage FindRobotPackage(const std::string& dir) {
  const std::filesystem::path folder(dir);
  std::error_code ec;
  if (!std::filesystem::is_directory(folder, ec)) {
    throw ConfigError(dir +
                      ": not a folder (expected a robot package: service.yaml, plant.yaml, "
                      "the URDF, model.yaml, collision.yaml, controller.yaml)");
  }
  RobotPackage package;
  package.service_yaml = (folder / "service.yaml").lexically_normal().string();
  package.plant_yaml = (folder / "plant.yaml").lexically_normal().string();
  for (const std::string* file : {&package.service_yaml, &package.plant_yaml}) {
    if (!std::filesystem::is_regular_file(*file, ec)) {
      throw ConfigError(*file + ": missing (a robot package has service.yaml and plant.yaml)");
    }
  }
  yaml::Node root = yaml::LoadDocument(yaml::ReadFile(package.service_yaml), package.service_yaml);
  root.file = &package.service_yaml;
  package.urdf = yaml::FilePath(root, "urdf", folder);
  package.model = yaml::FilePath(root, "model", folder);
  return package;
}

}  // namespace rwbc::config
