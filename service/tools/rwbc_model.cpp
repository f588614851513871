// rwbc-model: load a URDF with rwbc's model and print what the controller sees; with --json
// write FK of every frame, M(q) and g(q) at a given q so other tools can cross-check them.
// `rwbc-model init URDF --out DIR --tcp NAME=FRAME ...` writes a starter robot package
// (model_init.hpp).

#include <CLI/CLI.hpp>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>

#include "model_init.hpp"
#include "rwbc/config/robot_config.hpp"
#include "rwbc/core/collision/collision.hpp"
#include "rwbc/core/model/algorithms.hpp"
#include "rwbc/core/model/model.hpp"

namespace {

const char* TypeName(rwbc::core::JointType t) {
  switch (t) {
    case rwbc::core::JointType::kRevolute:
      return "revolute";
    case rwbc::core::JointType::kContinuous:
      return "continuous";
    case rwbc::core::JointType::kPrismatic:
      return "prismatic";
    case rwbc::core::JointType::kFixed:
      return "fixed";
  }
  return "?";
}

std::vector<double> Row(const Eigen::Ref<const Eigen::MatrixXd>& m, int i) {
  std::vector<double> r(static_cast<std::size_t>(m.cols()));
  for (int j = 0; j < m.cols(); ++j) r[static_cast<std::size_t>(j)] = m(i, j);
  return r;
}

/// "JOINT=SRC:MULT[,SRC:MULT...]" as a coupling. \return the problem, or "" (then \p out is set).
std::string ParseCoupling(const std::string& c, rwbc::core::JointCoupling& out) {
  const auto eq = c.find('=');
  if (eq == std::string::npos) {
    return "--couple '" + c + "': expected JOINT=SRC:MULT[,SRC:MULT...]";
  }
  out = rwbc::core::JointCoupling{c.substr(0, eq), {}, 0.0};
  std::stringstream terms(c.substr(eq + 1));
  std::string term;
  while (std::getline(terms, term, ',')) {
    const auto colon = term.find(':');
    try {
      if (colon == std::string::npos) throw std::invalid_argument("no ':'");
      out.terms.push_back({term.substr(0, colon), std::stod(term.substr(colon + 1))});
    } catch (const std::exception&) {
      return "--couple term '" + term + "': expected SRC:MULT";
    }
  }
  return "";
}

void PrintJson(const rwbc::core::Model& model, const rwbc::core::Workspace& ws,
               const Eigen::VectorXd& q, const Eigen::MatrixXd& M, const Eigen::VectorXd& g) {
  nlohmann::json out;
  out["robot"] = model.robot_name();
  out["dof"] = model.nv();
  out["coordinates"] = model.coordinate_names();
  out["q"] = std::vector<double>(q.data(), q.data() + q.size());
  out["total_mass_kg"] = model.total_mass();
  nlohmann::json frames = nlohmann::json::object();
  for (int f = 0; f < model.num_frames(); ++f) {
    const Eigen::Isometry3d& X = ws.X_WF[f];
    const Eigen::Quaterniond quat(X.linear());
    frames[model.frame(f).name] = {
        {"position_m", {X.translation().x(), X.translation().y(), X.translation().z()}},
        {"quaternion_xyzw", {quat.x(), quat.y(), quat.z(), quat.w()}}};
  }
  out["frames"] = frames;
  nlohmann::json m = nlohmann::json::array();
  for (int i = 0; i < model.nv(); ++i) m.push_back(Row(M, i));
  out["mass_matrix"] = m;
  out["gravity_torques"] = std::vector<double>(g.data(), g.data() + g.size());
  std::cout << std::setprecision(17) << out.dump(2) << "\n";
}

void PrintJoints(const rwbc::core::Model& model, const rwbc::core::ModelOptions& options) {
  std::cout << "robot " << model.robot_name() << ": " << model.nv() << " DOF, "
            << model.num_bodies() << " bodies, " << model.num_frames() << " frames, total mass "
            << std::fixed << std::setprecision(3) << model.total_mass() << " kg\n\n";
  std::cout << std::left << std::setw(4) << "#" << std::setw(34) << "joint" << std::setw(12)
            << "type" << std::right << std::setw(10) << "lower" << std::setw(10) << "upper"
            << std::setw(10) << "vel" << std::setw(10) << "effort"
            << "\n";
  for (int k = 0; k < model.nv(); ++k) {
    std::cout << std::left << std::setw(4) << k << std::setw(34) << model.coordinate_names()[k]
              << std::setw(12) << TypeName(model.coordinate_type(k)) << std::right
              << std::setprecision(3) << std::setw(10) << model.lower_limits()(k) << std::setw(10)
              << model.upper_limits()(k) << std::setw(10) << model.velocity_limits()(k)
              << std::setw(10) << model.effort_limits()(k) << "\n";
  }
  std::cout << "\ncoupled or locked joints:";
  bool any = false;
  for (int b = 1; b < model.num_bodies(); ++b) {
    const auto& terms = model.tree_terms(b);
    if (terms.size() == 1 && terms[0].multiplier == 1.0 && model.tree_offset(b) == 0.0) continue;
    any = true;
    std::cout << "\n  " << model.tree_joint_name(b) << " = " << model.tree_offset(b);
    for (const auto& t : terms) {
      std::cout << " + " << t.multiplier << " * " << model.coordinate_names()[t.coordinate];
    }
  }
  for (const auto& l : options.locked_joints) {
    any = true;
    std::cout << "\n  " << l.joint << " locked at " << l.position;
  }
  std::cout << (any ? "\n" : " none\n");
}

void PrintFrames(const rwbc::core::Model& model, const rwbc::core::Workspace& ws) {
  std::cout << "\nframes at q (world position, m):\n";
  for (int f = 0; f < model.num_frames(); ++f) {
    const Eigen::Vector3d p = ws.X_WF[f].translation();
    std::cout << "  " << std::left << std::setw(40) << model.frame(f).name << std::right
              << std::setw(9) << p.x() << std::setw(9) << p.y() << std::setw(9) << p.z() << "\n";
  }
}

/// A summary of collision.yaml \p path and the candidate hull pairs closer than the activation
/// distance at the configuration of \p ws.
void PrintCollision(const rwbc::core::Model& model, const rwbc::core::Workspace& ws,
                    const std::string& path) {
  const rwbc::core::CollisionModel collision = rwbc::config::LoadCollisionModel(path, model);
  std::cout << "\ncollision model: " << collision.hulls.size() << " sphere-swept hulls, "
            << collision.CandidatePairs().size() << " candidate pairs, activation distance "
            << collision.activation_distance << " m\n";
  rwbc::core::HullSet hulls(model, collision);
  hulls.Update(ws);
  std::cout << "candidate pairs within " << collision.activation_distance << " m at q:";
  bool any = false;
  for (const auto& [a, b] : collision.CandidatePairs()) {
    const double d = hulls.Distance(a, b).distance;
    if (d >= collision.activation_distance) continue;
    std::cout << "\n  " << hulls.name(a) << " - " << hulls.name(b) << ": " << d << " m";
    any = true;
  }
  std::cout << (any ? "\n" : " none\n");
}

int RunInit(int argc, char** argv) {
  CLI::App app{
      "Write a starter robot package for URDF into DIR: service.yaml, model.yaml, "
      "collision.yaml, controller.yaml, plant.yaml, each derived value with a comment saying "
      "how it was derived (docs/robots.md). The controller has two TCP slots, named right and "
      "left: give one or two --tcp, with those names.",
      "rwbc-model init"};
  rwbc::tools::InitOptions options;
  std::string out;
  std::vector<std::string> tcps;
  app.add_option("urdf", options.urdf,
                 "URDF file; ${NAME} is the environment variable NAME (kept in service.yaml)")
      ->required();
  app.add_option("--out", out, "package folder to write (created)")->required();
  app.add_option("--tcp", tcps,
                 "NAME=FRAME: a TCP (NAME right or left; at most 2) at URDF link "
                 "FRAME; its arm reaches up to the first branching body")
      ->required();
  app.add_option("--activation-distance", options.activation_distance,
                 "m, self-collision d0 the excluded pairs are sampled against (written to "
                 "controller.yaml when not the default)")
      ->check(CLI::Range(0.01, 0.5))
      ->capture_default_str();
  app.add_option("--samples", options.samples,
                 "random configurations for the excluded pairs and m0")
      ->check(CLI::Range(10, 1000000));
  CLI11_PARSE(app, argc, argv);
  for (const std::string& t : tcps) {
    rwbc::tools::InitTcp tcp;
    if (const std::string why = rwbc::tools::ParseTcpOption(t, tcp); !why.empty()) {
      std::cerr << "rwbc-model init: " << why << "\n";
      return 2;
    }
    options.tcps.push_back(tcp);
  }
  try {
    const rwbc::tools::StarterPackage p = rwbc::tools::DeriveStarterPackage(options);
    rwbc::tools::WriteStarterPackage(p, out);
    std::cout << rwbc::tools::Summary(p) << "wrote " << out
              << "/{service,model,collision,controller,plant}.yaml\n";
  } catch (const std::exception& e) {
    std::cerr << "rwbc-model init: " << e.what() << "\n";
    return 1;
  }
  return 0;
}

int RunShow(int argc, char** argv) {
  CLI::App app{
      "Inspect a URDF with rwbc's rigid-body model (rwbc-model init --help: write a "
      "starter robot package)"};
  std::string urdf;
  std::vector<double> q_values;
  std::vector<std::string> locked;
  std::vector<std::string> couplings;
  bool json = false;
  bool independent_mimic = false;
  app.add_option("urdf", urdf, "URDF file")->required()->check(CLI::ExistingFile);
  app.add_option("--q", q_values, "joint positions, one per coordinate (default: zeros)");
  app.add_option("--lock", locked, "treat this joint as fixed at 0 (repeatable)");
  app.add_option("--couple", couplings,
                 "JOINT=SRC:MULT[,SRC:MULT...] linear coupling, e.g. "
                 "j4=j2:-1,j3:-1 (repeatable)");
  std::string model_yaml;
  std::string collision_yaml;
  app.add_option("--model", model_yaml,
                 "model.yaml: the controller's couplings and locked joints (as rwbc-service)")
      ->check(CLI::ExistingFile);
  app.add_option("--collision", collision_yaml, "collision.yaml: load and summarise the hulls")
      ->check(CLI::ExistingFile);
  app.add_flag("--independent-mimic", independent_mimic, "treat URDF mimic joints as independent");
  app.add_flag("--json", json, "print FK of every frame, M(q) and g(q) as JSON");
  CLI11_PARSE(app, argc, argv);

  rwbc::core::ModelOptions options;
  try {
    if (!model_yaml.empty()) options = rwbc::config::LoadModelOptions(model_yaml, true);
  } catch (const std::exception& e) {
    std::cerr << "rwbc-model: " << e.what() << "\n";
    return 1;
  }
  if (independent_mimic) options.mimic = rwbc::core::MimicMode::kIndependent;
  for (const std::string& l : locked) options.locked_joints.push_back({l, 0.0});
  for (const std::string& c : couplings) {
    rwbc::core::JointCoupling coupling;
    if (const std::string why = ParseCoupling(c, coupling); !why.empty()) {
      std::cerr << "rwbc-model: " << why << "\n";
      return 2;
    }
    options.couplings.push_back(coupling);
  }

  try {
    const rwbc::core::Model model = rwbc::core::Model::FromUrdfFile(urdf, options);
    Eigen::VectorXd q = Eigen::VectorXd::Zero(model.nv());
    if (!q_values.empty()) {
      if (static_cast<int>(q_values.size()) != model.nv()) {
        std::cerr << "rwbc-model: --q has " << q_values.size() << " values, the model has "
                  << model.nv() << " coordinates\n";
        return 2;
      }
      for (int k = 0; k < model.nv(); ++k) q(k) = q_values[static_cast<std::size_t>(k)];
    }
    rwbc::core::Workspace ws(model);
    rwbc::core::ForwardKinematics(model, ws, q);
    const Eigen::MatrixXd& M = rwbc::core::ComputeMassMatrix(model, ws);
    const Eigen::VectorXd g = rwbc::core::ComputeGravity(model, ws);
    if (json) {
      PrintJson(model, ws, q, M, g);
      return 0;
    }
    PrintJoints(model, options);
    PrintFrames(model, ws);
    if (!collision_yaml.empty()) PrintCollision(model, ws, collision_yaml);
    std::cout << "\n|g(q)| = " << g.norm() << " Nm, trace M(q) = " << M.trace() << "\n";
    for (const std::string& w : model.warnings()) std::cout << "warning: " << w << "\n";
  } catch (const std::exception& e) {
    std::cerr << "rwbc-model: " << e.what() << "\n";
    return 1;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    if (argc > 1 && std::string(argv[1]) == "init") return RunInit(argc - 1, argv + 1);
    if (argc > 1 && std::string(argv[1]) == "show") return RunShow(argc - 1, argv + 1);
    return RunShow(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "rwbc-model: " << e.what() << "\n";
    return 1;
  }
}
