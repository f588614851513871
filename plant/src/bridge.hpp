#pragma once
/// \file
/// Conversions between the hardware messages (rwbc::SensorState, rwbc::ActuatorCommand) and the
/// simulation (rwbc::plant_sim). Free functions, no DDS: the plant loop calls them.
///
/// Joint order of every joint sequence on the plant's topics: the *actuated upper-body joints*,
/// i.e. the Plant's movable joints of kind kTorque or kPosition, in URDF text order. Left out:
/// the virtual base joints (reported as base_odometry / base_twist), the wheel-module joints
/// (legs, steering, wheels; reported in the per-wheel fields, in model.yaml's base_wheels order)
/// and coupled joints (a URDF mimic, a model.yaml coupling: they follow their sources
/// mechanically). The names are published on the latched `rwbc/plant/description`.

#include <cstdint>
#include <string>
#include <vector>

#include "rwbc.h"  // generated from idl/rwbc.idl
#include "rwbc/plant_sim/plant.hpp"

namespace rwbc::plant {

/// The plant's published joint order, resolved once at start.
struct JointMap {
  std::vector<std::string> names;      ///< published joint i
  std::vector<rwbc::JointMode> modes;  ///< the only mode joint i accepts
  std::vector<int> plant_index;        ///< published joint i → Plant joint index
  std::vector<int> servo_index;      ///< published joint i → ActuatorInput::position index, or -1
  std::vector<int> leg_plant_index;  ///< wheel module m → Plant index of its leg joint, or -1

  /// Builds the map of \p sim (see the file comment for the order).
  /// \throws std::runtime_error if the robot exceeds the IDL bounds (joints, wheels, name length).
  static JointMap FromPlant(const plant_sim::Plant& sim);
  [[nodiscard]] std::size_t size() const { return names.size(); }
};

/// Checks \p command against \p map and writes it into \p input (sized by Plant::ZeroInput();
/// entries of joints that are not in the map keep their values). A command with `brake` set is
/// valid whatever its sequences hold. Allocation-free once \p input is sized.
/// \return "" if applied, else the first problem: field, index, joint name and value, e.g.
///   "torques_nm[3] (<joint name>) is nan" or "torques_nm has 12 entries, expected 43".
std::string CommandToInput(const rwbc::ActuatorCommand& command, const JointMap& map,
                           plant_sim::ActuatorInput& input);

/// Fills \p out (not its header) from the sim's sensors after the last step.
void FillSensorState(const plant_sim::Plant& sim, const JointMap& map, rwbc::SensorState& out);

/// Fills \p out (not its header) from the sim's ground truth; \p links are poses to include.
void FillGroundTruth(const plant_sim::Plant& sim, const std::vector<std::string>& links,
                     rwbc::PlantGroundTruth& out);

/// Fills \p out (not its header) with the contacts of the last step (at most MAX_CONTACTS).
/// Contacts with static geometry name link_b "world". wrench_on_a is not measured (zero).
void FillContacts(const plant_sim::Plant& sim, rwbc::ContactArray& out);

/// Fills \p out (not its header) with the world objects within \p range_m of the base (the
/// simulated time-of-flight sensors), frame "world"; ids are the objects' indices in plant.yaml.
void FillObstacles(const plant_sim::Plant& sim, double range_m, rwbc::ObstacleArray& out);

/// Converts a Disturbance message. \return "" or the problem (the sim checks the link).
std::string ToSimDisturbance(const rwbc::Disturbance& msg, plant_sim::Disturbance& out);

}  // namespace rwbc::plant
