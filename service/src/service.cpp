#include "rwbc/service/service.hpp"

#include <pthread.h>
#include <sched.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <string>
#include <system_error>

#include "rwbc/dds/mailbox.hpp"
#include "rwbc/dds/participant.hpp"
#include "rwbc/dds/reader.hpp"
#include "rwbc/dds/topic_name.hpp"
#include "rwbc/dds/wake_signal.hpp"
#include "rwbc/dds/writer.hpp"
#include "rwbc/service/service_core.hpp"

namespace rwbc::service {
namespace {

using dds::Mailbox;
using Clock = ServiceCore::Clock;

constexpr std::size_t kMailboxCapacity = 64;
constexpr auto kPollPeriod = std::chrono::milliseconds(2);

/// Names the calling thread "rwbc-control" (as `top -H` and /proc show it) and, for a priority
/// above 0, moves it to SCHED_FIFO with that priority. \return "" or why the priority was refused.
/// Threads it starts later inherit the policy: the service starts none, but Fast DDS starts its
/// log thread on its first log entry, possibly from this thread (that thread sleeps between
/// entries). The thread shares short critical sections with DDS threads (mailboxes, the wake
/// signal, Fast DDS's writer mutexes), none with priority inheritance.
std::string ConfigureControlThread(int priority) {
  pthread_setname_np(pthread_self(), "rwbc-control");
  if (priority <= 0) return "";
  sched_param param{};
  param.sched_priority = priority;
  const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param);
  return rc == 0 ? "" : std::system_category().message(rc);
}

}  // namespace

/// The DDS shell: readers copy samples into inboxes on DDS threads, the control thread takes
/// them out and hands them to the core, and the core's outputs go to the writers.
class Service::Impl final : public Outbox {
 public:
  explicit Impl(const ServiceConfig& config)
      : core_(config, *this),
        participant_(config.domain_id, {"", "", "rwbc-service"}),
        sensor_reader_(participant_, Topic(dds::topics::kPlantSensors), dds::SensorQos(true),
                       [this](const rwbc::SensorState& s) {
                         sensors_.Publish(s);
                         sensor_signal_.Notify();
                       }),
        plant_description_reader_(participant_, Topic(dds::topics::kPlantDescription),
                                  dds::LatchedQos(), plant_description_),
        command_reader_(participant_, Topic(dds::topics::kCommand), dds::ReliableQos(16),
                        [this](const rwbc::ServiceCommand& c) { commands_.Push(c); }),
        tcp_goal_reader_(participant_, Topic(dds::topics::kGoalTcp), dds::ReliableQos(32),
                         [this](const rwbc::TcpGoal& g) { tcp_goals_.Push(g); }),
        posture_goal_reader_(participant_, Topic(dds::topics::kGoalPosture), dds::ReliableQos(16),
                             [this](const rwbc::PostureGoal& g) { posture_goals_.Push(g); }),
        gains_reader_(participant_, Topic(dds::topics::kGainsUpdate), dds::ReliableQos(16),
                      [this](const rwbc::GainUpdate& g) { gain_updates_.Push(g); }),
        planner_obstacle_reader_(participant_, Topic(dds::topics::kObstacles), dds::ReliableQos(1),
                                 planner_obstacles_),
        plant_obstacle_reader_(participant_, Topic(dds::topics::kPlantObstacles),
                               dds::ReliableQos(1), plant_obstacles_),
        actuator_writer_(participant_, Topic(dds::topics::kPlantCommand), dds::SensorQos(true)),
        // Reliable keep-last: a recorder that wants every sample gets it (a best-effort writer
        // lost a diagnostics sample under load), best-effort readers still match, and a keep-last
        // write never blocks the control thread.
        state_writer_(participant_, Topic(dds::topics::kState), dds::ReliableQos(32)),
        diagnostics_writer_(participant_, Topic(dds::topics::kDiagnostics), dds::ReliableQos(16)),
        goal_status_writer_(participant_, Topic(dds::topics::kGoalStatus), dds::ReliableQos(64)),
        status_writer_(participant_, Topic(dds::topics::kStatus), dds::LatchedQos()),
        gains_status_writer_(participant_, Topic(dds::topics::kGainsStatus), dds::LatchedQos()),
        description_writer_(participant_, Topic(dds::topics::kRobotDescription),
                            dds::LatchedQos()) {}

  void Run(const std::atomic<bool>& stop);

  void Actuator(const rwbc::ActuatorCommand& m) override { actuator_writer_.Write(m); }
  void State(const rwbc::RobotState& m) override { state_writer_.Write(m); }
  void Diagnostics(const rwbc::Diagnostics& m) override { diagnostics_writer_.Write(m); }
  void GoalStatus(const rwbc::GoalStatus& m) override { goal_status_writer_.Write(m); }
  void Status(rwbc::ServiceStatus& m) override {
    m.undecodable_samples(participant_.undecodable_samples());
    status_writer_.Write(m);
  }
  void GainStatus(const rwbc::GainStatus& m) override { gains_status_writer_.Write(m); }
  void Description(const rwbc::RobotDescription& m) override { description_writer_.Write(m); }

