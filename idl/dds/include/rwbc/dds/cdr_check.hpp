#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

/// Checking a serialized sample against the IDL before anything decodes it.
///
/// The decoders fastddsgen generates trust the bytes: a boolean byte of 2 throws
/// fastcdr::BadParamException out of the DataReader (which ends the process), an enum of 77 is
/// stored as is, a sequence or string past its IDL bound is accepted, and a sequence of enums or
/// strings is resized to the length the sample claims before any element is read (4 G elements
/// of a claimed length). CheckCdr walks the bytes first, with the schema that
/// idl/tools/cdr_schema.py reads from the IDL at build time, and allocates nothing.
namespace rwbc::dds {

/// Why a payload is not a sample of its type: the member path (e.g. "PostureGoal.joint_names[3]"),
/// the byte offset after the 4-byte encapsulation header, and the reason.
struct CdrProblem {
  std::size_t offset{0};
  char text[224]{};
};

/// One place in a valid sample that a reader checks (for tests that spoil samples on purpose).
struct CdrLeaf {
  enum class Kind { kBool, kEnum, kSequenceLength, kStringLength };
  Kind kind;
  std::string path;     ///< e.g. "PostureGoal.use_torso_pose"
  std::size_t offset;   ///< of its first byte in the payload, encapsulation header included
  std::uint32_t bound;  ///< sequence/string bound, number of enumerators; 0 for a boolean
  bool little_endian;   ///< byte order of the payload
};

/// \return true if \p payload (encapsulation header included, \p size bytes) is one XCDR1 sample
/// of the IDL struct \p type_name ("rwbc::PostureGoal"): a plain CDR header (big or little
/// endian), every boolean 0 or 1, every enum one of its enumerators, every sequence and string
/// within its bound, every string NUL-terminated, and no member past the end. Bytes after the
/// last member are allowed (RTPS pads payloads). Otherwise false, with \p problem filled if given.
/// An unknown type name is a problem too. Thread-safe, allocates nothing.
bool CheckCdr(std::string_view type_name, const std::uint8_t* payload, std::size_t size,
              CdrProblem* problem) noexcept;

/// \return true if \p type_name is a struct of the IDL.
bool IsIdlStruct(std::string_view type_name) noexcept;

/// \return the booleans, enums, sequence lengths and string lengths of a valid sample \p payload
/// of \p type_name, in wire order. \throws std::invalid_argument if CheckCdr rejects it.
std::vector<CdrLeaf> CdrLeaves(std::string_view type_name, const std::uint8_t* payload,
                               std::size_t size);

namespace detail {

enum class CdrKind : std::uint8_t { kPrimitive, kBool, kEnum, kString, kSequence, kStruct };

/// A type of the schema. size: bytes of a primitive, bool or enum (its alignment too); bound:
/// a sequence's or string's bound, an enum's number of enumerators; ref: a sequence's element
/// node or a struct's index in CdrSchema::structs; name: an enum's or struct's IDL name.
struct CdrNode {
  CdrKind kind;
  std::uint8_t size;
  std::uint32_t bound;
  std::int32_t ref;
  const char* name;
};

struct CdrField {
  const char* name;
  std::int32_t node;
};

struct CdrStruct {
  const char* name;  ///< scoped: "rwbc::SensorState"
  std::int32_t first_field;
  std::int32_t field_count;
};

struct CdrSchema {
  const CdrNode* nodes;
  const CdrField* fields;
  const CdrStruct* structs;
  std::size_t struct_count;
};

/// The schema of idl/rwbc.idl (generated at build time).
extern const CdrSchema kIdlSchema;

/// \return the struct \p type_name of kIdlSchema, or nullptr.
const CdrStruct* FindCdrStruct(std::string_view type_name) noexcept;

/// CheckCdr for a struct already looked up (what CheckedType calls per sample).
bool CheckCdr(const CdrStruct& type, const std::uint8_t* payload, std::size_t size,
              CdrProblem* problem) noexcept;

}  // namespace detail
}  // namespace rwbc::dds
