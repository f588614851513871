// rwbc-service against the real rwbc-plant (lock-step), both as child processes, over DDS on
// loopback with a domain of its own per test. Every wait is on a condition with a timeout.
#include <gtest/gtest.h>
#include <pthread.h>
#include <sched.h>
#include <signal.h>
#include <sys/resource.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

#include "service_fixture.hpp"

namespace rwbc::test {
namespace {

constexpr auto kLong = 90s;  // generous: the lock-step plant runs at ~0.2-0.5x real time here

class ServiceTest : public ::testing::Test {
 protected:
  void Start(std::uint32_t offset) {
    domain_ = IntegrationDomain(offset);
    CleanOrphanedPortsAtExit(domain_);  // the kill tests leave ports without their lock file
    processes_ = std::make_unique<Processes>(domain_);
    participant_ = std::make_unique<rwbc::dds::Participant>(
        domain_, rwbc::dds::ParticipantOptions{LoopbackProfile(), "", "rwbc-service-test"});
  }
  void TearDown() override {
    clients_.clear();
    participant_.reset();
    processes_.reset();
  }
  RobotClient& Client(const std::string& ns) {
    clients_.push_back(std::make_unique<RobotClient>(*participant_, ns));
    return *clients_.back();
  }

  /// Actual pose of TCP \p i from the newest state.
  static rwbc::Pose TcpPose(RobotClient& c, std::size_t i = 0) {
    c.WaitFor([i](const Observed& o) { return o.states > 0 && o.state.tcps().size() > i; }, kLong);
    return c.With([i](Observed& o) { return o.state.tcps().at(i).actual_pose(); });
  }

  /// After a link FAULT: waits for INACTIVE with the plant link up (re-latched, waiting for
  /// ACTIVATE). \return the status reason, or nullopt on timeout.
  std::optional<std::string> WaitForRelatch(RobotClient& c) {
    if (!c.WaitFor(
            [](const Observed& o) {
              return o.status.mode() == rwbc::SERVICE_MODE_INACTIVE && o.status.plant_link_ok();
            },
            kLong)) {
      return std::nullopt;
    }
    return c.With([](Observed& o) { return o.status.last_command_reason().to_string(); });
  }

  /// ACTIVATE again and \p steps steps of control with a finite TCP pose.
  void Reactivate(RobotClient& c, std::uint64_t steps) {
    c.SendCommand(rwbc::COMMAND_KIND_ACTIVATE);
    ASSERT_TRUE(c.WaitForMode(rwbc::SERVICE_MODE_ACTIVE, kLong)) << processes_->Log("service");
    ASSERT_TRUE(c.WaitSteps(steps, kLong));
    EXPECT_TRUE(std::isfinite(TcpPose(c).position_m().x()));
  }

  static rwbc::TcpGoal Goal(std::uint64_t id, const rwbc::Pose& target, double duration,
                            const std::string& tcp = "right") {
    return CubicTcpGoal(id, target, duration, tcp);
  }

  std::uint32_t domain_{0};
  std::unique_ptr<Processes> processes_;
  std::unique_ptr<rwbc::dds::Participant> participant_;
  std::vector<std::unique_ptr<RobotClient>> clients_;
};

TEST_F(ServiceTest, TcpGoalIsReachedAndSigtermExitsCleanly) {
  Start(0);
  processes_->StartPlant("", "plant");
  ChildProcess& service = processes_->StartService("", "service");
  RobotClient& c = Client("");
  ASSERT_TRUE(c.Activate()) << processes_->Log("service");
  ASSERT_TRUE(c.WaitFor([](const Observed& o) { return o.have_description; }, 10s));
  EXPECT_EQ(c.With([](Observed& o) { return o.description.joint_names().size(); }), 43U);

  const rwbc::Pose start = TcpPose(c);
  ASSERT_TRUE(c.SendTcpGoal(Goal(1, Offset(start, 0.10, 0.0, 0.05), 1.0)));
  const rwbc::GoalStatus done = c.WaitForGoal(
      1, {rwbc::GOAL_STATE_SUCCEEDED, rwbc::GOAL_STATE_ABORTED, rwbc::GOAL_STATE_REJECTED}, kLong);
  ASSERT_EQ(done.status(), rwbc::GOAL_STATE_SUCCEEDED) << done.reason();
  std::printf("TCP goal: succeeded with final error %.4f m, %.4f rad\n", done.position_error_m(),
              done.orientation_error_rad());
  c.With([](Observed& o) {
    std::printf(
        "first activation: first -> second torque command max |dtau| %.3f Nm (plant joint "
        "%zu), later steps %.3f Nm\n",
        o.handover_dtau, o.handover_joint, o.max_dtau_after_handover);
    return 0;
  });
  EXPECT_LT(done.position_error_m(), 0.01);
  const rwbc::Pose end = TcpPose(c);
  EXPECT_NEAR(end.position_m().x() - start.position_m().x(), 0.10, 0.015);
  // The passivity observer reaches rwbc/diagnostics: the damping towards the moving set-point
  // delivers power while the cubic runs.
  const auto [injected, power_max] = c.With([](Observed& o) {
    return std::pair{o.injected_energy, o.excess_power_max};
  });
  std::printf(
      "passivity observer: injected energy %.4g J (received samples), max excess power "
      "%.4g W\n",
      injected, power_max);
  EXPECT_TRUE(std::isfinite(injected) && std::isfinite(power_max));
  EXPECT_GT(injected, 0.0);
  EXPECT_GT(power_max, 0.0);
  EXPECT_EQ(c.With([](Observed& o) { return o.diagnostics.tank_energy_j(); }), 0.0)
      << "no energy tank in the shipped service.yaml";
  // The controller's potentials reach rwbc/diagnostics: the TCP spring is loaded while the
  // set-point moves ahead of the hand.
  const auto [potentials_valid, potential_max, collision_max] = c.With([](Observed& o) {
    return std::tuple{o.potentials_valid, o.potential_energy_max, o.collision_potential_energy_max};
  });
  std::printf("potentials in rwbc/diagnostics: largest %.4g J (tasks), %.4g J (collision)\n",
              potential_max, collision_max);
  EXPECT_TRUE(potentials_valid) << "a sample had a negative or non-finite potential";
  EXPECT_GT(potential_max, 0.0);

  service.Signal(SIGTERM);
  const auto rc = service.Wait(20s);
  ASSERT_TRUE(rc.has_value());
  EXPECT_EQ(*rc, 0) << processes_->Log("service");
}

// The plant in real time (1 kHz of wall clock, as `rwbc-plant` runs without --lockstep and as
// docker/compose.yaml starts it): every command reaches it at least a step late. The hold after
// ACTIVATE stays still and a TCP goal is reached. With 1 Nm/rad this failed: the finger
// posture (hand_stiffness 1 Nm/rad) went unstable with the delay, the fingers swung at hundreds
// of rad/s and took the arms with them (TCP errors up to 0.19 m; goals ABORTED), while every test
// ran the plant in lock-step.
TEST_F(ServiceTest, RealTimePlantHoldsStillAndReachesATcpGoal) {
  Start(8);
  processes_->StartPlant("", "plant", /*lockstep=*/false);
  processes_->StartService("", "service", 500.0);  // host stalls would trip the shipped 30 ms
  RobotClient& c = Client("");
  ASSERT_TRUE(c.Activate()) << processes_->Log("service");
  // Two seconds of holding: the largest TCP error over the state samples (100 Hz).
  const auto largest_error = [&c](std::chrono::milliseconds span) {
    double largest = 0.0;
    const auto end = std::chrono::steady_clock::now() + span;
    std::uint64_t seen = 0;
    while (std::chrono::steady_clock::now() < end) {
      c.WaitFor([seen](const Observed& o) { return o.states > seen; }, 100ms);
      c.With([&](Observed& o) {
        seen = o.states;
        for (const auto& tcp : o.state.tcps()) {
          const auto& e = tcp.position_error_m();
          largest = std::max(largest, std::sqrt(e.x() * e.x() + e.y() * e.y() + e.z() * e.z()));
        }
        return 0;
      });
    }
    return largest;
  };
  const double hold_error = largest_error(2s);
  std::printf("real time: largest TCP error over 2 s of holding %.5f m\n", hold_error);
  EXPECT_LT(hold_error, 0.005);
  EXPECT_EQ(c.With([](Observed& o) { return o.status.mode(); }), rwbc::SERVICE_MODE_ACTIVE)
      << processes_->Log("service");

  const rwbc::Pose start = TcpPose(c);
  ASSERT_TRUE(c.SendTcpGoal(Goal(1, Offset(start, 0.0, 0.0, 0.05), 2.0)));
  const rwbc::GoalStatus done = c.WaitForGoal(
      1, {rwbc::GOAL_STATE_SUCCEEDED, rwbc::GOAL_STATE_ABORTED, rwbc::GOAL_STATE_REJECTED}, kLong);
  std::printf("real time: TCP goal %s, final error %.4f m, %.4f rad\n",
              done.status() == rwbc::GOAL_STATE_SUCCEEDED ? "succeeded" : "not reached",
              done.position_error_m(), done.orientation_error_rad());
  ASSERT_EQ(done.status(), rwbc::GOAL_STATE_SUCCEEDED) << done.reason();
  EXPECT_LT(done.position_error_m(), 0.01);
}

// A planner streaming TCP set-points (INTERPOLATION_STREAMED) at 100 Hz along a circle of 5 cm
// radius in 4 s (7.9 cm/s) on the real-time plant: the service estimates the stream's velocity and
// gives it to the impedance as feed-forward, extrapolating the set-point along it until the next
// one (before, the zero desired velocity made the damping pull against the motion). The stream then
// stops mid-motion and the TCP comes to rest near the last set-point without a jump.
TEST_F(ServiceTest, StreamedSetPointsAreTrackedWithTheStreamsVelocity) {
  Start(9);
  processes_->StartPlant("", "plant", /*lockstep=*/false);
  processes_->StartService("", "service", 500.0);
  RobotClient& c = Client("");
  ASSERT_TRUE(c.Activate()) << processes_->Log("service");
  ASSERT_TRUE(c.WaitSteps(500, kLong));
  const rwbc::Pose start = TcpPose(c);
  const auto actual = [&c] {
    return c.With([](Observed& o) {
      const rwbc::Vector3& p = o.state.tcps().at(0).actual_pose().position_m();
      return Eigen::Vector3d(p.x(), p.y(), p.z());
    });
  };
  constexpr double kRadius = 0.05;
  constexpr double kPeriod = 4.0;
  constexpr int kSetPoints = 300;  // 3 s of the 4 s circle: the stream stops mid-motion
  const Eigen::Vector3d p0(start.position_m().x(), start.position_m().y(), start.position_m().z());
  const auto on_circle = [&](double t) {  // in the y-z plane, starting at the TCP
    const double a = 2.0 * M_PI * t / kPeriod;
    return Eigen::Vector3d(p0.x(), p0.y() + kRadius * std::sin(a),
                           p0.z() + kRadius * (1.0 - std::cos(a)));
  };
  double sum_sq = 0.0;
  int counted = 0;
  double largest = 0.0;
  Eigen::Vector3d last_sent = p0;
  const auto t0 = std::chrono::steady_clock::now();
  for (int k = 0; k < kSetPoints; ++k) {
    const Eigen::Vector3d p = on_circle(0.01 * k);
    rwbc::TcpGoal g =
        CubicTcpGoal(1000 + static_cast<std::uint64_t>(k),
                     Offset(start, p.x() - p0.x(), p.y() - p0.y(), p.z() - p0.z()), 0.0);
    g.interpolation(rwbc::INTERPOLATION_STREAMED);
    g.header().stamp_ns(
        static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                       std::chrono::steady_clock::now().time_since_epoch())
                                       .count()));
    ASSERT_TRUE(c.SendTcpGoal(g));
    std::this_thread::sleep_until(t0 + std::chrono::milliseconds(10 * (k + 1)));
    // The TCP against the set-point sent 10 ms ago (after the first half second's transient).
    const double e = (actual() - p).norm();
    if (k >= 50) {
      sum_sq += e * e;
      ++counted;
      largest = std::max(largest, e);
    }
    last_sent = p;
  }
  const double rms = std::sqrt(sum_sq / counted);
  std::printf("streamed circle: TCP against its set-point %.2f mm rms, %.2f mm at most\n",
              1e3 * rms, 1e3 * largest);
  // Without the feed-forward this was 12.96 mm rms (15.9 mm at most) in the same test. What is
  // left, 3.6 mm, is across the path, not along it (under 1 mm): the centripetal acceleration
  // (0.12 m/s^2) against the 500 N/m spring; the impedance has no acceleration feed-forward.
  EXPECT_LT(rms, 0.005);
  // The stream stops: the TCP comes to rest near the last set-point, every step small.
  double largest_step = 0.0;
  Eigen::Vector3d before = actual();
  std::uint64_t seen = c.With([](Observed& o) { return o.states; });
  const auto end = std::chrono::steady_clock::now() + 1500ms;
  while (std::chrono::steady_clock::now() < end) {
    c.WaitFor([seen](const Observed& o) { return o.states > seen; }, 100ms);
    seen = c.With([](Observed& o) { return o.states; });
    const Eigen::Vector3d now = actual();
    largest_step = std::max(largest_step, (now - before).norm());
    before = now;
  }
  const double rest = (before - last_sent).norm();
  std::printf(
      "after the stream stopped: %.2f mm from the last set-point, largest step between "
      "states %.2f mm\n",
      1e3 * rest, 1e3 * largest_step);
  EXPECT_LT(rest, 0.01);
  EXPECT_LT(largest_step, 0.003);  // 7.9 cm/s is 0.8 mm per 10 ms state period
  EXPECT_EQ(c.With([](Observed& o) { return o.status.mode(); }), rwbc::SERVICE_MODE_ACTIVE);
}

