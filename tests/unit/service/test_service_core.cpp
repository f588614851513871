// The service core in process, without DDS: every reachable row of the lifecycle table, goal
// preemption, repeated requests, the watchdog's loss and recovery and a plant restart, on a
// clock of the test's own (milliseconds of test time, no sleeping).
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "alloc_guard.hpp"
#include "rwbc/dds/enum_names.hpp"
#include "rwbc/service/config.hpp"
#include "rwbc/service/lifecycle.hpp"
#include "rwbc/service/service_core.hpp"

namespace {

using rwbc::service::FindLifecycleRule;
using rwbc::service::LifecycleEffect;
using rwbc::service::LifecycleRule;
using rwbc::service::LifecycleTable;
using rwbc::service::ServiceCore;
using Clock = ServiceCore::Clock;
using namespace std::chrono_literals;

const std::string kServiceYaml = std::string(RWBC_CONFIG_DIR) + "/robots/justin/service.yaml";

constexpr std::array kModes{rwbc::SERVICE_MODE_INACTIVE, rwbc::SERVICE_MODE_ACTIVE,
                            rwbc::SERVICE_MODE_GRAVITY_COMPENSATION, rwbc::SERVICE_MODE_FAULT};
constexpr auto& kCommands = rwbc::dds::kCommandKinds;

/// Every message the core wrote, in order.
struct Recorder final : rwbc::service::Outbox {
  bool keep{true};  ///< false: count the messages only (no allocation here)
  std::size_t count{0};
  std::vector<rwbc::ActuatorCommand> actuator;
  std::vector<rwbc::RobotState> state;
  std::vector<rwbc::Diagnostics> diagnostics;
  std::vector<rwbc::GoalStatus> goal_status;
  std::vector<rwbc::ServiceStatus> status;
  std::vector<rwbc::GainStatus> gain_status;
  std::vector<rwbc::RobotDescription> description;
  template <class T>
  void Keep(std::vector<T>& v, const T& m) {
    ++count;
    if (keep) v.push_back(m);
  }
  void Actuator(const rwbc::ActuatorCommand& m) override { Keep(actuator, m); }
  void State(const rwbc::RobotState& m) override { Keep(state, m); }
  void Diagnostics(const rwbc::Diagnostics& m) override { Keep(diagnostics, m); }
  void GoalStatus(const rwbc::GoalStatus& m) override { Keep(goal_status, m); }
  void Status(rwbc::ServiceStatus& m) override { Keep(status, m); }
  void GainStatus(const rwbc::GainStatus& m) override { Keep(gain_status, m); }
  void Description(const rwbc::RobotDescription& m) override { Keep(description, m); }
};

/// A core on Justin's shipped configuration, a plant that answers with its own joint order, and
/// a clock that moves 1 ms per sample.
class CoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    config_ = rwbc::service::LoadServiceConfig(kServiceYaml);
    core_.reset();
    out_ = Recorder{};
    step_ = 1;
    core_ = std::make_unique<ServiceCore>(config_, out_);
    core_->Start(now_);
    ASSERT_FALSE(out_.description.empty());
  }

  /// The plant's description: the order the core announced (a plant on the same URDF).
  rwbc::RobotDescription PlantDescription() const {
    rwbc::RobotDescription d = out_.description.front();
    d.wheel_module_names().clear();
    for (std::size_t i = 0; i < core_->mapping().num_wheels; ++i) {
      d.wheel_module_names().push_back("wheel_" + std::to_string(i));
    }
    return d;
  }

  /// Connects the plant: its description, then one sample.
  void LinkUp() {
    core_->OnDescription(PlantDescription());
    ASSERT_TRUE(core_->obeys_plant_description());
    while (out_.state.empty()) Sample();  // a RobotState with the TCP poses, for goals
    ASSERT_TRUE(core_->link_ok());
  }

  /// One sensor sample at rest (every joint at 0, the base at the origin), 1 ms after the last.
  void Sample(double position = 0.0) {
    const rwbc::SensorState s = NextSample(position);
    core_->OnSensors(s, now_);
    core_->Tick(now_);
  }

  /// The next sample of Sample() (the clock moved on), not yet given to the core.
  rwbc::SensorState NextSample(double position = 0.0) {
    const std::size_t n = core_->mapping().size();
    const std::size_t w = core_->mapping().num_wheels;
    rwbc::SensorState s;
    s.header().seq(step_);
    s.header().stamp_ns(step_ * 1'000'000ULL);
    s.step(step_);
    s.sim_time_s(1e-3 * static_cast<double>(step_));
    s.positions_rad(std::vector<double>(n, position));
    s.velocities_rad_per_s(std::vector<double>(n, 0.0));
    s.torques_nm(std::vector<double>(n, 0.0));
    s.steering_angles_rad(std::vector<double>(w, 0.0));
    s.steering_rates_rad_per_s(std::vector<double>(w, 0.0));
    s.wheel_speeds_rad_per_s(std::vector<double>(w, 0.0));
    s.leg_lengths_m(std::vector<double>(w, 0.0));
    s.leg_velocities_m_per_s(std::vector<double>(w, 0.0));
    ++step_;
    now_ += 1ms;
    return s;
  }

  rwbc::ServiceStatus Command(rwbc::CommandKind kind, std::uint64_t id,
                              const std::string& task = "") {
    rwbc::ServiceCommand c;
    c.header().stamp_ns(1000 + id);
    c.request_id(id);
    c.command(kind);
    c.task_name(task);
    core_->OnCommand(c, now_);
    return out_.status.back();
  }

  /// A FAULT that is not the watchdog's (so it stands while samples arrive): the plant's joint
  /// order changes while commanding.
  void FaultWithLinkUp() {
    LinkUp();
    Command(rwbc::COMMAND_KIND_ACTIVATE, 900);
    ASSERT_EQ(core_->mode(), rwbc::SERVICE_MODE_ACTIVE);
    rwbc::RobotDescription d = PlantDescription();
    std::reverse(d.joint_names().begin(), d.joint_names().end());
    std::reverse(d.joint_modes().begin(), d.joint_modes().end());
    core_->OnDescription(d);
    ASSERT_EQ(core_->mode(), rwbc::SERVICE_MODE_FAULT);
    Sample();
    ASSERT_TRUE(core_->link_ok());
  }

  /// A watchdog FAULT with no samples since.
  void FaultWithLinkDown() {
    LinkUp();
    Command(rwbc::COMMAND_KIND_ACTIVATE, 901);
    now_ += 1s;
    core_->Tick(now_);
    ASSERT_EQ(core_->mode(), rwbc::SERVICE_MODE_FAULT);
    ASSERT_FALSE(core_->link_ok());
  }

  /// Drives a fresh core into \p mode with the link \p up (false only for INACTIVE and FAULT).
  void Reach(rwbc::ServiceMode mode, bool up) {
    if (mode == rwbc::SERVICE_MODE_FAULT) return up ? FaultWithLinkUp() : FaultWithLinkDown();
    if (!up) return;  // a fresh core: INACTIVE, no plant yet
    LinkUp();
    if (mode == rwbc::SERVICE_MODE_ACTIVE) Command(rwbc::COMMAND_KIND_ACTIVATE, 902);
    if (mode == rwbc::SERVICE_MODE_GRAVITY_COMPENSATION) {
      Command(rwbc::COMMAND_KIND_GRAVITY_COMPENSATION, 903);
    }
    ASSERT_EQ(core_->mode(), mode);
  }

  rwbc::TcpGoal TcpGoal(std::uint64_t id, double dx, double duration) const {
    const rwbc::RobotState& s = out_.state.back();
    rwbc::TcpGoal g;
    g.header().stamp_ns(5000 + id);
    g.goal_id(id);
    g.tcp_name("right");
    g.reference_frame("world");
    g.target_pose(s.tcps()[0].actual_pose());
    g.target_pose().position_m().x(g.target_pose().position_m().x() + dx);
    g.duration_s(duration);
    g.interpolation(rwbc::INTERPOLATION_CUBIC);
    return g;
  }

  std::vector<rwbc::GoalState> StatesOf(std::uint64_t goal_id) const {
    std::vector<rwbc::GoalState> states;
    for (const auto& s : out_.goal_status) {
      if (s.goal_id() == goal_id) states.push_back(s.status());
    }
    return states;
  }

  rwbc::service::ServiceConfig config_;
  Recorder out_;
  std::unique_ptr<ServiceCore> core_;
  Clock::time_point now_{Clock::time_point{} + 100s};
  std::uint64_t step_{1};
};

