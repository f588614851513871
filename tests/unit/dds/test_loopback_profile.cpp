// The default profile keeps DDS on loopback: read back from the participant's QoS and from what a
// peer discovers; and a destroyed Participant leaves no shared-memory files behind.
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>
#include <gtest/gtest.h>

#include <cctype>
#include <chrono>
#include <condition_variable>
#include <cstdlib>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <set>
#include <string>
#include <vector>

#include "rwbc/dds/participant.hpp"
#include "rwbc/dds/reader.hpp"
#include "rwbc/dds/topic_name.hpp"
#include "rwbc/dds/writer.hpp"
#include "test_domain.hpp"

namespace rwbc::dds {
namespace {

namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::rtps::IPLocator;
using eprosima::fastrtps::rtps::Locator_t;
using test::LoopbackProfile;
using test::TestDomain;
using namespace std::chrono_literals;

TEST(LoopbackProfile, ParticipantQosHasNoMulticastAndLoopbackWhitelist) {
  Participant p(TestDomain(0), {LoopbackProfile(), "", "qos_check"});
  const fdds::DomainParticipantQos qos = p.native().get_qos();
  EXPECT_EQ(qos.name().to_string(), "qos_check");

  const auto& builtin = qos.wire_protocol().builtin;
  EXPECT_TRUE(builtin.metatrafficMulticastLocatorList.empty());
  EXPECT_TRUE(qos.wire_protocol().default_multicast_locator_list.empty());
  ASSERT_FALSE(builtin.metatrafficUnicastLocatorList.empty());
  for (const Locator_t& l : builtin.metatrafficUnicastLocatorList) {
    EXPECT_EQ(IPLocator::toIPv4string(l), "127.0.0.1");
  }
  ASSERT_FALSE(builtin.initialPeersList.empty());
  for (const Locator_t& l : builtin.initialPeersList) {
    EXPECT_FALSE(IPLocator::isMulticast(l));
    EXPECT_EQ(IPLocator::toIPv4string(l), "127.0.0.1");
  }

  EXPECT_FALSE(qos.transport().use_builtin_transports);
  bool has_udp = false;
  bool has_shm = false;
  for (const auto& t : qos.transport().user_transports) {
    if (const auto* udp =
            dynamic_cast<const eprosima::fastdds::rtps::UDPv4TransportDescriptor*>(t.get())) {
      has_udp = true;
      EXPECT_EQ(udp->interfaceWhiteList, std::vector<std::string>{"127.0.0.1"});
      EXPECT_GE(udp->maxInitialPeersRange, 32U) << "unicast discovery must reach many participants";
    } else if (dynamic_cast<const eprosima::fastdds::rtps::SharedMemTransportDescriptor*>(
                   t.get()) != nullptr) {
      has_shm = true;
    } else {
      ADD_FAILURE() << "unexpected transport in loopback.xml";
    }
  }
  EXPECT_TRUE(has_udp);
  EXPECT_TRUE(has_shm);
}

TEST(LoopbackProfile, DefaultFileHonoursEnvironment) {
  const char* saved = std::getenv("FASTRTPS_DEFAULT_PROFILES_FILE");
  const std::string saved_value = saved != nullptr ? saved : "";
  ::setenv("FASTRTPS_DEFAULT_PROFILES_FILE", "/some/where/profiles.xml", 1);
  EXPECT_EQ(DefaultProfileFile(), "/some/where/profiles.xml");
  ::unsetenv("FASTRTPS_DEFAULT_PROFILES_FILE");
  EXPECT_EQ(DefaultProfileFile(), LoopbackProfile());
  if (saved != nullptr) {
    ::setenv("FASTRTPS_DEFAULT_PROFILES_FILE", saved_value.c_str(), 1);
  }
}

// What a peer learns in discovery is what the participant really announces.
class DiscoveryRecorder : public fdds::DomainParticipantListener {
 public:
  void on_participant_discovery(
      fdds::DomainParticipant* /*participant*/,
      eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override {
    if (info.status != eprosima::fastrtps::rtps::ParticipantDiscoveryInfo::DISCOVERED_PARTICIPANT ||
        info.info.m_participantName.to_string() != "announcer") {
      return;
    }
    std::lock_guard<std::mutex> lock(mutex_);
    const auto& m = info.info.metatraffic_locators;
    const auto& d = info.info.default_locators;
    multicast_ = m.multicast.size() + d.multicast.size();
    for (const auto* list : {&m.unicast, &d.unicast}) {
      for (const Locator_t& l : *list) {
        if (l.kind == LOCATOR_KIND_UDPv4) {
          udp_addresses_.insert(IPLocator::toIPv4string(l));
        } else if (l.kind == LOCATOR_KIND_SHM) {
          ++shm_;
        } else {
          ++other_;
        }
      }
    }
    seen_ = true;
    cv_.notify_all();
  }

  bool Wait(std::chrono::seconds timeout) {
    std::unique_lock<std::mutex> lock(mutex_);
    return cv_.wait_for(lock, timeout, [&] { return seen_; });
  }

  std::mutex mutex_;
  std::condition_variable cv_;
  bool seen_{false};
  std::size_t multicast_{0};
  std::size_t shm_{0};
  std::size_t other_{0};
  std::set<std::string> udp_addresses_;
};

TEST(LoopbackProfile, AnnouncedLocatorsAreLoopbackUnicastOnly) {
  DiscoveryRecorder recorder;
  Participant observer(TestDomain(9), {LoopbackProfile(), "", "observer"});
  ASSERT_EQ(observer.native().set_listener(&recorder), ReturnCode_t::RETCODE_OK);
  {
    Participant announcer(TestDomain(9), {LoopbackProfile(), "", "announcer"});
    ASSERT_TRUE(recorder.Wait(10s)) << "announcer not discovered";
  }
  observer.native().set_listener(nullptr);
  std::lock_guard<std::mutex> lock(recorder.mutex_);
  EXPECT_EQ(recorder.multicast_, 0U);
  EXPECT_EQ(recorder.other_, 0U);
  EXPECT_EQ(recorder.udp_addresses_, std::set<std::string>{"127.0.0.1"});
  EXPECT_GT(recorder.shm_, 0U) << "user data should also be offered over shared memory";
}

std::set<std::string> FastrtpsShmFiles() {
  std::set<std::string> names;
  for (const auto& entry : std::filesystem::directory_iterator("/dev/shm")) {
    const std::string name = entry.path().filename().string();
    if (name.find("fastrtps_") != std::string::npos) {
      names.insert(name);
    }
  }
  return names;
}

// /dev/shm files this process has mapped or open now.
std::set<std::string> ShmFilesOfThisProcess() {
  std::set<std::string> names;
  std::ifstream maps("/proc/self/maps");
  for (std::string line; std::getline(maps, line);) {
    if (const auto pos = line.find("/dev/shm/"); pos != std::string::npos) {
      std::string name = line.substr(pos + 9);
      if (const auto space = name.find(' '); space != std::string::npos) {
        name.resize(space);
      }
      names.insert(name);
    }
  }
  for (const auto& entry : std::filesystem::directory_iterator("/proc/self/fd")) {
    std::error_code ec;
    const auto target = std::filesystem::read_symlink(entry.path(), ec).string();
    if (!ec && target.rfind("/dev/shm/", 0) == 0) {
      names.insert(target.substr(9));
    }
  }
  return names;
}

// Fast DDS names shared-memory port files fastrtps_port<port>[_el|_mutex...]; the ports of domain d
// are 7400 + 250 d .. 7400 + 250 d + 249, as for UDP.
bool IsPortFileOfDomain(const std::string& name, std::uint32_t domain) {
  const std::string tag = "fastrtps_port";
  const auto pos = name.find(tag);
  if (pos == std::string::npos) {
    return false;
  }
  std::size_t end = pos + tag.size();
  std::uint32_t port = 0;
  while (end < name.size() && std::isdigit(static_cast<unsigned char>(name[end])) != 0) {
    port = port * 10 + static_cast<std::uint32_t>(name[end] - '0');
    ++end;
  }
  const std::uint32_t first = 7400 + 250 * domain;
  return port >= first && port < first + 250;
}

TEST(LoopbackProfile, DestructionLeavesNoSharedMemoryFiles) {
  const std::set<std::string> before = FastrtpsShmFiles();
  std::set<std::string> ours;
  {
    Participant a(TestDomain(8), {LoopbackProfile(), "", "shm_a"});
    Participant b(TestDomain(8), {LoopbackProfile(), "", "shm_b"});
    const std::string topic = TopicName("", topics::kCommand);
    Writer<rwbc::ServiceCommand> writer(a, topic, ReliableQos());
    Reader<rwbc::ServiceCommand> reader(b, topic, ReliableQos());
    ASSERT_TRUE(writer.WaitForMatch(10s));
    ASSERT_TRUE(reader.WaitForMatch(10s));
    rwbc::ServiceCommand c;
    c.request_id(1);
    ASSERT_TRUE(writer.Write(c));
    ASSERT_TRUE(reader.WaitForData(10s));
    for (const std::string& name : ShmFilesOfThisProcess()) {
      if (name.find("fastrtps_") != std::string::npos && before.count(name) == 0) {
        ours.insert(name);
      }
    }
    // Port files are opened and closed on demand; those of our domain's ports are ours too
    // (other processes' files appear here as well, so only this domain's count).
    for (const std::string& name : FastrtpsShmFiles()) {
      if (before.count(name) == 0 && IsPortFileOfDomain(name, TestDomain(8))) {
        ours.insert(name);
      }
    }
  }
  ASSERT_FALSE(ours.empty()) << "the test did not see any shared-memory file: SHM unused?";
  const std::set<std::string> after = FastrtpsShmFiles();
  std::vector<std::string> left;
  for (const std::string& name : ours) {
    if (after.count(name) != 0) {
      left.push_back(name);
    }
  }
  EXPECT_TRUE(left.empty()) << "left behind: " << ::testing::PrintToString(left);
  for (const std::string& name : ShmFilesOfThisProcess()) {
    EXPECT_EQ(name.find("fastrtps_"), std::string::npos) << name << " still mapped or open";
  }
}

}  // namespace
}  // namespace rwbc::dds