// hierarchy.energy_tank from a service.yaml: the tank holds energy_tank.initial_energy
// (0.5 J) at ACTIVATE, reaches rwbc/diagnostics, and a goal is reached with it on.
TEST_F(ServiceTest, EnergyTankFromServiceYamlReachesDiagnostics) {
  Start(0);
  const std::string dir = std::string(RWBC_CONFIG_DIR) + "/robots/justin/";
  const std::string yaml = processes_->WriteFile(
      "service.yaml", "urdf: " + dir + "justin.urdf\nmodel: " + dir +
                          "model.yaml\ncollision: " + dir + "collision.yaml\ncontroller: " + dir +
                          "controller.yaml\nhierarchy: {energy_tank: true}\n");
  processes_->StartPlant("", "plant");
  processes_->StartService("", "service", 500.0, {"--config", yaml});
  RobotClient& c = Client("");
  ASSERT_TRUE(c.Activate()) << processes_->Log("service");
  const auto before = c.With([](Observed& o) { return o.diagnostics_count; });
  ASSERT_TRUE(
      c.WaitFor([&](const Observed& o) { return o.diagnostics_count > before + 2; }, kLong));
  const double at_rest = c.With([](Observed& o) { return o.diagnostics.tank_energy_j(); });
  const rwbc::Pose start = TcpPose(c);
  ASSERT_TRUE(c.SendTcpGoal(Goal(1, Offset(start, 0.10, 0.0, 0.05), 1.0)));
  const rwbc::GoalStatus done = c.WaitForGoal(
      1, {rwbc::GOAL_STATE_SUCCEEDED, rwbc::GOAL_STATE_ABORTED, rwbc::GOAL_STATE_REJECTED}, kLong);
  ASSERT_EQ(done.status(), rwbc::GOAL_STATE_SUCCEEDED) << done.reason();
  const auto after = c.With([](Observed& o) { return o.diagnostics_count; });
  ASSERT_TRUE(c.WaitFor([&](const Observed& o) { return o.diagnostics_count > after + 2; }, kLong));
  const auto [tank, blend] = c.With([](Observed& o) {
    return std::pair{o.diagnostics.tank_energy_j(), o.diagnostics.tank_blend_max()};
  });
  std::printf(
      "energy tank: %.4f J at rest after ACTIVATE, %.4f J after the goal (blend in the last "
      "sample %.3g); goal error %.4f m\n",
      at_rest, tank, blend, done.position_error_m());
  EXPECT_NEAR(at_rest, 0.5, 0.05);
  EXPECT_GT(tank, 0.0);
  EXPECT_LE(tank, 2.0);
  EXPECT_GE(blend, 0.0);
  EXPECT_LE(blend, 1.0);
  EXPECT_LT(done.position_error_m(), 0.01);
}

TEST_F(ServiceTest, PostureGoalIsReached) {
  Start(1);
  processes_->StartPlant("", "plant");
  processes_->StartService("", "service");
  RobotClient& c = Client("");
  ASSERT_TRUE(c.Activate()) << processes_->Log("service");
  rwbc::PostureGoal g;
  g.goal_id(7);
  g.joint_names({"neck_joint_1", "neck_joint_2"});
  g.joint_positions_rad({0.3, 0.0});
  g.duration_s(0.8);
  g.interpolation(rwbc::INTERPOLATION_QUINTIC);
  ASSERT_TRUE(c.SendPostureGoal(g));
  const rwbc::GoalStatus done = c.WaitForGoal(
      7, {rwbc::GOAL_STATE_SUCCEEDED, rwbc::GOAL_STATE_ABORTED, rwbc::GOAL_STATE_REJECTED}, kLong);
  ASSERT_EQ(done.status(), rwbc::GOAL_STATE_SUCCEEDED) << done.reason();
  std::printf("posture goal: succeeded, largest joint error %.4f rad\n",
              done.orientation_error_rad());
}

