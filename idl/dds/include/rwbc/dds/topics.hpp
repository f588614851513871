#pragma once

#include <string_view>

#include "rwbc.h"  // generated from idl/rwbc.idl
#include "rwbc/dds/checked_type.hpp"
#include "rwbc/dds/qos.hpp"
#include "rwbcPubSubTypes.h"

/// Topic suffixes of docs/api.md's table (pass them to TopicName) and the C++ type of each topic.
namespace rwbc::dds::topics {

inline constexpr std::string_view kPlantSensors = "plant/sensors";           ///< SensorState
inline constexpr std::string_view kPlantCommand = "plant/command";           ///< ActuatorCommand
inline constexpr std::string_view kPlantDisturbance = "plant/disturbance";   ///< Disturbance
inline constexpr std::string_view kPlantObstacles = "plant/obstacles";       ///< ObstacleArray
inline constexpr std::string_view kPlantGroundTruth = "plant/ground_truth";  ///< PlantGroundTruth
inline constexpr std::string_view kPlantContacts = "plant/contacts";         ///< ContactArray
/// The plant's own description (latched): what the service reads to learn the joint order.
inline constexpr std::string_view kPlantDescription = "plant/description";  ///< RobotDescription
inline constexpr std::string_view kObstacles = "obstacles";                 ///< ObstacleArray
inline constexpr std::string_view kState = "state";                         ///< RobotState
inline constexpr std::string_view kDiagnostics = "diagnostics";             ///< Diagnostics
inline constexpr std::string_view kRobotDescription = "robot_description";  ///< RobotDescription
inline constexpr std::string_view kGoalTcp = "goal/tcp";                    ///< TcpGoal
inline constexpr std::string_view kGoalPosture = "goal/posture";            ///< PostureGoal
inline constexpr std::string_view kGoalStatus = "goal/status";              ///< GoalStatus
inline constexpr std::string_view kGainsUpdate = "gains/update";            ///< GainUpdate
inline constexpr std::string_view kGainsStatus = "gains/status";            ///< GainStatus
inline constexpr std::string_view kCommand = "command";                     ///< ServiceCommand
inline constexpr std::string_view kStatus = "status";                       ///< ServiceStatus

}  // namespace rwbc::dds::topics

namespace rwbc::dds {

/// Maps a generated type to its PubSubType, so Writer<rwbc::SensorState> works: the generated
/// one behind CheckedType, so that no sample from the network can make its decoder throw.
template <class T>
struct TopicTraits;

#define RWBC_DDS_TOPIC_TRAITS(T)                           \
  template <>                                              \
  struct TopicTraits<::rwbc::T> {                          \
    using PubSubType = CheckedType<::rwbc::T##PubSubType>; \
  }

RWBC_DDS_TOPIC_TRAITS(SensorState);
RWBC_DDS_TOPIC_TRAITS(ActuatorCommand);
RWBC_DDS_TOPIC_TRAITS(Disturbance);
RWBC_DDS_TOPIC_TRAITS(ObstacleArray);
RWBC_DDS_TOPIC_TRAITS(RobotState);
RWBC_DDS_TOPIC_TRAITS(Diagnostics);
RWBC_DDS_TOPIC_TRAITS(RobotDescription);
RWBC_DDS_TOPIC_TRAITS(TcpGoal);
RWBC_DDS_TOPIC_TRAITS(PostureGoal);
RWBC_DDS_TOPIC_TRAITS(GoalStatus);
RWBC_DDS_TOPIC_TRAITS(GainUpdate);
RWBC_DDS_TOPIC_TRAITS(GainStatus);
RWBC_DDS_TOPIC_TRAITS(ServiceCommand);
RWBC_DDS_TOPIC_TRAITS(ServiceStatus);
RWBC_DDS_TOPIC_TRAITS(PlantGroundTruth);
RWBC_DDS_TOPIC_TRAITS(ContactArray);

#undef RWBC_DDS_TOPIC_TRAITS

}  // namespace rwbc::dds
