// Every top-level type survives serialize -> deserialize through its PubSubType (the checked
// one every Reader uses) with all fields equal, and a sample filled to its bounds fits the
// type's announced maximum size.
#include <fastdds/rtps/common/SerializedPayload.h>
#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <vector>

#include "rwbc/dds/topics.hpp"
#include "rwbc_samples.hpp"

namespace rwbc::dds {
namespace {

template <class T>
T RoundTrip(const T& in) {
  typename TopicTraits<T>::PubSubType type;
  T copy = in;  // serialize() takes a non-const pointer
  const std::uint32_t size = type.getSerializedSizeProvider(&copy)();
  eprosima::fastrtps::rtps::SerializedPayload_t payload(size);
  EXPECT_TRUE(type.serialize(&copy, &payload));
  EXPECT_LE(payload.length, size);
  T out;
  EXPECT_TRUE(type.deserialize(&payload, &out));
  return out;
}

using test::samples::MakeRobotDescription;
using test::samples::MakeSensorState;
using test::samples::Sample;

template <class T>
class SerializationOf : public ::testing::Test {};

using TopLevelTypes =
    ::testing::Types<rwbc::SensorState, rwbc::ActuatorCommand, rwbc::Disturbance,
                     rwbc::ObstacleArray, rwbc::RobotState, rwbc::Diagnostics,
                     rwbc::RobotDescription, rwbc::TcpGoal, rwbc::PostureGoal, rwbc::GoalStatus,
                     rwbc::GainUpdate, rwbc::GainStatus, rwbc::ServiceCommand, rwbc::ServiceStatus,
                     rwbc::PlantGroundTruth, rwbc::ContactArray>;
TYPED_TEST_SUITE(SerializationOf, TopLevelTypes);

TYPED_TEST(SerializationOf, RoundTripKeepsEveryField) {
  const TypeParam in = Sample<TypeParam>();
  EXPECT_EQ(RoundTrip(in), in);
}

TEST(Serialization, SensorStateAtBoundsFitsMaxSize) {
  auto in = MakeSensorState(rwbc::MAX_JOINTS, rwbc::MAX_WHEELS);
  rwbc::SensorStatePubSubType type;
  EXPECT_LE(type.getSerializedSizeProvider(&in)(), type.m_typeSize);
  EXPECT_EQ(RoundTrip(in), in);
}

TEST(Serialization, RobotDescriptionWithLargeUrdf) {
  const rwbc::RobotDescription r = MakeRobotDescription(200'000);
  const auto out = RoundTrip(r);
  EXPECT_EQ(out, r);
  EXPECT_GT(out.urdf_utf8().size(), 200'000U);
}

TEST(Serialization, TypeNamesAreModuleScoped) {
  // Cyclone DDS peers match on these names: no ROS-2 style "rwbc::msg::dds_::..." mangling.
  EXPECT_EQ(rwbc::SensorStatePubSubType().getName(), std::string("rwbc::SensorState"));
  EXPECT_EQ(rwbc::ServiceStatusPubSubType().getName(), std::string("rwbc::ServiceStatus"));
}

}  // namespace
}  // namespace rwbc::dds