/// Sends \p g and waits for its end. \return its last status.
rwbc::GoalStatus RunPostureGoal(RobotClient& c, const rwbc::PostureGoal& g) {
  EXPECT_TRUE(c.SendPostureGoal(g));
  return c.WaitForGoal(
      g.goal_id(),
      {rwbc::GOAL_STATE_SUCCEEDED, rwbc::GOAL_STATE_ABORTED, rwbc::GOAL_STATE_REJECTED}, kLong);
}

// A torso goal (the TCPs ride along with the torso), then base posture goals of 5, 10 and 30 cm
// and a turn. The base goals succeed:
// the base pose reference's rate (and the remaining error over goals.base_correction_s) drives
// the base beside its admittance, so the stiction meant for pushes (10 N against the 20 N/m base
// pose spring) does not stop it short; the TCPs and the torso, which have no goal, ride along
// with the base reference instead of holding the body back.
TEST_F(ServiceTest, TorsoAndBasePostureGoalsAreReached) {
  Start(3);
  processes_->StartPlant("", "plant");
  processes_->StartService("", "service");
  RobotClient& c = Client("");
  ASSERT_TRUE(c.Activate()) << processes_->Log("service");
  ASSERT_TRUE(c.WaitFor(
      [](const Observed& o) { return o.states > 0 && o.state.tcps().size() == 2; }, kLong));
  std::uint64_t id = 300;

  // The torso turned 0.15 rad about its vertical axis (torso_joint_1's, through the base's
  // origin), from where it is now (the plant's ground truth; the base has not moved, so the
  // plant's world is the odometry frame): a pose the torso's own joints reach.
  rwbc::dds::Reader<rwbc::PlantGroundTruth> truth(
      *participant_, rwbc::dds::TopicName("", topics::kPlantGroundTruth),
      rwbc::dds::BestEffortQos());
  rwbc::PlantGroundTruth t;
  const auto deadline = std::chrono::steady_clock::now() + kLong;
  bool have = false;
  while (!have && std::chrono::steady_clock::now() < deadline) {
    truth.WaitForData(std::chrono::milliseconds(100));
    have = truth.Take(t);
  }
  ASSERT_TRUE(have) << "no ground truth";
  const auto torso = std::find_if(t.links().begin(), t.links().end(), [](const auto& l) {
    return l.name().to_string() == "torso_frame";
  });
  ASSERT_NE(torso, t.links().end());
  const Eigen::AngleAxisd turn(0.15, Eigen::Vector3d::UnitZ());
  const rwbc::Vector3& p0 = torso->pose().position_m();
  const rwbc::Quaternion& q0 = torso->pose().orientation();
  const Eigen::Vector3d p1 = turn * Eigen::Vector3d(p0.x(), p0.y(), p0.z());
  const Eigen::Quaterniond q =
      Eigen::Quaterniond(turn) * Eigen::Quaterniond(q0.w(), q0.x(), q0.y(), q0.z());
  rwbc::PostureGoal torso_goal;
  torso_goal.goal_id(++id);
  torso_goal.use_torso_pose(true);
  torso_goal.torso_pose().position_m().x(p1.x());
  torso_goal.torso_pose().position_m().y(p1.y());
  torso_goal.torso_pose().position_m().z(p1.z());
  torso_goal.torso_pose().orientation().x(q.x());
  torso_goal.torso_pose().orientation().y(q.y());
  torso_goal.torso_pose().orientation().z(q.z());
  torso_goal.torso_pose().orientation().w(q.w());
  torso_goal.duration_s(1.5);
  torso_goal.interpolation(rwbc::INTERPOLATION_QUINTIC);
  const rwbc::GoalStatus torso_done = RunPostureGoal(c, torso_goal);
  std::printf("torso goal: %s, torso error %.4f m / %.4f rad\n", torso_done.reason().c_str(),
              torso_done.position_error_m(), torso_done.orientation_error_rad());
  EXPECT_EQ(torso_done.status(), rwbc::GOAL_STATE_SUCCEEDED) << torso_done.reason();

  const auto base_now = [&c] {
    return c.With([](Observed& o) {
      const rwbc::Pose2D& b = o.state.base_pose();
      return Eigen::Vector3d(b.x_m(), b.y_m(), b.theta_rad());
    });
  };
  const auto tcp_now = [&c](std::size_t i) {
    return c.With([i](Observed& o) {
      const rwbc::Vector3& p = o.state.tcps().at(i).actual_pose().position_m();
      return Eigen::Vector3d(p.x(), p.y(), p.z());
    });
  };
  const Eigen::Vector3d base_start = base_now();
  const std::array<Eigen::Vector3d, 2> tcp_start{tcp_now(0), tcp_now(1)};
  Eigen::Vector3d target = base_start;
  struct Step {
    double dx, dy, dtheta;
  };
  for (const Step& step :
       {Step{0.05, 0.0, 0.0}, Step{0.1, 0.0, 0.0}, Step{0.0, 0.3, 0.0}, Step{0.0, 0.0, 0.3}}) {
    target += Eigen::Vector3d(step.dx, step.dy, step.dtheta);
    rwbc::PostureGoal g;
    g.goal_id(++id);
    g.use_base_pose(true);
    g.base_pose().x_m(target.x());
    g.base_pose().y_m(target.y());
    g.base_pose().theta_rad(target.z());
    g.duration_s(1.5);
    g.interpolation(rwbc::INTERPOLATION_CUBIC);
    const rwbc::GoalStatus done = RunPostureGoal(c, g);
    const Eigen::Vector3d to = base_now();
    const double error = (to - target).head<2>().norm();
    std::printf("base goal (%+.2f, %+.2f, %+.2f): %s, base error %.4f m / %.4f rad\n", step.dx,
                step.dy, step.dtheta, done.reason().c_str(), error, std::abs(to.z() - target.z()));
    // Within the service's tolerances (service.yaml goals: 1 cm, 0.05 rad), read a little later.
    EXPECT_EQ(done.status(), rwbc::GOAL_STATE_SUCCEEDED) << done.reason();
    EXPECT_LT(error, 0.012);
    EXPECT_LT(std::abs(to.z() - target.z()), 0.052);
  }
  // The TCPs went with the base reference: each where the base's motion start -> target takes it
  // (held there by their springs, within the base's heading tolerance times the arm's reach;
  // without the carry they would have stayed 0.3 m and more behind).
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(target.z() - base_start.z(), Eigen::Vector3d::UnitZ()).toRotationMatrix();
  for (std::size_t i = 0; i < 2; ++i) {
    const Eigen::Vector3d o0(base_start.x(), base_start.y(), 0.0);
    const Eigen::Vector3d o1(target.x(), target.y(), 0.0);
    const double off = (tcp_now(i) - (R * (tcp_start[i] - o0) + o1)).norm();
    std::printf("TCP %zu: %.4f m from where the base's motion takes it\n", i, off);
    EXPECT_LT(off, 0.03);
  }
}

TEST_F(ServiceTest, PreemptingGoalTakesOverWithoutAJump) {
  Start(2);
  processes_->StartPlant("", "plant");
  processes_->StartService("", "service");
  RobotClient& c = Client("");
  ASSERT_TRUE(c.Activate()) << processes_->Log("service");
  const rwbc::Pose start = TcpPose(c);
  ASSERT_TRUE(c.WaitSteps(100, kLong));
  c.ResetDtau();
  // Baseline: the same kind of motion without preemption, for scale.
  ASSERT_TRUE(c.SendTcpGoal(Goal(1, Offset(start, 0.0, -0.08, 0.0), 0.6)));
  ASSERT_EQ(c.WaitForGoal(1, {rwbc::GOAL_STATE_SUCCEEDED}, kLong).status(),
            rwbc::GOAL_STATE_SUCCEEDED);
  const double baseline = c.With([](Observed& o) { return o.max_dtau; });

  const rwbc::Pose mid = TcpPose(c);
  c.ResetDtau();
  ASSERT_TRUE(c.SendTcpGoal(Goal(2, Offset(mid, 0.12, 0.0, 0.0), 1.2)));
  ASSERT_EQ(c.WaitForGoal(2, {rwbc::GOAL_STATE_ACTIVE}, kLong).status(), rwbc::GOAL_STATE_ACTIVE);
  ASSERT_TRUE(c.WaitSteps(500, kLong));  // mid-motion
  ASSERT_TRUE(c.SendTcpGoal(Goal(3, Offset(mid, 0.0, 0.0, 0.10), 1.0)));
  const rwbc::GoalStatus preempted = c.WaitForGoal(2, {rwbc::GOAL_STATE_PREEMPTED}, kLong);
  ASSERT_EQ(preempted.status(), rwbc::GOAL_STATE_PREEMPTED);
  EXPECT_EQ(preempted.preempted_by(), 3U);
  const rwbc::GoalStatus done =
      c.WaitForGoal(3, {rwbc::GOAL_STATE_SUCCEEDED, rwbc::GOAL_STATE_ABORTED}, kLong);
  ASSERT_EQ(done.status(), rwbc::GOAL_STATE_SUCCEEDED) << done.reason();
  const double dtau = c.With([](Observed& o) { return o.max_dtau; });
  const auto [joint, step] =
      c.With([](Observed& o) { return std::make_pair(o.max_dtau_joint, o.max_dtau_step); });
  std::printf(
      "preemption: max |dtau| between consecutive commands %.3f Nm at command index %zu, step %llu "
      "(plain goal: %.3f Nm)\n",
      dtau, joint, static_cast<unsigned long long>(step), baseline);
  EXPECT_LT(dtau, 1.5 * baseline + 0.5);
}

