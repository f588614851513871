// Repeated requests (issue 6): rwbc-goal and rwbc-cmd write an unanswered goal or command again,
// unchanged, because a reliable volatile reader that has not matched the writer yet drops a
// sample written right after the writer matched. rwbc-service must answer a repeat with the
// request's current status instead of executing it again. Real rwbc-plant (lock-step) and
// rwbc-service over DDS on loopback; every wait is on a condition with a timeout.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "rwbc/service/repeats.hpp"
#include "service_fixture.hpp"

namespace rwbc::test {
namespace {

constexpr auto kLong = 90s;    // the lock-step plant runs at ~0.2-0.5x real time here
constexpr double kDt = 0.001;  // plant time step (config/robots/justin/plant.yaml)

// ---- the repeat key and the bounded memory, without processes ------------------------------

rwbc::TcpGoal SomeTcpGoal() {
  rwbc::TcpGoal g;
  g.header().stamp_ns(1'700'000'000'000'000'000ULL);
  g.header().seq(0);
  g.goal_id(42);
  g.tcp_name("right_tcp");
  g.target_pose().position_m().x(0.5);
  g.target_pose().orientation().w(1.0);
  g.reference_frame("world");
  g.duration_s(1.0);
  g.interpolation(rwbc::INTERPOLATION_CUBIC);
  return g;
}

TEST(RepeatKey, SameSampleWrittenAgainHasTheSameKeyWhateverItsSeq) {
  const rwbc::TcpGoal g = SomeTcpGoal();
  rwbc::TcpGoal again = g;
  again.header().seq(7);
  EXPECT_EQ(rwbc::service::RepeatKey(g), rwbc::service::RepeatKey(again));
}

TEST(RepeatKey, EveryOtherFieldChangesTheKey) {
  const rwbc::TcpGoal g = SomeTcpGoal();
  const std::uint64_t k = rwbc::service::RepeatKey(g);
  std::vector<std::pair<std::string, rwbc::TcpGoal>> changed;
  auto add = [&](const std::string& what, auto&& edit) {
    rwbc::TcpGoal x = g;
    edit(x);
    changed.emplace_back(what, x);
  };
  add("stamp (a restarted client's goal 42)", [](auto& x) { x.header().stamp_ns(1); });
  add("goal_id", [](auto& x) { x.goal_id(43); });
  add("tcp_name", [](auto& x) { x.tcp_name("left_tcp"); });
  add("position", [](auto& x) { x.target_pose().position_m().x(0.5000001); });
  add("orientation", [](auto& x) { x.target_pose().orientation().z(1e-9); });
  add("reference_frame", [](auto& x) { x.reference_frame("base_link"); });
  add("duration_s", [](auto& x) { x.duration_s(2.0); });
  add("interpolation", [](auto& x) { x.interpolation(rwbc::INTERPOLATION_QUINTIC); });
  for (const auto& [what, x] : changed) {
    EXPECT_NE(rwbc::service::RepeatKey(x), k) << what;
  }

  rwbc::PostureGoal p;
  p.goal_id(5);
  p.joint_names({"ab", "c"});
  p.joint_positions_rad({0.1, 0.2});
  rwbc::PostureGoal q = p;
  q.joint_names({"a", "bc"});
  EXPECT_NE(rwbc::service::RepeatKey(p), rwbc::service::RepeatKey(q)) << "names are delimited";
  q = p;
  q.joint_positions_rad({0.1, 0.3});
  EXPECT_NE(rwbc::service::RepeatKey(p), rwbc::service::RepeatKey(q));

  rwbc::ServiceCommand c;
  c.request_id(9);
  c.command(rwbc::COMMAND_KIND_HOLD);
  rwbc::ServiceCommand d = c;
  d.header().seq(3);
  EXPECT_EQ(rwbc::service::RepeatKey(c), rwbc::service::RepeatKey(d));
  d.command(rwbc::COMMAND_KIND_ACTIVATE);
  EXPECT_NE(rwbc::service::RepeatKey(c), rwbc::service::RepeatKey(d));

  // Gain updates: a repeat told by request_id alone would give a second client (or a restarted
  // one) reusing id 1 for other parameters the first answer, unapplied.
  rwbc::GainUpdate u;
  u.request_id(1);
  u.ramp_time_s(0.5);
  rwbc::Parameter par;
  par.name("posture.stiffness");
  par.values({20.0});
  u.parameters({par});
  rwbc::GainUpdate v = u;
  v.header().seq(4);
  EXPECT_EQ(rwbc::service::RepeatKey(u), rwbc::service::RepeatKey(v));
  v = u;
  v.parameters()[0].values()[0] = 30.0;
  EXPECT_NE(rwbc::service::RepeatKey(u), rwbc::service::RepeatKey(v)) << "values";
  v = u;
  v.parameters()[0].name("posture.hand_stiffness");
  EXPECT_NE(rwbc::service::RepeatKey(u), rwbc::service::RepeatKey(v)) << "names";
  v = u;
  v.ramp_time_s(1.0);
  EXPECT_NE(rwbc::service::RepeatKey(u), rwbc::service::RepeatKey(v)) << "ramp";
  v = u;
  v.header().stamp_ns(5);
  EXPECT_NE(rwbc::service::RepeatKey(u), rwbc::service::RepeatKey(v)) << "stamp";
}

TEST(RecentRequests, RemembersTheNewestNAndForgetsTheOldest) {
  rwbc::service::RecentRequests<int, 3> recent;
  EXPECT_EQ(recent.Find(1, 10), nullptr);
  recent.Remember(1, 10, 100);
  recent.Remember(2, 20, 200);
  recent.Remember(3, 30, 300);
  ASSERT_NE(recent.Find(1, 10), nullptr);
  EXPECT_EQ(*recent.Find(1, 10), 100);
  EXPECT_EQ(recent.Find(1, 11), nullptr) << "same id, other content: not a repeat";
  recent.Remember(4, 40, 400);  // forgets (1, 10)
  EXPECT_EQ(recent.Find(1, 10), nullptr);
  ASSERT_NE(recent.Find(4, 40), nullptr);
  *recent.Find(4, 40) = 401;  // the answer is updated in place
  EXPECT_EQ(*recent.Find(4, 40), 401);
  recent.Remember(2, 20, 222);  // same request twice: the newest wins
  EXPECT_EQ(*recent.Find(2, 20), 222);
}

// ---- with rwbc-plant and rwbc-service --------------------------------------------------------

class ServiceResendTest : public ::testing::Test {
 protected:
  void Start(std::uint32_t offset) {
    // Offsets 0..9 of the pid-spread domain, like test_service.cpp: a different executable,
    // so a different pid and, mostly, a different domain.
    domain_ = IntegrationDomain(offset);
    processes_ = std::make_unique<Processes>(domain_);
    participant_ = std::make_unique<rwbc::dds::Participant>(
        domain_, rwbc::dds::ParticipantOptions{LoopbackProfile(), "", "rwbc-resend-test"});
    processes_->StartPlant("", "plant");
    processes_->StartService("", "service");
    client_ = std::make_unique<RobotClient>(*participant_, "");
  }
  void TearDown() override {
    client_.reset();
    participant_.reset();
    processes_.reset();
  }