TEST(LifecycleTable, EveryCommandHasARuleInEveryModeAndEveryRuleIsReachable) {
  std::vector<int> used(LifecycleTable().size(), 0);
  for (const auto command : kCommands) {
    for (const auto mode : kModes) {
      for (const bool link : {false, true}) {
        const LifecycleRule* rule = FindLifecycleRule(command, mode, link);
        ASSERT_NE(rule, nullptr) << rwbc::dds::CommandName(command) << " in "
                                 << rwbc::dds::ModeName(mode) << ", link " << link;
        ++used[static_cast<std::size_t>(rule - LifecycleTable().data())];
        EXPECT_TRUE(rule->accepted || rule->keep_mode) << rule->reason;
      }
    }
  }
  for (std::size_t i = 0; i < used.size(); ++i) {
    EXPECT_GT(used[i], 0) << "rule " << i << " (" << LifecycleTable()[i].reason
                          << ") is shadowed by the rows above it";
  }
  EXPECT_EQ(FindLifecycleRule(static_cast<rwbc::CommandKind>(42), rwbc::SERVICE_MODE_ACTIVE, true),
            nullptr);
}

// Every command in every state a running service can be in (INACTIVE and FAULT with and
// without sensor data, ACTIVE and GRAVITY_COMPENSATION with it): the answer and the mode after
// are the table's.
TEST_F(CoreTest, EveryCommandInEveryReachableStateDoesWhatTheTableSays) {
  struct State {
    rwbc::ServiceMode mode;
    bool up;
  };
  const std::array states{State{rwbc::SERVICE_MODE_INACTIVE, false},
                          State{rwbc::SERVICE_MODE_INACTIVE, true},
                          State{rwbc::SERVICE_MODE_ACTIVE, true},
                          State{rwbc::SERVICE_MODE_GRAVITY_COMPENSATION, true},
                          State{rwbc::SERVICE_MODE_FAULT, false},
                          State{rwbc::SERVICE_MODE_FAULT, true}};
  std::vector<int> covered(LifecycleTable().size(), 0);
  for (const State& from : states) {
    for (const auto command : kCommands) {
      SCOPED_TRACE(std::string(rwbc::dds::CommandName(command)) + " in " +
                   rwbc::dds::ModeName(from.mode) + (from.up ? ", link up" : ", link down"));
      SetUp();
      Reach(from.mode, from.up);
      if (HasFatalFailure()) return;
      const LifecycleRule* rule = FindLifecycleRule(command, from.mode, from.up);
      ASSERT_NE(rule, nullptr);
      ++covered[static_cast<std::size_t>(rule - LifecycleTable().data())];
      const rwbc::ServiceStatus s = Command(command, 1, "obstacles");
      EXPECT_EQ(s.last_command_result() == rwbc::COMMAND_RESULT_ACCEPTED, rule->accepted)
          << s.last_command_reason().to_string();
      EXPECT_EQ(core_->mode(), rule->accepted && !rule->keep_mode ? rule->next : from.mode);
      // The answer is the rule's, placeholders filled (task switches word their own).
      const std::string reason = s.last_command_reason().to_string();
      const std::string head(rule->reason.substr(0, rule->reason.find('{')));
      EXPECT_EQ(reason.rfind(head, 0), 0u) << reason << " vs " << rule->reason;
      EXPECT_EQ(reason.find('{'), std::string::npos) << reason;
      // A commanding mode commands the plant, any other brakes it.
      Sample();
      const bool commanding = core_->mode() == rwbc::SERVICE_MODE_ACTIVE ||
                              core_->mode() == rwbc::SERVICE_MODE_GRAVITY_COMPENSATION;
      if (core_->obeys_plant_description()) {
        EXPECT_EQ(out_.actuator.back().brake(), !commanding);
      }
    }
  }
  for (std::size_t i = 0; i < covered.size(); ++i) {
    EXPECT_GT(covered[i], 0) << "rule " << i << " (" << LifecycleTable()[i].reason
                             << ") not exercised";
  }
}

