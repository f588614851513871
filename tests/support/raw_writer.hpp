#pragma once

// Sends arbitrary bytes as samples of any type name, and spoils valid samples in the ways a
// buggy or hostile peer could: what the wire tests write to the real processes.
#include <fastdds/rtps/common/SerializedPayload.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <fastdds/dds/topic/TopicDataType.hpp>
#include <functional>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "rwbc/dds/cdr_check.hpp"
#include "rwbc/dds/endpoint.hpp"
#include "rwbc/dds/topics.hpp"

namespace rwbc::test {

using Bytes = std::vector<std::uint8_t>;

/// A type whose samples are their serialized payload, encapsulation header included, sent
/// verbatim under \p type_name: peers decode it as that type.
class RawPayloadType final : public eprosima::fastdds::dds::TopicDataType {
 public:
  RawPayloadType(const std::string& type_name, std::uint32_t max_bytes) {
    setName(type_name.c_str());
    m_typeSize = max_bytes;
    m_isGetKeyDefined = false;
  }
  bool serialize(void* data, eprosima::fastrtps::rtps::SerializedPayload_t* payload) override {
    const Bytes& b = *static_cast<const Bytes*>(data);
    if (b.size() > payload->max_size) return false;
    if (!b.empty()) std::memcpy(payload->data, b.data(), b.size());
    payload->length = static_cast<std::uint32_t>(b.size());
    payload->encapsulation = b.size() >= 2 && b[1] == 0 ? CDR_BE : CDR_LE;
    return true;
  }
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override {
    static_cast<Bytes*>(data)->assign(payload->data, payload->data + payload->length);
    return true;
  }
  std::function<std::uint32_t()> getSerializedSizeProvider(void* data) override {
    return [data] { return static_cast<std::uint32_t>(static_cast<Bytes*>(data)->size()); };
  }
  void* createData() override { return new Bytes(); }
  void deleteData(void* data) override { delete static_cast<Bytes*>(data); }
  bool getKey(void*, eprosima::fastrtps::rtps::InstanceHandle_t*, bool) override { return false; }
};

/// A writer of raw payloads on \p topic_name under \p type_name.
class RawWriter {
 public:
  RawWriter(dds::Participant& participant, const std::string& topic_name,
            const std::string& type_name, const dds::Qos& qos, std::uint32_t max_bytes = 1 << 20)
      : core_(participant, topic_name, std::make_unique<RawPayloadType>(type_name, max_bytes),
              qos) {}
  bool Write(const Bytes& payload) { return core_.Write(&payload); }
  bool WaitForMatch(std::chrono::milliseconds timeout, std::int32_t count = 1) const {
    return core_.matches().WaitFor(count, timeout);
  }
  eprosima::fastdds::dds::DataWriter& native() { return core_.native(); }

 private:
  dds::detail::WriterCore core_;
};

/// \return \p sample serialized by its PubSubType, encapsulation header included.
template <class T>
Bytes Serialize(const T& sample) {
  typename dds::TopicTraits<T>::PubSubType type;
  T copy = sample;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(&copy)());
  if (!type.serialize(&copy, &payload)) return {};
  return Bytes(payload.data, payload.data + payload.length);
}

/// A payload that is not a sample of its type, and how it was made.
struct Spoiled {
  std::string how;
  Bytes bytes;
};

