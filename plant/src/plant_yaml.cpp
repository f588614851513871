#include "plant_yaml.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <fstream>
#include <initializer_list>
#include <limits>
#include <set>
#include <sstream>
#include <string_view>

#include "rwbc/config/robot_config.hpp"
#include "rwbc/config/yaml_node.hpp"

namespace rwbc::plant {
namespace {

using config::yaml::Bool;
using config::yaml::ExpectMap;
using config::yaml::ExpectSequence;
using config::yaml::Fail;
using config::yaml::Integer;
using config::yaml::Node;
using config::yaml::ReadFile;
using config::yaml::String;

double Range(const Node& n, double min = -std::numeric_limits<double>::infinity(),
             double max = std::numeric_limits<double>::infinity(), bool min_exclusive = false) {
  const double v = config::yaml::Number(n, "expected a finite number");
  if (v < min || (min_exclusive && v == min) || v > max) {
    std::ostringstream range;
    range << "expected a number";
    if (std::isfinite(min)) range << (min_exclusive ? " > " : " >= ") << min;
    if (std::isfinite(max)) range << (std::isfinite(min) ? " and <= " : " <= ") << max;
    Fail(n, range.str());
  }
  return v;
}

Eigen::Vector3d Vector3(const Node& n, double min = -std::numeric_limits<double>::infinity(),
                        bool min_exclusive = false) {
  if (!n.node.IsSequence() || n.node.size() != 3) Fail(n, "expected a list of 3 numbers");
  Eigen::Vector3d v;
  for (std::size_t i = 0; i < 3; ++i) {
    v[static_cast<Eigen::Index>(i)] =
        Range(n.Index(i), min, std::numeric_limits<double>::infinity(), min_exclusive);
  }
  return v;
}

YAML::Node LoadText(const std::string& text, const std::string& source) {
  return config::yaml::LoadDocument(text, source).node;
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
  if (n.Has("erp")) sim.erp = Range(n.Key("erp"), 0.0, 1.0);
  if (n.Has("cfm")) sim.cfm = Range(n.Key("cfm"), 0.0, 1.0);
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
    o.radius_m = Range(require("radius_m"), 0.0, 1e3, true);
    forbid("size_m");
    forbid("length_m");
  } else if (kind == "capsule") {
    o.shape = plant_sim::ShapeKind::kCapsule;
    o.radius_m = Range(require("radius_m"), 0.0, 1e3, true);
    o.length_m = Range(require("length_m"), 0.0, 1e3);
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

// Top-level keys of plant.yaml, each read by one of the section parsers below.
const std::initializer_list<std::string_view> kPlantKeys = {"robot_name",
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
                                                            "decoupled_joints"};

// Robot name, time step, solver, gravity, seed, floor.
void ParseGeneral(const Node& root, PlantProcessConfig& c) {
  plant_sim::PlantConfig& sim = c.sim;
  if (root.Has("robot_name")) c.robot_name = String(root.Key("robot_name"));
  if (root.Has("time_step_s")) sim.time_step_s = Range(root.Key("time_step_s"), 1e-5, 0.01);
  if (root.Has("solver")) ParseSolver(root.Key("solver"), sim);
  if (root.Has("gravity_m_per_s2")) sim.gravity_W = Vector3(root.Key("gravity_m_per_s2"));
  if (root.Has("seed")) {
    sim.seed = static_cast<std::uint32_t>(Integer(root.Key("seed"), 0, 0xFFFFFFFFLL));
  }
  if (root.Has("floor")) sim.floor = Bool(root.Key("floor"));
}

void ParseContacts(const Node& n, plant_sim::PlantConfig& sim) {
  ExpectMap(n, {"mu", "max_per_pair", "self_collision"});
  if (n.Has("mu")) sim.contact_mu = Range(n.Key("mu"), 0.0, 1e3);
  if (n.Has("max_per_pair")) {
    sim.max_contacts_per_pair = static_cast<int>(Integer(n.Key("max_per_pair"), 1, 64));
  }
  if (n.Has("self_collision")) sim.self_collision = Bool(n.Key("self_collision"));
}

// world_objects and initial_positions.
void ParseWorld(const Node& root, plant_sim::PlantConfig& sim) {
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
        sim.initial_positions.emplace_back(joint, Range(n.Key(joint)));
      }
    }
  }
}

