#pragma once

#include <cstdint>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>

namespace rwbc::dds {

/// QoS presets of the topic table (docs/api.md, "Topics").
enum class QosKind : std::uint8_t {
  kSensor,      ///< plant/sensors, plant/command: best-effort keep-last, or reliable (lock-step)
  kReliable,    ///< goals, commands, gains, disturbances: reliable, volatile, keep-last depth
  kLatched,     ///< robot_description, status: reliable, transient-local, keep-last 1
  kBestEffort,  ///< state, diagnostics: best-effort keep-last 1
};

/// A QoS preset plus its two knobs. Writer and reader of one topic must use the same kind (a
/// best-effort writer never matches a reliable reader; a volatile writer never serves a
/// transient-local reader).
struct Qos {
  QosKind kind{QosKind::kReliable};
  std::int32_t depth{1};  ///< keep-last depth (>= 1); kLatched always keeps 1
  bool lock_step{false};  ///< kSensor only: reliable keep-last `depth` instead of best-effort
};

/// \return the preset for the plant's sensor and command topics.
constexpr Qos SensorQos(bool lock_step = false) { return {QosKind::kSensor, 1, lock_step}; }
/// \return the preset for reliable, volatile topics (a queue of \p depth samples).
constexpr Qos ReliableQos(std::int32_t depth = 16) { return {QosKind::kReliable, depth, false}; }
/// \return the preset for latched topics: a late-joining reader gets the last sample.
constexpr Qos LatchedQos() { return {QosKind::kLatched, 1, false}; }
/// \return the preset for best-effort streams where only the newest sample matters.
constexpr Qos BestEffortQos() { return {QosKind::kBestEffort, 1, false}; }

/// Whether an endpoint may use Fast DDS's data-sharing delivery (segments in /dev/shm).
enum class DataSharing : std::uint8_t {
  kOff,   ///< never: a dead peer cannot leave a shared mutex locked (see loopback.xml)
  kAuto,  ///< Fast DDS's default: on for peers on this host when the type allows it
};

/// \return DataWriter QoS for \p qos. \throws std::invalid_argument if depth < 1.
eprosima::fastdds::dds::DataWriterQos MakeWriterQos(const Qos& qos, DataSharing data_sharing);
/// \return DataReader QoS for \p qos, compatible with MakeWriterQos(qos, data_sharing).
/// \throws std::invalid_argument if depth < 1.
eprosima::fastdds::dds::DataReaderQos MakeReaderQos(const Qos& qos, DataSharing data_sharing);

}  // namespace rwbc::dds
