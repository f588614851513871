// CheckCdr and CheckedType: a sample that does not decode is refused with its field named, the
// decoder never throws and never touches the sample, and a Reader drops and counts it.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdint>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "raw_writer.hpp"
#include "rwbc/dds/cdr_check.hpp"
#include "rwbc/dds/participant.hpp"
#include "rwbc/dds/reader.hpp"
#include "rwbc/dds/topic_name.hpp"
#include "rwbc/dds/topics.hpp"
#include "rwbc/dds/writer.hpp"
#include "rwbc_samples.hpp"
#include "test_domain.hpp"

namespace rwbc::dds {
namespace {

using namespace std::chrono_literals;
using rwbc::test::Bytes;
using rwbc::test::samples::Sample;

template <class T>
std::string TypeName() {
  return typename TopicTraits<T>::PubSubType().getName();
}

template <class T>
bool Decode(const Bytes& bytes, T& out) {
  typename TopicTraits<T>::PubSubType type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<std::uint32_t>(bytes.size()));
  if (!bytes.empty()) std::copy(bytes.begin(), bytes.end(), payload.data);
  payload.length = static_cast<std::uint32_t>(bytes.size());
  return type.deserialize(&payload, &out);
}

std::string Problem(const std::string& type, const Bytes& bytes) {
  CdrProblem problem;
  EXPECT_FALSE(CheckCdr(type, bytes.data(), bytes.size(), &problem));
  return problem.text;
}

template <class T>
class CheckedTypeOf : public ::testing::Test {};

using TopLevelTypes =
    ::testing::Types<rwbc::SensorState, rwbc::ActuatorCommand, rwbc::Disturbance,
                     rwbc::ObstacleArray, rwbc::RobotState, rwbc::Diagnostics,
                     rwbc::RobotDescription, rwbc::TcpGoal, rwbc::PostureGoal, rwbc::GoalStatus,
                     rwbc::GainUpdate, rwbc::GainStatus, rwbc::ServiceCommand, rwbc::ServiceStatus,
                     rwbc::PlantGroundTruth, rwbc::ContactArray>;
TYPED_TEST_SUITE(CheckedTypeOf, TopLevelTypes);

TYPED_TEST(CheckedTypeOf, AcceptsAValidSample) {
  const Bytes valid = rwbc::test::Serialize(Sample<TypeParam>());
  ASSERT_FALSE(valid.empty());
  CdrProblem problem;
  EXPECT_TRUE(CheckCdr(TypeName<TypeParam>(), valid.data(), valid.size(), &problem))
      << problem.text;
  TypeParam out;
  EXPECT_TRUE(Decode(valid, out));
  EXPECT_EQ(out, Sample<TypeParam>());
}

TYPED_TEST(CheckedTypeOf, RefusesEverySpoiledSampleWithoutTouchingTheOutput) {
  const std::string type = TypeName<TypeParam>();
  const Bytes valid = rwbc::test::Serialize(Sample<TypeParam>());
  std::mt19937 rng(20261221);
  const auto spoiled = rwbc::test::SpoilPayloads(type, valid, rng, 200, 2 * valid.size());
  ASSERT_GT(spoiled.size(), 20U);
  TypeParam untouched;
  untouched.header().seq(987654321);
  std::uint64_t refused = 0;
  for (const auto& s : spoiled) {
    SCOPED_TRACE(s.how);
    const std::string why = Problem(type, s.bytes);
    EXPECT_FALSE(why.empty());
    TypeParam out = untouched;
    bool decoded = true;
    EXPECT_NO_THROW(decoded = Decode(s.bytes, out));
    EXPECT_FALSE(decoded);
    EXPECT_EQ(out, untouched);
    refused += decoded ? 0 : 1;
  }
  EXPECT_EQ(refused, spoiled.size());
}

TYPED_TEST(CheckedTypeOf, RandomBytesNeverThrowAndWhatPassesTheCheckDecodes) {
  const std::string type = TypeName<TypeParam>();
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> byte(0, 255);
  for (int i = 0; i < 500; ++i) {
    Bytes b(std::uniform_int_distribution<std::size_t>(0, 600)(rng));
    for (auto& v : b) v = static_cast<std::uint8_t>(byte(rng));
    if (b.size() >= 2) {
      b[0] = 0;
      b[1] = static_cast<std::uint8_t>(i % 2);
    }
    const bool passes = CheckCdr(type, b.data(), b.size(), nullptr);
    TypeParam out;
    bool decoded = false;
    EXPECT_NO_THROW(decoded = Decode(b, out));
    EXPECT_EQ(decoded, passes) << "payload " << i << " of " << b.size() << " bytes";
  }
}

TEST(CdrCheck, NamesTheFieldAndTheReason) {
  const std::string type = "rwbc::PostureGoal";
  const Bytes valid = rwbc::test::Serialize(Sample<rwbc::PostureGoal>());
  const auto leaves = CdrLeaves(type, valid.data(), valid.size());
  auto find = [&](const std::string& path) {
    for (const auto& l : leaves) {
      if (l.path == path) return l;
    }
    ADD_FAILURE() << "no leaf " << path;
    return leaves.front();
  };
  {
    Bytes b = valid;
    b[find("PostureGoal.use_torso_pose").offset] = 2;
    EXPECT_NE(Problem(type, b).find("PostureGoal.use_torso_pose: boolean byte 2, expected 0 or 1"),
              std::string::npos)
        << Problem(type, b);
  }
  {
    Bytes b = valid;
    const auto at = find("PostureGoal.joint_names").offset;
    rwbc::test::PutU32(b, at, 129, true);
    EXPECT_NE(Problem(type, b).find(
                  "PostureGoal.joint_names: sequence of 129 elements, its bound is 128"),
              std::string::npos)
        << Problem(type, b);
  }
  {
    Bytes b = valid;
    rwbc::test::PutU32(b, find("PostureGoal.interpolation").offset, 77, true);
    EXPECT_NE(Problem(type, b).find(
                  "PostureGoal.interpolation: 77 is not an enumerator of Interpolation (it has 3)"),
              std::string::npos)
        << Problem(type, b);
  }
  {
    Bytes b = valid;
    const auto at = find("PostureGoal.joint_names[1]").offset;  // "neck_tilt", 10 bytes
    b[at + 4 + 9] = 'x';
    EXPECT_NE(Problem(type, b).find("PostureGoal.joint_names[1]: string of 10 bytes does not end"),
              std::string::npos)
        << Problem(type, b);
  }
  {
    const Bytes b(valid.begin(), valid.begin() + 30);
    EXPECT_NE(
        Problem(type, b).find("PostureGoal.torso_pose.position_m.x: the payload ends at byte 30"),
        std::string::npos)
        << Problem(type, b);
  }
  EXPECT_NE(Problem("rwbc::NoSuchType", valid).find("not a struct of the IDL"), std::string::npos);
}

TEST(CdrCheck, BigEndianSamplesAreReadInTheirOrder) {
  // A ServiceCommand written big-endian by hand: header (16), request_id (8), command (4),
  // task_name "ab" (4 + 3).
  Bytes b = {0, 0, 0, 0};
  b.resize(4 + 24, 0);
  for (std::uint8_t v : {0, 0, 0, 4}) b.push_back(v);                 // COMMAND_KIND_ENABLE_TASK
  for (std::uint8_t v : {0, 0, 0, 3, 0x61, 0x62, 0}) b.push_back(v);  // "ab"
  CdrProblem problem;
  EXPECT_TRUE(CheckCdr("rwbc::ServiceCommand", b.data(), b.size(), &problem)) << problem.text;
  rwbc::ServiceCommand out;
  ASSERT_TRUE(Decode(b, out));
  EXPECT_EQ(out.command(), rwbc::COMMAND_KIND_ENABLE_TASK);
  EXPECT_EQ(out.task_name().to_string(), "ab");
  b[4 + 24 + 3] = 7;  // 7 is past the last enumerator (6)
  EXPECT_NE(Problem("rwbc::ServiceCommand", b).find("7 is not an enumerator of CommandKind"),
            std::string::npos);
}

TEST(CdrCheck, TheGeneratedDecoderAloneThrowsWhereTheCheckedOneRefuses) {
  // Why CheckedType exists: fastddsgen's decoder lets fastcdr's BadParamException out, and Fast
  // DDS does not catch it in take_next_sample, so one such sample ends the process.
  Bytes b = rwbc::test::Serialize(Sample<rwbc::PostureGoal>());
  b[CdrLeaves("rwbc::PostureGoal", b.data(), b.size()).front().offset] = 2;  // use_torso_pose
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<std::uint32_t>(b.size()));
  std::copy(b.begin(), b.end(), payload.data);
  payload.length = static_cast<std::uint32_t>(b.size());
  rwbc::PostureGoal out;
  EXPECT_ANY_THROW(rwbc::PostureGoalPubSubType().deserialize(&payload, &out));
  EXPECT_FALSE(CheckedType<rwbc::PostureGoalPubSubType>().deserialize(&payload, &out));
}

