// Writer -> reader over the loopback profile, in one process, each test on its own domain.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <optional>
#include <thread>

#include "rwbc/dds/latest_value.hpp"
#include "rwbc/dds/participant.hpp"
#include "rwbc/dds/reader.hpp"
#include "rwbc/dds/topic_name.hpp"
#include "rwbc/dds/writer.hpp"
#include "test_domain.hpp"

namespace rwbc::dds {
namespace {

using namespace std::chrono_literals;
using test::LoopbackProfile;
using test::TestDomain;

constexpr auto kMatchTimeout = 10s;
constexpr auto kDeliveryTimeout = 10s;

ParticipantOptions Loopback(const char* name) { return {LoopbackProfile(), "", name}; }

template <class Predicate>
bool WaitUntil(Predicate done, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!done()) {
    if (std::chrono::steady_clock::now() > deadline) {
      return false;
    }
    std::this_thread::sleep_for(1ms);
  }
  return true;
}

rwbc::SensorState Sensors(std::uint64_t step) {
  rwbc::SensorState s;
  s.header().seq(step);
  s.step(step);
  s.sim_time_s(0.001 * static_cast<double>(step));
  s.positions_rad(std::vector<double>(43, 0.5));
  return s;
}

TEST(PubSub, ReliableRoundTripPolledReader) {
  Participant pub(TestDomain(1), Loopback("pub"));
  Participant sub(TestDomain(1), Loopback("sub"));
  const std::string topic = TopicName("", topics::kGoalTcp);
  Writer<rwbc::TcpGoal> writer(pub, topic, ReliableQos());
  Reader<rwbc::TcpGoal> reader(sub, topic, ReliableQos());
  ASSERT_TRUE(writer.WaitForMatch(kMatchTimeout));
  ASSERT_TRUE(reader.WaitForMatch(kMatchTimeout));
  EXPECT_EQ(writer.matched_count(), 1);

  rwbc::TcpGoal goal;
  goal.goal_id(5);
  goal.tcp_name("tcp_left");
  goal.duration_s(2.0);
  goal.interpolation(rwbc::INTERPOLATION_QUINTIC);
  ASSERT_TRUE(writer.Write(goal));
  ASSERT_TRUE(reader.WaitForData(kDeliveryTimeout));
  rwbc::TcpGoal received;
  ASSERT_TRUE(reader.Take(received));
  EXPECT_EQ(received, goal);
  EXPECT_FALSE(reader.Take(received));
}

TEST(PubSub, LockStepSensorsIntoLatestValue) {
  Participant plant(TestDomain(2), Loopback("plant"));
  Participant service(TestDomain(2), Loopback("service"));
  const std::string topic = TopicName("robot_a", topics::kPlantSensors);
  LatestValue<rwbc::SensorState> latest;
  Writer<rwbc::SensorState> writer(plant, topic, SensorQos(/*lock_step=*/true));
  Reader<rwbc::SensorState> reader(service, topic, SensorQos(true), latest);
  ASSERT_TRUE(writer.WaitForMatch(kMatchTimeout));
  ASSERT_TRUE(reader.WaitForMatch(kMatchTimeout));

  // Lock-step: publish k, wait for k on the "control thread", then k + 1.
  rwbc::SensorState taken;
  for (std::uint64_t k = 1; k <= 50; ++k) {
    ASSERT_TRUE(writer.Write(Sensors(k)));
    ASSERT_TRUE(WaitUntil([&] { return latest.TryTake(taken); }, kDeliveryTimeout)) << k;
    EXPECT_EQ(taken, Sensors(k));
  }
  EXPECT_EQ(latest.published_count(), 50U);
}

TEST(PubSub, CallbackReaderSkipsNothingReliable) {
  Participant a(TestDomain(3), Loopback("a"));
  Participant b(TestDomain(3), Loopback("b"));
  const std::string topic = TopicName("", topics::kCommand);
  std::atomic<std::uint64_t> last_request{0};
  std::atomic<int> received{0};
  Writer<rwbc::ServiceCommand> writer(a, topic, ReliableQos(32));
  Reader<rwbc::ServiceCommand> reader(b, topic, ReliableQos(32),
                                      [&](const rwbc::ServiceCommand& c) {
                                        last_request.store(c.request_id());
                                        received.fetch_add(1);
                                      });
  ASSERT_TRUE(writer.WaitForMatch(kMatchTimeout));
  ASSERT_TRUE(reader.WaitForMatch(kMatchTimeout));
  rwbc::ServiceCommand c;
  for (std::uint64_t id = 1; id <= 10; ++id) {
    c.request_id(id);
    c.command(rwbc::COMMAND_KIND_ACTIVATE);
    ASSERT_TRUE(writer.Write(c));
  }
  EXPECT_TRUE(WaitUntil([&] { return received.load() == 10; }, kDeliveryTimeout))
      << received.load();
  EXPECT_EQ(last_request.load(), 10U);
}

// A writer that writes one reliable sample and is deleted at once (a lock-step plant's last
// sensor sample before it exits): the reader must still get it. Each round a fresh participant
// and writer write as soon as the writer has matched the reader, often before the reader has
// matched the writer, and are destroyed right away. Without the writer's teardown waiting for
// acknowledgements this lost a sample in 4 of 10 runs. (The same with one writer participant
// for all rounds lost nothing, so each round needs its own.) Run in a child process: a process
// gets 32 participant ids (loopback.xml), and the rest of this binary, run directly, needs
// its own.
[[noreturn]] void WriteLastSamplesAndExit() {
  constexpr std::uint64_t kRounds = 12;
  std::uint64_t delivered = 0;
  {
    Participant service(TestDomain(0), Loopback("service"));
    const std::string topic = TopicName("", topics::kPlantSensors);
    Reader<rwbc::SensorState> reader(service, topic, SensorQos(/*lock_step=*/true));
    for (std::uint64_t k = 1; k <= kRounds; ++k) {
      {
        Participant plant(TestDomain(0), Loopback("plant"));
        Writer<rwbc::SensorState> writer(plant, topic, SensorQos(/*lock_step=*/true));
        if (!writer.WaitForMatch(kMatchTimeout) || !writer.Write(Sensors(k))) {
          std::fprintf(stderr, "round %llu: no match or write failed\n",
                       static_cast<unsigned long long>(k));
          std::_Exit(2);
        }
      }
      rwbc::SensorState taken;
      if (reader.WaitForData(2s) && reader.Take(taken) && taken.step() == k) ++delivered;
      while (reader.Take(taken)) {
      }
      // The next round starts when the reader has seen this writer go.
      if (!WaitUntil([&] { return reader.matched_count() == 0; }, kMatchTimeout)) {
        std::fprintf(stderr, "round %llu: the writer did not go\n",
                     static_cast<unsigned long long>(k));
        std::_Exit(3);
      }
    }
  }
  std::fprintf(stderr, "delivered %llu of %llu\n", static_cast<unsigned long long>(delivered),
               static_cast<unsigned long long>(kRounds));
  std::_Exit(delivered == kRounds ? 0 : 1);
}

TEST(PubSub, ReliableSampleWrittenJustBeforeTheWriterGoesArrives) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_EXIT(WriteLastSamplesAndExit(), ::testing::ExitedWithCode(0), "delivered 12 of 12");
}

