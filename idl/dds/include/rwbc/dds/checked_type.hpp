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

/// \return the IDL struct of a generated type's name. \throws std::logic_error if the IDL's
/// schema has no such struct (a type that is not from idl/rwbc.idl).
const CdrStruct& SchemaOf(std::string_view type_name);

/// \return CheckCdr() of \p payload; counts and keeps the problem if it fails.
bool PassesSchema(const CdrStruct& type,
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
  CheckedType() : type_name_(this->getName()), schema_(detail::SchemaOf(type_name_)) {}

  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override {
    if (payload == nullptr || !detail::PassesSchema(schema_, *payload)) return false;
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
  const detail::CdrStruct& schema_;
};

}  // namespace rwbc::dds
