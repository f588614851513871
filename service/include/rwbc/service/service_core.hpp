#pragma once
/// \file
/// The service without DDS: everything rwbc-service decides, fed with the messages it reads and
/// writing the messages it publishes through an Outbox. The DDS shell (service.hpp) owns the
/// participant, the readers that fill its inboxes, the run loop and the writers; unit tests drive
/// this core directly, in process, with a wall clock of their own.
///
/// Parts: the lifecycle (lifecycle.hpp's table), goals (validation, preemption, repeats, the
/// interpolation of every reference: TCPs, torso, joint posture, base and gaze, and their
/// outcome), the gain book (the configured and accepted parameters, tasks switched off, mode
/// scaling), the sensor link (watchdog, plant restarts, missed and rejected samples), the
/// obstacle inbox (per source, merged) and the loop statistics.

#include <array>
#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include "rwbc.h"  // generated from idl/rwbc.idl
#include "rwbc/config/robot_config.hpp"
#include "rwbc/core/collision/collision_model.hpp"
#include "rwbc/core/common/params.hpp"
#include "rwbc/core/controller/controller.hpp"
#include "rwbc/core/model/model.hpp"
#include "rwbc/service/config.hpp"
#include "rwbc/service/convert.hpp"
#include "rwbc/service/gain_book.hpp"
#include "rwbc/service/gaze.hpp"
#include "rwbc/service/goal_tracker.hpp"
#include "rwbc/service/lifecycle.hpp"
#include "rwbc/service/loop_stats.hpp"
#include "rwbc/service/outbox.hpp"
#include "rwbc/service/repeats.hpp"
#include "rwbc/service/sensor_link.hpp"

namespace rwbc::service {

/// Obstacle sources, merged into the controller's obstacles.
enum class ObstacleSource : std::uint8_t {
  kPlanner,  ///< rwbc/obstacles
  kPlant,    ///< rwbc/plant/obstacles (simulated ToF)
};

/// The service's decisions. Single-threaded: call everything from one thread.
class ServiceCore {
 public:
  using Clock = std::chrono::steady_clock;

  /// Loads the URDF, model.yaml, collision.yaml and controller.yaml named in \p config and builds
  /// the model and the controller. \p out must outlive the core.
  /// \throws std::exception (ServiceConfigError, rwbc::core::ModelError, ...) naming the file.
  ServiceCore(const ServiceConfig& config, Outbox& out);
  ServiceCore(const ServiceCore&) = delete;
  ServiceCore& operator=(const ServiceCore&) = delete;
  ServiceCore(ServiceCore&&) = delete;
  ServiceCore& operator=(ServiceCore&&) = delete;
  ~ServiceCore() = default;

  /// Publishes the robot description, the gain status and the status (once, at start).
  void Start(Clock::time_point now);
  /// One pass of the loop's bookkeeping: the watchdog, the periodic status and gain status.
  void Tick(Clock::time_point now);
  /// Leaves the plant braking rather than on the last torques (at stop).
  void Finish();

  void OnDescription(const rwbc::RobotDescription& description);
  void OnCommand(const rwbc::ServiceCommand& command, Clock::time_point now);
  void OnGains(const rwbc::GainUpdate& update);
  void OnTcpGoal(const rwbc::TcpGoal& goal);
  void OnPostureGoal(const rwbc::PostureGoal& goal);
  void OnObstacles(ObstacleSource source, const rwbc::ObstacleArray& obstacles);
  /// One control step for \p sensors received at \p now; answers with an actuator command.
  void OnSensors(const rwbc::SensorState& sensors, Clock::time_point now);

  [[nodiscard]] rwbc::ServiceMode mode() const { return mode_; }
  [[nodiscard]] bool link_ok() const { return link_.ok(); }
  [[nodiscard]] const core::Model& model() const { return model_; }
  [[nodiscard]] const core::References& references() const { return refs_; }
  [[nodiscard]] const core::RobotState& state() const { return state_; }
  [[nodiscard]] const core::ParameterSet& user_parameters() const { return gains_.user(); }
  [[nodiscard]] const JointMapping& mapping() const { return mapping_; }
  [[nodiscard]] bool obeys_plant_description() const { return plant_mapping_; }
  [[nodiscard]] const ServiceConfig& config() const { return config_; }

 private:
  static constexpr std::size_t kObstacleSources = 2;
  /// Commands remembered with their first answer, so that a client's repeat of an unanswered
  /// command (see repeats.hpp) is answered instead of executed again.
  static constexpr std::size_t kCommandAnswers = 16;

  enum class FaultKind : std::uint8_t { kNone, kWatchdog, kOther };

  /// The first answer to a command (re-sent for a repeat). Fixed size: no allocation.
  struct CommandAnswer {
    rwbc::CommandResult result{rwbc::COMMAND_RESULT_NONE};
    rwbc::Message reason;
  };

  core::Controller Configure() { return core::Controller::Configure(model_, controller_config_); }