// Before the plant's description is known, a sensor sample is answered with a brake (which names
// no joint): a lock-step plant steps on instead of waiting out its timeout for every sample.
TEST_F(CoreTest, BeforeThePlantsDescriptionASampleIsAnsweredWithABrake) {
  Sample();
  Sample();
  ASSERT_EQ(out_.actuator.size(), 2U);
  for (std::size_t k = 0; k < 2; ++k) {
    EXPECT_TRUE(out_.actuator[k].brake());
    EXPECT_EQ(out_.actuator[k].step(), k + 1);
    EXPECT_EQ(out_.actuator[k].header().stamp_ns(), (k + 1) * 1'000'000ULL);
  }
  EXPECT_TRUE(out_.state.empty());  // nothing is read from a sample without the joint order
  LinkUp();
  EXPECT_TRUE(out_.actuator.back().brake());  // INACTIVE: brakes, now with the plant's joints
  EXPECT_EQ(out_.actuator.back().torques_nm().size(), core_->mapping().size());
}

TEST_F(CoreTest, AnUnknownTaskOrCommandIsRejectedAndNothingChanges) {
  LinkUp();
  Command(rwbc::COMMAND_KIND_ACTIVATE, 1);
  const rwbc::ServiceStatus s = Command(rwbc::COMMAND_KIND_DISABLE_TASK, 2, "no_such_task");
  EXPECT_EQ(s.last_command_result(), rwbc::COMMAND_RESULT_REJECTED);
  EXPECT_NE(s.last_command_reason().to_string().find("task_name = 'no_such_task': unknown task"),
            std::string::npos)
      << s.last_command_reason().to_string();
  EXPECT_TRUE(s.disabled_tasks().empty());
  const rwbc::ServiceStatus u = Command(static_cast<rwbc::CommandKind>(42), 3);
  EXPECT_EQ(u.last_command_result(), rwbc::COMMAND_RESULT_REJECTED);
  EXPECT_EQ(u.last_command_reason().to_string(), "command = 42: unknown command");
  EXPECT_EQ(core_->mode(), rwbc::SERVICE_MODE_ACTIVE);
}

