#include "rwbc/dds/participant.hpp"

#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>

#include <cstdio>
#include <cstdlib>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TopicDataType.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <stdexcept>
#include <string>

namespace rwbc::dds {

namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

namespace {

// Fast DDS's UDP port mapping (7400 + 250 * domain + ...) overflows past 232.
constexpr std::uint32_t kMaxDomainId = 232;

bool IsBuiltInDefault(const std::string& file) { return file == RWBC_DEFAULT_DDS_PROFILE; }

fdds::DomainParticipantQos LoadQos(const std::string& file, const ParticipantOptions& options) {
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  // Load the environment's default file now, once, so that Fast DDS does not do it lazily later.
  factory->load_profiles();
  if (factory->load_XML_profiles_file(file) != ReturnCode_t::RETCODE_OK) {
    throw std::runtime_error("rwbc::dds::Participant: cannot load DDS profiles file '" + file +
                             "' (see the Fast DDS log above for the XML error)");
  }
  fdds::DomainParticipantQos qos;
  std::string profile = options.profile_name;
  if (profile.empty() && IsBuiltInDefault(file)) {
    profile = kLoopbackProfileName;
  }
  if (!profile.empty()) {
    if (factory->get_participant_qos_from_profile(profile, qos) != ReturnCode_t::RETCODE_OK) {
      throw std::runtime_error("rwbc::dds::Participant: no participant profile '" + profile +
                               "' in '" + file + "'");
    }
  } else {
    // Copying PARTICIPANT_QOS_DEFAULT would ignore the XML; resetting the factory's default makes
    // it re-read the XML default profile.
    factory->set_default_participant_qos(fdds::PARTICIPANT_QOS_DEFAULT);
    factory->get_default_participant_qos(qos);
  }
  if (!options.name.empty()) {
    qos.name(options.name);
  }
  return qos;
}

}  // namespace

bool UsesSharedMemory(const fdds::DomainParticipantQos& qos) {
  if (qos.transport().use_builtin_transports) {
    return true;
  }
  for (const auto& transport : qos.transport().user_transports) {
    if (dynamic_cast<const eprosima::fastdds::rtps::SharedMemTransportDescriptor*>(
            transport.get()) != nullptr) {
      return true;
    }
  }
  return false;
}

DataSharing DataSharingFor(const fdds::DomainParticipantQos& qos) {
  return UsesSharedMemory(qos) ? DataSharing::kAuto : DataSharing::kOff;
}

std::string DefaultProfileFile() {
  const char* env = std::getenv("FASTRTPS_DEFAULT_PROFILES_FILE");
  if (env != nullptr && *env != '\0') {
    return env;
  }
  return RWBC_DEFAULT_DDS_PROFILE;
}

Participant::Participant(std::uint32_t domain_id, const ParticipantOptions& options)
    : domain_id_(domain_id),
      profile_file_(options.profile_file.empty() ? DefaultProfileFile() : options.profile_file) {
  if (domain_id_ > kMaxDomainId) {
    throw std::invalid_argument("rwbc::dds::Participant: domain id " + std::to_string(domain_id_) +
                                " out of range 0.." + std::to_string(kMaxDomainId));
  }
  const fdds::DomainParticipantQos qos = LoadQos(profile_file_, options);
  shared_memory_ = UsesSharedMemory(qos);
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  participant_ = factory->create_participant(domain_id_, qos);
  if (participant_ == nullptr) {
    throw std::runtime_error("rwbc::dds::Participant: cannot create a participant on domain " +
                             std::to_string(domain_id_) + " from '" + profile_file_ + "'");
  }
  publisher_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  subscriber_ = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  if (publisher_ == nullptr || subscriber_ == nullptr) {
    participant_->delete_contained_entities();
    factory->delete_participant(participant_);
    throw std::runtime_error("rwbc::dds::Participant: cannot create publisher/subscriber");
  }
}

namespace detail {
void Teardown(const char* what, const std::function<void()>& deletion) noexcept {
  try {
    deletion();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rwbc::dds: deleting a %s threw (%s); left to the process's exit\n", what,
                 e.what());
  } catch (...) {
    std::fprintf(stderr, "rwbc::dds: deleting a %s threw; left to the process's exit\n", what);
  }
}
}  // namespace detail

Participant::~Participant() {
  if (endpoints_.load() != 0) {
    std::fprintf(stderr,
                 "rwbc::dds::Participant destroyed with %d live Writer/Reader: destroy them "
                 "first\n",
                 endpoints_.load());
    std::abort();
  }
  detail::Teardown("DomainParticipant", [&] {
    for (auto& [name, topic] : topics_) {
      participant_->delete_topic(topic);
    }
    participant_->delete_publisher(publisher_);
    participant_->delete_subscriber(subscriber_);
    fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
  });
}

fdds::Topic& Participant::GetTopic(const std::string& topic_name,
                                   std::unique_ptr<fdds::TopicDataType> type) {
  std::lock_guard<std::mutex> lock(topics_mutex_);
  const std::string type_name = type->getName();
  if (auto it = topics_.find(topic_name); it != topics_.end()) {
    if (it->second->get_type_name() != type_name) {
      throw std::runtime_error("rwbc::dds::Participant: topic '" + topic_name + "' has type '" +
                               it->second->get_type_name() + "', not '" + type_name + "'");
    }
    return *it->second;
  }
  if (participant_->find_type(type_name).empty()) {
    // Cyclone DDS rejects Fast DDS's type information; we never generate type objects either.
    type->auto_fill_type_information(false);
    type->auto_fill_type_object(false);
    fdds::TypeSupport support(type.release());
    if (support.register_type(participant_) != ReturnCode_t::RETCODE_OK) {
      throw std::runtime_error("rwbc::dds::Participant: cannot register type '" + type_name + "'");
    }
  }
  fdds::Topic* topic = participant_->create_topic(topic_name, type_name, fdds::TOPIC_QOS_DEFAULT);
  if (topic == nullptr) {
    throw std::runtime_error("rwbc::dds::Participant: cannot create topic '" + topic_name +
                             "' of type '" + type_name + "'");
  }
  topics_.emplace(topic_name, topic);
  return *topic;
}

}  // namespace rwbc::dds