TEST(PubSub, LatchedDeliversLastSampleToLateJoiner) {
  Participant service(TestDomain(4), Loopback("service"));
  const std::string topic = TopicName("", topics::kStatus);
  Writer<rwbc::ServiceStatus> writer(service, topic, LatchedQos());
  rwbc::ServiceStatus status;
  for (std::uint64_t i = 1; i <= 3; ++i) {
    status.header().seq(i);
    status.mode(i == 3 ? rwbc::SERVICE_MODE_ACTIVE : rwbc::SERVICE_MODE_INACTIVE);
    ASSERT_TRUE(writer.Write(status));
  }
  // The client starts after the last status was published.
  Participant client(TestDomain(4), Loopback("client"));
  LatestValue<rwbc::ServiceStatus> latest;
  Reader<rwbc::ServiceStatus> reader(client, topic, LatchedQos(), latest);
  ASSERT_TRUE(reader.WaitForMatch(kMatchTimeout));
  ASSERT_TRUE(WaitUntil([&] { return latest.published_count() > 0; }, kDeliveryTimeout));
  auto got = latest.TakeIfNew();
  ASSERT_TRUE(got.has_value());
  EXPECT_EQ(got->header().seq(), 3U);
  EXPECT_EQ(got->mode(), rwbc::SERVICE_MODE_ACTIVE);
  EXPECT_EQ(latest.published_count(), 1U) << "keep-last 1: only the newest is replayed";
}