TEST_F(CoreTest, ANewGoalPreemptsTheRunningOneAndARepeatIsAnsweredNotRun) {
  LinkUp();
  Command(rwbc::COMMAND_KIND_ACTIVATE, 1);
  core_->OnTcpGoal(TcpGoal(11, 0.05, 2.0));
  EXPECT_EQ(StatesOf(11), (std::vector{rwbc::GOAL_STATE_ACCEPTED, rwbc::GOAL_STATE_ACTIVE}));
  Sample();
  const rwbc::TcpGoal second = TcpGoal(12, -0.05, 2.0);
  core_->OnTcpGoal(second);
  EXPECT_EQ(StatesOf(11).back(), rwbc::GOAL_STATE_PREEMPTED);
  const auto preempted = std::find_if(
      out_.goal_status.begin(), out_.goal_status.end(),
      [](const auto& s) { return s.goal_id() == 11 && s.status() == rwbc::GOAL_STATE_PREEMPTED; });
  ASSERT_NE(preempted, out_.goal_status.end());
  EXPECT_EQ(preempted->preempted_by(), 12u);
  EXPECT_EQ(StatesOf(12), (std::vector{rwbc::GOAL_STATE_ACCEPTED, rwbc::GOAL_STATE_ACTIVE}));
  // The same sample again (a client's re-send): answered ACTIVE with its progress, not restarted.
  for (int i = 0; i < 100; ++i) Sample();
  core_->OnTcpGoal(second);
  EXPECT_EQ(StatesOf(12).size(), 3u);
  EXPECT_EQ(out_.goal_status.back().status(), rwbc::GOAL_STATE_ACTIVE);
  EXPECT_NEAR(out_.goal_status.back().progress(), 0.1 / 2.0, 0.01);
  // HOLD aborts it; HOLD repeated (same id, stamp, content) does not abort the goal sent since.
  Command(rwbc::COMMAND_KIND_HOLD, 5);
  EXPECT_EQ(StatesOf(12).back(), rwbc::GOAL_STATE_ABORTED);
  core_->OnTcpGoal(TcpGoal(13, 0.02, 1.0));
  Command(rwbc::COMMAND_KIND_HOLD, 5);
  EXPECT_EQ(StatesOf(13).back(), rwbc::GOAL_STATE_ACTIVE);
  // Outside ACTIVE a goal is rejected, naming the mode.
  Command(rwbc::COMMAND_KIND_GRAVITY_COMPENSATION, 6);
  EXPECT_EQ(StatesOf(13).back(), rwbc::GOAL_STATE_ABORTED);
  core_->OnTcpGoal(TcpGoal(14, 0.02, 1.0));
  EXPECT_EQ(StatesOf(14), (std::vector{rwbc::GOAL_STATE_REJECTED}));
  EXPECT_NE(out_.goal_status.back().reason().to_string().find("GRAVITY_COMPENSATION"),
            std::string::npos);
}