  static rwbc::Pose TcpPose(RobotClient& c) {
    c.WaitFor([](const Observed& o) { return o.states > 0 && !o.state.tcps().empty(); }, kLong);
    return c.With([](Observed& o) { return o.state.tcps().at(0).actual_pose(); });
  }

  static rwbc::TcpGoal Goal(std::uint64_t id, const rwbc::Pose& target, double duration) {
    rwbc::TcpGoal g = CubicTcpGoal(id, target, duration);
    g.header().stamp_ns(RealtimeStamp());
    return g;
  }

  static std::uint64_t RealtimeStamp() {
    return static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                          std::chrono::system_clock::now().time_since_epoch())
                                          .count());
  }

  /// The statuses received so far for goal \p id, in order.
  static std::vector<rwbc::GoalStatus> StatusesOf(const Observed& o, std::uint64_t id) {
    std::vector<rwbc::GoalStatus> out;
    for (const rwbc::GoalStatus& s : o.goal_statuses) {
      if (s.goal_id() == id) out.push_back(s);
    }
    return out;
  }
  static std::size_t Count(const std::vector<rwbc::GoalStatus>& v, rwbc::GoalState state) {
    return static_cast<std::size_t>(
        std::count_if(v.begin(), v.end(), [state](const auto& s) { return s.status() == state; }));
  }
  std::vector<rwbc::GoalStatus> StatusesOf(std::uint64_t id) {
    return client_->With([id](Observed& o) { return StatusesOf(o, id); });
  }
  /// Waits until goal \p id has at least \p n statuses.
  bool WaitForStatusCount(std::uint64_t id, std::size_t n) {
    return client_->WaitFor([&](const Observed& o) { return StatusesOf(o, id).size() >= n; },
                            kLong);
  }
  /// Waits until goal \p id has at least \p n statuses in \p state.
  bool WaitForStateCount(std::uint64_t id, rwbc::GoalState state, std::size_t n) {
    return client_->WaitFor([&](const Observed& o) { return Count(StatusesOf(o, id), state) >= n; },
                            kLong);
  }
  static std::string Describe(const std::vector<rwbc::GoalStatus>& v) {
    static const char* names[] = {"ACCEPTED",  "REJECTED",  "ACTIVE",
                                  "SUCCEEDED", "PREEMPTED", "ABORTED"};
    std::string s;
    for (const auto& g : v) {
      char item[96];
      std::snprintf(item, sizeof item, "%s%s(%.2f)", s.empty() ? "" : " ",
                    names[static_cast<int>(g.status())], g.progress());
      s += item;
    }
    return s;
  }

