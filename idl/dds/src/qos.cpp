#include "rwbc/dds/qos.hpp"

#include <stdexcept>
#include <string>

namespace rwbc::dds {

namespace fdds = eprosima::fastdds::dds;

namespace {

struct Policies {
  fdds::ReliabilityQosPolicyKind reliability{fdds::RELIABLE_RELIABILITY_QOS};
  fdds::DurabilityQosPolicyKind durability{fdds::VOLATILE_DURABILITY_QOS};
  std::int32_t depth{1};
};

Policies PoliciesOf(const Qos& qos) {
  if (qos.depth < 1) {
    throw std::invalid_argument("rwbc::dds Qos: depth must be >= 1, got " +
                                std::to_string(qos.depth));
  }
  Policies p;
  p.depth = qos.depth;
  switch (qos.kind) {
    case QosKind::kSensor:
      p.reliability =
          qos.lock_step ? fdds::RELIABLE_RELIABILITY_QOS : fdds::BEST_EFFORT_RELIABILITY_QOS;
      break;
    case QosKind::kReliable:
      break;
    case QosKind::kLatched:
      p.durability = fdds::TRANSIENT_LOCAL_DURABILITY_QOS;
      p.depth = 1;
      break;
    case QosKind::kBestEffort:
      p.reliability = fdds::BEST_EFFORT_RELIABILITY_QOS;
      break;
  }
  return p;
}

// Keep-last with one instance (no keys): limits sized to the depth, so Fast DDS does not
// preallocate its default of 100 samples per endpoint (RobotDescription alone is ~300 KB).
template <class EndpointQos>
void ApplyHistory(EndpointQos& q, const Policies& p, DataSharing data_sharing) {
  q.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
  q.history().depth = p.depth;
  q.resource_limits().max_instances = 1;
  q.resource_limits().max_samples_per_instance = p.depth;
  q.resource_limits().max_samples = p.depth;
  q.resource_limits().allocated_samples = p.depth;
  q.reliability().kind = p.reliability;
  q.durability().kind = p.durability;
  if (data_sharing == DataSharing::kOff) {
    q.data_sharing().off();
  }
}

}  // namespace

fdds::DataWriterQos MakeWriterQos(const Qos& qos, DataSharing data_sharing) {
  const Policies p = PoliciesOf(qos);
  fdds::DataWriterQos q = fdds::DATAWRITER_QOS_DEFAULT;
  ApplyHistory(q, p, data_sharing);
  if (p.reliability == fdds::RELIABLE_RELIABILITY_QOS) {
    // Default heartbeat period is 3 s: a lost fragment would stall a lock-step run that long.
    q.reliable_writer_qos().times.heartbeatPeriod = eprosima::fastrtps::Duration_t(0, 50'000'000);
  }
  return q;
}

fdds::DataReaderQos MakeReaderQos(const Qos& qos, DataSharing data_sharing) {
  const Policies p = PoliciesOf(qos);
  fdds::DataReaderQos q = fdds::DATAREADER_QOS_DEFAULT;
  ApplyHistory(q, p, data_sharing);
  return q;
}

}  // namespace rwbc::dds