TEST_F(CoreTest, WatchdogLossIsAFaultAndTheLinkComingBackRelatchesToInactive) {
  LinkUp();
  Command(rwbc::COMMAND_KIND_ACTIVATE, 1);
  core_->OnTcpGoal(TcpGoal(21, 0.05, 2.0));
  // Within the limit: nothing happens.
  now_ += std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(0.5 * config_.watchdog_timeout_s));
  core_->Tick(now_);
  EXPECT_EQ(core_->mode(), rwbc::SERVICE_MODE_ACTIVE);
  // Rejected samples count as missing.
  Sample(std::numeric_limits<double>::quiet_NaN());
  now_ += std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(config_.watchdog_timeout_s));
  core_->Tick(now_);
  EXPECT_EQ(core_->mode(), rwbc::SERVICE_MODE_FAULT);
  const std::string fault = out_.status.back().fault_reason().to_string();
  EXPECT_NE(fault.find("watchdog: no valid sensor sample for"), std::string::npos) << fault;
  EXPECT_NE(fault.find("1 rejected meanwhile"), std::string::npos) << fault;
  EXPECT_EQ(StatesOf(21).back(), rwbc::GOAL_STATE_ABORTED);
  Sample();  // FAULT: braked
  EXPECT_TRUE(out_.actuator.back().brake());
  // resume_on_recovery false (shipped): re-latched, INACTIVE, waiting for ACTIVATE.
  ASSERT_FALSE(config_.resume_on_recovery);
  EXPECT_EQ(core_->mode(), rwbc::SERVICE_MODE_INACTIVE);
  const std::string back = out_.status.back().last_command_reason().to_string();
  EXPECT_NE(back.find("sensors back after"), std::string::npos) << back;
  EXPECT_NE(back.find("send ACTIVATE"), std::string::npos) << back;
  EXPECT_EQ(Command(rwbc::COMMAND_KIND_ACTIVATE, 2).last_command_result(),
            rwbc::COMMAND_RESULT_ACCEPTED);
}

TEST_F(CoreTest, WithResumeOnRecoveryTheServiceIsActiveAgainWhenSensorsReturn) {
  config_.resume_on_recovery = true;
  core_ = std::make_unique<ServiceCore>(config_, out_);
  core_->Start(now_);
  LinkUp();
  Command(rwbc::COMMAND_KIND_ACTIVATE, 1);
  now_ += 1s;
  core_->Tick(now_);
  ASSERT_EQ(core_->mode(), rwbc::SERVICE_MODE_FAULT);
  Sample();
  EXPECT_EQ(core_->mode(), rwbc::SERVICE_MODE_ACTIVE);
  EXPECT_NE(out_.status.back().last_command_reason().to_string().find("resumed"),
            std::string::npos);
  Sample();
  EXPECT_FALSE(out_.actuator.back().brake());
}

TEST_F(CoreTest, APlantRestartInsideTheWatchdogTimeIsAFaultAndARelatch) {
  LinkUp();
  Command(rwbc::COMMAND_KIND_ACTIVATE, 1);
  for (int i = 0; i < 200; ++i) Sample(0.6);
  core_->OnTcpGoal(TcpGoal(31, 0.05, 2.0));
  const std::string went_back =
      "plant step went back from " + std::to_string(step_ - 1) + " to 1 (plant restarted)";
  step_ = 1;  // the plant starts over
  Sample();
  EXPECT_EQ(StatesOf(31).back(), rwbc::GOAL_STATE_ABORTED);
  EXPECT_EQ(core_->mode(), rwbc::SERVICE_MODE_INACTIVE);
  const std::string why = out_.status.back().last_command_reason().to_string();
  EXPECT_EQ(why.rfind(went_back, 0), 0u) << why;
  // The FAULT in between was published.
  EXPECT_TRUE(std::any_of(out_.status.begin(), out_.status.end(), [](const auto& s) {
    return s.mode() == rwbc::SERVICE_MODE_FAULT &&
           s.fault_reason().to_string().find("plant restarted") != std::string::npos;
  }));
}