TEST(PubSub, LargeRobotDescriptionLatched) {
  Participant service(TestDomain(5), Loopback("service"));
  const std::string topic = TopicName("", topics::kRobotDescription);
  Writer<rwbc::RobotDescription> writer(service, topic, LatchedQos());
  rwbc::RobotDescription description;
  description.robot_name("justin");
  std::vector<std::uint8_t> urdf(200'000);
  for (std::size_t i = 0; i < urdf.size(); ++i) {
    urdf[i] = static_cast<std::uint8_t>('a' + i % 26);
  }
  description.urdf_utf8(urdf);
  description.joint_names({"j1", "j2"});
  ASSERT_TRUE(writer.Write(description));

  Participant client(TestDomain(5), Loopback("client"));
  Reader<rwbc::RobotDescription> reader(client, topic, LatchedQos());
  ASSERT_TRUE(reader.WaitForMatch(kMatchTimeout));
  ASSERT_TRUE(reader.WaitForData(kDeliveryTimeout));
  rwbc::RobotDescription received;
  ASSERT_TRUE(reader.Take(received));
  EXPECT_EQ(received, description);
}

TEST(PubSub, BestEffortWriterDoesNotMatchReliableReader) {
  Participant a(TestDomain(6), Loopback("a"));
  Participant b(TestDomain(6), Loopback("b"));
  const std::string topic = TopicName("", topics::kState);
  Writer<rwbc::RobotState> writer(a, topic, BestEffortQos());
  Reader<rwbc::RobotState> reliable(b, topic, ReliableQos());
  Reader<rwbc::RobotState> best_effort(b, topic, BestEffortQos());
  ASSERT_TRUE(best_effort.WaitForMatch(kMatchTimeout));
  ASSERT_TRUE(writer.WaitForMatch(kMatchTimeout));
  EXPECT_EQ(reliable.matched_count(), 0);
  EXPECT_EQ(writer.matched_count(), 1);
}

TEST(PubSub, TopicTypeMismatchThrows) {
  Participant p(TestDomain(7), Loopback("p"));
  Writer<rwbc::RobotState> writer(p, TopicName("", topics::kState), BestEffortQos());
  EXPECT_THROW(Writer<rwbc::Diagnostics>(p, TopicName("", topics::kState), BestEffortQos()),
               std::runtime_error);
}

TEST(PubSub, SameFileUnderAnotherPathAndDefaultProfile) {
  // The same file spelled differently (as FASTRTPS_DEFAULT_PROFILES_FILE might) must not be
  // loaded twice, and with no profile name the file's default participant profile applies.
  const std::string other_spelling = std::string(RWBC_CONFIG_DIR) + "/../config/dds/loopback.xml";
  Participant a(TestDomain(7), {other_spelling, "", "a"});
  Participant b(TestDomain(7), {other_spelling, kLoopbackProfileName, "b"});
  EXPECT_FALSE(a.native().get_qos().transport().use_builtin_transports);
  Writer<rwbc::GoalStatus> writer(a, TopicName("", topics::kGoalStatus), ReliableQos());
  Reader<rwbc::GoalStatus> reader(b, TopicName("", topics::kGoalStatus), ReliableQos());
  EXPECT_TRUE(writer.WaitForMatch(kMatchTimeout));
}

TEST(PubSub, BadDomainAndProfileThrow) {
  EXPECT_THROW(Participant(233, Loopback("x")), std::invalid_argument);
  EXPECT_THROW(Participant(TestDomain(8), {"/nonexistent/rwbc.xml", "", ""}), std::runtime_error);
  EXPECT_THROW(Participant(TestDomain(8), {LoopbackProfile(), "no_such_profile", ""}),
               std::runtime_error);
  EXPECT_THROW((void)MakeWriterQos({QosKind::kReliable, 0, false}, DataSharing::kOff),
               std::invalid_argument);
}

}  // namespace
}  // namespace rwbc::dds
