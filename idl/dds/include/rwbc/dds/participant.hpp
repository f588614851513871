#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>

#include "rwbc/dds/qos.hpp"

namespace eprosima::fastdds::dds {
class DomainParticipant;
class DomainParticipantQos;
class Publisher;
class Subscriber;
class Topic;
class TopicDataType;
}  // namespace eprosima::fastdds::dds

namespace rwbc::dds {

/// Name of the participant profile in config/dds/loopback.xml.
inline constexpr const char* kLoopbackProfileName = "rwbc_loopback";

/// \return the profile file a Participant loads when ParticipantOptions::profile_file is empty:
/// $FASTRTPS_DEFAULT_PROFILES_FILE if set and non-empty, else config/dds/loopback.xml (its path
/// is fixed at build time).
std::string DefaultProfileFile();

/// \return true if a participant with \p qos uses Fast DDS's shared-memory transport: it keeps
/// the built-in transports (which include it) or names a shared-memory user transport.
bool UsesSharedMemory(const eprosima::fastdds::dds::DomainParticipantQos& qos);

/// \return the data-sharing choice of endpoints on a participant with \p qos: kAuto exactly when
/// UsesSharedMemory(qos), else kOff (so with loopback.xml nothing lives in /dev/shm).
DataSharing DataSharingFor(const eprosima::fastdds::dds::DomainParticipantQos& qos);

/// How a Participant finds its QoS.
struct ParticipantOptions {
  /// XML profiles file; "" = DefaultProfileFile().
  std::string profile_file;
  /// Participant profile inside the file; "" = kLoopbackProfileName for the built-in
  /// loopback.xml, else the file's `is_default_profile` participant profile.
  /// \warning Name it if one process loads several files with default profiles: Fast DDS keeps a
  /// single, process-wide default.
  std::string profile_name;
  /// Participant name announced in discovery; "" keeps the profile's.
  std::string name;
};

/// A DDS domain participant with one publisher and one subscriber, created from an XML profile.
///
/// Owns every topic it created and the types it registered (type object and type information
/// are never sent: Cyclone DDS peers reject Fast DDS's). Writers and readers borrow it.
/// \warning Destroy every Writer and Reader before their Participant (checked: aborts).
class Participant {
 public:
  /// \param domain_id DDS domain, 0..232 (Fast DDS's UDP port mapping ends there); give every
  ///   test its own.
  /// \throws std::runtime_error naming the file and profile if loading or creation fails;
  ///   std::invalid_argument for a bad domain id.
  explicit Participant(std::uint32_t domain_id, const ParticipantOptions& options = {});
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;
  Participant(Participant&&) = delete;
  Participant& operator=(Participant&&) = delete;

  /// \return the topic \p topic_name of \p type's type, created (and the type registered) on
  ///   first use. Takes ownership of \p type. Call at configuration time, not per cycle.
  /// \throws std::runtime_error if the topic exists with another type or creation fails.
  eprosima::fastdds::dds::Topic& GetTopic(
      const std::string& topic_name, std::unique_ptr<eprosima::fastdds::dds::TopicDataType> type);

  eprosima::fastdds::dds::DomainParticipant& native() { return *participant_; }
  eprosima::fastdds::dds::Publisher& publisher() { return *publisher_; }
  eprosima::fastdds::dds::Subscriber& subscriber() { return *subscriber_; }
  [[nodiscard]] std::uint32_t domain_id() const { return domain_id_; }
  /// \return the profile file that was loaded.
  [[nodiscard]] const std::string& profile_file() const { return profile_file_; }
  /// \return UsesSharedMemory() of the profile.
  [[nodiscard]] bool shared_memory() const { return shared_memory_; }
  /// \return DataSharingFor() the profile: what Writers and Readers on this participant use.
  [[nodiscard]] DataSharing data_sharing() const {
    return shared_memory_ ? DataSharing::kAuto : DataSharing::kOff;
  }

  /// \return the samples that did not decode, summed over every Reader on this participant
  /// (each was dropped; see CheckedType).
  [[nodiscard]] std::uint64_t undecodable_samples() const { return undecodable_.load(); }

  /// Bookkeeping for Writer/Reader lifetimes and drop counts; not for users.
  void AddEndpoint() { endpoints_.fetch_add(1); }
  void RemoveEndpoint() { endpoints_.fetch_sub(1); }
  void AddUndecodable(std::uint64_t count) { undecodable_.fetch_add(count); }

 private:
  std::uint32_t domain_id_{0};
  std::string profile_file_;
  bool shared_memory_{false};
  eprosima::fastdds::dds::DomainParticipant* participant_{nullptr};
  eprosima::fastdds::dds::Publisher* publisher_{nullptr};
  eprosima::fastdds::dds::Subscriber* subscriber_{nullptr};
  std::mutex topics_mutex_;
  std::map<std::string, eprosima::fastdds::dds::Topic*> topics_;
  std::atomic<int> endpoints_{0};
  std::atomic<std::uint64_t> undecodable_{0};
};

namespace detail {
/// Runs a Fast DDS deletion for a destructor. What it throws goes to stderr instead of ending
/// the process: a peer killed while it held a shared-memory port's lock makes Fast DDS throw
/// boost::interprocess "mutex timeout ... owner died" from its teardown (rwbc-plant aborted on
/// SIGINT once after its service was killed with -9).
void Teardown(const char* what, const std::function<void()>& deletion) noexcept;
}  // namespace detail

}  // namespace rwbc::dds