TEST_F(CoreTest, ARepeatedGainUpdateIsAnsweredNotAppliedTwice) {
  LinkUp();
  rwbc::GainUpdate u;
  u.header().stamp_ns(77);
  u.request_id(40);
  rwbc::Parameter p;
  p.name("cartesian.right.stiffness_translational");
  p.values({300.0});
  u.parameters().push_back(p);
  u.ramp_time_s(0.0);
  core_->OnGains(u);
  ASSERT_TRUE(out_.gain_status.back().accepted()) << out_.gain_status.back().reason().to_string();
  const std::size_t answers = out_.gain_status.size();
  core_->OnGains(u);
  EXPECT_EQ(out_.gain_status.size(), answers + 1);
  EXPECT_TRUE(out_.gain_status.back().accepted());
  EXPECT_EQ(out_.gain_status.back().request_id(), 40u);
  // A bad value is refused naming the field, and the set in force stays.
  u.request_id(41);
  u.parameters()[0].values({-1.0});
  core_->OnGains(u);
  EXPECT_FALSE(out_.gain_status.back().accepted());
  const std::string refused = out_.gain_status.back().reason().to_string();
  EXPECT_NE(refused.find("cartesian.right.stiffness_translational"), std::string::npos) << refused;
  EXPECT_DOUBLE_EQ(
      core_->user_parameters()[rwbc::core::ParamId::kCartesianRightStiffnessTranslational], 300.0);
}

// rwbc/diagnostics carries the base's ICR (control law §7): a base goal makes the admittance
// move, and the ICR, its angle to the nearest wheel and each wheel's steering rate are filled.
TEST_F(CoreTest, DiagnosticsCarryTheBaseIcrAndTheSteeringRates) {
  LinkUp();
  Command(rwbc::COMMAND_KIND_ACTIVATE, 1);
  // A base spring that beats the virtual stiction, and no torso spring anchoring the base.
  Command(rwbc::COMMAND_KIND_DISABLE_TASK, 2, "torso");
  rwbc::GainUpdate u;
  u.request_id(3);
  rwbc::Parameter k;
  k.name("base_pose.stiffness_translational");
  k.values({200.0});
  u.parameters().push_back(k);
  core_->OnGains(u);
  ASSERT_TRUE(out_.gain_status.back().accepted()) << out_.gain_status.back().reason().to_string();
  rwbc::PostureGoal g;
  g.header().stamp_ns(6000);
  g.goal_id(51);
  g.use_base_pose(true);
  g.base_pose().x_m(0.3);
  g.base_pose().y_m(0.2);
  g.base_pose().theta_rad(0.3);
  g.duration_s(2.0);
  g.interpolation(rwbc::INTERPOLATION_CUBIC);
  core_->OnPostureGoal(g);
  ASSERT_EQ(StatesOf(51).back(), rwbc::GOAL_STATE_ACTIVE);
  const std::size_t before = out_.diagnostics.size();
  for (int i = 0; i < 1000; ++i) Sample();
  ASSERT_GT(out_.diagnostics.size(), before);
  const rwbc::Diagnostics& d = out_.diagnostics.back();
  ASSERT_EQ(d.steering_rates_rad_per_s().size(), core_->mapping().num_wheels);
  ASSERT_GT(core_->mapping().num_wheels, 0u);
  const double norm = std::hypot(d.icr_sphere().x(), d.icr_sphere().y(), d.icr_sphere().z());
  EXPECT_NEAR(norm, 1.0, 1e-9);
  EXPECT_GT(d.icr_singularity_distance(), 0.0);
  EXPECT_LE(d.icr_singularity_distance(), M_PI_2);
  const auto& rates = d.steering_rates_rad_per_s();
  EXPECT_TRUE(std::all_of(rates.begin(), rates.end(),
                          [](double r) { return std::isfinite(r) && r >= 0.0; }));
  EXPECT_TRUE(std::any_of(rates.begin(), rates.end(), [](double r) { return r > 0.0; }));
}

