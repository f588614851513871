// The one place that chooses the physics engine behind Plant: a second backend is added here
// (and selected by its own configuration), not in the bridge, the plant process or the tests.
#include "rwbc/plant_sim/plant.hpp"
#include "rwbc/plant_sim/plant_sim.hpp"

namespace rwbc::plant_sim {

std::unique_ptr<Plant> MakePlant(const std::string& urdf_xml, const PlantConfig& config) {
  return std::make_unique<PlantSim>(urdf_xml, config);
}

std::unique_ptr<Plant> LoadPlant(const std::string& urdf_path, const PlantConfig& config) {
  return PlantSim::FromUrdfFile(urdf_path, config);
}

}  // namespace rwbc::plant_sim
