#include "rwbc/dds/checked_type.hpp"

#include <cstdio>
#include <exception>
#include <stdexcept>
#include <string>

namespace rwbc::dds::detail {

DecodeFailures& ThisThreadDecodeFailures() noexcept {
  thread_local DecodeFailures failures;
  return failures;
}

const CdrStruct& SchemaOf(std::string_view type_name) {
  const CdrStruct* s = FindCdrStruct(type_name);
  if (s == nullptr) {
    throw std::logic_error("rwbc::dds::CheckedType: '" + std::string(type_name) +
                           "' is not a struct of idl/rwbc.idl");
  }
  return *s;
}

bool PassesSchema(const CdrStruct& type,
                  const eprosima::fastrtps::rtps::SerializedPayload_t& payload) noexcept {
  DecodeFailures& f = ThisThreadDecodeFailures();
  if (CheckCdr(type, payload.data, payload.length, &f.last)) return true;
  ++f.count;
  return false;
}

void NoteDecodeFailure(std::string_view type_name, const char* what) noexcept {
  DecodeFailures& f = ThisThreadDecodeFailures();
  ++f.count;
  f.last.offset = 0;
  std::snprintf(f.last.text, sizeof f.last.text, "%.*s: %s", static_cast<int>(type_name.size()),
                type_name.data(), what);
}

void NoteDecodeException(std::string_view type_name) noexcept {
  // fastcdr's exceptions (BadParamException, NotEnoughMemoryException) are std::exceptions.
  try {
    throw;
  } catch (const std::exception& e) {
    NoteDecodeFailure(type_name, e.what());
  } catch (...) {
    NoteDecodeFailure(type_name, "the generated decoder threw an unknown exception");
  }
}

}  // namespace rwbc::dds::detail