// The service's control step (sensor sample in, command out, state and diagnostics every few
// steps, every goal's references moved and tracked) allocates nothing once its messages are
// sized: a TCP goal and a posture goal with joints, base and gaze run throughout.
TEST_F(CoreTest, ActiveStepsWithGoalsRunningAllocateNothing) {
  LinkUp();
  Command(rwbc::COMMAND_KIND_ACTIVATE, 1);
  core_->OnTcpGoal(TcpGoal(71, 0.05, 5.0));
  rwbc::PostureGoal g;
  g.header().stamp_ns(8000);
  g.goal_id(72);
  g.joint_names({"right_arm_joint_1", "left_arm_joint_1"});
  g.joint_positions_rad({0.1, -0.1});
  g.use_base_pose(true);
  g.base_pose().x_m(0.1);
  g.use_gaze_point(true);
  g.gaze_point_m().x(2.0);
  g.gaze_point_m().z(1.0);
  g.duration_s(5.0);
  g.interpolation(rwbc::INTERPOLATION_QUINTIC);
  core_->OnPostureGoal(g);
  ASSERT_EQ(StatesOf(71).back(), rwbc::GOAL_STATE_ACTIVE);
  ASSERT_EQ(StatesOf(72).back(), rwbc::GOAL_STATE_ACTIVE);
  for (int i = 0; i < 300; ++i) Sample();  // every message sized once
  out_.keep = false;
  const std::size_t messages = out_.count;
  std::size_t allocations = 0;
  for (int i = 0; i < 1000; ++i) {
    const rwbc::SensorState s = NextSample();  // the sample itself is allocated outside
    const rwbc::test::CountAllocations count;
    core_->OnSensors(s, now_);
    allocations += count.count();
  }
  out_.keep = true;
  EXPECT_EQ(allocations, 0u);
  EXPECT_GE(out_.count - messages, 1000u + 100u + 10u);  // commands, states, diagnostics
  EXPECT_EQ(core_->mode(), rwbc::SERVICE_MODE_ACTIVE);
  EXPECT_EQ(StatesOf(71).back(), rwbc::GOAL_STATE_ACTIVE);
  EXPECT_EQ(StatesOf(72).back(), rwbc::GOAL_STATE_ACTIVE);
}

// rwbc/diagnostics names the active collision pairs without allocating on the control thread,
// also the first time pairs become active: the pair list's storage is reserved at configure time
// and the names are fixed strings.
TEST_F(CoreTest, DiagnosticsOfActiveCollisionPairsAllocateNothing) {
  LinkUp();
  Command(rwbc::COMMAND_KIND_ACTIVATE, 1);
  for (int i = 0; i < 300; ++i) Sample();  // at q = 0 no pair is active; every message sized once
  ASSERT_FALSE(out_.diagnostics.empty());
  ASSERT_TRUE(out_.diagnostics.back().active_collision_pairs().empty());
  out_.keep = false;
  std::size_t allocations = 0;
  std::size_t published = 0;
  for (int i = 0; i < 300; ++i) {
    const rwbc::SensorState s = NextSample(0.6);  // a pose where hulls come near each other
    const std::size_t before = out_.count;
    const rwbc::test::CountAllocations count;
    core_->OnSensors(s, now_);
    allocations += count.count();
    published += out_.count - before;
  }
  out_.keep = true;
  EXPECT_EQ(allocations, 0U);
  EXPECT_GE(published, 300U + 30U + 3U);  // commands, states, diagnostics
  for (int i = 0; i < 100; ++i) Sample(0.6);
  const auto& pairs = out_.diagnostics.back().active_collision_pairs();
  ASSERT_FALSE(pairs.empty()) << "no active pair at this pose: the check above proved nothing";
  std::size_t longest = 0;
  for (const auto& p : pairs) {
    longest = std::max({longest, p.link_a().size(), p.link_b().size()});
  }
  std::printf("%zu active pairs, longest name %zu characters\n", pairs.size(), longest);
  EXPECT_GT(longest, 15U);  // beyond std::string's small-string buffer
}

