#include <gtest/gtest.h>

#include <cctype>
#include <set>
#include <string>

#include "rwbc/core/common/params.hpp"
#include "rwbc/core/controller/task_table.hpp"

namespace rwbc::core {
namespace {

TEST(Params, DefaultsAreValidAndNamesUnique) {
  EXPECT_FALSE(Validate(ParameterSet::Defaults()).has_value());
  std::set<std::string> names;
  for (const ParamInfo& info : ParameterTable()) {
    EXPECT_TRUE(names.insert(std::string(info.name)).second) << info.name;
    EXPECT_NE(info.name.find('.'), std::string_view::npos) << info.name;
    EXPECT_FALSE(info.unit.empty()) << info.name;
    EXPECT_LE(info.min, info.default_value) << info.name;
    EXPECT_GE(info.max, info.default_value) << info.name;
    EXPECT_EQ(&Info(info.id), &info);
  }
  EXPECT_EQ(names.size(), kNumParams);
}

TEST(Params, PaperGainsAreTheDefaults) {
  const ParameterSet p = ParameterSet::Defaults();
  EXPECT_EQ(p[ParamId::kCartesianRightStiffnessTranslational], 500.0);
  EXPECT_EQ(p[ParamId::kCartesianRightStiffnessRotational], 100.0);
  EXPECT_EQ(p[ParamId::kCartesianRightDampingRatio], 0.7);
}

TEST(Params, LookupByName) {
  const auto id = FindParameter("cartesian.right.stiffness_translational");
  ASSERT_TRUE(id.has_value());
  EXPECT_EQ(*id, ParamId::kCartesianRightStiffnessTranslational);
  EXPECT_FALSE(FindParameter("cartesian.middle.stiffness").has_value());
}

TEST(Params, ValidationNamesFieldAndReason) {
  ParameterSet p = ParameterSet::Defaults();
  p[ParamId::kCartesianLeftDampingRatio] = 3.0;
  const auto error = Validate(p);
  ASSERT_TRUE(error.has_value());
  EXPECT_EQ(error->field, "cartesian.left.damping_ratio");
  EXPECT_NE(error->reason.find("outside [0, 2]"), std::string::npos) << error->reason;

  p = ParameterSet::Defaults();
  p[ParamId::kBaseMassTranslational] = std::numeric_limits<double>::quiet_NaN();
  const auto nan_error = Validate(p);
  ASSERT_TRUE(nan_error.has_value());
  EXPECT_EQ(nan_error->field, "base.mass_translational");
  EXPECT_NE(nan_error->reason.find("not finite"), std::string::npos);
}

TEST(Params, SafetyBarriersMustOutplayEverySaturatedSpring) {
  ParameterSet p = ParameterSet::Defaults();
  ASSERT_FALSE(Validate(p).has_value());
  // 2 (250 + 250 + 100 + 100) N = 1400 N.
  for (const ParamId safety :
       {ParamId::kSelfCollisionBarrierForce, ParamId::kObstaclesBarrierForce}) {
    p = ParameterSet::Defaults();
    p[safety] = 1399.0;
    auto error = Validate(p);
    ASSERT_TRUE(error.has_value());
    EXPECT_EQ(error->field, Info(safety).name);
    EXPECT_NE(error->reason.find("below 2 x (cartesian.right.max_force + "
                                 "cartesian.left.max_force + torso.max_force + "
                                 "base_pose.max_force) = 1400 N"),
              std::string::npos)
        << error->reason;
    p[safety] = 1400.0;
    EXPECT_FALSE(Validate(p).has_value());
  }
  // A stronger spring of any of the four needs a stronger repulsion.
  for (const ParamId spring : {ParamId::kCartesianRightMaxForce, ParamId::kCartesianLeftMaxForce,
                               ParamId::kTorsoMaxForce, ParamId::kBasePoseMaxForce}) {
    p = ParameterSet::Defaults();
    p[spring] += 60.0;  // 2 (700 + 60) N = 1520 N > 1500 N
    EXPECT_TRUE(Validate(p).has_value()) << Info(spring).name;
    p[ParamId::kSelfCollisionBarrierForce] = 1520.0;
    p[ParamId::kObstaclesBarrierForce] = 1520.0;
    EXPECT_FALSE(Validate(p).has_value()) << Info(spring).name;
  }
}

TEST(Params, SetByName) {
  ParameterSet p = ParameterSet::Defaults();
  EXPECT_FALSE(SetByName(p, "posture.stiffness", 42.0).has_value());
  EXPECT_EQ(p[ParamId::kPostureStiffness], 42.0);
  const auto unknown = SetByName(p, "posture.stifness", 1.0);
  ASSERT_TRUE(unknown.has_value());
  EXPECT_EQ(unknown->field, "posture.stifness");
  EXPECT_EQ(unknown->reason, "unknown parameter name");
  const auto range = SetByName(p, "posture.stiffness", -1.0);
  ASSERT_TRUE(range.has_value());
  EXPECT_EQ(p[ParamId::kPostureStiffness], 42.0);
}

TEST(Params, RampInterpolatesAndRejectsAtomically) {
  RampedParameters ramp;
  ParameterSet target = ParameterSet::Defaults();
  target[ParamId::kCartesianRightStiffnessTranslational] = 1000.0;
  ASSERT_FALSE(ramp.Request(target, 1.0, 2.0).has_value());
  ParameterSet now;
  ramp.Evaluate(1.0, now);
  EXPECT_DOUBLE_EQ(now[ParamId::kCartesianRightStiffnessTranslational], 500.0);
  ramp.Evaluate(2.0, now);
  EXPECT_DOUBLE_EQ(now[ParamId::kCartesianRightStiffnessTranslational], 750.0);
  EXPECT_TRUE(ramp.Ramping(2.0));
  ramp.Evaluate(3.5, now);
  EXPECT_DOUBLE_EQ(now[ParamId::kCartesianRightStiffnessTranslational], 1000.0);
  EXPECT_FALSE(ramp.Ramping(3.5));

  // A new request mid-ramp starts from the values in force; an invalid one changes nothing.
  ParameterSet bad = target;
  bad[ParamId::kCartesianRightStiffnessRotational] = 1e6;
  ASSERT_TRUE(ramp.Request(bad, 2.0, 1.0).has_value());
  ramp.Evaluate(2.0, now);
  EXPECT_DOUBLE_EQ(now[ParamId::kCartesianRightStiffnessTranslational], 750.0);
  ASSERT_FALSE(ramp.Request(ParameterSet::Defaults(), 2.0, 1.0).has_value());
  ramp.Evaluate(2.5, now);
  EXPECT_DOUBLE_EQ(now[ParamId::kCartesianRightStiffnessTranslational], 625.0);
  EXPECT_TRUE(ramp.Request(target, 2.0, -1.0).has_value());
}

// Requests for different parameters keep each other's ramps (a review finding: one
// ramp for the whole set let a 0.2 s task switch finish a 20 s stiffness ramp at once, and a
// gain update with ramp 0 during the ramp into gravity compensation step the stiffness to 0).
TEST(Params, EachParameterKeepsItsOwnRamp) {
  RampedParameters ramp;
  ParameterSet target = ParameterSet::Defaults();
  target[ParamId::kCartesianRightStiffnessTranslational] = 2500.0;  // 500 -> 2500 over 20 s
  ASSERT_FALSE(ramp.Request(target, 0.0, 20.0).has_value());
  target[ParamId::kTorsoWeight] = 0.0;  // a task switched off over 0.2 s, 1 s later
  ASSERT_FALSE(ramp.Request(target, 1.0, 0.2).has_value());
  ParameterSet now;
  ramp.Evaluate(1.2, now);
  EXPECT_DOUBLE_EQ(now[ParamId::kTorsoWeight], 0.0);
  EXPECT_DOUBLE_EQ(now[ParamId::kCartesianRightStiffnessTranslational], 500.0 + 2000.0 * 0.06);
  ramp.Evaluate(10.0, now);
  EXPECT_DOUBLE_EQ(now[ParamId::kCartesianRightStiffnessTranslational], 1500.0);
  EXPECT_TRUE(ramp.Ramping(10.0));
  ramp.Evaluate(20.0, now);
  EXPECT_DOUBLE_EQ(now[ParamId::kCartesianRightStiffnessTranslational], 2500.0);
  EXPECT_FALSE(ramp.Ramping(20.0));

  // Into gravity compensation (stiffness to 0 over 0.5 s), then an unrelated switch with
  // ramp 0: the stiffness goes on ramping.
  ParameterSet gc = target;
  gc[ParamId::kCartesianRightStiffnessTranslational] = 0.0;
  ASSERT_FALSE(ramp.Request(gc, 30.0, 0.5).has_value());
  gc[ParamId::kPostureWeight] = 0.0;
  ASSERT_FALSE(ramp.Request(gc, 30.1, 0.0).has_value());
  ramp.Evaluate(30.25, now);
  EXPECT_DOUBLE_EQ(now[ParamId::kCartesianRightStiffnessTranslational], 2500.0 * 0.5);
  EXPECT_DOUBLE_EQ(now[ParamId::kPostureWeight], 0.0);
}

}  // namespace
}  // namespace rwbc::core

