#pragma once
/// \file
/// The one error type of every configuration file (model.yaml, collision.yaml, service.yaml,
/// controller.yaml, plant.yaml): the message names the file, the key path, the value and what was
/// expected, e.g. `collision.yaml: hulls[3].radius = -0.1: expected a number >= 0 (line 40)`.

#include <stdexcept>

namespace rwbc::config {

/// Thrown for unreadable, malformed or invalid configuration; the message says where and why.
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace rwbc::config