TEST_F(ServiceTest, MalformedGoalsAreRejectedAndControlGoesOn) {
  Start(3);
  processes_->StartPlant("", "plant");
  processes_->StartService("", "service");
  RobotClient& c = Client("");
  ASSERT_TRUE(c.Activate()) << processes_->Log("service");
  const rwbc::Pose start = TcpPose(c);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();

  struct Case {
    std::string what;
    rwbc::TcpGoal goal;
    std::string field;  // the reason must name it
  };
  std::vector<Case> cases;
  auto add = [&](const std::string& what, rwbc::TcpGoal g, const std::string& field) {
    g.goal_id(100 + cases.size());
    cases.push_back({what, g, field});
  };
  rwbc::TcpGoal g = Goal(0, Offset(start, 0.05, 0, 0), 1.0);
  rwbc::TcpGoal x = g;
  x.target_pose().position_m().x(nan);
  add("NaN position", x, "target_pose.position_m");
  x = g;
  x.target_pose().position_m().z(inf);
  add("inf position", x, "target_pose.position_m");
  x = g;
  x.target_pose().orientation().w(nan);
  add("NaN quaternion", x, "target_pose.orientation");
  x = g;
  x.target_pose().orientation(rwbc::Quaternion{});
  x.target_pose().orientation().w(1.2);
  add("non-unit quaternion", x, "target_pose.orientation");
  x = g;
  x.tcp_name("middle");
  add("unknown TCP", x, "tcp_name");
  x = g;
  x.duration_s(0.0);
  add("zero duration", x, "duration_s");
  x = g;
  x.duration_s(-1.0);
  add("negative duration", x, "duration_s");
  x = g;
  x.duration_s(nan);
  add("NaN duration", x, "duration_s");
  x = Goal(0, Offset(start, 25.0, 0, 0), 1.0);
  add("far outside the workspace", x, "target_pose.position_m");
  x = g;
  x.reference_frame("no_such_frame");
  add("unknown frame", x, "reference_frame");

  const std::uint64_t commands_before = c.With([](Observed& o) { return o.torque_commands; });
  for (const Case& k : cases) ASSERT_TRUE(c.SendTcpGoal(k.goal));
  for (const Case& k : cases) {
    const rwbc::GoalStatus s = c.WaitForGoal(
        k.goal.goal_id(), {rwbc::GOAL_STATE_REJECTED, rwbc::GOAL_STATE_ACCEPTED}, 30s);
    EXPECT_EQ(s.status(), rwbc::GOAL_STATE_REJECTED) << k.what;
    EXPECT_NE(s.reason().to_string().find(k.field), std::string::npos)
        << k.what << ": reason '" << s.reason().to_string() << "' does not name " << k.field;
    std::printf("  %-26s -> REJECTED: %s\n", k.what.c_str(), s.reason().c_str());
  }
  // Still controlling: ACTIVE, torque commands flowing, TCP where it was.
  ASSERT_TRUE(c.WaitFor(
      [&](const Observed& o) { return o.torque_commands > commands_before + 200; }, kLong));
  EXPECT_EQ(c.With([](Observed& o) { return o.status.mode(); }), rwbc::SERVICE_MODE_ACTIVE);
  const rwbc::Pose now = TcpPose(c);
  EXPECT_NEAR(now.position_m().x(), start.position_m().x(), 0.01);
  // A valid goal is still served.
  ASSERT_TRUE(c.SendTcpGoal(Goal(999, Offset(start, 0.03, 0, 0), 0.5)));
  EXPECT_EQ(
      c.WaitForGoal(999, {rwbc::GOAL_STATE_SUCCEEDED, rwbc::GOAL_STATE_ABORTED}, kLong).status(),
      rwbc::GOAL_STATE_SUCCEEDED);
}

rwbc::Parameter Param(const std::string& name, std::vector<double> values) {
  rwbc::Parameter p;
  p.name(name);
  p.values(values);
  return p;
}

double ParamValue(const rwbc::GainStatus& s, const std::string& name) {
  for (const auto& p : s.parameters()) {
    if (p.name().to_string() == name && !p.values().empty()) return p.values()[0];
  }
  return std::numeric_limits<double>::quiet_NaN();
}

/// Mean TCP deflection |desired − actual| over the last part of a push of \p force_n along y.
double PushAndMeasure(RobotClient& c, double force_n) {
  rwbc::Disturbance d;
  d.link_name("right_tcp");
  d.wrench_world().force_n().y(force_n);
  d.duration_s(1.5);
  const std::uint64_t s0 = c.StateStep();
  EXPECT_TRUE(c.Push(d));
  // Settled part of the push: 0.9 .. 1.4 s after it started (sampled from rwbc/state).
  EXPECT_TRUE(c.WaitFor([&](const Observed& o) { return o.state.step() >= s0 + 900; }, kLong));
  double sum = 0.0;
  int n = 0;
  std::uint64_t last = 0;
  while (c.StateStep() < s0 + 1400) {
    c.WaitFor([&](const Observed& o) { return o.state.step() != last; }, 5s);
    const auto [step, e] = c.With([](Observed& o) {
      return std::make_pair(o.state.step(), o.state.tcps().at(0).position_error_m().y());
    });
    if (step == last) break;
    last = step;
    sum += std::abs(e);
    ++n;
  }
  // Let go and settle.
  c.WaitFor([&](const Observed& o) { return o.state.step() >= s0 + 2200; }, kLong);
  return n > 0 ? sum / n : std::numeric_limits<double>::quiet_NaN();
}

TEST_F(ServiceTest, GainUpdatesInvalidSetsRejectedWholeDoubledStiffnessHalvesDeflection) {
  Start(4);
  processes_->StartPlant("", "plant");
  processes_->StartService("", "service");
  RobotClient& c = Client("");
  ASSERT_TRUE(c.Activate()) << processes_->Log("service");
  const std::string kt = "cartesian.right.stiffness_translational";
  ASSERT_TRUE(c.WaitFor([](const Observed& o) { return !o.gain_statuses.empty(); }, 10s));
  const double k0 = c.With([&](Observed& o) { return ParamValue(o.gain_statuses.back(), kt); });
  const double kr0 = c.With([](Observed& o) {
    return ParamValue(o.gain_statuses.back(), "cartesian.left.stiffness_translational");
  });
  ASSERT_GT(k0, 0.0);

  struct Bad {
    std::string what;
    std::vector<rwbc::Parameter> params;
    std::string field;
  };
  // Each set also holds a valid change of the left TCP: it must not be applied either.
  const rwbc::Parameter valid = Param("cartesian.left.stiffness_translational", {800.0});
  const std::vector<Bad> bad = {
      {"negative stiffness", {valid, Param(kt, {-10.0})}, kt},
      {"unknown name", {valid, Param("cartesian.right.stiffnes", {600.0})}, "stiffnes"},
      {"NaN", {valid, Param(kt, {std::nan("")})}, kt},
      {"wrong length", {valid, Param(kt, {600.0, 600.0})}, kt},
  };
  std::uint64_t id = 10;
  for (const Bad& b : bad) {
    rwbc::GainUpdate u;
    u.request_id(++id);
    u.parameters(b.params);
    u.ramp_time_s(0.1);
    ASSERT_TRUE(c.SendGains(u));
    ASSERT_TRUE(c.WaitFor(
        [&](const Observed& o) {
          return !o.gain_statuses.empty() && o.gain_statuses.back().request_id() == id;
        },
        30s))
        << b.what;
    const rwbc::GainStatus s = c.With([](Observed& o) { return o.gain_statuses.back(); });
    EXPECT_FALSE(s.accepted()) << b.what;
    EXPECT_NE(s.reason().to_string().find(b.field), std::string::npos)
        << b.what << ": " << s.reason().to_string();
    EXPECT_EQ(ParamValue(s, kt), k0) << b.what;
    EXPECT_EQ(ParamValue(s, "cartesian.left.stiffness_translational"), kr0) << b.what;
    std::printf("  %-20s -> rejected: %s\n", b.what.c_str(), s.reason().c_str());
  }

  ASSERT_TRUE(c.WaitSteps(200, kLong));
  const double d1 = PushAndMeasure(c, 15.0);
  rwbc::GainUpdate u;
  u.request_id(++id);
  u.parameters({Param(kt, {2.0 * k0})});
  u.ramp_time_s(0.2);
  ASSERT_TRUE(c.SendGains(u));
  ASSERT_TRUE(c.WaitFor(
      [&](const Observed& o) {
        return !o.gain_statuses.empty() && o.gain_statuses.back().request_id() == id;
      },
      30s));
  const rwbc::GainStatus s = c.With([](Observed& o) { return o.gain_statuses.back(); });
  ASSERT_TRUE(s.accepted()) << s.reason();
  EXPECT_EQ(ParamValue(s, kt), 2.0 * k0);
  ASSERT_TRUE(c.WaitSteps(400, kLong));  // ramp done and settled
  const double d2 = PushAndMeasure(c, 15.0);
  std::printf("deflection under 15 N: K = %.0f N/m -> %.4f m, K = %.0f N/m -> %.4f m, ratio %.3f\n",
              k0, d1, 2.0 * k0, d2, d2 / d1);
  EXPECT_GT(d1, 0.005);
  EXPECT_NEAR(d2 / d1, 0.5, 0.1);
}

