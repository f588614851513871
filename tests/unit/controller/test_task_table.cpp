// The task table is the one list of tasks: every row has a unique name, and its weight and spring
// parameters are of its own task (the priority levels: test_controller.cpp).
#include <gtest/gtest.h>

#include <set>
#include <string>

#include "rwbc/core/controller/task_table.hpp"

namespace rwbc::core {
namespace {

bool StartsWith(std::string_view s, std::string_view prefix) {
  return s.substr(0, prefix.size()) == prefix;
}

TEST(TaskTable, RowsAreUniqueAndNameTheirOwnParameters) {
  std::set<std::string> names;
  for (const TaskInfo& task : TaskTable()) {
    EXPECT_TRUE(names.insert(std::string(task.name)).second) << task.name;
    EXPECT_EQ(FindTask(task.name), task.id);
    EXPECT_EQ(std::string(TaskName(task.id)), task.name);
    // "manipulability.right" switches with "manipulability.weight".
    const std::string_view group = task.name.substr(0, task.name.find('.'));
    if (task.weight) {
      const std::string_view weight = Info(*task.weight).name;
      EXPECT_TRUE(StartsWith(weight, group)) << task.name << ": " << weight;
      EXPECT_TRUE(weight.ends_with(".weight")) << weight;
    }
    for (const auto& spring : task.springs) {
      if (!spring) continue;
      const std::string_view name = Info(*spring).name;
      EXPECT_TRUE(StartsWith(name, task.name)) << task.name << ": " << name;
      EXPECT_NE(name.find("stiffness"), std::string_view::npos) << name;
    }
  }
  EXPECT_FALSE(FindTask("cartesian").has_value());
  EXPECT_STREQ(TaskName(TaskId::kCount), "unknown");
  // Every stiffness of a task that has springs is one of its springs (gravity compensation
  // switches them all off), and the table lists no other parameter as a spring.
  std::set<ParamId> springs;
  for (const TaskInfo& task : TaskTable()) {
    for (const auto& spring : task.springs) {
      if (spring) springs.insert(*spring);
    }
  }
  for (const ParamInfo& p : ParameterTable()) {
    bool spring_of_a_task = false;
    for (const TaskInfo& task : TaskTable()) {
      spring_of_a_task = spring_of_a_task ||
                         (task.springs[0] && StartsWith(p.name, std::string(task.name) + ".") &&
                          p.name.find("stiffness") != std::string_view::npos);
    }
    EXPECT_EQ(springs.count(p.id) == 1, spring_of_a_task) << p.name;
  }
}

}  // namespace
}  // namespace rwbc::core
