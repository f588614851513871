#pragma once
/// \file
/// plant.yaml (+ the parts of model.yaml the plant needs) → the typed configuration of the
/// rwbc-plant process. Read once at start; every error names the file, the key path, the value
/// and what was expected, e.g. `plant.yaml: solver.iterations = -3: expected an integer >= 1`.

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "rwbc/config/config_error.hpp"
#include "rwbc/config/robot_config.hpp"
#include "rwbc/plant_sim/plant_config.hpp"

namespace rwbc::plant {

/// Thrown for unreadable, malformed or invalid configuration (the one configuration error type).
using ConfigError = config::ConfigError;

/// Everything the plant process reads from its YAML files.
struct PlantProcessConfig {
  /// The simulation: plant.yaml's physics and world plus model.yaml's couplings, position
  /// joints and wheel modules.
  plant_sim::PlantConfig sim;
  std::string robot_name{"robot"};
  /// Wheel module names from model.yaml (`base_wheels[i].name`), order of every per-wheel field.
  std::vector<std::string> wheel_module_names;
  double tof_range_m{2.0};                ///< world objects this close to the base are published
  double command_max_age_s{0.02};         ///< real-time: older commands brake the plant
  std::int64_t lockstep_timeout_ms{100};  ///< lock-step: no command this long → brake, step
  /// Lock-step: poll for the command this long (yielding the CPU between polls) before blocking
  /// on the condition variable, which saves a thread wake-up per step. 0 = block at once.
  std::int64_t lockstep_spin_us{0};
  std::int64_t obstacles_every_steps{100};      ///< publication decimation of plant/obstacles
  std::int64_t ground_truth_every_steps{10};    ///< ... of plant/ground_truth
  std::int64_t contacts_every_steps{10};        ///< ... of plant/contacts
  std::vector<std::string> ground_truth_links;  ///< link poses on plant/ground_truth
  double invalid_command_log_period_s{1.0};     ///< rate limit of "command rejected" logs
};

/// The plant's part of model.yaml (couplings, position-controlled joints, wheel modules, base
/// joints) applied to \p c. \throws ConfigError naming the file.
void ApplyModel(const config::ModelYaml& model, const std::string& source, PlantProcessConfig& c);

/// The robot of \p model_yaml_path on an otherwise default plant (no world, default physics):
/// what a test builds its own plant from.
PlantProcessConfig PlantFromModel(const std::string& model_yaml_path);

/// Reads \p plant_yaml_path and \p model_yaml_path. Unknown keys of plant.yaml are errors;
/// model.yaml keys the plant does not use are skipped (the controller reads them).
/// \throws ConfigError naming the file, key path, value and expectation.
PlantProcessConfig LoadPlantProcessConfig(const std::string& plant_yaml_path,
                                          const std::string& model_yaml_path);

/// As LoadPlantProcessConfig, from YAML text; \p plant_source and \p model_source name the texts
/// in messages.
PlantProcessConfig ParsePlantProcessConfig(const std::string& plant_yaml,
                                           const std::string& plant_source,
                                           const std::string& model_yaml,
                                           const std::string& model_source);

}  // namespace rwbc::plant