TEST_F(ServiceTest, PlantKilledFaultThenRecoveryWithoutTorqueJump) {
  Start(5);
  ChildProcess* plant = &processes_->StartPlant("", "plant");
  processes_->StartService("", "service", 30.0);
  RobotClient& c = Client("");
  ASSERT_TRUE(c.Activate()) << processes_->Log("service");
  ASSERT_TRUE(c.WaitSteps(200, kLong));
  c.ResetDtau();  // baseline: steady holding, for scale
  ASSERT_TRUE(c.WaitSteps(300, kLong));
  const double steady = c.With([](Observed& o) { return o.max_dtau_after_handover; });
  std::printf("steady hold: largest |dtau| in one step %.3f Nm\n", steady);

  const auto t_kill = std::chrono::steady_clock::now();
  ::kill(plant->pid(), SIGKILL);
  ASSERT_TRUE(c.WaitForMode(rwbc::SERVICE_MODE_FAULT, 10s)) << processes_->Log("service");
  const double fault_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t_kill).count();
  const std::string reason =
      c.With([](Observed& o) { return o.status.fault_reason().to_string(); });
  std::printf("plant kill -9 -> service FAULT after %.1f ms (%s)\n", fault_ms, reason.c_str());
  EXPECT_NE(reason.find("watchdog"), std::string::npos);
  EXPECT_LT(fault_ms, 50.0 + 200.0);  // 30 ms watchdog; VM stalls of up to ~160 ms happen here
  plant->Wait(5s);
  ASSERT_TRUE(CleanSharedMemoryAfterKill(plant->pid()));

  // Restart: the service re-latches and waits for ACTIVATE (resume_on_recovery: false).
  c.ResetDtau();
  const std::uint64_t torque_at_kill = c.With([](Observed& o) { return o.torque_commands; });
  plant = &processes_->StartPlant("", "plant2");
  ASSERT_TRUE(c.WaitFor(
      [](const Observed& o) {
        return o.status.mode() == rwbc::SERVICE_MODE_INACTIVE && o.status.plant_link_ok();
      },
      kLong))
      << processes_->Log("service");
  EXPECT_EQ(c.With([](Observed& o) { return o.torque_commands; }), torque_at_kill)
      << "the service commanded torques before ACTIVATE";
  // The fresh plant settles onto its wheels in its first steps (braked); activate after that,
  // as an operator would.
  ASSERT_TRUE(c.WaitSteps(300, kLong));
  c.ResetDtau();
  c.SendCommand(rwbc::COMMAND_KIND_ACTIVATE);
  ASSERT_TRUE(c.WaitForMode(rwbc::SERVICE_MODE_ACTIVE, kLong));
  ASSERT_TRUE(c.WaitSteps(500, kLong));
  const auto [handover, after] = c.With([](Observed& o) {
    std::printf(
        "recovery: largest |dtau| in one step after re-activation %.3f Nm; first -> second "
        "torque command %.3f Nm (plant joint %zu), later steps %.3f Nm\n",
        o.max_dtau, o.handover_dtau, o.handover_joint, o.max_dtau_after_handover);
    return std::make_pair(o.handover_dtau, o.max_dtau_after_handover);
  });
  // No jump: recovery is no rougher than steady holding before the kill (per-step torque changes
  // of a few Nm are the controller's normal level on this plant).
  EXPECT_LT(after, 3.0 * steady + 2.0);
  // The brake -> torque handover, first to second command after Controller::Activate, is no
  // rougher than a steady step either (it was 14-23 Nm on left_arm_joint_2 before; 0.006 Nm
  // against a steady 0.000-0.02 Nm when measured).
  EXPECT_LT(handover, 3.0 * steady + 0.5);
  const rwbc::Pose p = TcpPose(c);
  EXPECT_TRUE(std::isfinite(p.position_m().x()));
}

// A plant restarted faster than the watchdog notices (here a 60 s watchdog): its step counter,
// clock and pose start over. Logging "plant step went back" and going on with the old plant's
// goals, ramps and references in the new clock would be wrong: it is a link that broke and came
// back: FAULT naming the restart, re-latched, waiting for ACTIVATE.
TEST_F(ServiceTest, PlantRestartedInsideTheWatchdogTimeRelatches) {
  Start(9);
  ChildProcess* plant = &processes_->StartPlant("", "plant");
  processes_->StartService("", "service", 60000.0);
  RobotClient& c = Client("");
  ASSERT_TRUE(c.Activate()) << processes_->Log("service");
  ASSERT_TRUE(c.WaitSteps(300, kLong));
  ::kill(plant->pid(), SIGKILL);
  plant->Wait(5s);
  ASSERT_TRUE(CleanSharedMemoryAfterKill(plant->pid()));
  EXPECT_EQ(c.With([](Observed& o) { return o.status.mode(); }), rwbc::SERVICE_MODE_ACTIVE)
      << "the 60 s watchdog tripped: the test needs the restart inside it";
  plant = &processes_->StartPlant("", "plant2");
  // FAULT and the re-latch happen on the same sample, and rwbc/status keeps one sample: the
  // INACTIVE status names the restart itself.
  const auto reason = WaitForRelatch(c);
  ASSERT_TRUE(reason.has_value()) << processes_->Log("service");
  std::printf("restart inside the watchdog: %s\n", reason->c_str());
  EXPECT_NE(reason->find("(plant restarted): desired poses re-latched"), std::string::npos)
      << *reason;
  EXPECT_NE(processes_->Log("service").find("FAULT: plant step went back"), std::string::npos);
  ASSERT_TRUE(c.WaitSteps(300, kLong));
  Reactivate(c, 200);
}

