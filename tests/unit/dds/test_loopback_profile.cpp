// The default profile keeps DDS on loopback and out of shared memory: read back from the
// participant's QoS, from what a peer discovers and from what the process maps; the
// shared-memory variant (loopback-shm.xml) stays on loopback too, and a destroyed Participant
// leaves none of its shared-memory files behind.
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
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
using test::kLoopbackShmProfileName;
using test::LoopbackProfile;
using test::LoopbackShmProfile;
using test::TestDomain;
using namespace std::chrono_literals;

struct Transports {
  bool udp{false};
  bool shm{false};
};

// Checks what both loopback profiles promise: no multicast, discovery and UDP on 127.0.0.1 only,
// no built-in transports, announcements every 0.5 s (a starting client is matched within about
// that, not Fast DDS's 3 s) well inside the lease. \return the user transports found.
Transports CheckLoopbackQos(const fdds::DomainParticipantQos& qos) {
  const auto& builtin = qos.wire_protocol().builtin;
  const auto& discovery = builtin.discovery_config;
  EXPECT_EQ(discovery.leaseDuration_announcementperiod,
            eprosima::fastrtps::Duration_t(0, 500'000'000));
  EXPECT_GE(discovery.leaseDuration.to_ns(),
            10 * discovery.leaseDuration_announcementperiod.to_ns());
  EXPECT_TRUE(builtin.metatrafficMulticastLocatorList.empty());
  EXPECT_TRUE(qos.wire_protocol().default_multicast_locator_list.empty());
  EXPECT_FALSE(builtin.metatrafficUnicastLocatorList.empty());
  for (const Locator_t& l : builtin.metatrafficUnicastLocatorList) {
    EXPECT_EQ(IPLocator::toIPv4string(l), "127.0.0.1");
  }
  EXPECT_FALSE(builtin.initialPeersList.empty());
  for (const Locator_t& l : builtin.initialPeersList) {
    EXPECT_FALSE(IPLocator::isMulticast(l));
    EXPECT_EQ(IPLocator::toIPv4string(l), "127.0.0.1");
  }
  EXPECT_FALSE(qos.transport().use_builtin_transports);
  Transports found;
  for (const auto& t : qos.transport().user_transports) {
    if (const auto* udp =
            dynamic_cast<const eprosima::fastdds::rtps::UDPv4TransportDescriptor*>(t.get())) {
      found.udp = true;
      EXPECT_EQ(udp->interfaceWhiteList, std::vector<std::string>{"127.0.0.1"});
      EXPECT_GE(udp->maxInitialPeersRange, 32U) << "unicast discovery must reach many participants";
    } else if (dynamic_cast<const eprosima::fastdds::rtps::SharedMemTransportDescriptor*>(
                   t.get()) != nullptr) {
      found.shm = true;
    } else {
      ADD_FAILURE() << "unexpected transport";
    }
  }
  return found;
}

TEST(LoopbackProfile, ParticipantQosHasNoMulticastAndLoopbackWhitelist) {
  Participant p(TestDomain(0), {LoopbackProfile(), "", "qos_check"});
  const fdds::DomainParticipantQos qos = p.native().get_qos();
  EXPECT_EQ(qos.name().to_string(), "qos_check");
  const Transports t = CheckLoopbackQos(qos);
  EXPECT_TRUE(t.udp);
  EXPECT_FALSE(t.shm) << "loopback.xml must not use Fast DDS's shared-memory transport";
  EXPECT_FALSE(UsesSharedMemory(qos));
  EXPECT_FALSE(p.shared_memory());
}

TEST(LoopbackProfile, ShmVariantAddsSharedMemoryAndStaysOnLoopback) {
  Participant p(TestDomain(0), {LoopbackShmProfile(), kLoopbackShmProfileName, "qos_check_shm"});
  const fdds::DomainParticipantQos qos = p.native().get_qos();
  const Transports t = CheckLoopbackQos(qos);
  EXPECT_TRUE(t.udp) << "UDP is needed for Cyclone DDS peers";
  EXPECT_TRUE(t.shm);
  EXPECT_TRUE(p.shared_memory());
}

