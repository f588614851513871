#include "rwbc/service/config.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <sstream>
#include <string_view>
#include <utility>

#include "rwbc/config/yaml_node.hpp"
#include "rwbc/core/controller/task_table.hpp"
#include "rwbc/dds/topic_name.hpp"

namespace rwbc::service {
namespace {

using config::yaml::Fail;
using config::yaml::Node;

void RejectUnknownKeys(const Node& n, std::initializer_list<std::string_view> known) {
  config::yaml::ExpectMap(n, known);
}

double Finite(const Node& n) { return config::yaml::Number(n, "expected a finite number"); }

/// \return \p n as an integer in [lo, hi]; else fails with "expected an integer in [lo, hi]"
/// and \p note.
int IntegerIn(const Node& n, int lo, int hi, const std::string& note = "") {
  const double value = Finite(n);
  if (value < lo || value > hi || value != std::floor(value)) {
    Fail(n,
         "expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]" + note);
  }
  return static_cast<int>(value);
}

void ReadPositive(const Node& parent, const std::string& key, double& value) {
  if (!parent.Has(key)) return;
  const Node n = parent.Key(key);
  const double v = Finite(n);
  if (!(v > 0.0)) Fail(n, "expected a number > 0");
  value = v;
}

/// A number in [lo, hi]; \p note says why the bounds are what they are.
void ReadInRange(const Node& parent, const std::string& key, double lo, double hi,
                 const std::string& note, double& value) {
  if (!parent.Has(key)) return;
  const Node n = parent.Key(key);
  const double v = Finite(n);
  if (!(v >= lo && v <= hi)) {
    std::ostringstream s;
    s << "expected a number in [" << lo << ", " << hi << "]" << note;
    Fail(n, s.str());
  }
  value = v;
}

void ReadNonNegative(const Node& parent, const std::string& key, double& value) {
  if (!parent.Has(key)) return;
  const Node n = parent.Key(key);
  const double v = Finite(n);
  if (v < 0.0) Fail(n, "expected a number >= 0");
  value = v;
}

void ReadBool(const Node& parent, const std::string& key, bool& value) {
  if (!parent.Has(key)) return;
  const Node n = parent.Key(key);
  value = config::yaml::Bool(n);
}

void ReadString(const Node& parent, const std::string& key, std::string& value) {
  if (!parent.Has(key)) return;
  const Node n = parent.Key(key);
  if (!n.node.IsScalar()) Fail(n, "expected a string");
  value = n.node.Scalar();
}

Node LoadYaml(const std::string& path) {
  Node root = config::yaml::LoadDocument(config::yaml::ReadFile(path), path);
  return root;
}

void CollectParameters(const Node& n, core::ParameterSet& set) {
  if (n.node.IsMap()) {
    for (const auto& entry : n.node) {
      CollectParameters(n.Key(entry.first.as<std::string>()), set);
    }
    return;
  }
  if (n.path.empty()) Fail(n, "expected a map of parameter sections");
  const double value = Finite(n);
  if (!core::FindParameter(n.path)) {
    Fail(n, "unknown parameter '" + n.path + "' (see rwbc/core/common/params.hpp for the names)");
  }
  if (const auto error = core::SetByName(set, n.path, value)) Fail(n, error->reason);
}

void ReadRates(const Node& r, ServiceConfig& config) {
  RejectUnknownKeys(r, {"state_hz", "diagnostics_hz", "status_hz"});
  // From once a minute to every step of a 1 kHz loop (and beyond: faster is every step).
  const std::string why =
      " (Hz; slower than 1/60 Hz would overflow the period, faster than "
      "the control rate publishes every step)";
  ReadInRange(r, "state_hz", 1.0 / 60.0, 1e4, why, config.state_rate_hz);
  ReadInRange(r, "diagnostics_hz", 1.0 / 60.0, 1e4, why, config.diagnostics_rate_hz);
  ReadInRange(r, "status_hz", 1.0 / 60.0, 1e4, why, config.status_rate_hz);
}

void ReadWatchdog(const Node& w, ServiceConfig& config) {
  RejectUnknownKeys(w, {"timeout_ms", "resume_on_recovery"});
  double ms = config.watchdog_timeout_s * 1e3;
  // As the command line's --watchdog-ms. The control thread looks every 2 ms, so a shorter
  // limit would trip between two samples of a 1 kHz plant.
  ReadInRange(w, "timeout_ms", 2.0, 60000.0, " (ms; as --watchdog-ms)", ms);
  config.watchdog_timeout_s = ms * 1e-3;
  ReadBool(w, "resume_on_recovery", config.resume_on_recovery);
}

void ReadControlThread(const Node& t, ServiceConfig& config) {
  RejectUnknownKeys(t, {"priority"});
  if (t.Has("priority")) {
    config.control_thread_priority =
        IntegerIn(t.Key("priority"), 0, 99, " (0: the default scheduler)");
  }
}

void ReadRamps(const Node& r, ServiceConfig& config) {
  RejectUnknownKeys(r, {"mode_s", "task_s", "max_gain_s"});
  // A stiffness or weight ramp shorter than 0.05 s (50 steps at 1 kHz) is a step: the springs'
  // stored energy would be released (mode) or a task's torque switched (task) at once.
  const std::string step = " (a shorter ramp is a torque step)";
  ReadInRange(r, "mode_s", 0.05, 60.0, step, config.mode_ramp_s);
  ReadInRange(r, "task_s", 0.05, 60.0, step, config.task_ramp_s);
  ReadNonNegative(r, "max_gain_s", config.max_gain_ramp_s);
}

void ReadGoals(const Node& g, ServiceConfig& config) {
  RejectUnknownKeys(g, {"max_distance_m", "max_base_distance_m", "reach_frame", "min_duration_s",
                        "max_duration_s", "position_tolerance_m", "orientation_tolerance_rad",
                        "joint_tolerance_rad", "settle_timeout_s", "base_correction_s"});
  GoalLimits& l = config.goals;
  ReadPositive(g, "max_distance_m", l.max_distance_m);
  ReadPositive(g, "max_base_distance_m", l.max_base_distance_m);
  ReadString(g, "reach_frame", l.reach_frame);
  ReadPositive(g, "min_duration_s", l.min_duration_s);
  ReadPositive(g, "max_duration_s", l.max_duration_s);
  ReadPositive(g, "position_tolerance_m", l.position_tolerance_m);
  ReadPositive(g, "orientation_tolerance_rad", l.orientation_tolerance_rad);
  ReadPositive(g, "joint_tolerance_rad", l.joint_tolerance_rad);
  ReadNonNegative(g, "settle_timeout_s", l.settle_timeout_s);
  ReadInRange(g, "base_correction_s", 0.05, 60.0, "", l.base_correction_s);
  if (l.min_duration_s > l.max_duration_s) {
    Fail(g.Key("min_duration_s"),
         "expected <= goals.max_duration_s = " + std::to_string(l.max_duration_s));
  }
}

void ReadGaze(const Node& g, ServiceConfig& config) {
  RejectUnknownKeys(g, {"joints", "frame", "eye_m", "direction", "tolerance_rad"});
  GazeConfig& gaze = config.gaze;
  if (g.Has("joints")) {
    const Node j = g.Key("joints");
    if (!j.node.IsSequence() || j.node.size() != 2) Fail(j, "expected [pan_joint, tilt_joint]");
    for (std::size_t i = 0; i < 2; ++i) {
      if (!j.node[i].IsScalar()) Fail(j, "expected two joint names");
      gaze.joints[i] = j.node[i].Scalar();
    }
  }
  ReadString(g, "frame", gaze.frame);
  const auto read_vector = [&](const std::string& key, Eigen::Vector3d& v) {
    if (!g.Has(key)) return;
    const Node n = g.Key(key);
    if (!n.node.IsSequence() || n.node.size() != 3) Fail(n, "expected [x, y, z]");
    for (std::size_t i = 0; i < 3; ++i) {
      v(static_cast<Eigen::Index>(i)) =
          Finite(Node{n.node[i], n.file, n.path + "[" + std::to_string(i) + "]"});
    }
  };
  read_vector("eye_m", gaze.eye_F);
  read_vector("direction", gaze.direction_F);
  if (!(gaze.direction_F.norm() > 1e-9)) Fail(g.Key("direction"), "expected a non-zero vector");
  ReadPositive(g, "tolerance_rad", gaze.tolerance_rad);
}

void ReadObstacles(const Node& o, ServiceConfig& config) {
  RejectUnknownKeys(o, {"use_plant_sensing"});
  ReadBool(o, "use_plant_sensing", config.use_plant_obstacles);
}

void ReadHierarchy(const Node& h, ServiceConfig& config) {
  RejectUnknownKeys(
      h, {"projector", "limits_above_tcp", "manipulability_constraint", "torso_on_upper_body",
          "hold_posture", "nullspace_velocity_damping", "energy_tank"});
  HierarchyConfig& c = config.hierarchy;
  if (h.Has("projector")) {
    const Node n = h.Key("projector");
    const std::string kind = n.node.IsScalar() ? n.node.Scalar() : std::string();
    if (kind == "dynamically_consistent") {
      c.projector = core::ProjectorType::kDynamicallyConsistent;
    } else if (kind == "static") {
      c.projector = core::ProjectorType::kStatic;
    } else if (kind == "none") {
      c.projector = core::ProjectorType::kNone;
    } else {
      Fail(n, "expected dynamically_consistent, static or none");
    }
  }
  ReadBool(h, "limits_above_tcp", c.limits_above_tcp);
  ReadBool(h, "manipulability_constraint", c.manipulability_constraint);
  ReadBool(h, "torso_on_upper_body", c.torso_on_upper_body);
  ReadBool(h, "hold_posture", c.hold_posture);
  ReadBool(h, "nullspace_velocity_damping", c.nullspace_velocity_damping);
  ReadBool(h, "energy_tank", c.energy_tank);
  if (c.energy_tank && c.nullspace_velocity_damping) {
    Fail(h.Key("energy_tank"), "energy_tank and nullspace_velocity_damping exclude each other");
  }
}

}  // namespace

ServiceConfig LoadServiceConfig(const std::string& path) {
  ServiceConfig config;
  config.source = path;
  Node root = LoadYaml(path);
  root.file = &path;
  RejectUnknownKeys(
      root, {"robot_namespace", "domain", "urdf", "model", "collision", "controller", "rates",
             "watchdog", "goals", "ramps", "gaze", "obstacles", "hierarchy", "control_thread"});
  const std::filesystem::path base = std::filesystem::path(path).parent_path();
  config.urdf_path = config::yaml::FilePath(root, "urdf", base);
  config.model_path = config::yaml::FilePath(root, "model", base);
  config.collision_path = config::yaml::FilePath(root, "collision", base);
  config.controller_path = config::yaml::FilePath(root, "controller", base);
  ReadString(root, "robot_namespace", config.robot_namespace);
  if (const std::string why = dds::ValidateNamespace(config.robot_namespace); !why.empty()) {
    Fail(root.Key("robot_namespace"), why);
  }
  if (root.Has("domain")) {
    config.domain_id = static_cast<std::uint32_t>(IntegerIn(root.Key("domain"), 0, 232));
  }
  using Reader = void (*)(const Node&, ServiceConfig&);
  constexpr std::pair<const char*, Reader> kSections[] = {{"rates", ReadRates},
                                                          {"watchdog", ReadWatchdog},
                                                          {"control_thread", ReadControlThread},
                                                          {"ramps", ReadRamps},
                                                          {"goals", ReadGoals},
                                                          {"gaze", ReadGaze},
                                                          {"obstacles", ReadObstacles},
                                                          {"hierarchy", ReadHierarchy}};
  for (const auto& [key, read] : kSections) {
    if (root.Has(key)) read(root.Key(key), config);
  }
  return config;
}

core::ParameterSet ParseControllerParameters(const std::string& yaml_text,
                                             const std::string& source) {
  Node root = config::yaml::LoadDocument(yaml_text, source);
  root.file = &source;
  core::ParameterSet set = core::ParameterSet::Defaults();
  if (!root.node.IsMap()) Fail(root, "expected a map of parameter sections");
  CollectParameters(root, set);
  if (const auto error = core::Validate(set)) {
    throw ServiceConfigError(source + ": " + error->field + ": " + error->reason);
  }
  return set;
}

core::ParameterSet LoadControllerParameters(const std::string& path) {
  return ParseControllerParameters(config::yaml::ReadFile(path), path);
}

}  // namespace rwbc::service