 private:
  std::string Topic(std::string_view suffix) const {
    return dds::TopicName(core_.config().robot_namespace, suffix);
  }
  /// Hands everything that arrived to the core: lifecycle commands first (an ACTIVATE latches
  /// the state of the previous sample), then gains and goals, then obstacles.
  void TakeInboxes();

  ServiceCore core_;  // first: a bad configuration stops the start before any DDS entity exists

  // Hand-off from DDS threads (declared before the readers that fill them).
  dds::LatestValue<rwbc::SensorState> sensors_;
  dds::WakeSignal sensor_signal_;
  dds::LatestValue<rwbc::RobotDescription> plant_description_;
  Mailbox<rwbc::ServiceCommand> commands_{kMailboxCapacity};
  Mailbox<rwbc::TcpGoal> tcp_goals_{kMailboxCapacity};
  Mailbox<rwbc::PostureGoal> posture_goals_{kMailboxCapacity};
  Mailbox<rwbc::GainUpdate> gain_updates_{kMailboxCapacity};
  dds::LatestValue<rwbc::ObstacleArray> planner_obstacles_;
  dds::LatestValue<rwbc::ObstacleArray> plant_obstacles_;

  dds::Participant participant_;
  dds::Reader<rwbc::SensorState> sensor_reader_;
  dds::Reader<rwbc::RobotDescription> plant_description_reader_;
  dds::Reader<rwbc::ServiceCommand> command_reader_;
  dds::Reader<rwbc::TcpGoal> tcp_goal_reader_;
  dds::Reader<rwbc::PostureGoal> posture_goal_reader_;
  dds::Reader<rwbc::GainUpdate> gains_reader_;
  dds::Reader<rwbc::ObstacleArray> planner_obstacle_reader_;
  dds::Reader<rwbc::ObstacleArray> plant_obstacle_reader_;
  dds::Writer<rwbc::ActuatorCommand> actuator_writer_;
  dds::Writer<rwbc::RobotState> state_writer_;
  dds::Writer<rwbc::Diagnostics> diagnostics_writer_;
  dds::Writer<rwbc::GoalStatus> goal_status_writer_;
  dds::Writer<rwbc::ServiceStatus> status_writer_;
  dds::Writer<rwbc::GainStatus> gains_status_writer_;
  dds::Writer<rwbc::RobotDescription> description_writer_;

  // Buffers the inboxes are emptied into (reused: no allocation per pass once sized).
  rwbc::SensorState sensor_msg_;
  rwbc::RobotDescription description_msg_;
  rwbc::ServiceCommand command_msg_;
  rwbc::TcpGoal tcp_goal_msg_;
  rwbc::PostureGoal posture_goal_msg_;
  rwbc::GainUpdate gains_msg_;
  rwbc::ObstacleArray obstacle_msg_;
};

void Service::Impl::Run(const std::atomic<bool>& stop) {
  const int priority = core_.config().control_thread_priority;
  if (const std::string why = ConfigureControlThread(priority); !why.empty()) {
    spdlog::warn(
        "control_thread.priority {}: SCHED_FIFO refused ({}); the control thread runs at the "
        "default scheduler",
        priority, why);
  } else if (priority > 0) {
    spdlog::info("control thread: SCHED_FIFO, priority {}", priority);
  }
  core_.Start(Clock::now());
  while (!stop.load()) {
    const bool signalled = sensor_signal_.WaitFor(kPollPeriod);
    TakeInboxes();
    if (signalled && sensors_.TryTake(sensor_msg_)) core_.OnSensors(sensor_msg_, Clock::now());
    core_.Tick(Clock::now());
  }
  core_.Finish();
}

void Service::Impl::TakeInboxes() {
  if (plant_description_.TryTake(description_msg_)) core_.OnDescription(description_msg_);
  while (commands_.TryPop(command_msg_)) core_.OnCommand(command_msg_, Clock::now());
  while (gain_updates_.TryPop(gains_msg_)) core_.OnGains(gains_msg_);
  while (tcp_goals_.TryPop(tcp_goal_msg_)) core_.OnTcpGoal(tcp_goal_msg_);
  while (posture_goals_.TryPop(posture_goal_msg_)) core_.OnPostureGoal(posture_goal_msg_);
  if (planner_obstacles_.TryTake(obstacle_msg_)) {
    core_.OnObstacles(ObstacleSource::kPlanner, obstacle_msg_);
  }
  if (plant_obstacles_.TryTake(obstacle_msg_) && core_.config().use_plant_obstacles) {
    core_.OnObstacles(ObstacleSource::kPlant, obstacle_msg_);
  }
}

// ----------------------------------------------------------------------------------- Service

Service::Service(const ServiceConfig& config) : impl_(std::make_unique<Impl>(config)) {}

Service::~Service() { Stop(); }

void Service::Start() {
  thread_ = std::thread([this] { impl_->Run(stop_); });
}

void Service::Stop() {
  stop_.store(true);
  if (thread_.joinable()) thread_.join();
}

}  // namespace rwbc::service
