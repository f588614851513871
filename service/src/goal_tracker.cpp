#include "rwbc/service/goal_tracker.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <utility>

#include "messages.hpp"
#include "rwbc/core/model/algorithms.hpp"
#include "rwbc/dds/enum_names.hpp"

namespace rwbc::service {
namespace {

using dds::GoalStateName;
using dds::ModeName;
using internal::RealtimeNs;
using internal::Truncate;

double Wrap(double angle) { return std::remainder(angle, 2.0 * M_PI); }

GazeSolver MakeGaze(const core::Model& model, const ServiceConfig& config) {
  if (config.gaze.joints[0].empty() && config.gaze.joints[1].empty()) return GazeSolver();
  try {
    return GazeSolver(model, config.gaze);
  } catch (const std::invalid_argument& e) {
    throw ServiceConfigError(config.source + ": " + e.what());
  }
}

}  // namespace

GoalTracker::GoalTracker(const core::Model& model, const TcpGoalContext& context,
                         const ServiceConfig& config, int torso_frame, Outbox& out)
    : model_(model),
      context_(context),
      limits_(context.limits),
      gaze_tolerance_rad_(config.gaze.tolerance_rad),
      torso_frame_(torso_frame),
      out_(out),
      gaze_(MakeGaze(model, config)) {
  posture_.q_from.reserve(static_cast<std::size_t>(model_.nv()));
  if (torso_frame_ >= 0) {
    const int body = model_.frame(torso_frame_).body;
    for (int k = 0; k < model_.nv(); ++k) {
      if (model_.IsAncestor(model_.coordinate_body(k), body)) torso_coordinates_.push_back(k);
    }
  }
}

void GoalTracker::SendStatus(const GoalRef& goal, rwbc::GoalKind kind, rwbc::GoalState state,
                             const std::string& reason, double progress, double position_error,
                             double orientation_error, std::uint64_t preempted_by) {
  rwbc::GoalStatus s;
  s.header().seq(seq_++);
  s.header().stamp_ns(RealtimeNs());
  s.goal_id(goal.id);
  s.kind(kind);
  s.status(state);
  s.reason(Truncate(reason, static_cast<std::size_t>(rwbc::MAX_MESSAGE_LENGTH)));
  s.progress(progress);
  s.position_error_m(position_error);
  s.orientation_error_rad(orientation_error);
  s.preempted_by(preempted_by);
  out_.GoalStatus(s);
  // goal_id 0 is rejected and never runs: nothing to remember.
  if (goal.id != 0) {
    Seen& seen = SeenOf(kind);
    if (rwbc::GoalStatus* last = seen.Find(goal.id, goal.key)) {
      *last = s;
    } else {
      seen.Remember(goal.id, goal.key, s);
    }
  }
}

bool GoalTracker::AnswerRepeat(const GoalRef& goal, rwbc::GoalKind kind, const GoalWorld& world) {
  if (goal.id == 0) return false;
  rwbc::GoalStatus* last = SeenOf(kind).Find(goal.id, goal.key);
  if (last == nullptr) return false;
  // Not executed again: a repeat would preempt the goal by itself and restart its trajectory.
  // A goal still running is answered ACTIVE with its progress and errors now, any other with
  // the last status it was given (ACCEPTED is always followed by ACTIVE).
  rwbc::GoalStatus& s = *last;
  const double t = world.state.time;
  const core::Diagnostics& d = world.diagnostics;
  bool running = false;
  if (kind == rwbc::GOAL_KIND_TCP) {
    for (std::size_t side = 0; side < tcp_.size(); ++side) {
      const TcpGoalSlot& slot = tcp_[side];
      if (!slot.active || slot.goal.id != goal.id || slot.goal.key != goal.key) continue;
      running = true;
      const double span = slot.t_end - slot.t0;
      s.progress(span > 0.0 ? std::clamp((t - slot.t0) / span, 0.0, 1.0) : 1.0);
      s.position_error_m(d.tcp_position_error[side]);
      s.orientation_error_rad(d.tcp_rotation_error[side]);
    }
  } else if (posture_.active && posture_.goal.id == goal.id && posture_.goal.key == goal.key) {
    running = true;
    s.progress(posture_.duration > 0.0 ? std::clamp((t - posture_.t0) / posture_.duration, 0.0, 1.0)
                                       : 1.0);
  }
  if (running) {
    s.status(rwbc::GOAL_STATE_ACTIVE);
    s.reason("");
    s.preempted_by(0);
  }
  s.header().seq(seq_++);
  s.header().stamp_ns(RealtimeNs());
  out_.GoalStatus(s);
  spdlog::info(
      "{} goal {} repeated (same id, stamp and content): not run again, answered {} "
      "(progress {:.2f})",
      kind == rwbc::GOAL_KIND_TCP ? "TCP" : "posture", goal.id, GoalStateName(s.status()),
      s.progress());
  return true;
}

void GoalTracker::OnTcpGoal(const rwbc::TcpGoal& goal, rwbc::ServiceMode mode,
                            const GoalWorld& world) {
  const GoalRef ref{goal.goal_id(), RepeatKey(goal)};
  if (AnswerRepeat(ref, rwbc::GOAL_KIND_TCP, world)) return;
  if (mode != rwbc::SERVICE_MODE_ACTIVE) {
    SendStatus(ref, rwbc::GOAL_KIND_TCP, rwbc::GOAL_STATE_REJECTED,
               std::string("mode: the service is ") + ModeName(mode) + ", TCP goals need ACTIVE");
    return;
  }
  TcpTarget target;
  if (const auto why = ToTcpTarget(goal, context_, target)) {
    spdlog::warn("TCP goal {} rejected: {}", goal.goal_id(), *why);
    SendStatus(ref, rwbc::GOAL_KIND_TCP, rwbc::GOAL_STATE_REJECTED, *why);
    return;
  }
  const auto side = static_cast<std::size_t>(target.side);
  const double t = world.state.time;
  TcpGoalSlot& slot = tcp_[side];
  if (slot.active) {
    SendStatus(slot.goal, rwbc::GOAL_KIND_TCP, rwbc::GOAL_STATE_PREEMPTED,
               "preempted by goal " + std::to_string(goal.goal_id()), 0.0, 0.0, 0.0,
               goal.goal_id());
  }
  // Start from the desired pose and twist in force now: neither the set-point nor its velocity
  // jumps when a moving goal is preempted.
  const core::PoseSample now = world.refs.tcp[side].Sample(t);
  if (target.streamed) {
    StreamSetPoint(side, target.X_W, goal.header().stamp_ns(), t, world);
  } else {
    streams_[side].active = false;
    world.refs.tcp[side].Start(now.pose, target.X_W, t, target.duration_s, target.law, now.twist_W);
  }
  slot = {true, ref, t, t + target.duration_s};
  SendStatus(ref, rwbc::GOAL_KIND_TCP, rwbc::GOAL_STATE_ACCEPTED, "");
  SendStatus(ref, rwbc::GOAL_KIND_TCP, rwbc::GOAL_STATE_ACTIVE, "");
  spdlog::info("TCP goal {} for {} accepted: {:.3f} s", goal.goal_id(), context_.tcp_names[side],
               target.duration_s);
}

void GoalTracker::OnPostureGoal(const rwbc::PostureGoal& goal, rwbc::ServiceMode mode,
                                const GoalWorld& world) {
  const GoalRef ref{goal.goal_id(), RepeatKey(goal)};
  if (AnswerRepeat(ref, rwbc::GOAL_KIND_POSTURE, world)) return;
  if (mode != rwbc::SERVICE_MODE_ACTIVE) {
    SendStatus(
        ref, rwbc::GOAL_KIND_POSTURE, rwbc::GOAL_STATE_REJECTED,
        std::string("mode: the service is ") + ModeName(mode) + ", posture goals need ACTIVE");
    return;
  }
  PostureTarget target;
  PostureReach reach;
  reach.reach_origin_W =
      world.ws.X_WF[static_cast<std::size_t>(context_.reach_frame)].translation();
  const auto& base = world.base;
  if (base[0] >= 0 && base[1] >= 0)
    reach.base_xy_W = {world.state.q(base[0]), world.state.q(base[1])};
  if (const auto why =
          ToPostureTarget(goal, model_, base, torso_frame_ >= 0, limits_, target,
                          gaze_.configured() ? &gaze_.coordinates() : nullptr, &reach)) {
    spdlog::warn("posture goal {} rejected: {}", goal.goal_id(), *why);
    SendStatus(ref, rwbc::GOAL_KIND_POSTURE, rwbc::GOAL_STATE_REJECTED, *why);
    return;
  }
  StartPosture(ref, std::move(target), world);
}

void GoalTracker::StartPosture(const GoalRef& ref, PostureTarget target, const GoalWorld& world) {
  const double t = world.state.time;
  if (posture_.active) {
    SendStatus(posture_.goal, rwbc::GOAL_KIND_POSTURE, rwbc::GOAL_STATE_PREEMPTED,
               "preempted by goal " + std::to_string(ref.id), 0.0, 0.0, 0.0, ref.id);
  }
  posture_.active = true;
  posture_.goal = ref;
  posture_.t0 = t;
  posture_.duration = target.duration_s;
  posture_.law = target.law;
  posture_.base_from = world.refs.base_pose_W;
  posture_.carry_torso = target.use_base && !target.use_torso && torso_frame_ >= 0;
  if (torso_frame_ >= 0) posture_.torso_from = world.refs.torso.Sample(t).pose;
  for (std::size_t s = 0; s < posture_.carry_tcp.size(); ++s) {
    posture_.carry_tcp[s] =
        (target.use_base || target.use_torso) && !tcp_[s].active && !context_.tcp_names[s].empty();
    if (posture_.carry_tcp[s]) posture_.tcp_from[s] = world.refs.tcp[s].Sample(t).pose;
  }
  posture_.q_from.clear();
  for (int k : target.coordinates) {
    // A joint whose posture spring was off (the paper's free null space) starts it where it is.
    if (world.refs.posture_active(k) == 0.0) {
      world.refs.q_posture(k) = world.state.q(k);
      world.refs.posture_active(k) = 1.0;
    }
    posture_.q_from.push_back(world.refs.q_posture(k));
  }
  const std::string accepted_reason = AimGaze(ref.id, target, world);
  if (target.use_torso) {
    const core::PoseSample now = world.refs.torso.Sample(t);
    if (target.streamed) {
      world.refs.torso.SetPoint(target.torso_W);
    } else {
      world.refs.torso.Start(now.pose, target.torso_W, t, target.duration_s, target.law,
                             now.twist_W);
    }
  }
  posture_.target = std::move(target);
  SendStatus(ref, rwbc::GOAL_KIND_POSTURE, rwbc::GOAL_STATE_ACCEPTED, accepted_reason);
  SendStatus(ref, rwbc::GOAL_KIND_POSTURE, rwbc::GOAL_STATE_ACTIVE, "");
}

std::string GoalTracker::AimGaze(std::uint64_t goal_id, const PostureTarget& target,
                                 const GoalWorld& world) {
  if (!target.use_gaze) return "";
  std::string warning;
  const auto& c = gaze_.coordinates();
  posture_.gaze_from = {world.refs.q_posture(c[0]), world.refs.q_posture(c[1])};
  // world.ws holds the kinematics of the last step: the head's base as it is now.
  posture_.gaze = gaze_.Solve(world.ws, target.gaze_W, posture_.gaze_from);
  const GazeSolution& g = posture_.gaze;
  spdlog::info(
      "posture goal {}: gaze point ({:.3f}, {:.3f}, {:.3f}) -> pan {:.3f}, tilt {:.3f} rad "
      "(now {:.3f}, {:.3f}; pointing error left {:.4f} rad)",
      goal_id, target.gaze_W.x(), target.gaze_W.y(), target.gaze_W.z(), g.q[0], g.q[1],
      world.state.q(c[0]), world.state.q(c[1]), g.error_rad);
  if (g.error_rad > gaze_tolerance_rad_) {
    char text[240];
    std::snprintf(text, sizeof text,
                  "gaze_point_m outside the neck's range: pan %.3f, tilt %.3f rad%s%s%s%s, "
                  "pointing error %.3f rad left (tolerance %.3f)",
                  g.q[0], g.q[1], g.clamped[0] || g.clamped[1] ? ", at the limit of " : "",
                  g.clamped[0] ? gaze_.config().joints[0].c_str() : "",
                  g.clamped[0] && g.clamped[1] ? " and " : "",
                  g.clamped[1] ? gaze_.config().joints[1].c_str() : "", g.error_rad,
                  gaze_tolerance_rad_);
    warning = text;
    spdlog::warn("posture goal {}: {}", goal_id, warning);
  }
  return warning;
}

namespace {

// Streams: a set-point later than this after the previous one starts the stream again at rest.
constexpr double kStreamGapS = 0.25;
// Faster than this between two set-points is a step, not a stream: m/s, rad/s.
constexpr double kStreamMaxSpeed = 2.0;
constexpr double kStreamMaxRate = 6.0;

}  // namespace

void GoalTracker::StreamSetPoint(std::size_t side, const core::Pose& pose, std::uint64_t stamp_ns,
                                 double t, const GoalWorld& world) {
  TcpStream& s = streams_[side];
  // The interval from the planner's stamps when they increase (its own clock, free of the
  // network's jitter), else from the arrival times.
  double dt = t - s.t_received;
  if (stamp_ns > s.stamp_ns && s.stamp_ns > 0)
    dt = 1e-9 * static_cast<double>(stamp_ns - s.stamp_ns);
  Eigen::Matrix<double, 6, 1> raw = Eigen::Matrix<double, 6, 1>::Zero();
  const bool continues = s.active && dt > 1e-4 && dt <= kStreamGapS;
  if (continues) {
    raw.head<3>() = (pose.p_W - s.pose.p_W) / dt;
    const Eigen::AngleAxisd turn(pose.q_WF * s.pose.q_WF.conjugate());
    raw.tail<3>() = turn.angle() * turn.axis() / dt;
    // Faster than a stream moves: a step (a new target), which the impedance takes at rest.
    const bool step =
        raw.head<3>().norm() > kStreamMaxSpeed || raw.tail<3>().norm() > kStreamMaxRate;
    if (step) raw.setZero();
    s.twist = raw;  // a filter over two set-points changed nothing on the 100 Hz circle
    s.period_s = s.period_s > 0.0 ? 0.5 * (dt + s.period_s) : dt;
  } else {
    s.twist.setZero();
    s.period_s = 0.0;
  }
  s.active = true;
  s.t_received = t;
  s.stamp_ns = stamp_ns;
  s.pose = pose;
  world.refs.tcp[side].SetPoint(pose, s.twist);
}

void GoalTracker::UpdateStreams(double t, const GoalWorld& world) {
  for (std::size_t side = 0; side < streams_.size(); ++side) {
    TcpStream& s = streams_[side];
    if (!s.active) continue;
    const double since = t - s.t_received;
    const double silent = s.period_s > 0.0 ? std::max(3.0 * s.period_s, 0.05) : kStreamGapS;
    if (since > silent) {
      // The stream stopped: the set-point stays where it was sent, at rest.
      s.active = false;
      world.refs.tcp[side].SetPoint(s.pose);
      continue;
    }
    if (s.twist.isZero(0.0)) continue;
    // Along the twist for at most one of the stream's periods: the next set-point is due then.
    const double ahead = std::min(since, s.period_s);
    core::Pose p;
    p.p_W = s.pose.p_W + ahead * s.twist.head<3>();
    const double angle = ahead * s.twist.tail<3>().norm();
    p.q_WF = angle > 0.0
                 ? Eigen::Quaterniond(Eigen::AngleAxisd(angle, s.twist.tail<3>().normalized())) *
                       s.pose.q_WF
                 : s.pose.q_WF;
    world.refs.tcp[side].SetPoint(p, s.twist);
  }
}

void GoalTracker::UpdateReferences(double t, const GoalWorld& world) {
  world.refs.base_rate_W.setZero();  // only a running base trajectory drives the base itself
  UpdateStreams(t, world);
  if (!posture_.active) return;
  const double tau = posture_.duration > 0.0 ? (t - posture_.t0) / posture_.duration : 1.0;
  const double s = core::EvaluateTimeLaw(posture_.law, tau).s;
  const PostureTarget& target = posture_.target;
  for (std::size_t i = 0; i < target.coordinates.size(); ++i) {
    world.refs.q_posture(target.coordinates[i]) =
        posture_.q_from[i] + s * (target.positions[i] - posture_.q_from[i]);
  }
  if (target.use_gaze) {
    // Re-aimed every step from the head's current base (torso and base move): a fixation of
    // a world point. world.ws holds the previous step's kinematics; allocation-free.
    posture_.gaze = gaze_.Solve(world.ws, target.gaze_W, posture_.gaze.q);
    const auto& c = gaze_.coordinates();
    for (std::size_t i = 0; i < 2; ++i) {
      world.refs.q_posture(c[i]) =
          posture_.gaze_from[i] + s * (posture_.gaze.q[i] - posture_.gaze_from[i]);
    }
  }
  if (target.use_base) {
    Eigen::Vector3d delta = target.base_W - posture_.base_from;
    delta.z() = Wrap(delta.z());
    world.refs.base_pose_W = posture_.base_from + s * delta;
    const double ds_dt = posture_.duration > 0.0 && tau < 1.0
                             ? core::EvaluateTimeLaw(posture_.law, tau).ds / posture_.duration
                             : 0.0;
    // The reference's rate and the base's remaining error over base_correction_s: a velocity
    // beside the admittance, whose stiction would leave the base up to F_s / K short.
    const auto& b = world.base;
    Eigen::Vector3d error = Eigen::Vector3d::Zero();
    if (b[0] >= 0 && b[1] >= 0) {
      error.head<2>() = world.refs.base_pose_W.head<2>() -
                        Eigen::Vector2d(world.state.q(b[0]), world.state.q(b[1]));
    }
    if (b[2] >= 0) error.z() = Wrap(world.refs.base_pose_W.z() - world.state.q(b[2]));
    const Eigen::Vector3d rate = ds_dt * delta;
    world.refs.base_rate_W = rate + error / limits_.base_correction_s;
    CarryReferences(t, rate, world);
  } else if (target.use_torso) {
    CarryReferences(t, Eigen::Vector3d::Zero(), world);
  }
}

namespace {

// Moves \p p0 rigidly with a frame that went from origin o0 to o1 and turned by R, and gives it
// the twist of that frame (velocity v of o1, angular velocity omega).
void CarryRigidly(const core::Pose& p0, const Eigen::Vector3d& o0, const Eigen::Vector3d& o1,
                  const Eigen::Matrix3d& R, const Eigen::Vector3d& v, const Eigen::Vector3d& omega,
                  core::SE3Trajectory& ref) noexcept {
  core::Pose p;
  p.p_W = R * (p0.p_W - o0) + o1;
  p.q_WF = Eigen::Quaterniond(R) * p0.q_WF;
  Eigen::Matrix<double, 6, 1> twist;
  twist << v + omega.cross(p.p_W - o1), omega;
  ref.SetPoint(p, twist);
}

}  // namespace

// A goal that moves the base or the torso moves the body on it: the references without a goal of
// their own keep their pose relative to the moving reference (the torso's and the TCPs' springs
// are world poses, which would hold the body back where it was; so would the arms' joint posture
// if the TCPs stayed while the torso turned). The TCPs go with the torso reference when the goal
// moves the torso, else with the base reference; the torso with the base reference.
void GoalTracker::CarryReferences(double t, const Eigen::Vector3d& base_rate,
                                  const GoalWorld& world) {
  const PostureTarget& target = posture_.target;
  const Eigen::Vector3d& from = posture_.base_from;
  const Eigen::Vector3d& now = world.refs.base_pose_W;
  const Eigen::Matrix3d R_base =
      Eigen::AngleAxisd(now.z() - from.z(), Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Vector3d b0(from.x(), from.y(), 0.0);
  const Eigen::Vector3d b1(now.x(), now.y(), 0.0);
  const Eigen::Vector3d v_base(base_rate.x(), base_rate.y(), 0.0);
  const Eigen::Vector3d w_base(0.0, 0.0, base_rate.z());
  if (posture_.carry_torso) {
    CarryRigidly(posture_.torso_from, b0, b1, R_base, v_base, w_base, world.refs.torso);
  }
  const core::PoseSample torso = world.refs.torso.Sample(t);
  const Eigen::Matrix3d R_torso =
      (torso.pose.q_WF * posture_.torso_from.q_WF.conjugate()).toRotationMatrix();
  for (std::size_t s = 0; s < posture_.carry_tcp.size(); ++s) {
    if (tcp_[s].active) posture_.carry_tcp[s] = false;  // a TCP goal took this TCP over
    if (!posture_.carry_tcp[s]) continue;
    if (target.use_torso) {
      CarryRigidly(posture_.tcp_from[s], posture_.torso_from.p_W, torso.pose.p_W, R_torso,
                   torso.twist_W.head<3>(), torso.twist_W.tail<3>(), world.refs.tcp[s]);
    } else {
      CarryRigidly(posture_.tcp_from[s], b0, b1, R_base, v_base, w_base, world.refs.tcp[s]);
    }
  }
  // The torso's own joints follow where the torso goal takes them: their posture spring would
  // hold the torso back (it latches where they end, with the goal).
  if (target.use_torso) {
    const auto& base = world.base;
    for (int k : torso_coordinates_) {
      if (std::find(base.begin(), base.end(), k) == base.end() &&
          std::find(target.coordinates.begin(), target.coordinates.end(), k) ==
              target.coordinates.end()) {
        world.refs.q_posture(k) = world.state.q(k);
      }
    }
  }
}

void GoalTracker::Track(double t, const GoalWorld& world) {
  TrackTcpGoals(t, world);
  if (posture_.active && t >= posture_.t0 + posture_.duration) TrackPostureGoal(t, world);
}

void GoalTracker::TrackTcpGoals(double t, const GoalWorld& world) {
  const core::Diagnostics& d = world.diagnostics;
  const GoalLimits& limits = limits_;
  for (int s = 0; s < core::kNumSides; ++s) {
    TcpGoalSlot& slot = tcp_[static_cast<std::size_t>(s)];
    if (!slot.active || t < slot.t_end) continue;
    const double pe = d.tcp_position_error[static_cast<std::size_t>(s)];
    const double oe = d.tcp_rotation_error[static_cast<std::size_t>(s)];
    if (pe <= limits.position_tolerance_m && oe <= limits.orientation_tolerance_rad) {
      slot.active = false;
      SendStatus(slot.goal, rwbc::GOAL_KIND_TCP, rwbc::GOAL_STATE_SUCCEEDED, "", 1.0, pe, oe);
    } else if (t > slot.t_end + limits.settle_timeout_s) {
      slot.active = false;
      char text[200];
      std::snprintf(text, sizeof text,
                    "not within tolerance %.3f s after the trajectory ended: position error "
                    "%.4f m (tolerance %.4f), orientation error %.4f rad (tolerance %.4f)",
                    limits.settle_timeout_s, pe, limits.position_tolerance_m, oe,
                    limits.orientation_tolerance_rad);
      SendStatus(slot.goal, rwbc::GOAL_KIND_TCP, rwbc::GOAL_STATE_ABORTED, text, 1.0, pe, oe);
    }
  }
}

void GoalTracker::TrackPostureGoal(double t, const GoalWorld& world) {
  const GoalLimits& limits = limits_;
  const PostureTarget& target = posture_.target;
  double joint_error = 0.0;
  int worst = -1;  // the coordinate with the largest error (a name is looked up only to abort)
  for (std::size_t i = 0; i < target.coordinates.size(); ++i) {
    const double e = std::abs(world.state.q(target.coordinates[i]) - target.positions[i]);
    if (worst < 0 || e > joint_error) {
      joint_error = e;
      worst = target.coordinates[i];
    }
  }
  double torso_error = 0.0;
  double torso_angle = 0.0;
  if (target.use_torso && torso_frame_ >= 0) {
    const auto& X = world.ws.X_WF[static_cast<std::size_t>(torso_frame_)];
    torso_error = (X.translation() - target.torso_W.p_W).norm();
    torso_angle = Eigen::Quaterniond(X.linear()).angularDistance(target.torso_W.q_WF);
  }
  double base_error = 0.0;
  double base_angle = 0.0;
  if (target.use_base) {
    const auto& b = world.base;
    base_error = std::hypot(world.state.q(b[0]) - target.base_W.x(),
                            world.state.q(b[1]) - target.base_W.y());
    if (b[2] >= 0) base_angle = std::abs(Wrap(world.state.q(b[2]) - target.base_W.z()));
  }
  double gaze_error = 0.0;
  if (target.use_gaze) {
    const auto& c = gaze_.coordinates();
    gaze_error =
        gaze_.PointingError(world.ws, target.gaze_W, {world.state.q(c[0]), world.state.q(c[1])});
  }
  const bool ok =
      joint_error <= limits.joint_tolerance_rad && torso_error <= limits.position_tolerance_m &&
      torso_angle <= limits.orientation_tolerance_rad &&
      base_error <= limits.position_tolerance_m && base_angle <= limits.orientation_tolerance_rad &&
      gaze_error <= gaze_tolerance_rad_;
  // GoalStatus: position_error_m the torso's and the base's, orientation_error_rad the largest
  // angle (joints, torso, base heading, gaze).
  const double position_error = std::max(torso_error, base_error);
  const double angle_error = std::max({joint_error, torso_angle, base_angle, gaze_error});
  if (ok) {
    posture_.active = false;
    SendStatus(posture_.goal, rwbc::GOAL_KIND_POSTURE, rwbc::GOAL_STATE_SUCCEEDED, "", 1.0,
               position_error, angle_error);
  } else if (t > posture_.t0 + posture_.duration + limits.settle_timeout_s) {
    posture_.active = false;
    char text[400];
    std::snprintf(
        text, sizeof text,
        "not within tolerance %.1f s after the trajectory ended:%s%s%s joint error %.4f "
        "(tolerance %.4f), torso %.4f m / %.4f rad, base %.4f m / %.4f rad (tolerances "
        "%.4f m, %.4f rad), gaze pointing error %.4f rad (tolerance %.4f)%s",
        limits.settle_timeout_s, worst >= 0 ? " worst joint " : "",
        worst >= 0 ? model_.coordinate_names()[static_cast<std::size_t>(worst)].c_str() : "",
        worst >= 0 ? "," : "", joint_error, limits.joint_tolerance_rad, torso_error, torso_angle,
        base_error, base_angle, limits.position_tolerance_m, limits.orientation_tolerance_rad,
        gaze_error, gaze_tolerance_rad_,
        posture_.gaze.clamped[0] || posture_.gaze.clamped[1] ? ", neck at a limit" : "");
    SendStatus(posture_.goal, rwbc::GOAL_KIND_POSTURE, rwbc::GOAL_STATE_ABORTED, text, 1.0,
               position_error, angle_error);
  }
}

void GoalTracker::AbortAll(const std::string& reason) {
  for (TcpStream& s : streams_) s.active = false;  // the references are latched again
  for (TcpGoalSlot& slot : tcp_) {
    if (slot.active) {
      slot.active = false;
      SendStatus(slot.goal, rwbc::GOAL_KIND_TCP, rwbc::GOAL_STATE_ABORTED, reason);
    }
  }
  if (posture_.active) {
    posture_.active = false;
    SendStatus(posture_.goal, rwbc::GOAL_KIND_POSTURE, rwbc::GOAL_STATE_ABORTED, reason);
  }
}

}  // namespace rwbc::service
