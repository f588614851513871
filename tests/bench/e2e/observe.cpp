#include "e2e/observe.hpp"

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <thread>

#include "rwbc/dds/qos.hpp"
#include "rwbc/dds/topic_name.hpp"

namespace rwbc::bench::e2e {

namespace topics = rwbc::dds::topics;

bool WaitUntil(const std::function<bool()>& done, std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  while (!done()) {
    if (StopFlag().load() || Clock::now() > deadline) return false;
    std::this_thread::sleep_for(5ms);
  }
  return true;
}

// --------------------------------------------------------------------------- guard participant

DomainGuard::DomainGuard(std::uint32_t domain) {
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  factory->load_XML_profiles_file(Profile());
  fdds::DomainParticipantQos qos;
  factory->get_participant_qos_from_profile(ProfileName(), qos);
  qos.name("bench_e2e_guard");
  participant_ = factory->create_participant(domain, qos, this);
  if (participant_ == nullptr) throw std::runtime_error("guard participant");
}

DomainGuard::~DomainGuard() {
  fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
}

void DomainGuard::on_participant_discovery(
    fdds::DomainParticipant* /*participant*/,
    eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) {
  if (info.status != eprosima::fastrtps::rtps::ParticipantDiscoveryInfo::DISCOVERED_PARTICIPANT) {
    return;
  }
  const std::string name = info.info.m_participantName.to_string();
  std::lock_guard<std::mutex> lock(mutex_);
  if (name.rfind("rwbc-", 0) == 0 || name.rfind("bench_e2e", 0) == 0) {
    if (!expected_) foreign_.insert(name + " (before this run started it)");
  } else {
    foreign_.insert(name.empty() ? "<unnamed>" : name);
  }
}

// --------------------------------------------------------------------------- the tap

LoopTap::LoopTap(rwbc::dds::Participant& p, std::size_t capacity)
    : steps_(capacity),
      sensors_(p, rwbc::dds::TopicName("", topics::kPlantSensors),
               [this](const rwbc::SensorState& s, std::int64_t written, std::int64_t /*seen*/) {
                 std::lock_guard<std::mutex> lock(mutex_);
                 ++sensor_samples_;
                 last_sensor_step_ = s.step();
                 if (!have_sensor_sample_) {
                   sensor_sample_ = s;
                   have_sensor_sample_ = true;
                 }
                 if (s.step() >= steps_.size()) return;
                 StepRecord& r = steps_[s.step()];
                 r.sensor_written_ns = written;
                 r.sensor_braking = s.braking();
               }),
      commands_(p, rwbc::dds::TopicName("", topics::kPlantCommand),
                [this](const rwbc::ActuatorCommand& c, std::int64_t written, std::int64_t seen) {
                  std::lock_guard<std::mutex> lock(mutex_);
                  ++command_samples_;
                  if (!c.brake()) ++torque_commands_;
                  if (!c.brake() && !have_command_sample_) {
                    command_sample_ = c;
                    have_command_sample_ = true;
                  }
                  if (c.step() >= steps_.size()) return;
                  StepRecord& r = steps_[c.step()];
                  if (r.commands++ == 0) {
                    r.command_written_ns = written;
                    r.command_seen_ns = seen;
                    r.command_brake = c.brake();
                  }
                }) {}

// --------------------------------------------------------------------------- service client

ServiceClient::ServiceClient(rwbc::dds::Participant& p)
    : command_(p, rwbc::dds::TopicName("", topics::kCommand), rwbc::dds::ReliableQos(16)),
      status_reader_(p, rwbc::dds::TopicName("", topics::kStatus), rwbc::dds::LatchedQos(),
                     [this](const rwbc::ServiceStatus& s) {
                       std::lock_guard<std::mutex> lock(mutex_);
                       statuses_.push_back({s, RealtimeNs()});
                     }),
      diagnostics_reader_(p, rwbc::dds::TopicName("", topics::kDiagnostics),
                          rwbc::dds::BestEffortQos(), [this](const rwbc::Diagnostics& d) {
                            std::lock_guard<std::mutex> lock(mutex_);
                            diag_log_.push_back({d.step(), d.compute_time_s(), RealtimeNs()});
                          }) {}

bool ServiceClient::WaitFor(const std::function<bool(const rwbc::ServiceStatus&)>& pred,
                            std::chrono::milliseconds timeout) {
  bool dead = false;
  const bool ok = WaitUntil(
      [&] {
        const auto s = Latest();
        dead = alive && !alive();
        return dead || (s && pred(*s));
      },
      timeout);
  return ok && !dead;
}

bool ServiceClient::Send(rwbc::CommandKind kind) {
  if (!command_.WaitForMatch(10s)) return false;
  rwbc::ServiceCommand c;
  c.request_id(++request_id_);
  c.command(kind);
  return command_.Write(c);
}

std::optional<rwbc::ServiceStatus> LastStatusIn(const std::vector<ServiceClient::Status>& all,
                                                rwbc::ServiceMode mode, std::int64_t until_ns) {
  std::optional<rwbc::ServiceStatus> found;
  for (const auto& s : all) {
    if (until_ns != 0 && s.seen_ns > until_ns) break;
    if (s.status.mode() == mode) found = s.status;
  }
  return found;
}

std::size_t CountFaults(const std::vector<ServiceClient::Status>& all, std::int64_t from_ns,
                        std::int64_t until_ns) {
  std::size_t faults = 0;
  rwbc::ServiceMode previous = rwbc::SERVICE_MODE_INACTIVE;
  for (const auto& s : all) {
    if (s.seen_ns >= from_ns && s.seen_ns <= until_ns &&
        s.status.mode() == rwbc::SERVICE_MODE_FAULT && previous != rwbc::SERVICE_MODE_FAULT) {
      ++faults;
    }
    previous = s.status.mode();
  }
  return faults;
}

}  // namespace rwbc::bench::e2e
