#include "rwbc/dds/cdr_check.hpp"

#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <stdexcept>

namespace rwbc::dds {

namespace {

using detail::CdrKind;
using detail::CdrNode;
using detail::CdrSchema;
using detail::CdrStruct;

constexpr std::size_t kHeaderBytes = 4;  // encapsulation kind (2) + options (2)
constexpr int kMaxDepth = 16;            // nesting of members; the IDL has 4

const CdrStruct* FindStruct(const CdrSchema& schema, std::string_view name) noexcept {
  for (std::size_t s = 0; s < schema.struct_count; ++s) {
    if (name == schema.structs[s].name) return &schema.structs[s];
  }
  return nullptr;
}

std::string_view Unscoped(const char* scoped) noexcept {
  std::string_view v(scoped);
  const auto at = v.rfind("::");
  return at == std::string_view::npos ? v : v.substr(at + 2);
}

/// One pass over a payload. Nothing here allocates unless leaves are collected.
class Walk {
 public:
  Walk(const CdrSchema& schema, const std::uint8_t* body, std::size_t size, bool little,
       CdrProblem* problem, std::vector<CdrLeaf>* leaves) noexcept
      : schema_(schema),
        body_(body),
        size_(size),
        little_(little),
        problem_(problem),
        leaves_(leaves) {}

  bool Struct(const CdrStruct& s) noexcept {
    for (std::int32_t f = 0; f < s.field_count; ++f) {
      const auto& field = schema_.fields[s.first_field + f];
      if (!Push(field.name, -1)) return false;
      if (!Node(field.node)) return false;
      --depth_;
    }
    return true;
  }

  bool Root(const CdrStruct& s) noexcept {
    root_ = Unscoped(s.name);
    return Struct(s);
  }

 private:
  struct Segment {
    const char* name;
    std::int64_t index;  // -1: a member, else an element of the sequence named before it
  };

  bool Push(const char* name, std::int64_t index) noexcept {
    if (depth_ == kMaxDepth) return Fail("members nested deeper than %d", kMaxDepth);
    path_[depth_++] = {name, index};
    return true;
  }

  bool Node(std::int32_t index) noexcept {
    const CdrNode& n = schema_.nodes[index];
    switch (n.kind) {
      case CdrKind::kPrimitive:
        return Skip(n.size, 1);
      case CdrKind::kBool: {
        if (!Reach(1, 1, "a boolean")) return false;
        const std::uint8_t b = body_[pos_];
        Leaf(CdrLeaf::Kind::kBool, 0);
        if (b > 1) return Fail("boolean byte %u, expected 0 or 1", static_cast<unsigned>(b));
        ++pos_;
        return true;
      }
      case CdrKind::kEnum: {
        std::uint32_t v = 0;
        if (!ReadU32(v, CdrLeaf::Kind::kEnum, n.bound)) return false;
        if (v >= n.bound) {
          return Fail("%u is not an enumerator of %s (it has %u)", v, n.name, n.bound);
        }
        return true;
      }
      case CdrKind::kString: {
        std::uint32_t length = 0;  // bytes, terminating NUL included
        if (!ReadU32(length, CdrLeaf::Kind::kStringLength, n.bound)) return false;
        if (length == 0) return true;  // some writers send "" as length 0
        if (length - 1 > n.bound) {
          return Fail("string of %u characters, its bound is %u", length - 1, n.bound);
        }
        if (!Reach(1, length, "the string")) return false;
        if (body_[pos_ + length - 1] != 0) {
          return Fail("string of %u bytes does not end in NUL", length);
        }
        pos_ += length;
        return true;
      }
      case CdrKind::kSequence: {
        std::uint32_t count = 0;
        if (!ReadU32(count, CdrLeaf::Kind::kSequenceLength, n.bound)) return false;
        if (count > n.bound)
          return Fail("sequence of %u elements, its bound is %u", count, n.bound);
        if (count == 0) return true;
        const CdrNode& element = schema_.nodes[n.ref];
        if (element.kind == CdrKind::kPrimitive) return Skip(element.size, count);
        for (std::uint32_t i = 0; i < count; ++i) {
          if (!Push(nullptr, i)) return false;
          if (!Node(n.ref)) return false;
          --depth_;
        }
        return true;
      }
      case CdrKind::kStruct:
        return Struct(schema_.structs[n.ref]);
    }
    return Fail("schema node %d has no kind", index);
  }

  /// Moves to the next multiple of \p alignment and checks that \p bytes follow there.
  bool Reach(std::size_t alignment, std::size_t bytes, const char* what) noexcept {
    const std::size_t at = pos_ + (alignment - pos_ % alignment) % alignment;
    if (at > size_ || bytes > size_ - at) {
      return Fail("the payload ends at byte %zu, %s needs bytes %zu to %zu", size_ + kHeaderBytes,
                  what, at + kHeaderBytes, at + kHeaderBytes + bytes - 1);
    }
    pos_ = at;
    return true;
  }

  bool Skip(std::size_t element_size, std::size_t count) noexcept {
    if (!Reach(element_size, element_size * count, "the value")) return false;
    pos_ += element_size * count;
    return true;
  }