// A package whose model.yaml names a TCP frame the URDF does not have stops the service at start
// with the file, the key and the frame (the controller alone named only the frame).
TEST(ServiceCoreStart, ATcpFrameNotInTheUrdfIsNamedWithItsFileAndKey) {
  rwbc::service::ServiceConfig config = rwbc::service::LoadServiceConfig(kServiceYaml);
  std::stringstream text;
  text << std::ifstream(config.model_path).rdbuf();
  std::string yaml = text.str();
  const std::string good = "tcp_frames: {right: right_tcp";
  ASSERT_NE(yaml.find(good), std::string::npos);
  yaml.replace(yaml.find(good), good.size(), "tcp_frames: {right: no_such_tcp");
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("rwbc_model_" + std::to_string(::getpid()) + ".yaml"))
                               .string();
  std::ofstream(path) << yaml;
  config.model_path = path;
  Recorder out;
  std::string error;
  try {
    ServiceCore core(config, out);
  } catch (const std::exception& e) {
    error = e.what();
  }
  std::filesystem::remove(path);
  EXPECT_NE(error.find(path + ": tcp_frames.right = \"no_such_tcp\": unknown frame"),
            std::string::npos)
      << error;
}

// Streamed set-points: the service estimates the stream's velocity (from the planner's stamps)
// and moves the set-point along it until the next one; a set-point farther from the last than a
// stream moves is a step, held at rest; a stream that falls silent stops where it was sent.
TEST_F(CoreTest, AStreamIsExtrapolatedAlongItsVelocityAndAStepIsNot) {
  LinkUp();
  Command(rwbc::COMMAND_KIND_ACTIVATE, 1);
  const double x0 = out_.state.back().tcps()[0].actual_pose().position_m().x();
  const auto stream = [&](std::uint64_t id, double x, std::uint64_t stamp_ns) {
    rwbc::TcpGoal g = TcpGoal(id, 0.0, 0.0);
    g.target_pose().position_m().x(x);
    g.interpolation(rwbc::INTERPOLATION_STREAMED);
    g.header().stamp_ns(stamp_ns);
    core_->OnTcpGoal(g);
  };
  const auto desired_x = [&] {
    const std::size_t before = out_.state.size();
    while (out_.state.size() == before) Sample();
    return out_.state.back().tcps()[0].desired_pose().position_m().x();
  };
  // 0.05 m/s: 0.5 mm every 10 ms (the planner's stamps), sent every 10 samples (1 ms each).
  for (int k = 0; k < 5; ++k) {
    stream(100 + k, x0 + 0.0005 * k, 1'000'000'000ULL + 10'000'000ULL * k);
    for (int i = 0; i < 10; ++i) Sample();
  }
  // The last set-point (x0 + 2 mm) was sent 10 samples ago; the state after the next sample has
  // the set-point moved on along the stream's 0.05 m/s, at most one period (0.5 mm) ahead.
  const double ahead = desired_x() - (x0 + 0.002);
  std::printf("streamed set-point moved on %.3f mm past the last one sent\n", 1e3 * ahead);
  EXPECT_GT(ahead, 0.0003);
  EXPECT_LE(ahead, 0.0005 + 1e-9);
  // Silent for longer than three periods: the set-point stays where it was sent.
  for (int i = 0; i < 60; ++i) Sample();
  EXPECT_NEAR(desired_x(), x0 + 0.002, 1e-9);
  // A step of 20 cm 10 ms after a set-point (20 m/s): not a stream, held at rest.
  stream(200, x0 + 0.002, 2'000'000'000ULL);
  stream(201, x0 + 0.202, 2'010'000'000ULL);
  for (int i = 0; i < 5; ++i) Sample();
  EXPECT_NEAR(desired_x(), x0 + 0.202, 1e-9);
}

// A robot without a gaze section (no neck named): the service starts, and a gaze goal is
// refused with the reason.
TEST_F(CoreTest, WithoutGazeJointsGazeGoalsAreRefused) {
  config_.gaze = rwbc::service::GazeConfig{};
  core_ = std::make_unique<ServiceCore>(config_, out_);
  core_->Start(now_);
  out_.description.assign(1, out_.description.back());
  LinkUp();
  Command(rwbc::COMMAND_KIND_ACTIVATE, 1);
  rwbc::PostureGoal g;
  g.header().stamp_ns(7000);
  g.goal_id(61);
  g.use_gaze_point(true);
  g.gaze_point_m().x(2.0);
  g.gaze_point_m().z(1.0);
  g.duration_s(1.0);
  g.interpolation(rwbc::INTERPOLATION_CUBIC);
  core_->OnPostureGoal(g);
  ASSERT_EQ(StatesOf(61), (std::vector{rwbc::GOAL_STATE_REJECTED}));
  const std::string why = out_.goal_status.back().reason().to_string();
  EXPECT_NE(why.find("gaze"), std::string::npos) << why;
}

}  // namespace
