// The service core's parts on their own: the gain book, the sensor link, the loop statistics.
#include <gtest/gtest.h>

#include <chrono>
#include <string>

#include "rwbc/core/common/params.hpp"
#include "rwbc/core/controller/task_table.hpp"
#include "rwbc/service/gain_book.hpp"
#include "rwbc/service/loop_stats.hpp"
#include "rwbc/service/sensor_link.hpp"

namespace {

using rwbc::core::ParamId;
using rwbc::core::TaskId;
using rwbc::service::GainBook;
using rwbc::service::LoopStats;
using rwbc::service::SensorLink;
using namespace std::chrono_literals;

TEST(GainBook, GravityCompensationZeroesEveryTaskSpringOfTheTableAndNothingElse) {
  const rwbc::core::ParameterSet configured;
  GainBook book(configured);
  const rwbc::core::ParameterSet active = book.Effective(rwbc::SERVICE_MODE_ACTIVE);
  const rwbc::core::ParameterSet gravity = book.Effective(rwbc::SERVICE_MODE_GRAVITY_COMPENSATION);
  int springs = 0;
  for (const rwbc::core::TaskInfo& task : rwbc::core::TaskTable()) {
    for (const auto& spring : task.springs) {
      if (!spring) continue;
      ++springs;
      EXPECT_EQ(gravity[*spring], 0.0) << task.name;
      EXPECT_EQ(active[*spring], configured[*spring]) << task.name;
    }
  }
  EXPECT_GT(springs, 4);
  EXPECT_EQ(gravity[ParamId::kNullspaceDampingGain], configured[ParamId::kNullspaceDampingGain]);
}

TEST(GainBook, SwitchingATaskSwitchesTheTasksSharingItsWeight) {
  GainBook book(rwbc::core::ParameterSet{});
  const GainBook::SwitchAnswer off = book.Switch("manipulability.left", false, 0.5);
  ASSERT_TRUE(off.accepted) << off.reason;
  EXPECT_TRUE(book.disabled(TaskId::kManipulabilityLeft));
  EXPECT_TRUE(book.disabled(TaskId::kManipulabilityRight));
  EXPECT_NE(off.reason.find("manipulability.right"), std::string::npos) << off.reason;
  EXPECT_NE(off.reason.find("0.5 s"), std::string::npos) << off.reason;
  EXPECT_EQ(book.Effective(rwbc::SERVICE_MODE_ACTIVE)[ParamId::kManipulabilityWeight], 0.0);
  EXPECT_TRUE(book.Switch("manipulability.right", true, 0.5).accepted);
  EXPECT_FALSE(book.disabled(TaskId::kManipulabilityLeft));
  const GainBook::SwitchAnswer unknown = book.Switch("no_such_task", false, 0.5);
  EXPECT_FALSE(unknown.accepted);
  EXPECT_NE(unknown.reason.find("unknown task"), std::string::npos) << unknown.reason;
  EXPECT_FALSE(book.Switch("gravity", false, 0.5).accepted);  // no weight: cannot be switched
}

TEST(GainBook, RemembersTheNewestAnswersByIdAndContent) {
  GainBook book(rwbc::core::ParameterSet{});
  book.Remember(0, 1, true, "");  // id 0 is never a repeat
  EXPECT_EQ(book.FindAnswer(0, 1), nullptr);
  book.Remember(7, 70, false, "why");
  ASSERT_NE(book.FindAnswer(7, 70), nullptr);
  EXPECT_EQ(book.FindAnswer(7, 70)->reason, "why");
  EXPECT_EQ(book.FindAnswer(7, 71), nullptr);  // same id, other content: a new request
  for (std::uint64_t id = 100; id < 200; ++id) book.Remember(id, id, true, "");
  EXPECT_EQ(book.FindAnswer(7, 70), nullptr);  // forgotten
  EXPECT_NE(book.FindAnswer(199, 199), nullptr);
}

TEST(SensorLink, CountsMissedStepsSeesRestartsAndTheWatchdogTripsOnce) {
  const SensorLink::Clock::time_point t0{};
  SensorLink link(std::chrono::milliseconds(50));
  link.Start(t0);
  EXPECT_FALSE(link.ok());
  EXPECT_FALSE(link.Check(t0 + 1s, 0.05));  // down already: nothing to report
  EXPECT_FALSE(link.Use(10, t0 + 1ms).restarted);
  link.Up();
  EXPECT_FALSE(link.Use(14, t0 + 2ms).restarted);
  EXPECT_EQ(link.missed(), 3u);
  const SensorLink::Sample back = link.Use(2, t0 + 3ms);
  EXPECT_TRUE(back.restarted);
  EXPECT_EQ(back.previous_step, 14u);
  EXPECT_FALSE(link.Check(t0 + 40ms, 0.05));
  link.Reject();
  const auto lost = link.Check(t0 + 60ms, 0.05);
  ASSERT_TRUE(lost);
  EXPECT_NE(lost->find("1 rejected"), std::string::npos) << *lost;
  EXPECT_FALSE(link.ok());
  EXPECT_FALSE(link.Check(t0 + 90ms, 0.05));  // reported once
  EXPECT_NEAR(link.down_ms(t0 + 70ms), 10.0, 1e-9);
  EXPECT_TRUE(link.have_state());
}

TEST(LoopStats, MedianP99AndTheObserverSumsSinceTheLastDiagnostics) {
  LoopStats stats;
  for (int i = 1; i <= 100; ++i) stats.RecordCompute(1e-6 * i);
  rwbc::LoopStatistics loop;
  stats.Fill(loop);
  EXPECT_EQ(loop.steps(), 100u);
  EXPECT_DOUBLE_EQ(loop.compute_time_median_s(), 51e-6);
  EXPECT_DOUBLE_EQ(loop.compute_time_p99_s(), 100e-6);
  EXPECT_DOUBLE_EQ(loop.compute_time_max_s(), 100e-6);
  // Π⁺ of a step integrated over the time to the next; a gap is not.
  stats.RecordPower(0.000, 2.0, 0.1);
  stats.RecordPower(0.001, -1.0, 0.3);
  stats.RecordPower(0.002, 4.0, 0.0);
  stats.RecordPower(1.000, 0.0, 0.0);  // a 1 s gap after Π = 4
  const LoopStats::SinceDiagnostics since = stats.TakeSinceDiagnostics();
  EXPECT_DOUBLE_EQ(since.injected_j, 2.0 * 0.001);
  EXPECT_DOUBLE_EQ(since.excess_power_max_w, 4.0);
  EXPECT_DOUBLE_EQ(since.tank_blend_max, 0.3);
  EXPECT_DOUBLE_EQ(since.compute_max_s, 100e-6);
  EXPECT_EQ(stats.TakeSinceDiagnostics().compute_max_s, 0.0);
}

}  // namespace