// brake, position_servo_gain_per_s, coupling: settings of the joints model.yaml declared.
void ParseJointActuators(const Node& root, plant_sim::PlantConfig& sim) {
  if (root.Has("brake")) {
    const Node n = root.Key("brake");
    ExpectMap(n, {"torque_fraction"});
    if (n.Has("torque_fraction")) {
      sim.brake_torque_fraction = Range(n.Key("torque_fraction"), 0.0, 1.0, true);
    }
  }
  double servo_gain = 40.0;
  if (root.Has("position_servo_gain_per_s")) {
    servo_gain = Range(root.Key("position_servo_gain_per_s"), 0.0, 1e4, true);
  }
  for (auto& p : sim.position_joints) p.servo_gain_per_s = servo_gain;
  if (root.Has("coupling")) {
    const Node n = root.Key("coupling");
    ExpectMap(n, {"gain_per_s", "max_torque_nm"});
    if (n.Has("gain_per_s")) sim.coupling_gain_per_s = Range(n.Key("gain_per_s"), 0.0, 1e4);
    if (n.Has("max_torque_nm")) {
      sim.coupling_max_torque_nm = Range(n.Key("max_torque_nm"), 0.0, 1e9, true);
    }
  }
}

// wheel_modules: drive settings applied to every module model.yaml declared.
void ParseWheelModules(const Node& n, plant_sim::PlantConfig& sim) {
  ExpectMap(n, {"steering_rate_limit_rad_per_s", "wheel_speed_limit_m_per_s", "steering_gain_per_s",
                "steering_hysteresis_rad"});
  for (auto& m : sim.wheel_modules) {
    if (n.Has("steering_rate_limit_rad_per_s")) {
      m.steering_rate_limit_rad_per_s =
          Range(n.Key("steering_rate_limit_rad_per_s"), 0.0, 1e3, true);
    }
    if (n.Has("wheel_speed_limit_m_per_s")) {
      m.wheel_speed_limit_m_per_s = Range(n.Key("wheel_speed_limit_m_per_s"), 0.0, 1e3, true);
    }
    if (n.Has("steering_gain_per_s")) {
      m.steering_gain_per_s = Range(n.Key("steering_gain_per_s"), 0.0, 1e4, true);
    }
    if (n.Has("steering_hysteresis_rad")) {
      m.steering_hysteresis_rad = Range(n.Key("steering_hysteresis_rad"), 0.0, 3.2);
    }
  }
}