// Loads lan.xml and checks its participant profile; exits 0 if it is UDP only with multicast
// discovery. Runs in a death-test child: loading lan.xml makes its profile the process-wide
// default, and a participant created from that default would multicast on the host.
[[noreturn]] void CheckLanProfileAndExit() {
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  const std::string file = std::string(RWBC_CONFIG_DIR) + "/dds/lan.xml";
  fdds::DomainParticipantQos qos;
  const bool ok =
      factory->load_XML_profiles_file(file) == ReturnCode_t::RETCODE_OK &&
      factory->get_participant_qos_from_profile("rwbc_lan", qos) == ReturnCode_t::RETCODE_OK &&
      !qos.transport().use_builtin_transports && qos.transport().user_transports.size() == 1 &&
      dynamic_cast<const eprosima::fastdds::rtps::UDPv4TransportDescriptor*>(
          qos.transport().user_transports[0].get()) != nullptr &&
      !UsesSharedMemory(qos) &&
      !qos.wire_protocol().builtin.metatrafficMulticastLocatorList.empty();
  std::fprintf(stderr, "lan.xml: %s\n", ok ? "UDP only, multicast discovery" : "not as expected");
  std::_Exit(ok ? 0 : 1);
}

TEST(LanProfile, UsesUdpOnlyWithMulticastDiscovery) {
  // Read only, in a child process (see above); no participant is created.
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_EXIT(CheckLanProfileAndExit(), ::testing::ExitedWithCode(0), "UDP only");
}