  std::uint32_t domain_{0};
  std::unique_ptr<Processes> processes_;
  std::unique_ptr<rwbc::dds::Participant> participant_;
  std::unique_ptr<RobotClient> client_;
};

TEST_F(ServiceResendTest, RepeatedTcpGoalRunsOnceAndANewIdStillPreempts) {
  Start(0);
  RobotClient& c = *client_;
  ASSERT_TRUE(c.Activate()) << processes_->Log("service");
  const rwbc::Pose start = TcpPose(c);
  ASSERT_TRUE(c.WaitSteps(100, kLong));

  // Goal 11, then the very same sample three times while it runs (seq bumped: a writer may).
  // 2.5 s: the repeats (0.25 s apart in plant time) must arrive while it runs, also when a
  // loaded host delays a reliable sample by hundreds of lock-step steps (a lost datagram waits
  // for the writer's next heartbeat).
  const double duration = 2.5;
  rwbc::TcpGoal g = Goal(11, Offset(start, 0.10, 0.0, 0.0), duration);
  const std::uint64_t step_sent = c.StateStep();
  ASSERT_TRUE(c.SendTcpGoal(g));
  ASSERT_EQ(c.WaitForGoal(11, {rwbc::GOAL_STATE_ACTIVE}, kLong).status(), rwbc::GOAL_STATE_ACTIVE);
  for (std::size_t i = 1; i <= 3; ++i) {
    ASSERT_TRUE(c.WaitSteps(250, kLong));
    g.header().seq(i);
    ASSERT_TRUE(c.SendTcpGoal(g));
    ASSERT_TRUE(WaitForStatusCount(11, 2 + i))
        << "repeat " << i << " not answered: " << Describe(StatusesOf(11));
  }
  ASSERT_TRUE(WaitForStateCount(11, rwbc::GOAL_STATE_SUCCEEDED, 1))
      << Describe(StatusesOf(11)) << "\n"
      << processes_->Log("service");
  const std::uint64_t step_done = c.StateStep();
  const std::vector<rwbc::GoalStatus> s11 = StatusesOf(11);
  std::printf(
      "goal 11 sent once + 3 repeats: %s; SUCCEEDED %.3f s (plant) after sending "
      "(duration %.1f s)\n",
      Describe(s11).c_str(), static_cast<double>(step_done - step_sent) * kDt, duration);
  // One ACCEPTED/ACTIVE sequence, each repeat answered ACTIVE with the goal's progress (a
  // restarted trajectory would start again near 0), never preempted by itself.
  EXPECT_EQ(Count(s11, rwbc::GOAL_STATE_ACCEPTED), 1U);
  EXPECT_EQ(Count(s11, rwbc::GOAL_STATE_PREEMPTED), 0U);
  EXPECT_EQ(Count(s11, rwbc::GOAL_STATE_SUCCEEDED), 1U);
  ASSERT_EQ(s11.size(), 6U);  // ACCEPTED, ACTIVE, 3 answers, SUCCEEDED
  double last_progress = 0.0;
  for (std::size_t i = 2; i < 5; ++i) {
    EXPECT_EQ(s11[i].status(), rwbc::GOAL_STATE_ACTIVE) << "answer to repeat " << i - 1;
    EXPECT_GT(s11[i].progress(), last_progress + 0.05) << "answer to repeat " << i - 1;
    last_progress = s11[i].progress();
  }
  EXPECT_EQ(s11.back().status(), rwbc::GOAL_STATE_SUCCEEDED);
  // Not restarted: a restart at the last repeat (>= 0.75 s in) would end the trajectory at
  // >= 3.25 s; the goal's own trajectory ends at 2.5 s and settles within tenths of a second.
  EXPECT_LT(static_cast<double>(step_done - step_sent) * kDt, duration + 0.6);

  // A repeat after the end is answered with the final status; nothing moves.
  const std::uint64_t before = StatusesOf(11).size();
  g.header().seq(4);
  ASSERT_TRUE(c.SendTcpGoal(g));
  ASSERT_TRUE(WaitForStatusCount(11, before + 1));
  EXPECT_EQ(StatusesOf(11).back().status(), rwbc::GOAL_STATE_SUCCEEDED);
  EXPECT_EQ(Count(StatusesOf(11), rwbc::GOAL_STATE_ACCEPTED), 1U);

  // A new id still preempts, also right after a repeat of the goal it preempts.
  const rwbc::Pose mid = TcpPose(c);
  rwbc::TcpGoal g12 = Goal(12, Offset(mid, 0.0, -0.08, 0.0), 1.2);
  ASSERT_TRUE(c.SendTcpGoal(g12));
  ASSERT_EQ(c.WaitForGoal(12, {rwbc::GOAL_STATE_ACTIVE}, kLong).status(), rwbc::GOAL_STATE_ACTIVE);
  ASSERT_TRUE(c.WaitSteps(300, kLong));
  ASSERT_TRUE(c.SendTcpGoal(g12));
  ASSERT_TRUE(WaitForStatusCount(12, 3));
  ASSERT_TRUE(c.SendTcpGoal(Goal(13, Offset(mid, 0.0, 0.0, 0.06), 0.8)));
  const rwbc::GoalStatus preempted = c.WaitForGoal(12, {rwbc::GOAL_STATE_PREEMPTED}, kLong);
  ASSERT_EQ(preempted.status(), rwbc::GOAL_STATE_PREEMPTED) << Describe(StatusesOf(12));
  EXPECT_EQ(preempted.preempted_by(), 13U);
  const std::vector<rwbc::GoalStatus> s12 = StatusesOf(12);
  EXPECT_EQ(Count(s12, rwbc::GOAL_STATE_ACCEPTED), 1U) << Describe(s12);
  EXPECT_EQ(s12[2].status(), rwbc::GOAL_STATE_ACTIVE) << Describe(s12);
  EXPECT_EQ(Count(s12, rwbc::GOAL_STATE_PREEMPTED), 1U) << Describe(s12);
  ASSERT_TRUE(WaitForStateCount(13, rwbc::GOAL_STATE_SUCCEEDED, 1)) << Describe(StatusesOf(13));

  // The same id with a new stamp and target (a client that restarted and numbers from 1 again)
  // is a new goal: executed.
  ASSERT_TRUE(c.SendTcpGoal(Goal(13, Offset(mid, 0.0, 0.0, 0.0), 0.8)));
  ASSERT_TRUE(WaitForStateCount(13, rwbc::GOAL_STATE_SUCCEEDED, 2)) << Describe(StatusesOf(13));
  EXPECT_EQ(Count(StatusesOf(13), rwbc::GOAL_STATE_ACCEPTED), 2U) << Describe(StatusesOf(13));
}