  // Lifecycle.
  /// Carries out \p rule for \p c. \return false if the effect failed (then \p reason says why).
  bool ApplyRule(const LifecycleRule& rule, const rwbc::ServiceCommand& c, std::string& reason);
  std::string SwitchTask(const rwbc::ServiceCommand& c, bool& accepted);
  void SetMode(rwbc::ServiceMode mode, const std::string& reason);
  void EnterFault(FaultKind kind, const std::string& reason);
  bool Latch();
  void RequestEffective(double ramp_s);
  bool Commanding() const {
    return mode_ == rwbc::SERVICE_MODE_ACTIVE || mode_ == rwbc::SERVICE_MODE_GRAVITY_COMPENSATION;
  }

  // Sensor link.
  /// Writes actuator_msg_ as the answer to \p sensors (sequence number, the sample's stamp).
  void SendActuator(const rwbc::SensorState& sensors);
  /// Bookkeeping of a sample that converted: missed steps, a plant restart, the link coming
  /// back (and the re-latch after a watchdog FAULT).
  void AcceptSample(const rwbc::SensorState& sensors, Clock::time_point now);
  void LinkBack(const rwbc::SensorState& sensors, Clock::time_point now);
  void CheckWatchdog(Clock::time_point now);
  /// The controller step and its loop statistics. \return true if it commanded.
  bool StepController();

  // Gains.
  void AnswerGains(std::uint64_t request_id, std::uint64_t key, bool accepted,
                   const std::string& reason);

  /// The robot as the goal tracker sees it now.
  GoalWorld World() {
    return {state_, ws_, command_.diagnostics, mapping_.base_coordinates, refs_};
  }

  // Outputs.
  void PublishDescription();
  void PublishState(const rwbc::SensorState& sensors);
  void PublishDiagnostics(std::uint64_t step);
  void PublishStatus();
  void PublishGainStatus(std::uint64_t request_id, bool accepted, const std::string& reason);

  ServiceConfig config_;
  Outbox& out_;
  core::ModelOptions model_options_;
  config::RobotDescriptionConfig description_config_;
  std::string urdf_text_;
  core::Model model_;
  core::CollisionModel collision_;  // validated at start; self-collision and obstacle tasks
  core::ControllerConfig controller_config_;
  core::Controller controller_;
  core::Workspace ws_;
  core::RobotState state_;
  core::References refs_;
  core::Command command_;
  GainBook gains_;                 // configured + accepted gain updates, tasks switched off
  core::RampedParameters params_;  // what the controller evaluates (mode and tasks applied)
  JointMapping mapping_;
  bool plant_mapping_{false};  // mapping_ comes from the plant's own description

  std::array<int, core::kNumSides> tcp_frame_{-1, -1};
  TcpGoalContext goal_context_;
  GoalTracker goals_;
  /// The gain status in force, re-written about once a second: Fast DDS (2.x) does not always
  /// hand a transient-local sample to a late-joining reader (eProsima/Fast-DDS#3822; seen as a
  /// client waiting 10 s for the start-up status), so latching alone is not enough.
  rwbc::GainStatus last_gain_status_;
  Clock::time_point last_gain_status_wall_{};
  Clock::time_point next_status_{};
  Clock::duration status_period_{};

  // Lifecycle and sensor link.
  rwbc::ServiceMode mode_{rwbc::SERVICE_MODE_INACTIVE};
  FaultKind fault_kind_{FaultKind::kNone};
  std::string fault_reason_;
  std::string transition_reason_{"started"};
  std::uint64_t last_request_id_{0};
  rwbc::CommandResult last_command_result_{rwbc::COMMAND_RESULT_NONE};
  Clock::time_point now_{};  ///< the wall clock of the latest call that gave one
  SensorLink link_;
  char restart_text_[160]{};  ///< "plant step went back ..." until the re-latch reports it

  LoopStats stats_;
  std::uint64_t state_every_{10};
  std::uint64_t diagnostics_every_{100};

  // Obstacles: the newest valid set per source, merged into refs_.obstacles.
  std::array<ObstacleSet, kObstacleSources> obstacle_sets_{};
  std::array<std::uint64_t, kObstacleSources> obstacle_rejected_{};
  std::array<ObstacleOrigin, core::Obstacles::kCapacity> obstacle_origin_{};
  int obstacles_left_out_{0};

  RecentRequests<CommandAnswer, kCommandAnswers> command_answers_;

  // Message buffers (reused: no allocation per step once sized).
  rwbc::ActuatorCommand actuator_msg_;
  rwbc::RobotState state_msg_;
  rwbc::Diagnostics diagnostics_msg_;
  std::uint64_t seq_actuator_{0};
  std::uint64_t seq_state_{0};
  std::uint64_t seq_diagnostics_{0};
  std::uint64_t seq_status_{0};
  std::uint64_t seq_gains_{0};
};

}  // namespace rwbc::service
