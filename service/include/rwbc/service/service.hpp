#pragma once
/// \file
/// rwbc-service: the whole-body controller behind DDS.
///
/// Topics (each prefixed by the robot namespace, see rwbc::dds::TopicName):
///  - reads `rwbc/plant/sensors` (SensorState, SensorQos(lock_step)) into a latest-value buffer,
///    `rwbc/plant/description` (RobotDescription, latched: the plant's joint order),
///    `rwbc/command` (ServiceCommand), `rwbc/goal/tcp` (TcpGoal), `rwbc/goal/posture`
///    (PostureGoal), `rwbc/gains/update` (GainUpdate), all reliable, into bounded mailboxes;
///    `rwbc/obstacles` (planners) and `rwbc/plant/obstacles` (simulated ToF), ObstacleArray,
///    reliable keep-last 1, into latest-value buffers: each validated on the control thread (a
///    bad sample is logged with the field and dropped, the previous set stays), converted to
///    world and merged into the controller's obstacles (the nearest 16 when more);
///  - writes `rwbc/plant/command` (ActuatorCommand answering SensorState.step; braking unless
///    ACTIVE or GRAVITY_COMPENSATION), `rwbc/state` and `rwbc/diagnostics` (best-effort, at the
///    configured rates in plant time; diagnostics list active self-collision pairs by hull name
///    and obstacle pairs as (hull, "obstacle:<planner|plant>:<id>")), `rwbc/goal/status`
///    (reliable), `rwbc/status`,
///    `rwbc/gains/status` and `rwbc/robot_description` (latched).
///
/// A goal, command or gain update that repeats one received before (same id, header.stamp_ns
/// and content; header.seq may differ: see rwbc/service/repeats.hpp) is not executed again but
/// answered: a goal with its current status (ACTIVE with its progress while it runs), a command
/// or gain update with its first answer. Clients write an unanswered request again because a
/// reliable volatile reader can drop a sample written right after matching.
///
/// One control step per sensor sample on a dedicated thread; DDS threads only copy samples in.
/// Before the plant's joint order is known and outside ACTIVE / GRAVITY_COMPENSATION the service
/// answers every sensor sample with a braking command (the plant holds itself).

#include <atomic>
#include <memory>
#include <thread>

#include "rwbc/service/config.hpp"

namespace rwbc::service {

/// The running service: configuration loaded, DDS entities created, control thread started.
/// Not copyable or movable (it owns a thread and DDS entities).
class Service {
 public:
  /// Loads the URDF, model.yaml, collision.yaml and controller.yaml named in \p config, builds the
  /// model and the controller and creates the DDS entities.
  /// \throws std::exception (ServiceConfigError, rwbc::core::ModelError, ...) naming the file.
  explicit Service(const ServiceConfig& config);
  ~Service();
  Service(const Service&) = delete;
  Service& operator=(const Service&) = delete;
  Service(Service&&) = delete;
  Service& operator=(Service&&) = delete;

  /// Starts the control thread. \warning Call once.
  void Start();
  /// Asks the control thread to finish and joins it. Idempotent.
  void Stop();

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace rwbc::service
