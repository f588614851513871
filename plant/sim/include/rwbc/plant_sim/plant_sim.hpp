#pragma once
/// \file
/// The ODE backend of Plant: a robot built from URDF, with the actuators and sensors of the
/// real hardware. No DDS, no YAML, no controller.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "rwbc/plant_sim/plant.hpp"
#include "rwbc/plant_sim/plant_config.hpp"

namespace rwbc::plant_sim {

/// The simulated robot. Builds an ODE world from URDF: one ODE body per group of links rigidly
/// attached to each other (fixed joints merged, body frame at the merged centre of mass, axes of
/// the first link), hinges for revolute/continuous, sliders for prismatic joints, URDF limits as
/// ODE stops. The root link is welded to the world; a mobile base is three virtual joints
/// (x, y sliders, θ hinge) velocity-driven by ODE motors to the platform velocity that fits the
/// simulated steered wheels.
///
/// Couplings must be of the form of Justin's torso: the coupled joint and its sources are
/// parallel hinges forming a chain, multipliers ∓1 so that the relative rotation across the
/// chain is constant; the plant holds it with an ODE angular motor (a rigid mechanism, whose
/// constraint torque acts as Aᵀλ). Commanded torques on coupled joints are ignored.
///
/// Collisions: URDF <collision> boxes, spheres, cylinders; links without any get a fallback
/// capsule (PlantConfig::fallback_capsule_radius_m); meshes are ignored. Pairs on the same
/// body, on bodies joined by a joint, and pairs already touching in the initial pose are not
/// checked; platform, wheel modules and virtual links do not touch the floor (the base is
/// carried by the virtual joints).
class PlantSim final : public Plant {
 public:
  /// Builds from a URDF file. Throws PlantError naming the bad link, joint or config entry.
  static std::unique_ptr<PlantSim> FromUrdfFile(const std::string& path,
                                                const PlantConfig& config = {});
  /// Builds from URDF text. Throws PlantError naming the bad link, joint or config entry.
  PlantSim(const std::string& urdf_xml, const PlantConfig& config = {});
  ~PlantSim() override;
  PlantSim(const PlantSim&) = delete;
  PlantSim& operator=(const PlantSim&) = delete;
  PlantSim(PlantSim&&) = delete;
  PlantSim& operator=(PlantSim&&) = delete;

  StepStatus Step(const ActuatorInput& input) override;
  [[nodiscard]] ActuatorInput ZeroInput() const override;
  void ApplyDisturbance(const Disturbance& disturbance) override;
  [[nodiscard]] const SensorReadout& sensors() const override { return sensors_; }
  [[nodiscard]] const GroundTruth& ground_truth() const override { return truth_; }
  [[nodiscard]] std::vector<Obstacle> ObstaclesInRange(double range_m) const override;
  [[nodiscard]] const std::vector<std::string>& joint_names() const override {
    return joint_names_;
  }
  [[nodiscard]] JointKind joint_kind(int j) const override { return joint_kinds_[j]; }
  [[nodiscard]] Eigen::Isometry3d LinkPose(std::string_view link) const override;
  [[nodiscard]] const RobotConfig& hardware() const override { return config_; }
  [[nodiscard]] const WorldConfig& world() const override { return config_; }
  [[nodiscard]] const std::vector<std::string>& warnings() const override { return warnings_; }
  /// The whole configuration, ODE settings included.
  [[nodiscard]] const PlantConfig& config() const { return config_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  PlantConfig config_;
  std::vector<std::string> joint_names_;
  std::vector<JointKind> joint_kinds_;
  std::vector<std::string> warnings_;
  SensorReadout sensors_;
  GroundTruth truth_;
};

}  // namespace rwbc::plant_sim
