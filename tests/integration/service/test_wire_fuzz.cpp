// Spoiled samples on the wire, against the real processes: a raw writer sends, under each
// topic's type name, payloads that do not decode (a boolean byte of 2, an enum of 77, sequence
// and string lengths past their bounds, strings without their NUL, an XCDR2 header, truncations,
// flipped bits, random bytes) to every topic that rwbc-service, rwbc-plant and rwbc-echo read.
// Every process lives, the service stays ACTIVE, each process counted exactly what it was sent,
// and a valid goal afterwards is reached.
//
// Only payloads that do not decode are sent (SpoilPayloads keeps a random one only if CheckCdr
// rejects it): a spoiled sample that still decodes is a valid sample from an unauthenticated
// peer, which DDS Security answers, not the decoder. Seeded; a few hundred writes per process.
#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <cstdio>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "raw_writer.hpp"
#include "rwbc_samples.hpp"
#include "service_fixture.hpp"

namespace rwbc::test {
namespace {

constexpr auto kLong = 90s;
constexpr std::uint32_t kSeed = 20261221;
constexpr int kRandomPerTopic = 25;  // of each random kind; about half survive the filter

/// One topic to spoil: its suffix, the IDL type and a valid sample's bytes.
struct Target {
  std::string_view suffix;
  std::string type;
  Bytes valid;
  rwbc::dds::Qos qos;     ///< the readers' (a volatile writer matches no transient-local reader)
  std::size_t max_bytes;  ///< the type's largest payload
};

constexpr std::size_t kBatch = 8;

template <class T>
Target Make(std::string_view suffix, rwbc::dds::Qos qos = rwbc::dds::ReliableQos(2 * kBatch)) {
  typename rwbc::dds::TopicTraits<T>::PubSubType type;
  return {suffix, type.getName(), Serialize(samples::Sample<T>()), qos, type.m_typeSize};
}

/// Writes every spoiled payload of \p targets in batches of up to kBatch, each batch acknowledged
/// by every reader before the next. A reader's listener takes (and so decodes or drops) each sample
/// on the receiving thread before that thread reads the next message, so nothing is replaced in
/// a keep-last history unseen and each reader counts every payload. \return how many.
std::uint64_t SpoilAll(rwbc::dds::Participant& p, const std::vector<Target>& targets,
                       std::mt19937& rng) {
  std::uint64_t sent = 0;
  for (const Target& t : targets) {
    const auto t0 = std::chrono::steady_clock::now();
    RawWriter raw(p, rwbc::dds::TopicName("", t.suffix), t.type, t.qos);
    EXPECT_TRUE(raw.WaitForMatch(10s)) << t.suffix;
    // Random lengths up to the type's largest payload: Fast DDS refuses a larger one before any
    // decoder ("larger than the history payload size"), with its own log line, uncounted.
    const auto payloads = SpoilPayloads(t.type, t.valid, rng, kRandomPerTopic,
                                        std::min(2 * t.valid.size(), t.max_bytes));
    // A keep-last writer of depth d holds d unacknowledged samples (latched topics: 1).
    const std::size_t batch = std::min<std::size_t>(kBatch, static_cast<std::size_t>(t.qos.depth));
    for (std::size_t i = 0; i < payloads.size(); ++i) {
      EXPECT_TRUE(raw.Write(payloads[i].bytes)) << t.suffix << ": " << payloads[i].how;
      ++sent;
      if ((i + 1) % batch == 0 || i + 1 == payloads.size()) {
        EXPECT_EQ(raw.native().wait_for_acknowledgments(eprosima::fastrtps::Duration_t(10, 0)),
                  eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK)
            << t.suffix << ": up to " << payloads[i].how;
      }
    }
    std::printf("%-20.*s %zu spoiled payloads in %.2f s\n", static_cast<int>(t.suffix.size()),
                t.suffix.data(), payloads.size(),
                std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  return sent;
}

TEST(WireFuzz, EveryProcessDropsAndCountsWhatDoesNotDecodeAndControlGoesOn) {
  const std::uint32_t domain = IntegrationDomain(0);
  CleanOrphanedPortsAtExit(domain);
  Processes processes(domain);
  const std::string stats = processes.File("plant.stats");
  ChildProcess& plant = processes.StartPlant("", "plant", true, {"--stats-file", stats});
  ChildProcess& service = processes.StartService("", "service");
  const std::string domain_arg = std::to_string(domain);
  ChildProcess& echo =
      processes.Start(RWBC_ECHO_EXE, {"status", "--domain", domain_arg, "--timeout", "60"}, "echo");
  rwbc::dds::Participant participant(domain, {LoopbackProfile(), "", "wire-fuzz-test"});
  RobotClient c(participant, "");
  ASSERT_TRUE(c.Activate()) << processes.Log("service");
  ASSERT_TRUE(c.WaitSteps(200, kLong));
  const std::size_t statuses_before = c.With([](Observed& o) { return o.statuses.size(); });

  rwbc::dds::Participant raw(domain, {LoopbackProfile(), "", "wire-fuzz-raw"});
  std::mt19937 rng(kSeed);
  namespace t = rwbc::dds::topics;
  const std::uint64_t to_service = SpoilAll(
      raw,
      {Make<rwbc::TcpGoal>(t::kGoalTcp), Make<rwbc::PostureGoal>(t::kGoalPosture),
       Make<rwbc::GainUpdate>(t::kGainsUpdate), Make<rwbc::ServiceCommand>(t::kCommand),
       Make<rwbc::ObstacleArray>(t::kObstacles), Make<rwbc::ObstacleArray>(t::kPlantObstacles),
       Make<rwbc::SensorState>(t::kPlantSensors),
       Make<rwbc::RobotDescription>(t::kPlantDescription, rwbc::dds::LatchedQos())},
      rng);
  const std::uint64_t to_plant_command =
      SpoilAll(raw, {Make<rwbc::ActuatorCommand>(t::kPlantCommand)}, rng);
  const std::uint64_t to_plant =
      to_plant_command +
      SpoilAll(raw, {Make<rwbc::Disturbance>(t::kPlantDisturbance, rwbc::dds::LatchedQos())}, rng);
  const std::uint64_t to_echo =
      SpoilAll(raw, {Make<rwbc::ServiceStatus>(t::kStatus, rwbc::dds::LatchedQos())}, rng);
  std::printf("sent %llu to the service, %llu to the plant, %llu to rwbc-echo\n",
              static_cast<unsigned long long>(to_service),
              static_cast<unsigned long long>(to_plant), static_cast<unsigned long long>(to_echo));
  ASSERT_GT(to_service, 300U);

  // The service counted every one (rwbc/status), and never left ACTIVE.
  EXPECT_TRUE(c.WaitFor(
      [&](const Observed& o) { return o.status.undecodable_samples() >= to_service; }, 30s));
  c.With([&](Observed& o) {
    EXPECT_EQ(o.status.undecodable_samples(), to_service);
    for (std::size_t i = statuses_before; i < o.statuses.size(); ++i) {
      EXPECT_EQ(o.statuses[i].mode(), rwbc::SERVICE_MODE_ACTIVE)
          << o.statuses[i].fault_reason() << " / " << o.statuses[i].last_command_reason();
      if (o.statuses[i].mode() != rwbc::SERVICE_MODE_ACTIVE) break;
    }
    return 0;
  });
  EXPECT_NE(processes.Log("service").find("rwbc/goal/posture: dropped a sample that does not "
                                          "decode: PostureGoal."),
            std::string::npos)
      << processes.Log("service");
  // The test's own readers of rwbc/status and rwbc/plant/command dropped theirs too.
  EXPECT_EQ(participant.undecodable_samples(), to_echo + to_plant_command);

  // Control goes on: a valid TCP goal is reached.
  ASSERT_TRUE(
      c.WaitFor([](const Observed& o) { return o.states > 0 && !o.state.tcps().empty(); }, kLong));
  const rwbc::Pose start = c.With([](Observed& o) { return o.state.tcps().at(0).actual_pose(); });
  rwbc::TcpGoal goal;
  goal.goal_id(1);
  goal.tcp_name("right");
  goal.target_pose(Offset(start, 0.05, 0.0, 0.03));
  goal.reference_frame("world");
  goal.duration_s(1.0);
  goal.interpolation(rwbc::INTERPOLATION_CUBIC);
  ASSERT_TRUE(c.SendTcpGoal(goal));
  const rwbc::GoalStatus done = c.WaitForGoal(
      1, {rwbc::GOAL_STATE_SUCCEEDED, rwbc::GOAL_STATE_ABORTED, rwbc::GOAL_STATE_REJECTED}, kLong);
  EXPECT_EQ(done.status(), rwbc::GOAL_STATE_SUCCEEDED) << done.reason();
  EXPECT_EQ(c.With([](Observed& o) { return o.status.mode(); }), rwbc::SERVICE_MODE_ACTIVE);

  // rwbc-echo lives and still prints the service's status.
  const std::size_t printed = ReadFile(processes.File("echo.out")).size();
  const auto deadline = std::chrono::steady_clock::now() + 20s;
  while (ReadFile(processes.File("echo.out")).size() == printed &&
         std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(50ms);
  }
  EXPECT_TRUE(echo.running()) << processes.Log("echo");
  EXPECT_GT(ReadFile(processes.File("echo.out")).size(), printed) << processes.Log("echo");
  EXPECT_NE(processes.Log("echo").find("rwbc/status: dropped a sample that does not decode"),
            std::string::npos)
      << processes.Log("echo");

  // Every process ends cleanly; the plant counted what it was sent.
  ASSERT_TRUE(service.running()) << processes.Log("service");
  ASSERT_TRUE(plant.running()) << processes.Log("plant");
  echo.Signal(SIGINT);
  service.Signal(SIGTERM);
  const auto service_rc = service.Wait(20s);
  ASSERT_TRUE(service_rc.has_value());
  EXPECT_EQ(*service_rc, 0) << processes.Log("service");
  plant.Signal(SIGINT);
  const auto plant_rc = plant.Wait(20s);
  ASSERT_TRUE(plant_rc.has_value());
  EXPECT_EQ(*plant_rc, 0) << processes.Log("plant");
  EXPECT_EQ(ReadStats(stats).at("undecodable_samples"), static_cast<double>(to_plant))
      << processes.Log("plant");
  const auto echo_rc = echo.Wait(20s);
  ASSERT_TRUE(echo_rc.has_value());
  EXPECT_EQ(*echo_rc, 0) << processes.Log("echo");
}

}  // namespace
}  // namespace rwbc::test