#include <fstream>
#include <map>
#include <vector>

namespace rwbc::core {
namespace {

// controller.yaml lists exactly the parameters of the code, with the defaults of the code
// (nested maps, two-space indentation; read here without a YAML library).
TEST(Params, ControllerYamlMatchesDefaults) {
  std::ifstream in(std::string(RWBC_CONFIG_DIR) + "/robots/justin/controller.yaml");
  ASSERT_TRUE(in.good());
  std::map<std::string, double> values;
  std::vector<std::string> path;
  std::string line;
  while (std::getline(in, line)) {
    const std::string content = line.substr(0, line.find('#'));
    const auto first = content.find_first_not_of(' ');
    if (first == std::string::npos) continue;
    const std::size_t depth = first / 2;
    const auto colon = content.find(':');
    ASSERT_NE(colon, std::string::npos) << line;
    const std::string key = content.substr(first, colon - first);
    const std::string rest = content.substr(colon + 1);
    path.resize(depth);
    if (rest.find_first_not_of(' ') == std::string::npos) {
      path.push_back(key);
      continue;
    }
    std::string name;
    for (const std::string& part : path) name += part + ".";
    values[name + key] = std::stod(rest);
  }
  EXPECT_EQ(values.size(), kNumParams);
  const ParameterSet defaults = ParameterSet::Defaults();
  for (const ParamInfo& info : ParameterTable()) {
    const auto it = values.find(std::string(info.name));
    ASSERT_NE(it, values.end()) << info.name << " missing in controller.yaml";
    EXPECT_DOUBLE_EQ(it->second, defaults[info.id]) << info.name;
  }
}

// docs/configuration.md's parameter table lists exactly the parameters of the code, with their
// units, ranges, defaults and descriptions (rows "| `name` | unit | [min, max] | default | ... |",
// Markdown escapes undone).
TEST(Params, ConfigurationDocMatchesTable) {
  std::ifstream in(std::string(RWBC_CONFIG_DIR) + "/../docs/configuration.md");
  ASSERT_TRUE(in.good());
  std::map<std::string, std::vector<std::string>> rows;
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("| `", 0) != 0) continue;
    std::vector<std::string> cells;
    std::string cell;
    for (std::size_t i = 1; i < line.size(); ++i) {
      if (line[i] == '\\' && i + 1 < line.size() && std::ispunct(line[i + 1]) != 0) {
        cell += line[++i];  // a Markdown escape, \| or \*
      } else if (line[i] == '|') {
        cells.push_back(cell.substr(1, cell.size() - 2));  // one space either side
        cell.clear();
      } else {
        cell += line[i];
      }
    }
    if (cells.size() != 5 || cells[2].front() != '[') continue;  // other tables of the file
    rows[cells[0].substr(1, cells[0].size() - 2)] = cells;
  }
  EXPECT_EQ(rows.size(), kNumParams);
  for (const ParamInfo& info : ParameterTable()) {
    const auto it = rows.find(std::string(info.name));
    ASSERT_NE(it, rows.end()) << info.name << " missing in docs/configuration.md";
    const std::vector<std::string>& c = it->second;
    EXPECT_EQ(c[1], info.unit) << info.name;
    const std::string& range = c[2];
    const auto comma = range.find(',');
    ASSERT_NE(comma, std::string::npos) << info.name;
    EXPECT_DOUBLE_EQ(std::stod(range.substr(1, comma - 1)), info.min) << info.name;
    EXPECT_DOUBLE_EQ(std::stod(range.substr(comma + 1)), info.max) << info.name;
    EXPECT_DOUBLE_EQ(std::stod(c[3]), info.default_value) << info.name;
    EXPECT_EQ(c[4], info.description) << info.name;
  }
}

}  // namespace
}  // namespace rwbc::core
