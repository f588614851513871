#pragma once

#include <fastdds/rtps/common/SerializedPayload.h>

#include <cstdint>
#include <string_view>

#include "rwbc/dds/cdr_check.hpp"

namespace rwbc::dds {

namespace detail {

/// Samples that did not decode on the calling thread, and why the last one did not. Fast DDS
/// decodes inside take_next_sample on the thread that takes, so ReaderCore compares the count
/// before and after a take to learn what its topic dropped.
struct DecodeFailures {
  std::uint64_t count{0};
  CdrProblem last;
};
DecodeFailures& ThisThreadDecodeFailures() noexcept;

/// \return CheckCdr() of \p payload for \p type_name; counts and keeps the problem if it fails.
bool PassesSchema(std::string_view type_name,
                  const eprosima::fastrtps::rtps::SerializedPayload_t& payload) noexcept;
/// Counts a failure of the generated decoder: \p what, or the exception now being handled.
void NoteDecodeFailure(std::string_view type_name, const char* what) noexcept;
void NoteDecodeException(std::string_view type_name) noexcept;

}  // namespace detail

/// The generated PubSubType \p Generated with a decoder that cannot throw or over-allocate:
/// every sample is checked against the IDL (CheckCdr) before the generated code reads it, and
/// anything the generated code still throws is caught. A sample that fails either is refused
/// (deserialize returns false, the sample untouched) and counted for the reader that took it.
/// Every Reader and Writer of ours uses it (TopicTraits); the type name on the wire is the
/// generated one, so peers see no difference.
template <class Generated>
class CheckedType final : public Generated {
 public:
  CheckedType() : type_name_(this->getName()) {}

  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override {
    if (payload == nullptr || !detail::PassesSchema(type_name_, *payload)) return false;
    try {
      if (Generated::deserialize(payload, data)) return true;
      detail::NoteDecodeFailure(type_name_, "the generated decoder refused it");
    } catch (...) {
      detail::NoteDecodeException(type_name_);
    }
    return false;
  }

 private:
  std::string_view type_name_;  // points into the base's name, which lives as long as *this
};

}  // namespace rwbc::dds