TEST(LoopbackProfile, BuiltinTransportsCountAsSharedMemory) {
  fdds::DomainParticipantQos qos;
  qos.transport().use_builtin_transports = true;
  EXPECT_TRUE(UsesSharedMemory(qos)) << "Fast DDS's built-in transports include shared memory";
  qos.transport().use_builtin_transports = false;
  EXPECT_FALSE(UsesSharedMemory(qos));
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

// \return how often shared-memory locators appeared in what a participant of \p profile
// announced to an observer of the same profile (Fast DDS drops locators of transports the
// receiver lacks). Checks the UDP side: 127.0.0.1 unicast only.
std::size_t AnnouncedShmLocators(const std::string& file, const std::string& profile) {
  DiscoveryRecorder recorder;
  Participant observer(TestDomain(9), {file, profile, "observer"});
  EXPECT_EQ(observer.native().set_listener(&recorder), ReturnCode_t::RETCODE_OK);
  {
    Participant announcer(TestDomain(9), {file, profile, "announcer"});
    EXPECT_TRUE(recorder.Wait(10s)) << "announcer not discovered";
  }
  observer.native().set_listener(nullptr);
  std::lock_guard<std::mutex> lock(recorder.mutex_);
  EXPECT_TRUE(recorder.seen_);
  EXPECT_EQ(recorder.multicast_, 0U);
  EXPECT_EQ(recorder.other_, 0U);
  EXPECT_EQ(recorder.udp_addresses_, std::set<std::string>{"127.0.0.1"});
  return recorder.shm_;
}

TEST(LoopbackProfile, AnnouncedLocatorsAreLoopbackUnicastOnly) {
  EXPECT_EQ(AnnouncedShmLocators(LoopbackProfile(), ""), 0U);
}

TEST(LoopbackProfile, ShmVariantAlsoOffersSharedMemory) {
  EXPECT_GT(AnnouncedShmLocators(LoopbackShmProfile(), kLoopbackShmProfileName), 0U)
      << "loopback-shm.xml should offer user data over shared memory too";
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

// Fast DDS's files in /dev/shm: the transport's (fastrtps_*) and data-sharing segments
// (fast_datasharing_*).
bool IsFastDdsShmFile(const std::string& name) {
  return name.find("fastrtps_") != std::string::npos ||
         name.find("fast_datasharing_") != std::string::npos;
}

// \return the Fast DDS files in /dev/shm this process maps or holds open while a writer of
// \p profile sends a sensor sample (a bounded type, eligible for data-sharing delivery) and a
// command (an unbounded one) to a reader of the same profile in this process.
std::set<std::string> FastDdsShmFilesWhileExchanging(const std::string& file,
                                                     const std::string& profile) {
  Participant a(TestDomain(8), {file, profile, "exchange_a"});
  Participant b(TestDomain(8), {file, profile, "exchange_b"});
  Writer<rwbc::SensorState> sensor_writer(a, TopicName("", topics::kPlantSensors), SensorQos());
  Reader<rwbc::SensorState> sensor_reader(b, TopicName("", topics::kPlantSensors), SensorQos());
  Writer<rwbc::ServiceCommand> command_writer(a, TopicName("", topics::kCommand), ReliableQos());
  Reader<rwbc::ServiceCommand> command_reader(b, TopicName("", topics::kCommand), ReliableQos());
  EXPECT_TRUE(sensor_writer.WaitForMatch(10s));
  EXPECT_TRUE(sensor_reader.WaitForMatch(10s));
  EXPECT_TRUE(command_writer.WaitForMatch(10s));
  EXPECT_TRUE(command_reader.WaitForMatch(10s));
  rwbc::SensorState sensors;
  sensors.step(41);
  rwbc::ServiceCommand command;
  command.request_id(7);
  // Best effort: repeat until one arrives (bounded).
  for (int i = 0; i < 100 && !sensor_reader.WaitForData(50ms); ++i) {
    EXPECT_TRUE(sensor_writer.Write(sensors));
  }
  EXPECT_TRUE(command_writer.Write(command));
  EXPECT_TRUE(command_reader.WaitForData(10s));
  rwbc::SensorState got_sensors;
  EXPECT_TRUE(sensor_reader.Take(got_sensors));
  EXPECT_EQ(got_sensors.step(), 41U);
  rwbc::ServiceCommand got_command;
  EXPECT_TRUE(command_reader.Take(got_command));
  EXPECT_EQ(got_command.request_id(), 7U);
  std::set<std::string> files;
  for (const std::string& name : ShmFilesOfThisProcess()) {
    if (IsFastDdsShmFile(name)) files.insert(name);
  }
  return files;
}

TEST(LoopbackProfile, DefaultProfileUsesNoSharedMemoryAtAll) {
  // Over loopback.xml the process maps and opens no Fast DDS file in /dev/shm, so a kill -9 of
  // it can leave none locked or behind.
  const std::set<std::string> files = FastDdsShmFilesWhileExchanging(LoopbackProfile(), "");
  EXPECT_TRUE(files.empty()) << "mapped or open with loopback.xml: "
                             << ::testing::PrintToString(files);
}

TEST(LoopbackProfile, ShmVariantUsesTransportAndDataSharingSegments) {
  // The other side of the check above: with loopback-shm.xml the same exchange does use both.
  const std::set<std::string> files =
      FastDdsShmFilesWhileExchanging(LoopbackShmProfile(), kLoopbackShmProfileName);
  const auto has = [&](const char* tag) {
    return std::any_of(files.begin(), files.end(),
                       [&](const std::string& n) { return n.find(tag) != std::string::npos; });
  };
  EXPECT_TRUE(has("fastrtps_")) << ::testing::PrintToString(files);
  EXPECT_TRUE(has("fast_datasharing_")) << ::testing::PrintToString(files);
}

TEST(LoopbackProfile, ShmVariantDestructionLeavesNoSharedMemoryFiles) {
  const std::set<std::string> before = FastrtpsShmFiles();
  std::set<std::string> ours;
  {
    Participant a(TestDomain(8), {LoopbackShmProfile(), kLoopbackShmProfileName, "shm_a"});
    Participant b(TestDomain(8), {LoopbackShmProfile(), kLoopbackShmProfileName, "shm_b"});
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