  bool ReadU32(std::uint32_t& v, CdrLeaf::Kind kind, std::uint32_t bound) noexcept {
    if (!Reach(4, 4, "a 4-byte value")) return false;
    const std::uint8_t* p = body_ + pos_;
    v = little_ ? (std::uint32_t{p[0]} | std::uint32_t{p[1]} << 8 | std::uint32_t{p[2]} << 16 |
                   std::uint32_t{p[3]} << 24)
                : (std::uint32_t{p[3]} | std::uint32_t{p[2]} << 8 | std::uint32_t{p[1]} << 16 |
                   std::uint32_t{p[0]} << 24);
    Leaf(kind, bound);
    pos_ += 4;
    return true;
  }

  void Leaf(CdrLeaf::Kind kind, std::uint32_t bound) {
    if (leaves_ == nullptr) return;
    leaves_->push_back({kind, Path(), pos_ + kHeaderBytes, bound, little_});
  }

  std::string Path() const {
    std::string path(root_);
    for (int d = 0; d < depth_; ++d) {
      if (path_[d].index >= 0) {
        path += '[';
        path += std::to_string(path_[d].index);
        path += ']';
      } else {
        path += ".";
        path += path_[d].name;
      }
    }
    return path;
  }

  __attribute__((format(printf, 2, 3))) bool Fail(const char* format, ...) noexcept {
    if (problem_ == nullptr) return false;
    problem_->offset = pos_;
    char* out = problem_->text;
    std::size_t room = sizeof problem_->text;
    auto put = [&](int written) {
      if (written < 0) return;
      const auto w = static_cast<std::size_t>(written);
      const std::size_t used = w < room ? w : room - 1;
      out += used;
      room -= used;
    };
    put(std::snprintf(out, room, "%.*s", static_cast<int>(root_.size()), root_.data()));
    for (int d = 0; d < depth_ && room > 1; ++d) {
      if (path_[d].index >= 0) {
        put(std::snprintf(out, room, "[%lld]", static_cast<long long>(path_[d].index)));
      } else {
        put(std::snprintf(out, room, ".%s", path_[d].name));
      }
    }
    put(std::snprintf(out, room, ": "));
    va_list args;
    va_start(args, format);
    put(std::vsnprintf(out, room, format, args));
    va_end(args);
    put(std::snprintf(out, room, " (byte %zu)", pos_ + kHeaderBytes));
    return false;
  }

  const CdrSchema& schema_;
  const std::uint8_t* body_;
  std::size_t size_;
  std::size_t pos_{0};
  bool little_;
  CdrProblem* problem_;
  std::vector<CdrLeaf>* leaves_;
  std::string_view root_;
  Segment path_[kMaxDepth]{};
  int depth_{0};
};

bool Fail(std::string_view type_name, const char* text, CdrProblem* problem) noexcept {
  if (problem != nullptr) {
    problem->offset = 0;
    std::snprintf(problem->text, sizeof problem->text, "%.*s: %s",
                  static_cast<int>(type_name.size()), type_name.data(), text);
  }
  return false;
}

bool Check(const CdrStruct& s, const std::uint8_t* payload, std::size_t size, CdrProblem* problem,
           std::vector<CdrLeaf>* leaves) noexcept {
  if (payload == nullptr || size < kHeaderBytes) {
    return Fail(s.name, "shorter than its 4-byte header", problem);
  }
  // Plain CDR only (the IDL's structs are @final, XCDR1): 0x0000 big, 0x0001 little endian.
  if (payload[0] != 0 || payload[1] > 1) {
    char text[96];
    std::snprintf(text, sizeof text, "encapsulation 0x%02x%02x is not plain CDR (0x0000, 0x0001)",
                  static_cast<unsigned>(payload[0]), static_cast<unsigned>(payload[1]));
    return Fail(s.name, text, problem);
  }
  Walk walk(detail::kIdlSchema, payload + kHeaderBytes, size - kHeaderBytes, payload[1] == 1,
            problem, leaves);
  return walk.Root(s);
}

bool Check(std::string_view type_name, const std::uint8_t* payload, std::size_t size,
           CdrProblem* problem, std::vector<CdrLeaf>* leaves) noexcept {
  const CdrStruct* s = FindStruct(detail::kIdlSchema, type_name);
  if (s == nullptr) return Fail(type_name, "not a struct of the IDL", problem);
  return Check(*s, payload, size, problem, leaves);
}

}  // namespace

bool CheckCdr(std::string_view type_name, const std::uint8_t* payload, std::size_t size,
              CdrProblem* problem) noexcept {
  return Check(type_name, payload, size, problem, nullptr);
}

namespace detail {

const CdrStruct* FindCdrStruct(std::string_view type_name) noexcept {
  return FindStruct(kIdlSchema, type_name);
}

bool CheckCdr(const CdrStruct& type, const std::uint8_t* payload, std::size_t size,
              CdrProblem* problem) noexcept {
  return Check(type, payload, size, problem, nullptr);
}

}  // namespace detail

bool IsIdlStruct(std::string_view type_name) noexcept {
  return FindStruct(detail::kIdlSchema, type_name) != nullptr;
}

std::vector<CdrLeaf> CdrLeaves(std::string_view type_name, const std::uint8_t* payload,
                               std::size_t size) {
  std::vector<CdrLeaf> leaves;
  CdrProblem problem;
  if (!Check(type_name, payload, size, &problem, &leaves)) {
    throw std::invalid_argument(std::string("CdrLeaves: ") + problem.text);
  }
  return leaves;
}

}  // namespace rwbc::dds
