// What the check before decoding costs a reader: CheckCdr alone, and the checked decoder against
// the generated one (the anchor, in the same process), for the plant's sensor sample (the 1 kHz
// stream the service reads) and the service's command (what the plant reads).
//
//   build/release/bin/bench_cdr_check --benchmark_repetitions=5 --benchmark_report_aggregates_only
#include <benchmark/benchmark.h>
#include <fastdds/rtps/common/SerializedPayload.h>

#include "raw_writer.hpp"
#include "rwbc/dds/cdr_check.hpp"
#include "rwbc/dds/topics.hpp"
#include "rwbc_samples.hpp"

namespace {

using rwbc::test::Bytes;

template <class T>
eprosima::fastrtps::rtps::SerializedPayload_t Payload(const T& sample) {
  const Bytes b = rwbc::test::Serialize(sample);
  eprosima::fastrtps::rtps::SerializedPayload_t p(static_cast<std::uint32_t>(b.size()));
  std::copy(b.begin(), b.end(), p.data);
  p.length = static_cast<std::uint32_t>(b.size());
  return p;
}

template <class T>
T Sample();
template <>
rwbc::SensorState Sample() {
  return rwbc::test::samples::MakeSensorState(43, 4);  // Justin's plant
}
template <>
rwbc::ActuatorCommand Sample() {
  rwbc::ActuatorCommand c = rwbc::test::samples::Sample<rwbc::ActuatorCommand>();
  c.modes(std::vector<rwbc::JointMode>(43, rwbc::JOINT_MODE_TORQUE));
  c.torques_nm(std::vector<double>(43, 1.0));
  c.positions_rad(std::vector<double>(43, 0.0));
  return c;
}

template <class T>
void BM_Check(benchmark::State& state) {
  auto payload = Payload(Sample<T>());
  const std::string name = typename rwbc::dds::TopicTraits<T>::PubSubType().getName();
  for (auto _ : state) {
    benchmark::DoNotOptimize(rwbc::dds::CheckCdr(name, payload.data, payload.length, nullptr));
  }
}

template <class T, class Type>
void BM_Decode(benchmark::State& state) {
  auto payload = Payload(Sample<T>());
  Type type;
  T out;
  for (auto _ : state) {
    benchmark::DoNotOptimize(type.deserialize(&payload, &out));
    benchmark::ClobberMemory();
  }
}

BENCHMARK(BM_Check<rwbc::SensorState>);
BENCHMARK(BM_Decode<rwbc::SensorState, rwbc::SensorStatePubSubType>)
    ->Name("BM_DecodeGenerated/SensorState");
BENCHMARK(BM_Decode<rwbc::SensorState, rwbc::dds::TopicTraits<rwbc::SensorState>::PubSubType>)
    ->Name("BM_DecodeChecked/SensorState");
BENCHMARK(BM_Check<rwbc::ActuatorCommand>);
BENCHMARK(BM_Decode<rwbc::ActuatorCommand, rwbc::ActuatorCommandPubSubType>)
    ->Name("BM_DecodeGenerated/ActuatorCommand");
BENCHMARK(
    BM_Decode<rwbc::ActuatorCommand, rwbc::dds::TopicTraits<rwbc::ActuatorCommand>::PubSubType>)
    ->Name("BM_DecodeChecked/ActuatorCommand");

}  // namespace

BENCHMARK_MAIN();
