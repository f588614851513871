#pragma once
/// \file
/// The goal tracker of the service core: validates TCP and posture goals, preempts, answers
/// repeats, owns the interpolation of every reference a goal moves (TCPs and torso through their
/// trajectories, joint posture, base pose and gaze here), and reports each goal's outcome.

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "rwbc.h"  // generated from idl/rwbc.idl
#include "rwbc/core/controller/controller.hpp"
#include "rwbc/core/model/model.hpp"
#include "rwbc/service/config.hpp"
#include "rwbc/service/convert.hpp"
#include "rwbc/service/gaze.hpp"
#include "rwbc/service/outbox.hpp"
#include "rwbc/service/repeats.hpp"

namespace rwbc::service {

/// What the tracker reads and moves at a call: the robot as the last control step left it.
struct GoalWorld {
  const core::RobotState& state;
  const core::Workspace& ws;             ///< kinematics of the last step
  const core::Diagnostics& diagnostics;  ///< of the last step (TCP errors)
  const std::array<int, 3>& base;        ///< base coordinates of the joint order in force
  core::References& refs;                ///< the references goals move
};

class GoalTracker {
 public:
  /// Goals (per kind) remembered with their status, so that a client's repeat of an unanswered
  /// goal (see repeats.hpp) is answered instead of executed again. Sized for the clients'
  /// re-send window (a few seconds) at any sane request rate; a streamed set-point stream of a
  /// hundred goals per second forgets its oldest goals within a second, which only means such an
  /// old goal, repeated, would be run again.
  static constexpr std::size_t kRememberedGoals = 32;

  /// \p context and \p model must outlive the tracker. \throws ServiceConfigError for a gaze
  /// section that does not fit the model.
  GoalTracker(const core::Model& model, const TcpGoalContext& context, const ServiceConfig& config,
              int torso_frame, Outbox& out);

  void OnTcpGoal(const rwbc::TcpGoal& goal, rwbc::ServiceMode mode, const GoalWorld& world);
  void OnPostureGoal(const rwbc::PostureGoal& goal, rwbc::ServiceMode mode, const GoalWorld& world);
  /// Moves the posture goal's references (joints, gaze, base) to time \p t (allocation-free).
  void UpdateReferences(double t, const GoalWorld& world);
  /// Ends goals whose trajectory is over: SUCCEEDED within tolerance, ABORTED after the settle
  /// time.
  void Track(double t, const GoalWorld& world);
  /// Aborts every running goal with \p reason.
  void AbortAll(const std::string& reason);

  [[nodiscard]] const TcpGoalContext& context() const noexcept { return context_; }
  /// The id of the TCP goal running on \p side, 0 if none.
  [[nodiscard]] std::uint64_t tcp_goal_id(std::size_t side) const noexcept {
    return tcp_[side].active ? tcp_[side].goal.id : 0;
  }

 private:
  /// A goal as the service knows it in its status memory: id and repeat key.
  struct GoalRef {
    std::uint64_t id{0};
    std::uint64_t key{0};  ///< RepeatKey of the goal sample
  };
  struct TcpGoalSlot {
    bool active{false};
    GoalRef goal;
    double t0{0.0};
    double t_end{0.0};
  };
  /// A TCP's stream of set-points (INTERPOLATION_STREAMED goals): the newest one and the velocity
  /// estimated from the stream, which the set-point carries as feed-forward and is extrapolated
  /// with until the next one (control law §12).
  struct TcpStream {
    bool active{false};         ///< a streamed set-point is in force and fresh
    double t_received{0.0};     ///< plant time it arrived, s
    std::uint64_t stamp_ns{0};  ///< its header stamp (the planner's clock)
    double period_s{0.0};       ///< filtered interval between set-points, s
    core::Pose pose;            ///< the newest set-point
    Eigen::Matrix<double, 6, 1> twist{Eigen::Matrix<double, 6, 1>::Zero()};  ///< estimated [v; ω]
  };
  /// Estimates the stream's twist from a new set-point \p pose stamped \p stamp_ns, received at
  /// \p t. A gap (no set-point for kStreamGapS) restarts it at rest.
  void StreamSetPoint(std::size_t side, const core::Pose& pose, std::uint64_t stamp_ns, double t,
                      const GoalWorld& world);
  /// Moves each fresh stream's set-point along its twist to \p t; a stream silent for longer
  /// than a few of its periods stops: the set-point stays, its velocity goes to zero.
  void UpdateStreams(double t, const GoalWorld& world);
  struct PostureGoalSlot {
    bool active{false};
    GoalRef goal;
    double t0{0.0};
    double duration{0.0};
    core::TimeLaw law{core::TimeLaw::kCubic};
    PostureTarget target;
    Eigen::Vector3d base_from{Eigen::Vector3d::Zero()};
    std::vector<double> q_from;
    std::array<double, 2> gaze_from{0.0, 0.0};  ///< pan / tilt references when the goal started
    GazeSolution gaze;                          ///< newest solution for the gaze point
    /// A goal that moves the base or the torso carries the references that have no goal of
    /// their own with it (the torso with the base unless the goal sets it; a TCP, while no TCP
    /// goal runs on it, with the torso if the goal moves it, else with the base): their desired
    /// poses when the goal started, and which are carried.
    core::Pose torso_from;
    bool carry_torso{false};
    std::array<core::Pose, core::kNumSides> tcp_from{};
    std::array<bool, core::kNumSides> carry_tcp{};
  };
  using Seen = RecentRequests<rwbc::GoalStatus, kRememberedGoals>;

  void StartPosture(const GoalRef& ref, PostureTarget target, const GoalWorld& world);
  /// Aims the gaze of a new posture goal. \return "" or the warning its ACCEPTED status carries.
  std::string AimGaze(std::uint64_t goal_id, const PostureTarget& target, const GoalWorld& world);
  /// Moves the carried references rigidly with the base or torso reference (see
  /// PostureGoalSlot); \p base_rate is the base reference's (ẋ, ẏ, θ̇).
  void CarryReferences(double t, const Eigen::Vector3d& base_rate, const GoalWorld& world);
  void TrackTcpGoals(double t, const GoalWorld& world);
  void TrackPostureGoal(double t, const GoalWorld& world);
  /// Writes a goal status and remembers it as the goal's current status (for repeats).
  void SendStatus(const GoalRef& goal, rwbc::GoalKind kind, rwbc::GoalState state,
                  const std::string& reason, double progress = 0.0, double position_error = 0.0,
                  double orientation_error = 0.0, std::uint64_t preempted_by = 0);
  /// If \p goal was received before, writes its current status again. \return true if so.
  bool AnswerRepeat(const GoalRef& goal, rwbc::GoalKind kind, const GoalWorld& world);
  Seen& SeenOf(rwbc::GoalKind kind) {
    return kind == rwbc::GOAL_KIND_TCP ? tcp_seen_ : posture_seen_;
  }

  const core::Model& model_;
  const TcpGoalContext& context_;
  GoalLimits limits_;
  double gaze_tolerance_rad_;
  int torso_frame_;
  Outbox& out_;
  GazeSolver gaze_;

  std::array<TcpGoalSlot, core::kNumSides> tcp_{};
  std::array<TcpStream, core::kNumSides> streams_{};
  PostureGoalSlot posture_;
  /// The coordinates that move the torso frame, but the base's (a torso goal lets their posture
  /// references follow them).
  std::vector<int> torso_coordinates_;
  Seen tcp_seen_;
  Seen posture_seen_;
  std::uint64_t seq_{0};
};

}  // namespace rwbc::service