// tof_range_m, realtime, lockstep, publish: the process loop.
void ParseProcessLoop(const Node& root, PlantProcessConfig& c) {
  if (root.Has("tof_range_m")) c.tof_range_m = Range(root.Key("tof_range_m"), 0.0, 100.0);
  if (root.Has("realtime")) {
    const Node n = root.Key("realtime");
    ExpectMap(n, {"command_max_age_s"});
    if (n.Has("command_max_age_s")) {
      c.command_max_age_s = Range(n.Key("command_max_age_s"), 0.0, 10.0, true);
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
}

// decoupled_joints, ground_truth_links, log.
void ParseListsAndLog(const Node& root, PlantProcessConfig& c) {
  if (root.Has("decoupled_joints")) {
    const Node n = root.Key("decoupled_joints");
    if (!n.node.IsNull()) {
      ExpectSequence(n);
      for (std::size_t i = 0; i < n.node.size(); ++i) {
        c.sim.decoupled_joints.push_back(String(n.Index(i)));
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
      c.invalid_command_log_period_s = Range(n.Key("invalid_command_period_s"), 0.0, 3600.0);
    }
  }
}

// default_effort_limit, min_body_mass_kg, fallback_capsule_radius_m: repairs of the URDF.
void ParseUrdfDefaults(const Node& root, plant_sim::PlantConfig& sim) {
  if (root.Has("default_effort_limit")) {
    sim.default_effort_limit = Range(root.Key("default_effort_limit"), 0.0, 1e6, true);
  }
  if (root.Has("min_body_mass_kg")) {
    sim.min_body_mass_kg = Range(root.Key("min_body_mass_kg"), 0.0, 1e3, true);
  }
  if (root.Has("fallback_capsule_radius_m")) {
    sim.fallback_capsule_radius_m = Range(root.Key("fallback_capsule_radius_m"), 0.0, 1.0, true);
  }
}

// Reads the sections in a fixed order: of several errors, the first one met is reported.
void ParsePlant(const Node& root, PlantProcessConfig& c) {
  if (!root.node.IsDefined() || root.node.IsNull()) Fail(root, "expected a map (empty file?)");
  ExpectMap(root, kPlantKeys);
  ParseGeneral(root, c);
  if (root.Has("contacts")) ParseContacts(root.Key("contacts"), c.sim);
  ParseWorld(root, c.sim);
  ParseJointActuators(root, c.sim);
  if (root.Has("wheel_modules")) ParseWheelModules(root.Key("wheel_modules"), c.sim);
  ParseProcessLoop(root, c);
  ParseListsAndLog(root, c);
  ParseUrdfDefaults(root, c.sim);
}

// ------------------------------------------------------------------------------- model.yaml

// Only the keys the plant uses; the rest of model.yaml belongs to the controller.
// model.yaml through the one parser of both processes (rwbc::config); the plant takes the
// couplings, the position-controlled joints and the wheel modules.
}  // namespace

void ApplyModel(const config::ModelYaml& model, const std::string& source, PlantProcessConfig& c) {
  plant_sim::PlantConfig& sim = c.sim;
  for (const core::JointCoupling& jc : model.couplings) {
    plant_sim::Coupling coupling;
    coupling.joint = jc.joint;
    coupling.offset = jc.offset;
    for (const core::CouplingTerm& t : jc.terms)
      coupling.terms.emplace_back(t.source, t.multiplier);
    sim.couplings.push_back(coupling);
  }
  for (const std::string& joint : model.description.position_controlled_joints) {
    sim.position_joints.push_back({joint, 40.0});
  }
  const auto& wheels = model.description.base_wheels;
  if (wheels.size() > 8) {
    throw ConfigError(source + ": base_wheels: " + std::to_string(wheels.size()) +
                      " modules, expected at most 8 (MAX_WHEELS)");
  }
  for (const config::WheelModuleConfig& w : wheels) {
    plant_sim::WheelModule m;
    c.wheel_module_names.push_back(w.name);
    m.leg_joint = w.leg_joint;
    m.steer_joint = w.steer_joint;
    m.wheel_joint = w.wheel_joint;
    m.nominal_contact_xy_m = {w.nominal_xy_B.x(), w.nominal_xy_B.y()};
    m.wheel_radius_m = w.wheel_radius;
    sim.wheel_modules.push_back(m);
  }
  sim.base.x_joint = model.description.base_joints[0];
  sim.base.y_joint = model.description.base_joints[1];
  sim.base.theta_joint = model.description.base_joints[2];
}

PlantProcessConfig PlantFromModel(const std::string& model_yaml_path) {
  PlantProcessConfig c;
  ApplyModel(config::ParseModelYaml(ReadFile(model_yaml_path), model_yaml_path), model_yaml_path,
             c);
  return c;
}

PlantProcessConfig ParsePlantProcessConfig(const std::string& plant_yaml,
                                           const std::string& plant_source,
                                           const std::string& model_yaml,
                                           const std::string& model_source) {
  PlantProcessConfig c;
  // model.yaml first: plant.yaml's servo and wheel settings apply to what it declares.
  ApplyModel(config::ParseModelYaml(model_yaml, model_source), model_source, c);
  ParsePlant({LoadText(plant_yaml, plant_source), &plant_source, ""}, c);
  return c;
}

PlantProcessConfig LoadPlantProcessConfig(const std::string& plant_yaml_path,
                                          const std::string& model_yaml_path) {
  return ParsePlantProcessConfig(ReadFile(plant_yaml_path), plant_yaml_path,
                                 ReadFile(model_yaml_path), model_yaml_path);
}

}  // namespace rwbc::plant
