#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>

#include "rwbc/dds/endpoint.hpp"
#include "rwbc/dds/participant.hpp"
#include "rwbc/dds/qos.hpp"
#include "rwbc/dds/topics.hpp"

namespace rwbc::dds {

/// Typed DDS data writer (RAII) for topic type \p T (a generated type, e.g. rwbc::SensorState).
///
/// Example: `Writer<rwbc::SensorState> w(p, TopicName(ns, topics::kPlantSensors), SensorQos());`
/// \warning Destroy before its Participant.
template <class T, class PubSubT = typename TopicTraits<T>::PubSubType>
class Writer {
 public:
  /// \throws std::runtime_error if the topic or the writer cannot be created.
  Writer(Participant& participant, const std::string& topic_name, const Qos& qos)
      : core_(participant, topic_name, std::make_unique<PubSubT>(), qos) {}

  /// Publishes \p sample. \return false if Fast DDS refused it (e.g. serialisation failed).
  bool Write(const T& sample) { return core_.Write(&sample); }

  /// Blocks until at least \p count readers match or \p timeout passes. \return true if matched.
  bool WaitForMatch(std::chrono::milliseconds timeout, std::int32_t count = 1) const {
    return core_.matches().WaitFor(count, timeout);
  }
  /// \return the number of matched readers now.
  [[nodiscard]] std::int32_t matched_count() const { return core_.matches().count(); }

  eprosima::fastdds::dds::DataWriter& native() { return core_.native(); }

 private:
  detail::WriterCore core_;
};

}  // namespace rwbc::dds