// DISABLE_TASK / ENABLE_TASK: the status lists the switched tasks and the diagnostics show
// them disabled. The two arms' manipulability tasks share manipulability.weight, so switching
// one switches both, and the answer says so (the other arm is not switched off silently and
// reported enabled).
TEST_F(ServiceTest, TasksAreSwitchedOffAndOnAndSharedWeightsSaySo) {
  Start(3);
  processes_->StartPlant("", "plant");
  processes_->StartService("", "service");
  RobotClient& c = Client("");
  ASSERT_TRUE(c.Activate()) << processes_->Log("service");
  const auto disabled = [](const Observed& o) {
    std::set<std::string> names;
    for (const auto& n : o.status.disabled_tasks()) names.insert(n.to_string());
    return names;
  };
  const auto enabled_in_diagnostics = [](const rwbc::Diagnostics& d, const std::string& task) {
    for (const auto& t : d.tasks()) {
      if (t.name().to_string() == task) return t.enabled();
    }
    ADD_FAILURE() << "no task " << task << " in rwbc/diagnostics";
    return true;
  };

  // The levels are the controller's: the collision tasks are added unprojected (level 1; until
  // the task table the service reported them at 2), the end stops sit above the TCPs
  // (limits_above_tcp, the Justin default: 0).
  std::map<std::string, int> levels;
  ASSERT_TRUE(c.WaitForDiagnostics(
      [&](const rwbc::Diagnostics& d) {
        for (const auto& t : d.tasks()) levels[t.name().to_string()] = t.priority_level();
        return !d.tasks().empty();
      },
      kLong));
  EXPECT_EQ(levels["gravity"], 1);
  EXPECT_EQ(levels["cartesian.right"], 1);
  EXPECT_EQ(levels["self_collision"], 1);
  EXPECT_EQ(levels["obstacles"], 1);
  EXPECT_EQ(levels["joint_limits"], 0);
  EXPECT_EQ(levels["torso"], 2);
  EXPECT_EQ(levels["posture"], 2);

  c.SendCommand(rwbc::COMMAND_KIND_DISABLE_TASK, "manipulability.right");
  ASSERT_TRUE(c.WaitFor(
      [&](const Observed& o) { return disabled(o).count("manipulability.right") > 0; }, kLong));
  const auto [names, reason] = c.With([&](Observed& o) {
    return std::pair{disabled(o), o.status.last_command_reason().to_string()};
  });
  std::printf("DISABLE_TASK manipulability.right: %s\n", reason.c_str());
  EXPECT_EQ(names, (std::set<std::string>{"manipulability.left", "manipulability.right"}));
  EXPECT_NE(reason.find("disabled with it: manipulability.left (they share "
                        "manipulability.weight)"),
            std::string::npos)
      << reason;
  EXPECT_TRUE(c.WaitForDiagnostics(
      [&](const rwbc::Diagnostics& d) {
        return !enabled_in_diagnostics(d, "manipulability.left") &&
               !enabled_in_diagnostics(d, "manipulability.right") &&
               enabled_in_diagnostics(d, "torso");
      },
      kLong));

  c.SendCommand(rwbc::COMMAND_KIND_DISABLE_TASK, "torso");
  ASSERT_TRUE(c.WaitFor([&](const Observed& o) { return disabled(o).count("torso") > 0; }, kLong));
  c.SendCommand(rwbc::COMMAND_KIND_ENABLE_TASK, "manipulability.left");
  ASSERT_TRUE(c.WaitFor(
      [&](const Observed& o) { return disabled(o) == std::set<std::string>{"torso"}; }, kLong))
      << "ENABLE_TASK manipulability.left must enable both arms' task";
  EXPECT_TRUE(c.WaitForDiagnostics(
      [&](const rwbc::Diagnostics& d) {
        return enabled_in_diagnostics(d, "manipulability.right") &&
               !enabled_in_diagnostics(d, "torso");
      },
      kLong));

  c.SendCommand(rwbc::COMMAND_KIND_DISABLE_TASK, "no.such.task");
  ASSERT_TRUE(c.WaitFor(
      [](const Observed& o) {
        return o.status.last_command_result() == rwbc::COMMAND_RESULT_REJECTED;
      },
      kLong));
  EXPECT_NE(c.With([](Observed& o) {
               return o.status.last_command_reason().to_string();
             }).find("task_name = 'no.such.task': unknown task"),
            std::string::npos);
  EXPECT_EQ(c.With([](Observed& o) { return o.status.mode(); }), rwbc::SERVICE_MODE_ACTIVE);
}

// A stream of sensor samples the service must reject (positions_rad[3] = NaN) counts as no
// samples: the watchdog trips, and valid samples afterwards re-latch as after a silent link.
// The real plant runs in namespace "raw" and the service in "relay"; this test forwards every
// sample between them and, while it spoils, sends a NaN copy of the newest sensor sample every
// 0.2 ms instead (faster than the control thread's 2 ms poll, so the service is rarely idle).
// Before the fix the watchdog was looked at only on a pass without a sample: the service stayed
// ACTIVE with the plant braking under it until a host stall happened to leave a pass empty
// (with that loop put back: 1.5 s with 0.5 ms spoiling, 0.29 s with 0.2 ms; never with a steady
// 1 kHz plant), and said "no sensor sample". Since then the FAULT comes at the watchdog's 200 ms
// (200.0 ms in the run that checked this) and names the rejected samples. Which of the two
// happened is told by the reason, not by the time: the stalls make time no witness here.
TEST_F(ServiceTest, RejectedSensorSamplesTripTheWatchdogAndRecoveryRelatches) {
  Start(4);
  processes_->StartPlant("raw", "plant");
  processes_->StartService("relay", "service", 200.0);
  std::mutex m;
  rwbc::SensorState newest;  // the plant's newest sample, under m
  bool have_newest = false;
  std::atomic<bool> spoil{false};
  rwbc::dds::Writer<rwbc::SensorState> sensors_to_service(
      *participant_, rwbc::dds::TopicName("relay", topics::kPlantSensors),
      rwbc::dds::SensorQos(true));
  rwbc::dds::Writer<rwbc::RobotDescription> description_to_service(
      *participant_, rwbc::dds::TopicName("relay", topics::kPlantDescription),
      rwbc::dds::LatchedQos());
  rwbc::dds::Writer<rwbc::ActuatorCommand> commands_to_plant(
      *participant_, rwbc::dds::TopicName("raw", topics::kPlantCommand),
      rwbc::dds::SensorQos(true));
  rwbc::dds::Reader<rwbc::SensorState> sensors_from_plant(
      *participant_, rwbc::dds::TopicName("raw", topics::kPlantSensors), rwbc::dds::SensorQos(true),
      [&](const rwbc::SensorState& s) {
        {
          std::lock_guard<std::mutex> lock(m);
          newest = s;
          have_newest = true;
        }
        if (!spoil.load()) sensors_to_service.Write(s);
      });
  rwbc::dds::Reader<rwbc::RobotDescription> description_from_plant(
      *participant_, rwbc::dds::TopicName("raw", topics::kPlantDescription),
      rwbc::dds::LatchedQos(),
      [&](const rwbc::RobotDescription& d) { description_to_service.Write(d); });
  rwbc::dds::Reader<rwbc::ActuatorCommand> commands_from_service(
      *participant_, rwbc::dds::TopicName("relay", topics::kPlantCommand),
      rwbc::dds::SensorQos(true),
      [&](const rwbc::ActuatorCommand& c) { commands_to_plant.Write(c); });

  RobotClient& c = Client("relay");
  ASSERT_TRUE(c.Activate()) << processes_->Log("service");
  ASSERT_TRUE(c.WaitSteps(200, kLong));

  const std::uint64_t torques_before = c.With([](Observed& o) { return o.torque_commands; });
  spoil = true;
  const auto t_spoil = std::chrono::steady_clock::now();
  std::atomic<bool> stop{false};
  std::uint64_t spoiled = 0;
  std::thread spoiler([&] {
    rwbc::SensorState bad;
    std::uint64_t step = 0;
    while (!stop.load()) {
      {
        std::lock_guard<std::mutex> lock(m);
        if (have_newest) bad = newest;
      }
      if (bad.positions_rad().size() > 3) {
        step = std::max<std::uint64_t>(step + 1, bad.step());
        bad.step(step);
        bad.positions_rad()[3] = std::numeric_limits<double>::quiet_NaN();
        sensors_to_service.Write(bad);
        ++spoiled;
      }
      std::this_thread::sleep_for(200us);
    }
  });
  const bool faulted = c.WaitForMode(rwbc::SERVICE_MODE_FAULT, 20s);
  const double fault_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t_spoil).count();
  const std::string reason =
      c.With([](Observed& o) { return o.status.fault_reason().to_string(); });
  // Still spoiling: the service stays in FAULT and commands no torques.
  std::this_thread::sleep_for(300ms);
  const rwbc::ServiceMode mode_while_spoiled = c.With([](Observed& o) { return o.status.mode(); });
  const std::uint64_t torques_spoiled = c.With([](Observed& o) { return o.torque_commands; });
  stop = true;
  spoiler.join();
  spoil = false;
  std::printf("%llu NaN samples; FAULT after %.1f ms: %s\n",
              static_cast<unsigned long long>(spoiled), fault_ms, reason.c_str());
  ASSERT_TRUE(faulted) << "no FAULT while every sample was rejected\n"
                       << processes_->Log("service");
  EXPECT_NE(reason.find("watchdog: no valid sensor sample for"), std::string::npos) << reason;
  EXPECT_NE(reason.find("rejected meanwhile"), std::string::npos) << reason;
  EXPECT_EQ(mode_while_spoiled, rwbc::SERVICE_MODE_FAULT);
  // A torque command or two may have been in flight when the spoiling began.
  EXPECT_LE(torques_spoiled, torques_before + 2);
  EXPECT_GT(spoiled, 100U);

  // Valid samples again: re-latched, waiting for ACTIVATE (resume_on_recovery false).
  const auto relatched = WaitForRelatch(c);
  ASSERT_TRUE(relatched.has_value()) << processes_->Log("service");
  EXPECT_NE(relatched->find("re-latched"), std::string::npos) << *relatched;
  Reactivate(c, 100);
}

