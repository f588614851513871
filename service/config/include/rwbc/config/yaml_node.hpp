#pragma once
/// \file
/// The one YAML key-path helper of the configuration parsers (rwbc-service's and rwbc-plant's):
/// a node that knows its file and key path, and readers that fail with a ConfigError naming the
/// file, the path, the value as it reads and the line, e.g.
/// `plant.yaml: solver.iterations = 0: expected an integer in [1, 10000] (line 14)`.

#include <yaml-cpp/yaml.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <initializer_list>
#include <string>
#include <string_view>

#include "rwbc/config/config_error.hpp"

namespace rwbc::config::yaml {

/// A node and where it sits: the file and the key path from the document root.
struct Node {
  YAML::Node node;
  const std::string* file{nullptr};
  std::string path;

  /// The child at `key` (an undefined node, reported as "null", if it is missing).
  [[nodiscard]] Node Key(const std::string& key) const;
  /// The element `i` of a sequence (undefined if there is none).
  [[nodiscard]] Node Index(std::size_t i) const;
  /// True if this is a map with `key`.
  [[nodiscard]] bool Has(const std::string& key) const;
};

/// The value as it reads in the file: numbers bare, strings quoted, collections in flow style.
[[nodiscard]] std::string Show(const YAML::Node& node);

/// Throws "<file>: <path> = <value>: <expected> (line N)".
[[noreturn]] void Fail(const Node& n, const std::string& expected);
/// Throws "<file>: <path>: <problem> (line N)" (no value: for a key that is missing or unknown).
[[noreturn]] void FailAt(const Node& n, const std::string& problem);

/// A map whose keys are all in `allowed`.
void ExpectMap(const Node& n, std::initializer_list<std::string_view> allowed);
/// A sequence.
void ExpectSequence(const Node& n);
/// The child at `key`, which must be there.
[[nodiscard]] Node Required(const Node& n, const std::string& key);

/// A finite number; else Fail(n, expected).
[[nodiscard]] double Number(const Node& n, const std::string& expected = "expected a number");
/// An integer in [min, max].
[[nodiscard]] std::int64_t Integer(const Node& n, std::int64_t min, std::int64_t max);
/// true or false.
[[nodiscard]] bool Bool(const Node& n);
/// A non-empty string.
[[nodiscard]] std::string String(const Node& n);

/// The file the child `key` of `parent` names: required, `${NAME}` replaced by the environment
/// variable NAME (unset: an error naming it), relative to `base` unless absolute, and an existing
/// regular file. \return the path, normalised.
[[nodiscard]] std::string FilePath(const Node& parent, const std::string& key,
                                   const std::filesystem::path& base);

/// Parses `text` (`file` names it in messages; the returned root's `file` is unset).
[[nodiscard]] Node LoadDocument(const std::string& text, const std::string& file);
/// The whole file; ConfigError if it cannot be read.
[[nodiscard]] std::string ReadFile(const std::string& path);

}  // namespace rwbc::config::yaml
