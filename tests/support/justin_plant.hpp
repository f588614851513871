#pragma once

// Justin's robot on a bare plant (model.yaml's couplings, position-controlled joints, wheel
// modules and base joints; no world, default physics), for tests that set up their own plant.
#include "justin_config.hpp"
#include "plant_yaml.hpp"
#include "rwbc/plant_sim/plant_config.hpp"

namespace rwbc_test {

inline rwbc::plant_sim::PlantConfig JustinPlantModel() {
  return rwbc::plant::PlantFromModel(kJustinModelYaml).sim;
}

}  // namespace rwbc_test
