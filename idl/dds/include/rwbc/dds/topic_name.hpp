#pragma once

#include <string>
#include <string_view>

namespace rwbc::dds {

/// Full DDS topic name of an rwbc topic.
///
/// Scheme: `rwbc/<suffix>` without a robot namespace, `<ns>/rwbc/<suffix>` with one, e.g.
/// TopicName("", "plant/sensors") == "rwbc/plant/sensors" and
/// TopicName("justin2", "state") == "justin2/rwbc/state". The namespace is one or more segments
/// separated by '/'; the suffix likewise. A segment is 1..63 characters of [A-Za-z0-9_] that does
/// not start with a digit (the ROS 2 rule, so names map onto ROS 2 topics unchanged); no leading,
/// trailing or doubled '/'.
/// \param robot_namespace topic prefix from the robot's configuration, "" for none.
/// \param suffix topic within rwbc, e.g. one of rwbc::dds::topics.
/// \return the full name.
/// \throws std::invalid_argument naming the offending string, position and character.
std::string TopicName(std::string_view robot_namespace, std::string_view suffix);

/// Checks a robot namespace (as TopicName does); "" is valid.
/// \return "" if valid, else why not.
std::string ValidateNamespace(std::string_view robot_namespace);

}  // namespace rwbc::dds