TEST_F(ServiceTest, ServiceKilledPlantBrakes) {
  Start(6);
  processes_->StartPlant("", "plant");
  ChildProcess& service = processes_->StartService("", "service");
  RobotClient& c = Client("");
  std::mutex m;
  std::condition_variable cv;
  std::uint64_t braking = 0;
  std::uint64_t not_braking = 0;
  rwbc::dds::Reader<rwbc::SensorState> sensors(
      *participant_, rwbc::dds::TopicName("", topics::kPlantSensors), rwbc::dds::SensorQos(true),
      [&](const rwbc::SensorState& s) {
        {
          std::lock_guard<std::mutex> lock(m);
          (s.braking() ? braking : not_braking)++;
        }
        cv.notify_all();
      });
  ASSERT_TRUE(c.Activate()) << processes_->Log("service");
  {
    std::unique_lock<std::mutex> lock(m);
    ASSERT_TRUE(cv.wait_for(lock, kLong, [&] { return not_braking > 100; }));
  }
  ::kill(service.pid(), SIGKILL);
  service.Wait(5s);
  std::uint64_t braking_at_kill = 0;
  {
    std::lock_guard<std::mutex> lock(m);
    braking_at_kill = braking;
  }
  {
    std::unique_lock<std::mutex> lock(m);
    EXPECT_TRUE(cv.wait_for(lock, 30s, [&] { return braking > braking_at_kill + 5; }))
        << "the plant did not brake after the service was killed: " << braking
        << " braking samples (" << braking_at_kill << " at the kill), " << not_braking
        << " not braking; plant log:\n"
        << processes_->Log("plant");
  }
  ASSERT_TRUE(CleanSharedMemoryAfterKill(service.pid()));
}

TEST_F(ServiceTest, TwoRobotsInTwoNamespacesDoNotInterfere) {
  Start(7);
  processes_->StartPlant("robot_a", "plant_a");
  processes_->StartService("robot_a", "service_a");
  processes_->StartPlant("robot_b", "plant_b");
  processes_->StartService("robot_b", "service_b");
  RobotClient& a = Client("robot_a");
  RobotClient& b = Client("robot_b");
  ASSERT_TRUE(a.Activate()) << processes_->Log("service_a");
  ASSERT_TRUE(b.Activate()) << processes_->Log("service_b");
  const rwbc::Pose a0 = TcpPose(a);
  const rwbc::Pose b0 = TcpPose(b);
  ASSERT_TRUE(a.SendTcpGoal(Goal(1, Offset(a0, 0.1, 0.0, 0.0), 0.8)));
  const rwbc::GoalStatus done = a.WaitForGoal(1, {rwbc::GOAL_STATE_SUCCEEDED}, kLong);
  EXPECT_EQ(done.status(), rwbc::GOAL_STATE_SUCCEEDED);
  ASSERT_TRUE(b.WaitSteps(100, kLong));
  const rwbc::Pose a1 = TcpPose(a);
  const rwbc::Pose b1 = TcpPose(b);
  std::printf("two robots: A moved %.4f m, B moved %.4f m\n",
              std::abs(a1.position_m().x() - a0.position_m().x()),
              std::abs(b1.position_m().x() - b0.position_m().x()));
  EXPECT_NEAR(a1.position_m().x() - a0.position_m().x(), 0.1, 0.015);
  EXPECT_NEAR(b1.position_m().x(), b0.position_m().x(), 0.005);
  EXPECT_TRUE(b.With([](Observed& o) {
    for (const auto& s : o.goal_statuses) {
      if (s.goal_id() == 1) return false;
    }
    return true;
  })) << "robot B answered robot A's goal";
}

rwbc::ObstacleArray OneSphere(double x, double y, double z, double radius, std::uint32_t id) {
  rwbc::ObstacleArray a;
  a.frame_name("world");
  rwbc::Obstacle o;
  o.id(id);
  o.kind(rwbc::OBSTACLE_KIND_SPHERE);
  o.pose().position_m().x(x);
  o.pose().position_m().y(y);
  o.pose().position_m().z(z);
  o.pose().orientation().w(1.0);
  o.dimensions_m().x(radius);
  a.obstacles().push_back(o);
  return a;
}

bool HasObstaclePair(const rwbc::Diagnostics& d, const std::string& name) {
  for (const auto& p : d.active_collision_pairs()) {
    if (p.link_b().to_string() == name) return true;
  }
  return false;
}

TEST_F(ServiceTest, PlannerObstaclesAreAvoidedAndMalformedOnesRejected) {
  Start(8);
  processes_->StartPlant("", "plant");
  processes_->StartService("", "service");
  RobotClient& c = Client("");
  ASSERT_TRUE(c.Activate()) << processes_->Log("service");
  // A sphere beside the base platform (its side at y = 0.26 m in the start pose): 0.14 m away,
  // inside the 0.2 m activation distance of obstacles.activation_distance.
  const rwbc::ObstacleArray sphere = OneSphere(0.0, 0.5, 0.2, 0.1, 42);
  // Reliable volatile: a sample written right after matching may be lost, and a planner
  // publishes its set periodically anyway; so write until the diagnostics show it.
  bool seen = false;
  for (int i = 0; i < 20 && !seen; ++i) {
    ASSERT_TRUE(c.SendObstacles(sphere));
    seen = c.WaitForDiagnostics(
        [](const rwbc::Diagnostics& d) {
          return d.min_obstacle_distance_m() < 0.2 && HasObstaclePair(d, "obstacle:planner:42");
        },
        5s);
  }
  ASSERT_TRUE(seen) << processes_->Log("service");
  const double d0 = c.With([](Observed& o) { return o.diagnostics.min_obstacle_distance_m(); });
  std::printf("planner obstacle: min obstacle distance %.4f m, %zu active pairs\n", d0,
              c.With([](Observed& o) { return o.diagnostics.active_collision_pairs().size(); }));
  EXPECT_GT(d0, 0.0);

  // Malformed: a NaN radius, a negative box edge, an unknown kind. Each is rejected with the
  // field named in the log (the unknown kind does not decode, so the reader drops it before the
  // service's checks); the sphere stays; control goes on.
  rwbc::ObstacleArray nan_radius = OneSphere(0.0, 0.5, 0.2, std::nan(""), 43);
  rwbc::ObstacleArray negative_box = OneSphere(0.0, 0.5, 0.2, 0.1, 44);
  negative_box.obstacles()[0].kind(rwbc::OBSTACLE_KIND_BOX);
  negative_box.obstacles()[0].dimensions_m().y(0.1);
  negative_box.obstacles()[0].dimensions_m().z(-0.2);
  rwbc::ObstacleArray unknown_kind = OneSphere(0.0, 0.5, 0.2, 0.1, 45);
  unknown_kind.obstacles()[0].kind(static_cast<rwbc::ObstacleKind>(7));
  for (const rwbc::ObstacleArray* bad : {&nan_radius, &negative_box, &unknown_kind}) {
    ASSERT_TRUE(c.SendObstacles(*bad));
    ASSERT_TRUE(c.WaitSteps(200, kLong));
  }
  const bool still = c.WaitForDiagnostics(
      [](const rwbc::Diagnostics& d) {
        return d.min_obstacle_distance_m() < 0.2 && HasObstaclePair(d, "obstacle:planner:42");
      },
      kLong);
  EXPECT_TRUE(still) << "the previous obstacles were not kept";
  EXPECT_EQ(c.With([](Observed& o) { return o.status.mode(); }), rwbc::SERVICE_MODE_ACTIVE);
  const std::string log = processes_->Log("service");
  EXPECT_NE(log.find("obstacles[0].dimensions_m.x = nan: sphere radius"), std::string::npos) << log;
  EXPECT_NE(log.find("obstacles[0].dimensions_m.z = -0.2: box edge length"), std::string::npos)
      << log;
  EXPECT_NE(log.find("rwbc/obstacles: dropped a sample that does not decode: "
                     "ObstacleArray.obstacles[0].kind: 7 is not an enumerator of ObstacleKind"),
            std::string::npos)
      << log;

  // An empty set removes it.
  rwbc::ObstacleArray none;
  none.frame_name("world");
  bool gone = false;
  for (int i = 0; i < 20 && !gone; ++i) {
    ASSERT_TRUE(c.SendObstacles(none));
    gone = c.WaitForDiagnostics(
        [](const rwbc::Diagnostics& d) { return !HasObstaclePair(d, "obstacle:planner:42"); }, 5s);
  }
  EXPECT_TRUE(gone);
}

