// The topic table (docs/api.md) as the clients read it, and a type-erased JSON reader over it.
#include <stdexcept>

#include "rwbc/clients/common.hpp"
#include "rwbc/dds/reader.hpp"
#include "rwbc/dds/topic_name.hpp"

namespace rwbc::clients {

namespace {

using rwbc::dds::Qos;
using rwbc::dds::QosKind;

// Readers keep a queue so that a burst of samples (1 kHz state in lock-step) is not thinned out
// between two takes; keep-last depth is the only difference from the writers' presets.
constexpr Qos kBestEffortQueue{QosKind::kBestEffort, 256, false};
constexpr Qos kReliableQueue{QosKind::kReliable, 64, false};
constexpr Qos kLatched{QosKind::kLatched, 1, false};

template <class T>
class TypedJsonReader final : public JsonReader {
 public:
  TypedJsonReader(rwbc::dds::Participant& participant, const std::string& topic, const Qos& qos,
                  bool with_urdf)
      : reader_(participant, topic, qos), with_urdf_(with_urdf) {}

  bool Take(nlohmann::json& out) override {
    if (!reader_.Take(sample_)) return false;
    if constexpr (std::is_same_v<T, rwbc::RobotDescription>) {
      out = ToJson(sample_, with_urdf_);
    } else {
      out = ToJson(sample_);
    }
    return true;
  }
  bool WaitForData(std::chrono::milliseconds timeout) override {
    return reader_.WaitForData(timeout);
  }
  [[nodiscard]] std::int32_t matched_count() const override { return reader_.matched_count(); }

 private:
  rwbc::dds::Reader<T> reader_;
  T sample_{};
  bool with_urdf_{false};
};

}  // namespace

const std::vector<TopicEntry>& TopicTable() {
  namespace t = rwbc::dds::topics;
  static const std::vector<TopicEntry> table{
      {t::kState, "RobotState", kBestEffortQueue, "service: joints, base, TCP poses and errors"},
      {t::kDiagnostics, "Diagnostics", kBestEffortQueue, "service: per-task torques, distances"},
      {t::kStatus, "ServiceStatus", kLatched, "service: mode, faults, last command result"},
      {t::kRobotDescription, "RobotDescription", kLatched, "service: URDF and names (latched)"},
      {t::kGoalStatus, "GoalStatus", kReliableQueue, "service: answers to goals"},
      {t::kGainsStatus, "GainStatus", kLatched, "service: parameters in force (latched)"},
      {t::kGoalTcp, "TcpGoal", kReliableQueue, "clients: TCP goals"},
      {t::kGoalPosture, "PostureGoal", kReliableQueue, "clients: posture goals"},
      {t::kGainsUpdate, "GainUpdate", kReliableQueue, "clients: gain updates"},
      {t::kCommand, "ServiceCommand", kReliableQueue, "clients: lifecycle commands"},
      {t::kObstacles, "ObstacleArray", kReliableQueue, "planners: obstacles"},
      {t::kPlantSensors, "SensorState", kBestEffortQueue, "plant: sensors, one per step"},
      {t::kPlantCommand, "ActuatorCommand", kBestEffortQueue, "service: actuator commands"},
      {t::kPlantDisturbance, "Disturbance", kLatched, "clients: wrenches on the plant"},
      {t::kPlantObstacles, "ObstacleArray", kReliableQueue, "plant: simulated ToF obstacles"},
      {t::kPlantGroundTruth, "PlantGroundTruth", kBestEffortQueue, "plant: exact poses (debug)"},
      {t::kPlantContacts, "ContactArray", kBestEffortQueue, "plant: contacts (debug)"},
      {rwbc::dds::topics::kPlantDescription, "RobotDescription", kLatched,
       "plant: URDF and joint order (latched)"},
  };
  return table;
}

const TopicEntry* FindTopic(std::string_view name, std::string_view robot_namespace) {
  for (const TopicEntry& e : TopicTable()) {
    if (name == e.suffix) return &e;
    if (name == rwbc::dds::TopicName(robot_namespace, e.suffix)) return &e;
  }
  return nullptr;
}

std::unique_ptr<JsonReader> MakeJsonReader(rwbc::dds::Participant& participant,
                                           const TopicEntry& entry,
                                           std::string_view robot_namespace, bool with_urdf) {
  const std::string topic = rwbc::dds::TopicName(robot_namespace, entry.suffix);
  const std::string_view type = entry.type_name;
  const Qos& qos = entry.reader_qos;
  if (type == "RobotState") {
    return std::make_unique<TypedJsonReader<rwbc::RobotState>>(participant, topic, qos, with_urdf);
  }
  if (type == "Diagnostics") {
    return std::make_unique<TypedJsonReader<rwbc::Diagnostics>>(participant, topic, qos, with_urdf);
  }
  if (type == "ServiceStatus") {
    return std::make_unique<TypedJsonReader<rwbc::ServiceStatus>>(participant, topic, qos,
                                                                  with_urdf);
  }
  if (type == "RobotDescription") {
    return std::make_unique<TypedJsonReader<rwbc::RobotDescription>>(participant, topic, qos,
                                                                     with_urdf);
  }
  if (type == "GoalStatus") {
    return std::make_unique<TypedJsonReader<rwbc::GoalStatus>>(participant, topic, qos, with_urdf);
  }
  if (type == "GainStatus") {
    return std::make_unique<TypedJsonReader<rwbc::GainStatus>>(participant, topic, qos, with_urdf);
  }
  if (type == "TcpGoal") {
    return std::make_unique<TypedJsonReader<rwbc::TcpGoal>>(participant, topic, qos, with_urdf);
  }
  if (type == "PostureGoal") {
    return std::make_unique<TypedJsonReader<rwbc::PostureGoal>>(participant, topic, qos, with_urdf);
  }
  if (type == "GainUpdate") {
    return std::make_unique<TypedJsonReader<rwbc::GainUpdate>>(participant, topic, qos, with_urdf);
  }
  if (type == "ServiceCommand") {
    return std::make_unique<TypedJsonReader<rwbc::ServiceCommand>>(participant, topic, qos,
                                                                   with_urdf);
  }
  if (type == "ObstacleArray") {
    return std::make_unique<TypedJsonReader<rwbc::ObstacleArray>>(participant, topic, qos,
                                                                  with_urdf);
  }
  if (type == "SensorState") {
    return std::make_unique<TypedJsonReader<rwbc::SensorState>>(participant, topic, qos, with_urdf);
  }
  if (type == "ActuatorCommand") {
    return std::make_unique<TypedJsonReader<rwbc::ActuatorCommand>>(participant, topic, qos,
                                                                    with_urdf);
  }
  if (type == "Disturbance") {
    return std::make_unique<TypedJsonReader<rwbc::Disturbance>>(participant, topic, qos, with_urdf);
  }
  if (type == "PlantGroundTruth") {
    return std::make_unique<TypedJsonReader<rwbc::PlantGroundTruth>>(participant, topic, qos,
                                                                     with_urdf);
  }
  if (type == "ContactArray") {
    return std::make_unique<TypedJsonReader<rwbc::ContactArray>>(participant, topic, qos,
                                                                 with_urdf);
  }
  throw std::logic_error("topic table: no reader for type " + std::string(type));
}

}  // namespace rwbc::clients