inline void PutU32(Bytes& b, std::size_t at, std::uint32_t v, bool little) {
  for (int i = 0; i < 4; ++i) {
    const int shift = little ? 8 * i : 8 * (3 - i);
    b[at + static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(v >> shift);
  }
}

/// Payloads made from \p valid (a sample of \p type_name) that CheckCdr rejects: first, invalid
/// by construction (the unit tests check that CheckCdr rejects each), every boolean
/// set to 2, every enum to 77 (or its count), every sequence length past its bound (by one and
/// by 2^32 - 16), every non-empty string's NUL replaced, the header's encapsulation made
/// XCDR2; then \p random_count each of truncations, flipped bytes and random bytes (of random
/// length from 1 to \p max_bytes), drawn from \p rng and kept only if CheckCdr rejects them.
inline std::vector<Spoiled> SpoilPayloads(const std::string& type_name, const Bytes& valid,
                                          std::mt19937& rng, int random_count,
                                          std::size_t max_bytes) {
  std::vector<Spoiled> out;
  // Fast DDS pads a payload with zeros to a multiple of 4 bytes on the wire, which can give a
  // string cut before its NUL its NUL back: judge (and send) payloads as they arrive.
  auto rejected = [&](Bytes& b) {
    b.resize((b.size() + 3) / 4 * 4, 0);
    return !dds::CheckCdr(type_name, b.data(), b.size(), nullptr);
  };
  for (const dds::CdrLeaf& leaf : dds::CdrLeaves(type_name, valid.data(), valid.size())) {
    Bytes b = valid;
    switch (leaf.kind) {
      case dds::CdrLeaf::Kind::kBool:
        b[leaf.offset] = 2;
        out.push_back({leaf.path + " = boolean byte 2", b});
        break;
      case dds::CdrLeaf::Kind::kEnum:
        PutU32(b, leaf.offset, std::max<std::uint32_t>(77, leaf.bound), leaf.little_endian);
        out.push_back({leaf.path + " = enum 77", b});
        break;
      case dds::CdrLeaf::Kind::kSequenceLength:
        PutU32(b, leaf.offset, leaf.bound + 1, leaf.little_endian);
        out.push_back({leaf.path + " length = bound + 1", b});
        PutU32(b, leaf.offset, 0xFFFFFFF0U, leaf.little_endian);
        out.push_back({leaf.path + " length = 2^32 - 16", b});
        break;
      case dds::CdrLeaf::Kind::kStringLength: {
        std::uint32_t length = 0;
        for (int i = 0; i < 4; ++i) {
          const int shift = leaf.little_endian ? 8 * i : 8 * (3 - i);
          length |= std::uint32_t{valid[leaf.offset + static_cast<std::size_t>(i)]} << shift;
        }
        if (length == 0) break;
        b[leaf.offset + 4 + length - 1] = 'x';
        out.push_back({leaf.path + " without its NUL", b});
        PutU32(b, leaf.offset, leaf.bound + 2, leaf.little_endian);
        if (rejected(b)) out.push_back({leaf.path + " length = bound + 2", b});
        break;
      }
    }
  }
  {
    Bytes b = valid;
    b[1] = 0x07;  // PL_CDR2_LE
    out.push_back({"encapsulation XCDR2", b});
  }
  std::uniform_int_distribution<std::size_t> byte_at(0, valid.size() - 1);
  std::uniform_int_distribution<int> bit(0, 7);
  std::uniform_int_distribution<int> byte_value(0, 255);
  for (int i = 0; i < random_count; ++i) {
    // At least one byte: an empty payload is no sample at all. Fast DDS's reader discards such
    // a DATA before any decoder and never acknowledges it, so the sending writer's reliable
    // stream to that reader stalls (that writer's only; the reader's process goes on).
    Bytes cut(valid.begin(), valid.begin() + 1 +
                                 static_cast<std::ptrdiff_t>(byte_at(rng)) %
                                     static_cast<std::ptrdiff_t>(valid.size() - 1));
    if (rejected(cut))
      out.push_back({"truncated to " + std::to_string(cut.size()) + " bytes", cut});
    Bytes flipped = valid;
    const int flips = 1 + i % 4;
    for (int f = 0; f < flips; ++f) {
      flipped[byte_at(rng)] ^= static_cast<std::uint8_t>(1U << bit(rng));
    }
    if (rejected(flipped)) out.push_back({std::to_string(flips) + " bits flipped", flipped});
    Bytes noise(std::uniform_int_distribution<std::size_t>(1, max_bytes)(rng));
    for (auto& v : noise) v = static_cast<std::uint8_t>(byte_value(rng));
    if (noise.size() >= 2 && i % 2 == 0) {
      noise[0] = 0;  // half of them with a plain CDR header, to get past it
      noise[1] = 1;
    }
    if (rejected(noise)) {
      out.push_back({std::to_string(noise.size()) + " random bytes", std::move(noise)});
    }
  }
  return out;
}

}  // namespace rwbc::test