TEST(ReaderCore, DropsWhatDoesNotDecodeAndDeliversWhatDoes) {
  // Pins Fast DDS 2.9's behaviour that ReaderCore::TakeNext relies on: a sample whose decoder
  // returns false is removed and never returned; the next one is.
  Participant pub(test::TestDomain(3), {test::LoopbackProfile(), "", "raw"});
  Participant sub(test::TestDomain(3), {test::LoopbackProfile(), "", "sub"});
  const std::string topic = TopicName("", topics::kGoalPosture);
  rwbc::test::RawWriter raw(pub, topic, "rwbc::PostureGoal", ReliableQos(16));
  std::mutex mutex;
  std::vector<std::uint64_t> received;
  Reader<rwbc::PostureGoal> reader(sub, topic, ReliableQos(16), [&](const rwbc::PostureGoal& g) {
    std::lock_guard<std::mutex> lock(mutex);
    received.push_back(g.goal_id());
  });
  ASSERT_TRUE(raw.WaitForMatch(10s));
  ASSERT_TRUE(reader.WaitForMatch(10s));

  rwbc::PostureGoal goal = Sample<rwbc::PostureGoal>();
  auto valid = [&](std::uint64_t id) {
    goal.goal_id(id);
    return rwbc::test::Serialize(goal);
  };
  Bytes spoiled = valid(0);
  spoiled[CdrLeaves("rwbc::PostureGoal", spoiled.data(), spoiled.size()).front().offset] = 2;
  const Bytes bad = spoiled;
  const Bytes truncated(bad.begin(), bad.begin() + 11);
  // Back to back, so that some land in the reader's history together.
  for (const Bytes* b : {&bad, &truncated}) ASSERT_TRUE(raw.Write(*b));
  ASSERT_TRUE(raw.Write(valid(1)));
  for (const Bytes* b : {&bad, &bad, &truncated}) ASSERT_TRUE(raw.Write(*b));
  ASSERT_TRUE(raw.Write(valid(2)));
  ASSERT_TRUE(raw.Write(bad));
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  while (reader.undecodable_samples() < 6 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(1ms);
  }
  std::this_thread::sleep_for(50ms);
  std::lock_guard<std::mutex> lock(mutex);
  EXPECT_EQ(received, (std::vector<std::uint64_t>{1, 2}));
  EXPECT_EQ(reader.undecodable_samples(), 6U);
  EXPECT_EQ(sub.undecodable_samples(), 6U);
}

}  // namespace
}  // namespace rwbc::dds