TEST_F(ServiceResendTest, RepeatedPostureGoalAndCommandAreAnsweredNotExecutedAgain) {
  Start(1);
  RobotClient& c = *client_;
  ASSERT_TRUE(c.Activate()) << processes_->Log("service");
  const rwbc::Pose start = TcpPose(c);

  // Posture goal written twice: one ACCEPTED, the repeat answered ACTIVE, SUCCEEDED once.
  rwbc::PostureGoal p;
  p.header().stamp_ns(RealtimeStamp());
  p.goal_id(21);
  p.joint_names({"neck_joint_1"});
  p.joint_positions_rad({0.2});
  p.duration_s(0.8);
  p.interpolation(rwbc::INTERPOLATION_CUBIC);
  ASSERT_TRUE(c.SendPostureGoal(p));
  ASSERT_EQ(c.WaitForGoal(21, {rwbc::GOAL_STATE_ACTIVE}, kLong).status(), rwbc::GOAL_STATE_ACTIVE);
  ASSERT_TRUE(c.WaitSteps(200, kLong));
  ASSERT_TRUE(c.SendPostureGoal(p));
  ASSERT_TRUE(WaitForStatusCount(21, 3));
  ASSERT_TRUE(WaitForStateCount(21, rwbc::GOAL_STATE_SUCCEEDED, 1)) << Describe(StatusesOf(21));
  const std::vector<rwbc::GoalStatus> s21 = StatusesOf(21);
  std::printf("posture goal 21 sent twice: %s\n", Describe(s21).c_str());
  EXPECT_EQ(Count(s21, rwbc::GOAL_STATE_ACCEPTED), 1U);
  EXPECT_EQ(Count(s21, rwbc::GOAL_STATE_PREEMPTED), 0U);
  EXPECT_EQ(s21[2].status(), rwbc::GOAL_STATE_ACTIVE);

  // HOLD is not idempotent: it aborts the running goal. Its repeat must not abort the next one.
  ASSERT_TRUE(c.SendTcpGoal(Goal(31, Offset(start, 0.08, 0.0, 0.0), 3.0)));
  ASSERT_EQ(c.WaitForGoal(31, {rwbc::GOAL_STATE_ACTIVE}, kLong).status(), rwbc::GOAL_STATE_ACTIVE);
  rwbc::ServiceCommand hold;
  hold.header().stamp_ns(RealtimeStamp());
  hold.request_id(500);
  hold.command(rwbc::COMMAND_KIND_HOLD);
  ASSERT_TRUE(c.command_.Write(hold));
  const rwbc::GoalStatus aborted = c.WaitForGoal(31, {rwbc::GOAL_STATE_ABORTED}, kLong);
  ASSERT_EQ(aborted.status(), rwbc::GOAL_STATE_ABORTED) << Describe(StatusesOf(31));
  ASSERT_TRUE(c.WaitFor(
      [](const Observed& o) { return o.have_status && o.status.last_request_id() == 500; }, kLong));

  const rwbc::Pose held = TcpPose(c);
  ASSERT_TRUE(c.SendTcpGoal(Goal(32, Offset(held, 0.0, 0.0, 0.05), 1.5)));
  ASSERT_EQ(c.WaitForGoal(32, {rwbc::GOAL_STATE_ACTIVE}, kLong).status(), rwbc::GOAL_STATE_ACTIVE);
  hold.header().seq(1);
  ASSERT_TRUE(c.command_.Write(hold));  // the repeat
  // Commands are handled in order: once a later one is answered, the repeat has been handled.
  rwbc::ServiceCommand activate;
  activate.header().stamp_ns(RealtimeStamp());
  activate.request_id(501);
  activate.command(rwbc::COMMAND_KIND_ACTIVATE);
  ASSERT_TRUE(c.command_.Write(activate));
  ASSERT_TRUE(c.WaitFor(
      [](const Observed& o) { return o.have_status && o.status.last_request_id() == 501; }, kLong));
  const rwbc::GoalStatus done =
      c.WaitForGoal(32, {rwbc::GOAL_STATE_SUCCEEDED, rwbc::GOAL_STATE_ABORTED}, kLong);
  EXPECT_EQ(done.status(), rwbc::GOAL_STATE_SUCCEEDED)
      << done.reason() << " (" << Describe(StatusesOf(32)) << ")";
  // The repeat was answered with HOLD's first answer (accepted), on rwbc/status.
  const bool answered = c.With([](Observed& o) {
    for (const rwbc::ServiceStatus& s : o.statuses) {
      if (s.last_request_id() == 500 &&
          std::string(s.last_command_reason().c_str()).starts_with("HOLD")) {
        return true;
      }
    }
    return false;
  });
  EXPECT_TRUE(answered);
}

}  // namespace
}  // namespace rwbc::test
