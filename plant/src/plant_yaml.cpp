#include "plant_yaml.hpp"

#include <yaml-cpp/yaml.h>

#include <Eigen/Geometry>
#include <cmath>
#include <fstream>
#include <initializer_list>
#include <limits>
#include <set>
#include <sstream>
#include <string_view>

namespace rwbc::plant {
namespace {

// A node and where it sits: the file and the key path from the document root.
struct Node {
  YAML::Node node;
  const std::string* file{nullptr};
  std::string path;

  // yaml-cpp returns an invalid "zombie" node for a missing key, which throws on every use but
  // IsDefined(); replace it with a valid, undefined node (reported as "null").
  static YAML::Node Defined(const YAML::Node& n) {
    return n.IsDefined() ? n : YAML::Node(YAML::NodeType::Undefined);
  }
  [[nodiscard]] Node Key(const std::string& key) const {
    const YAML::Node& n = node;
    return {Defined(n[key]), file, path.empty() ? key : path + "." + key};
  }
  [[nodiscard]] Node Index(std::size_t i) const {
    const YAML::Node& n = node;
    return {Defined(n[i]), file, path + "[" + std::to_string(i) + "]"};
  }
  [[nodiscard]] bool Has(const std::string& key) const {
    const YAML::Node& n = node;
    return n.IsMap() && n[key].IsDefined();
  }
};

std::string Show(const YAML::Node& node) {
  if (!node.IsDefined() || node.IsNull()) return "null";
  if (node.IsScalar()) return node.Scalar();
  YAML::Emitter out;
  out.SetSeqFormat(YAML::Flow);
  out.SetMapFormat(YAML::Flow);
  out << node;
  return out.c_str();
}

std::string Where(const Node& n) {
  std::string line;
  if (n.node.IsDefined() && n.node.Mark().line >= 0) {
    line = " (line " + std::to_string(n.node.Mark().line + 1) + ")";
  }
  return line;
}

[[noreturn]] void Fail(const Node& n, const std::string& expected) {
  throw ConfigError(*n.file + ": " + (n.path.empty() ? "<document>" : n.path) + " = " +
                    Show(n.node) + ": " + expected + Where(n));
}

void ExpectMap(const Node& n, std::initializer_list<std::string_view> allowed) {
  if (!n.node.IsMap()) Fail(n, "expected a map");
  for (const auto& kv : n.node) {
    const std::string key = kv.first.as<std::string>();
    bool known = false;
    for (std::string_view a : allowed) known = known || key == a;
    if (!known) {
      std::string list;
      for (std::string_view a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
      throw ConfigError(*n.file + ": " + (n.path.empty() ? key : n.path + "." + key) +
                        ": unknown key (expected one of: " + list + ")" +
                        Where({kv.first, n.file, n.path}));
    }
  }
}

double Number(const Node& n, double min = -std::numeric_limits<double>::infinity(),
              double max = std::numeric_limits<double>::infinity(), bool min_exclusive = false) {
  double v = 0.0;
  if (!n.node.IsScalar() || !YAML::convert<double>::decode(n.node, v) || !std::isfinite(v)) {
    Fail(n, "expected a finite number");
  }
  if (v < min || (min_exclusive && v == min) || v > max) {
    std::ostringstream range;
    range << "expected a number";
    if (std::isfinite(min)) range << (min_exclusive ? " > " : " >= ") << min;
    if (std::isfinite(max)) range << (std::isfinite(min) ? " and <= " : " <= ") << max;
    Fail(n, range.str());
  }
  return v;
}

std::int64_t Integer(const Node& n, std::int64_t min, std::int64_t max) {
  std::int64_t v = 0;
  if (!n.node.IsScalar() || !YAML::convert<std::int64_t>::decode(n.node, v) || v < min || v > max) {
    Fail(n, "expected an integer in [" + std::to_string(min) + ", " + std::to_string(max) + "]");
  }
  return v;
}

bool Bool(const Node& n) {
  bool v = false;
  if (!n.node.IsScalar() || !YAML::convert<bool>::decode(n.node, v)) {
    Fail(n, "expected true or false");
  }
  return v;
}

std::string String(const Node& n) {
  if (!n.node.IsScalar() || n.node.Scalar().empty()) Fail(n, "expected a non-empty string");
  return n.node.Scalar();
}

Eigen::Vector3d Vector3(const Node& n, double min = -std::numeric_limits<double>::infinity(),
                        bool min_exclusive = false) {
  if (!n.node.IsSequence() || n.node.size() != 3) Fail(n, "expected a list of 3 numbers");
  Eigen::Vector3d v;
  for (std::size_t i = 0; i < 3; ++i) {
    v[static_cast<Eigen::Index>(i)] =
        Number(n.Index(i), min, std::numeric_limits<double>::infinity(), min_exclusive);
  }
  return v;
}

void ExpectSequence(const Node& n) {
  if (!n.node.IsSequence()) Fail(n, "expected a list");
}

YAML::Node LoadText(const std::string& text, const std::string& source) {
  try {
    return YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ConfigError(source + ": invalid YAML: " + e.what());
  }
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError(path + ": cannot open the file");
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// ------------------------------------------------------------------------------- plant.yaml

void ParseSolver(const Node& n, plant_sim::PlantConfig& sim) {
  ExpectMap(n, {"type", "iterations", "erp", "cfm"});
  if (n.Has("type")) {
    const Node t = n.Key("type");
    const std::string type = String(t);
    if (type == "worldstep") {
      sim.solver = plant_sim::Solver::kWorldStep;
    } else if (type == "quickstep") {
      sim.solver = plant_sim::Solver::kQuickStep;
    } else {
      Fail(t, "expected worldstep or quickstep");
    }
  }
  if (n.Has("iterations")) {
    sim.quickstep_iterations = static_cast<int>(Integer(n.Key("iterations"), 1, 10000));
  }
  if (n.Has("erp")) sim.erp = Number(n.Key("erp"), 0.0, 1.0);
  if (n.Has("cfm")) sim.cfm = Number(n.Key("cfm"), 0.0, 1.0);
}

plant_sim::WorldObject ParseWorldObject(const Node& n, std::set<std::string>& names) {
  ExpectMap(n, {"name", "shape", "size_m", "radius_m", "length_m", "position_m", "rpy_rad"});
  plant_sim::WorldObject o;
  const Node name = n.Key("name");
  o.name = String(name);
  if (!names.insert(o.name).second) Fail(name, "expected a name not used by another object");
  const Node shape = n.Key("shape");
  const std::string kind = String(shape);
  auto require = [&](const char* key) {
    if (!n.Has(key)) Fail(n.Key(key), std::string("expected it for shape ") + kind);
    return n.Key(key);
  };
  auto forbid = [&](const char* key) {
    if (n.Has(key)) Fail(n.Key(key), std::string("expected no ") + key + " for shape " + kind);
  };
  if (kind == "box") {
    o.shape = plant_sim::ShapeKind::kBox;
    o.box_size_m = Vector3(require("size_m"), 0.0, true);
    forbid("radius_m");
    forbid("length_m");
  } else if (kind == "sphere") {
    o.shape = plant_sim::ShapeKind::kSphere;
    o.radius_m = Number(require("radius_m"), 0.0, 1e3, true);
    forbid("size_m");
    forbid("length_m");
  } else if (kind == "capsule") {
    o.shape = plant_sim::ShapeKind::kCapsule;
    o.radius_m = Number(require("radius_m"), 0.0, 1e3, true);
    o.length_m = Number(require("length_m"), 0.0, 1e3);
    forbid("size_m");
  } else {
    Fail(shape, "expected box, sphere or capsule");
  }
  const Eigen::Vector3d p = Vector3(n.Key("position_m"));
  Eigen::Vector3d rpy = Eigen::Vector3d::Zero();
  if (n.Has("rpy_rad")) rpy = Vector3(n.Key("rpy_rad"));
  o.X_WO = Eigen::Isometry3d::Identity();
  o.X_WO.translation() = p;
  // URDF convention: R = Rz(yaw) Ry(pitch) Rx(roll).
  o.X_WO.linear() = (Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()) *
                     Eigen::AngleAxisd(rpy.y(), Eigen::Vector3d::UnitY()) *
                     Eigen::AngleAxisd(rpy.x(), Eigen::Vector3d::UnitX()))
                        .toRotationMatrix();
  return o;
}

void ParsePlant(const Node& root, PlantProcessConfig& c) {
  if (!root.node.IsDefined() || root.node.IsNull()) Fail(root, "expected a map (empty file?)");
  ExpectMap(root, {"robot_name",
                   "time_step_s",
                   "solver",
                   "gravity_m_per_s2",
                   "seed",
                   "floor",
                   "contacts",
                   "world_objects",
                   "initial_positions",
                   "brake",
                   "position_servo_gain_per_s",
                   "coupling",
                   "wheel_modules",
                   "tof_range_m",
                   "realtime",
                   "lockstep",
                   "publish",
                   "ground_truth_links",
                   "log",
                   "default_effort_limit",
                   "min_body_mass_kg",
                   "fallback_capsule_radius_m",
                   "decoupled_joints"});
  plant_sim::PlantConfig& sim = c.sim;
  if (root.Has("robot_name")) c.robot_name = String(root.Key("robot_name"));
  if (root.Has("time_step_s")) sim.time_step_s = Number(root.Key("time_step_s"), 1e-5, 0.01);
  if (root.Has("solver")) ParseSolver(root.Key("solver"), sim);
  if (root.Has("gravity_m_per_s2")) sim.gravity_W = Vector3(root.Key("gravity_m_per_s2"));
  if (root.Has("seed")) {
    sim.seed = static_cast<std::uint32_t>(Integer(root.Key("seed"), 0, 0xFFFFFFFFLL));
  }
  if (root.Has("floor")) sim.floor = Bool(root.Key("floor"));
  if (root.Has("contacts")) {
    const Node n = root.Key("contacts");
    ExpectMap(n, {"mu", "max_per_pair", "self_collision"});
    if (n.Has("mu")) sim.contact_mu = Number(n.Key("mu"), 0.0, 1e3);
    if (n.Has("max_per_pair")) {
      sim.max_contacts_per_pair = static_cast<int>(Integer(n.Key("max_per_pair"), 1, 64));
    }
    if (n.Has("self_collision")) sim.self_collision = Bool(n.Key("self_collision"));
  }
  if (root.Has("world_objects")) {
    const Node n = root.Key("world_objects");
    if (!n.node.IsNull()) {
      ExpectSequence(n);
      std::set<std::string> names;
      for (std::size_t i = 0; i < n.node.size(); ++i) {
        sim.world_objects.push_back(ParseWorldObject(n.Index(i), names));
      }
    }
  }
  if (root.Has("initial_positions")) {
    const Node n = root.Key("initial_positions");
    if (!n.node.IsNull()) {
      if (!n.node.IsMap()) Fail(n, "expected a map joint name → position (rad or m)");
      for (const auto& kv : n.node) {
        const std::string joint = kv.first.as<std::string>();
        sim.initial_positions.emplace_back(joint, Number(n.Key(joint)));
      }
    }
  }
  if (root.Has("brake")) {
    const Node n = root.Key("brake");
    ExpectMap(n, {"torque_fraction"});
    if (n.Has("torque_fraction")) {
      sim.brake_torque_fraction = Number(n.Key("torque_fraction"), 0.0, 1.0, true);
    }
  }
  double servo_gain = 40.0;
  if (root.Has("position_servo_gain_per_s")) {
    servo_gain = Number(root.Key("position_servo_gain_per_s"), 0.0, 1e4, true);
  }
  for (auto& p : sim.position_joints) p.servo_gain_per_s = servo_gain;
  if (root.Has("coupling")) {
    const Node n = root.Key("coupling");
    ExpectMap(n, {"gain_per_s", "max_torque_nm"});
    if (n.Has("gain_per_s")) sim.coupling_gain_per_s = Number(n.Key("gain_per_s"), 0.0, 1e4);
    if (n.Has("max_torque_nm")) {
      sim.coupling_max_torque_nm = Number(n.Key("max_torque_nm"), 0.0, 1e9, true);
    }
  }
  if (root.Has("wheel_modules")) {
    const Node n = root.Key("wheel_modules");
    ExpectMap(n, {"steering_rate_limit_rad_per_s", "wheel_speed_limit_m_per_s",
                  "steering_gain_per_s", "steering_hysteresis_rad"});
    for (auto& m : sim.wheel_modules) {
      if (n.Has("steering_rate_limit_rad_per_s")) {
        m.steering_rate_limit_rad_per_s =
            Number(n.Key("steering_rate_limit_rad_per_s"), 0.0, 1e3, true);
      }
      if (n.Has("wheel_speed_limit_m_per_s")) {
        m.wheel_speed_limit_m_per_s = Number(n.Key("wheel_speed_limit_m_per_s"), 0.0, 1e3, true);
      }
      if (n.Has("steering_gain_per_s")) {
        m.steering_gain_per_s = Number(n.Key("steering_gain_per_s"), 0.0, 1e4, true);
      }
      if (n.Has("steering_hysteresis_rad")) {
        m.steering_hysteresis_rad = Number(n.Key("steering_hysteresis_rad"), 0.0, 3.2);
      }
    }
  }
  if (root.Has("tof_range_m")) c.tof_range_m = Number(root.Key("tof_range_m"), 0.0, 100.0);
  if (root.Has("realtime")) {
    const Node n = root.Key("realtime");
    ExpectMap(n, {"command_max_age_s"});
    if (n.Has("command_max_age_s")) {
      c.command_max_age_s = Number(n.Key("command_max_age_s"), 0.0, 10.0, true);
    }
  }
  if (root.Has("lockstep")) {
    const Node n = root.Key("lockstep");
    ExpectMap(n, {"timeout_ms", "spin_us"});
    if (n.Has("timeout_ms")) c.lockstep_timeout_ms = Integer(n.Key("timeout_ms"), 1, 600000);
    if (n.Has("spin_us")) c.lockstep_spin_us = Integer(n.Key("spin_us"), 0, 10000);
  }
  if (root.Has("publish")) {
    const Node n = root.Key("publish");
    ExpectMap(n, {"obstacles_every_steps", "ground_truth_every_steps", "contacts_every_steps"});
    constexpr std::int64_t kMax = 1000000;
    if (n.Has("obstacles_every_steps")) {
      c.obstacles_every_steps = Integer(n.Key("obstacles_every_steps"), 1, kMax);
    }
    if (n.Has("ground_truth_every_steps")) {
      c.ground_truth_every_steps = Integer(n.Key("ground_truth_every_steps"), 1, kMax);
    }
    if (n.Has("contacts_every_steps")) {
      c.contacts_every_steps = Integer(n.Key("contacts_every_steps"), 1, kMax);
    }
  }
  if (root.Has("decoupled_joints")) {
    const Node n = root.Key("decoupled_joints");
    if (!n.node.IsNull()) {
      ExpectSequence(n);
      for (std::size_t i = 0; i < n.node.size(); ++i) {
        sim.decoupled_joints.push_back(String(n.Index(i)));
      }
    }
  }
  if (root.Has("ground_truth_links")) {
    const Node n = root.Key("ground_truth_links");
    ExpectSequence(n);
    if (n.node.size() > 16) Fail(n, "expected at most 16 links (MAX_TRACKED_LINKS)");
    for (std::size_t i = 0; i < n.node.size(); ++i) {
      c.ground_truth_links.push_back(String(n.Index(i)));
    }
  }
  if (root.Has("log")) {
    const Node n = root.Key("log");
    ExpectMap(n, {"invalid_command_period_s"});
    if (n.Has("invalid_command_period_s")) {
      c.invalid_command_log_period_s = Number(n.Key("invalid_command_period_s"), 0.0, 3600.0);
    }
  }
  if (root.Has("default_effort_limit")) {
    sim.default_effort_limit = Number(root.Key("default_effort_limit"), 0.0, 1e6, true);
  }
  if (root.Has("min_body_mass_kg")) {
    sim.min_body_mass_kg = Number(root.Key("min_body_mass_kg"), 0.0, 1e3, true);
  }
  if (root.Has("fallback_capsule_radius_m")) {
    sim.fallback_capsule_radius_m = Number(root.Key("fallback_capsule_radius_m"), 0.0, 1.0, true);
  }
}

// ------------------------------------------------------------------------------- model.yaml

// Only the keys the plant uses; the rest of model.yaml belongs to the controller.
void ParseModel(const Node& root, PlantProcessConfig& c) {
  if (!root.node.IsMap()) Fail(root, "expected a map");
  plant_sim::PlantConfig& sim = c.sim;
  if (root.Has("couplings")) {
    const Node list = root.Key("couplings");
    ExpectSequence(list);
    for (std::size_t i = 0; i < list.node.size(); ++i) {
      const Node n = list.Index(i);
      ExpectMap(n, {"joint", "offset", "terms"});
      plant_sim::Coupling coupling;
      coupling.joint = String(n.Key("joint"));
      if (n.Has("offset")) coupling.offset = Number(n.Key("offset"));
      const Node terms = n.Key("terms");
      ExpectSequence(terms);
      for (std::size_t t = 0; t < terms.node.size(); ++t) {
        const Node term = terms.Index(t);
        ExpectMap(term, {"source", "multiplier"});
        coupling.terms.emplace_back(String(term.Key("source")), Number(term.Key("multiplier")));
      }
      sim.couplings.push_back(coupling);
    }
  }
  if (root.Has("position_controlled_joints")) {
    const Node list = root.Key("position_controlled_joints");
    ExpectSequence(list);
    for (std::size_t i = 0; i < list.node.size(); ++i) {
      sim.position_joints.push_back({String(list.Index(i)), 40.0});
    }
  }
  if (root.Has("base_wheels")) {
    const Node list = root.Key("base_wheels");
    ExpectSequence(list);
    if (list.node.size() > 8) Fail(list, "expected at most 8 wheel modules (MAX_WHEELS)");
    for (std::size_t i = 0; i < list.node.size(); ++i) {
      const Node n = list.Index(i);
      ExpectMap(n,
                {"name", "leg_joint", "steer_joint", "wheel_joint", "nominal_xy", "wheel_radius"});
      plant_sim::WheelModule m;
      c.wheel_module_names.push_back(String(n.Key("name")));
      m.leg_joint = String(n.Key("leg_joint"));
      m.steer_joint = String(n.Key("steer_joint"));
      m.wheel_joint = String(n.Key("wheel_joint"));
      const Node xy = n.Key("nominal_xy");
      if (!xy.node.IsSequence() || xy.node.size() != 2) Fail(xy, "expected a list of 2 numbers");
      m.nominal_contact_xy_m = {Number(xy.Index(0)), Number(xy.Index(1))};
      m.wheel_radius_m = Number(n.Key("wheel_radius"), 0.0, 10.0, true);
      sim.wheel_modules.push_back(m);
    }
  }
}

}  // namespace

PlantProcessConfig ParsePlantProcessConfig(const std::string& plant_yaml,
                                           const std::string& plant_source,
                                           const std::string& model_yaml,
                                           const std::string& model_source) {
  PlantProcessConfig c;
  // model.yaml first: plant.yaml's servo and wheel settings apply to what it declares.
  ParseModel({LoadText(model_yaml, model_source), &model_source, ""}, c);
  ParsePlant({LoadText(plant_yaml, plant_source), &plant_source, ""}, c);
  return c;
}

PlantProcessConfig LoadPlantProcessConfig(const std::string& plant_yaml_path,
                                          const std::string& model_yaml_path) {
  return ParsePlantProcessConfig(ReadFile(plant_yaml_path), plant_yaml_path,
                                 ReadFile(model_yaml_path), model_yaml_path);
}

}  // namespace rwbc::plant