TEST_F(ServiceTest, GazeGoalPointsTheHead) {
  Start(9);
  processes_->StartPlant("", "plant");
  processes_->StartService("", "service");
  RobotClient& c = Client("");
  ASSERT_TRUE(c.Activate()) << processes_->Log("service");
  rwbc::PostureGoal g;
  g.goal_id(11);
  g.use_gaze_point(true);
  // Ahead, to the left and low (a table top): pan and tilt both move, inside their limits.
  g.gaze_point_m().x(1.5);
  g.gaze_point_m().y(0.8);
  g.gaze_point_m().z(0.8);
  g.duration_s(1.0);
  g.interpolation(rwbc::INTERPOLATION_QUINTIC);
  ASSERT_TRUE(c.SendPostureGoal(g));
  const rwbc::GoalStatus done = c.WaitForGoal(
      11, {rwbc::GOAL_STATE_SUCCEEDED, rwbc::GOAL_STATE_ABORTED, rwbc::GOAL_STATE_REJECTED}, kLong);
  ASSERT_EQ(done.status(), rwbc::GOAL_STATE_SUCCEEDED) << done.reason();
  std::printf("gaze goal: succeeded, pointing error %.4f rad\n", done.orientation_error_rad());
  EXPECT_LT(done.orientation_error_rad(), 0.05);
  ASSERT_TRUE(c.WaitFor([](const Observed& o) { return o.have_description; }, 10s));
  const auto [pan, tilt] = c.With([](Observed& o) {
    double p = 0.0;
    double t = 0.0;
    const auto& names = o.description.joint_names();
    for (std::size_t i = 0; i < names.size() && i < o.state.positions_rad().size(); ++i) {
      if (names[i].to_string() == "neck_joint_1") p = o.state.positions_rad()[i];
      if (names[i].to_string() == "neck_joint_2") t = o.state.positions_rad()[i];
    }
    return std::make_pair(p, t);
  });
  std::printf("gaze goal: neck pan %.3f rad, tilt %.3f rad\n", pan, tilt);
  EXPECT_GT(pan, 0.1) << processes_->Log("service");  // turned left
  EXPECT_GT(tilt, 0.1);                               // looking down

  // Malformed gaze goals are rejected with the field named.
  rwbc::PostureGoal bad = g;
  bad.goal_id(12);
  bad.gaze_point_m().y(std::nan(""));
  ASSERT_TRUE(c.SendPostureGoal(bad));
  const rwbc::GoalStatus rejected = c.WaitForGoal(12, {rwbc::GOAL_STATE_REJECTED}, kLong);
  ASSERT_EQ(rejected.status(), rwbc::GOAL_STATE_REJECTED);
  EXPECT_NE(rejected.reason().to_string().find("gaze_point_m"), std::string::npos)
      << rejected.reason();
  // Behind the robot: outside the neck's range; accepted with the clamping reported, aborted.
  rwbc::PostureGoal behind = g;
  behind.goal_id(13);
  behind.gaze_point_m().x(-2.0);
  behind.gaze_point_m().y(0.0);
  behind.gaze_point_m().z(1.4);
  behind.duration_s(0.5);
  ASSERT_TRUE(c.SendPostureGoal(behind));
  const rwbc::GoalStatus accepted = c.WaitForGoal(13, {rwbc::GOAL_STATE_ACCEPTED}, kLong);
  EXPECT_NE(accepted.reason().to_string().find("outside the neck's range"), std::string::npos)
      << accepted.reason();
}

/// Scheduling of the thread named \p name in process \p pid, from /proc/<pid>/task/*/stat
/// (fields 40 rt_priority and 41 policy); nullopt if no thread has that name.
struct ThreadScheduling {
  int policy{-1};
  int priority{-1};
};
std::optional<ThreadScheduling> SchedulingOfThread(pid_t pid, const std::string& name) {
  const std::filesystem::path tasks = "/proc/" + std::to_string(pid) + "/task";
  std::error_code ec;
  for (const auto& task : std::filesystem::directory_iterator(tasks, ec)) {
    std::string comm = ReadFile((task.path() / "comm").string());
    while (!comm.empty() && comm.back() == '\n') comm.pop_back();
    if (comm != name) continue;
    const std::string stat = ReadFile((task.path() / "stat").string());
    const auto close = stat.rfind(')');  // the name in parentheses may hold spaces
    if (close == std::string::npos) return std::nullopt;
    std::istringstream fields(stat.substr(close + 2));
    std::vector<std::string> f;
    for (std::string x; fields >> x;) f.push_back(x);
    if (f.size() < 39) return std::nullopt;
    return ThreadScheduling{std::stoi(f[41 - 3]), std::stoi(f[40 - 3])};
  }
  return std::nullopt;
}

// The shipped service.yaml asks for SCHED_FIFO 50 on the control thread: granted where this
// host lets a process raise it (root here), else a warning and the default scheduler.
TEST_F(ServiceTest, ControlThreadRunsAtTheConfiguredFifoPriority) {
  Start(1);
  ChildProcess& service = processes_->StartService("", "service");
  RobotClient& c = Client("");
  ASSERT_TRUE(c.WaitFor([](const Observed& o) { return o.have_status; }, kLong))
      << processes_->Log("service");
  // May this host grant it? The same request from a thread of this test process.
  int granted = -1;
  std::thread probe([&] {
    sched_param param{};
    param.sched_priority = 50;
    granted = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param);
  });
  probe.join();
  const std::optional<ThreadScheduling> s = SchedulingOfThread(service.pid(), "rwbc-control");
  ASSERT_TRUE(s.has_value()) << "no thread named rwbc-control in the service";
  std::printf("control thread: policy %d, rt_priority %d (this host %s SCHED_FIFO)\n", s->policy,
              s->priority, granted == 0 ? "grants" : "refuses");
  if (granted == 0) {
    EXPECT_EQ(s->policy, SCHED_FIFO);
    EXPECT_EQ(s->priority, 50);
    EXPECT_NE(processes_->Log("service").find("SCHED_FIFO, priority 50"), std::string::npos)
        << processes_->Log("service");
  } else {
    EXPECT_EQ(s->policy, SCHED_OTHER);
    EXPECT_NE(processes_->Log("service").find("control_thread.priority 50: SCHED_FIFO refused"),
              std::string::npos)
        << processes_->Log("service");
  }
}

// Without the right to raise the priority (root with CAP_SYS_NICE dropped from the bounding and
// inheritable sets by util-linux's setpriv, and a soft RLIMIT_RTPRIO of 0): a warning naming the
// key, and the service runs on at the default scheduler and still answers an ACTIVATE.
TEST_F(ServiceTest, ControlThreadPriorityRefusedWarnsAndTheServiceRunsOn) {
  if (!std::filesystem::exists("/usr/bin/setpriv")) GTEST_SKIP() << "no /usr/bin/setpriv";
  // Dropping a capability from the bounding set needs CAP_SETPCAP: root. Elsewhere the service
  // has no CAP_SYS_NICE anyway, and ControlThreadRunsAtTheConfiguredFifoPriority checks the
  // refusal.
  if (::geteuid() != 0) GTEST_SKIP() << "not root";
  rlimit rtprio{};
  ASSERT_EQ(::getrlimit(RLIMIT_RTPRIO, &rtprio), 0);
  const rlimit saved = rtprio;
  rtprio.rlim_cur = 0;  // lowering the soft limit needs no privilege; the child inherits it
  ASSERT_EQ(::setrlimit(RLIMIT_RTPRIO, &rtprio), 0);
  struct Restore {
    rlimit limit;
    ~Restore() { ::setrlimit(RLIMIT_RTPRIO, &limit); }
  } restore{saved};
  Start(2);
  TempDir dir;
  ChildProcess service("/usr/bin/setpriv",
                       {"--bounding-set", "-sys_nice", "--inh-caps", "-sys_nice", RWBC_SERVICE_EXE,
                        "--domain", std::to_string(domain_), "--watchdog-ms", "500"},
                       dir.File("service.out"), dir.File("service.err"));
  processes_->StartPlant("", "plant");
  RobotClient& c = Client("");
  ASSERT_TRUE(c.Activate()) << ReadFile(dir.File("service.err"));
  const std::optional<ThreadScheduling> s = SchedulingOfThread(service.pid(), "rwbc-control");
  ASSERT_TRUE(s.has_value()) << "no thread named rwbc-control in the service";
  EXPECT_EQ(s->policy, SCHED_OTHER);
  const std::string log = ReadFile(dir.File("service.err"));
  EXPECT_NE(log.find("control_thread.priority 50: SCHED_FIFO refused (Operation not permitted)"),
            std::string::npos)
      << log;
  EXPECT_TRUE(c.WaitForDiagnostics([](const rwbc::Diagnostics&) { return true; }, kLong))
      << "the service computes steps (rwbc/diagnostics) at the default scheduler";
}

TEST(ServiceProcess, BadConfigExitsNonZeroWithTheReason) {
  TempDir dir;
  const std::string bad = dir.Write("service.yaml", "urdf: nowhere.urdf\n");
  ChildProcess p(RWBC_SERVICE_EXE, {"--config", bad}, dir.File("out"), dir.File("err"));
  const auto rc = p.Wait(20s);
  ASSERT_TRUE(rc.has_value());
  EXPECT_EQ(*rc, 2);
  EXPECT_NE(ReadFile(dir.File("err")).find("urdf"), std::string::npos) << ReadFile(dir.File("err"));
}

}  // namespace
}  // namespace rwbc::test
