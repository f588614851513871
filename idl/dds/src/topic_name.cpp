#include "rwbc/dds/topic_name.hpp"

#include <cctype>
#include <stdexcept>

namespace rwbc::dds {

namespace {

constexpr std::size_t kMaxSegmentLength = 63;

bool IsSegmentChar(char c) { return std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '_'; }

// "" if \p path is one or more valid segments separated by single '/', else the reason.
std::string ValidatePath(std::string_view path, std::string_view what) {
  const auto quoted = [&] { return std::string(what) + " '" + std::string(path) + "'"; };
  if (path.empty()) {
    return quoted() + " is empty";
  }
  std::size_t segment_start = 0;
  for (std::size_t i = 0; i <= path.size(); ++i) {
    if (i == path.size() || path[i] == '/') {
      const std::size_t length = i - segment_start;
      if (length == 0) {
        return quoted() + ": empty segment at position " + std::to_string(i) +
               " (leading, trailing or doubled '/')";
      }
      if (length > kMaxSegmentLength) {
        return quoted() + ": segment at position " + std::to_string(segment_start) + " has " +
               std::to_string(length) + " characters, at most " +
               std::to_string(kMaxSegmentLength) + " allowed";
      }
      if (std::isdigit(static_cast<unsigned char>(path[segment_start])) != 0) {
        return quoted() + ": segment at position " + std::to_string(segment_start) +
               " starts with a digit";
      }
      segment_start = i + 1;
    } else if (!IsSegmentChar(path[i])) {
      return quoted() + ": character '" + std::string(1, path[i]) + "' at position " +
             std::to_string(i) + " is not one of [A-Za-z0-9_/]";
    }
  }
  return {};
}

}  // namespace

std::string ValidateNamespace(std::string_view robot_namespace) {
  if (robot_namespace.empty()) {
    return {};
  }
  return ValidatePath(robot_namespace, "robot namespace");
}

std::string TopicName(std::string_view robot_namespace, std::string_view suffix) {
  if (std::string error = ValidateNamespace(robot_namespace); !error.empty()) {
    throw std::invalid_argument("rwbc::dds::TopicName: " + error);
  }
  if (std::string error = ValidatePath(suffix, "topic suffix"); !error.empty()) {
    throw std::invalid_argument("rwbc::dds::TopicName: " + error);
  }
  std::string name;
  name.reserve(robot_namespace.size() + suffix.size() + 6);
  if (!robot_namespace.empty()) {
    name.append(robot_namespace).append("/");
  }
  name.append("rwbc/").append(suffix);
  return name;
}

}  // namespace rwbc::dds
