#pragma once
/// \file
/// What bench_e2e sees of the processes it starts: the guard participant that names foreign
/// participants on the domain (DomainGuard), the tap on the plant's sensors and commands
/// (StepRecord, Tap, LoopTap) and the service as a client sees it (ServiceClient, LastStatusIn,
/// CountFaults); WaitUntil, the polling they share with the runs.
#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "bare_echo.hpp"
#include "rwbc/dds/participant.hpp"
#include "rwbc/dds/reader.hpp"
#include "rwbc/dds/writer.hpp"

namespace rwbc::bench::e2e {

/// Polls \p done every 5 ms until it holds, \p timeout passes or a stop signal came.
bool WaitUntil(const std::function<bool()>& done, std::chrono::milliseconds timeout);

// --------------------------------------------------------------------------- guard participant

/// A participant that only listens to discovery: names every other participant on the domain,
/// so a foreign one (another run on the same domain id) is reported instead of skewing figures.
class DomainGuard : public fdds::DomainParticipantListener {
 public:
  explicit DomainGuard(std::uint32_t domain);
  ~DomainGuard() override;
  DomainGuard(const DomainGuard&) = delete;
  DomainGuard& operator=(const DomainGuard&) = delete;
  DomainGuard(DomainGuard&&) = delete;
  DomainGuard& operator=(DomainGuard&&) = delete;

  void on_participant_discovery(fdds::DomainParticipant* /*participant*/,
                                eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override;

  /// From now on, rwbc-* and bench_e2e* participants are ours.
  void ExpectOurs() {
    std::lock_guard<std::mutex> lock(mutex_);
    expected_ = true;
  }
  std::set<std::string> foreign() {
    std::lock_guard<std::mutex> lock(mutex_);
    return foreign_;
  }

 private:
  fdds::DomainParticipant* participant_{nullptr};
  std::mutex mutex_;
  std::set<std::string> foreign_;
  bool expected_{false};
};

// --------------------------------------------------------------------------- the tap

/// What the tap saw of one plant step. Times are CLOCK_REALTIME ns, 0 = not seen.
struct StepRecord {
  std::int64_t sensor_written_ns{0};   ///< source timestamp of SensorState k (the plant's write)
  std::int64_t command_written_ns{0};  ///< source timestamp of the first command answering k
  std::int64_t command_seen_ns{0};     ///< its arrival in this process
  std::uint16_t commands{0};           ///< commands answering k that arrived
  bool sensor_braking{false};
  bool command_brake{false};
};

/// A raw best-effort reader of one rwbc topic that hands each valid sample to \p on together with
/// its source timestamp and its arrival time (CLOCK_REALTIME ns).
template <class T, class PubSubT>
class Tap : public fdds::DataReaderListener {
 public:
  using OnSample = std::function<void(const T&, std::int64_t written_ns, std::int64_t seen_ns)>;
  Tap(rwbc::dds::Participant& p, const std::string& topic, OnSample on)
      : participant_(p), on_(std::move(on)) {
    fdds::Topic& t = p.GetTopic(topic, std::make_unique<PubSubT>());
    fdds::DataReaderQos qos = fdds::DATAREADER_QOS_DEFAULT;
    // Best-effort matches the plant's writer in both modes and never makes a writer wait.
    qos.reliability().kind = fdds::BEST_EFFORT_RELIABILITY_QOS;
    qos.durability().kind = fdds::VOLATILE_DURABILITY_QOS;
    qos.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
    qos.history().depth = 64;
    qos.resource_limits().max_instances = 1;
    qos.resource_limits().max_samples_per_instance = 64;
    qos.resource_limits().max_samples = 64;
    qos.resource_limits().allocated_samples = 64;
    if (p.data_sharing() == rwbc::dds::DataSharing::kOff) qos.data_sharing().off();
    reader_ = p.subscriber().create_datareader(&t, qos, this);
    if (reader_ == nullptr) throw std::runtime_error("tap reader on " + topic);
  }
  ~Tap() override { participant_.subscriber().delete_datareader(reader_); }
  Tap(const Tap&) = delete;
  Tap& operator=(const Tap&) = delete;
  Tap(Tap&&) = delete;
  Tap& operator=(Tap&&) = delete;

  void on_data_available(fdds::DataReader* reader) override {
    fdds::SampleInfo info;
    while (reader->take_next_sample(&sample_, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      on_(sample_, info.source_timestamp.to_ns(), RealtimeNs());
    }
  }
  void on_subscription_matched(fdds::DataReader* /*reader*/,
                               const fdds::SubscriptionMatchedStatus& status) override {
    matched_.store(status.current_count);
  }
  [[nodiscard]] int matched() const { return matched_.load(); }

 private:
  rwbc::dds::Participant& participant_;
  OnSample on_;
  T sample_;
  fdds::DataReader* reader_{nullptr};
  std::atomic<int> matched_{0};
};

/// Both taps and the per-step records they fill (sensors and commands on their own DDS threads,
/// each under the mutex; read after the taps are gone or under the mutex).
class LoopTap {
 public:
  LoopTap(rwbc::dds::Participant& p, std::size_t capacity);

  [[nodiscard]] bool Matched() const { return sensors_.matched() > 0 && commands_.matched() > 0; }
  std::uint64_t sensor_samples() {
    std::lock_guard<std::mutex> lock(mutex_);
    return sensor_samples_;
  }
  std::uint64_t torque_commands() {
    std::lock_guard<std::mutex> lock(mutex_);
    return torque_commands_;
  }
  std::uint64_t last_sensor_step() {
    std::lock_guard<std::mutex> lock(mutex_);
    return last_sensor_step_;
  }
  /// A copy of the records (consistent: taken under the lock).
  std::vector<StepRecord> Records() {
    std::lock_guard<std::mutex> lock(mutex_);
    return steps_;
  }
  /// The first sensor sample and the first non-braking command seen (for the echo's sizes).
  bool Samples(rwbc::SensorState& s, rwbc::ActuatorCommand& c) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!have_sensor_sample_ || !have_command_sample_) return false;
    s = sensor_sample_;
    c = command_sample_;
    return true;
  }

 private:
  std::mutex mutex_;
  std::vector<StepRecord> steps_;
  std::uint64_t sensor_samples_{0};
  std::uint64_t command_samples_{0};
  std::uint64_t torque_commands_{0};
  std::uint64_t last_sensor_step_{0};
  rwbc::SensorState sensor_sample_;
  rwbc::ActuatorCommand command_sample_;
  bool have_sensor_sample_{false};
  bool have_command_sample_{false};
  // Last: the taps stop calling into the members above before those are destroyed.
  Tap<rwbc::SensorState, rwbc::SensorStatePubSubType> sensors_;
  Tap<rwbc::ActuatorCommand, rwbc::ActuatorCommandPubSubType> commands_;
};

// --------------------------------------------------------------------------- service client

/// The service as a client sees it: status and diagnostics in, lifecycle commands out.
class ServiceClient {
 public:
  struct Diag {
    std::uint64_t step{0};
    double compute_s{0.0};
    std::int64_t seen_ns{0};
  };
  struct Status {
    rwbc::ServiceStatus status;
    std::int64_t seen_ns{0};
  };

  explicit ServiceClient(rwbc::dds::Participant& p);

  std::optional<rwbc::ServiceStatus> Latest() {
    std::lock_guard<std::mutex> lock(mutex_);
    if (statuses_.empty()) return std::nullopt;
    return statuses_.back().status;
  }
  /// Waits until the newest status satisfies \p pred; false on timeout or once \p alive fails.
  bool WaitFor(const std::function<bool(const rwbc::ServiceStatus&)>& pred,
               std::chrono::milliseconds timeout);
  /// Checked while waiting: the processes behind the service still run.
  std::function<bool()> alive;
  bool WaitForMode(rwbc::ServiceMode mode, std::chrono::milliseconds timeout) {
    return WaitFor([mode](const rwbc::ServiceStatus& s) { return s.mode() == mode; }, timeout);
  }
  bool Send(rwbc::CommandKind kind);
  std::vector<Diag> Diagnostics() {
    std::lock_guard<std::mutex> lock(mutex_);
    return diag_log_;
  }
  std::vector<Status> Statuses() {
    std::lock_guard<std::mutex> lock(mutex_);
    return statuses_;
  }

 private:
  std::mutex mutex_;
  std::vector<Status> statuses_;
  std::vector<Diag> diag_log_;
  std::uint64_t request_id_{0};
  rwbc::dds::Writer<rwbc::ServiceCommand> command_;
  rwbc::dds::Reader<rwbc::ServiceStatus> status_reader_;
  rwbc::dds::Reader<rwbc::Diagnostics> diagnostics_reader_;
};

/// The last status with \p mode received at or before \p until_ns (0: any time).
std::optional<rwbc::ServiceStatus> LastStatusIn(const std::vector<ServiceClient::Status>& all,
                                                rwbc::ServiceMode mode, std::int64_t until_ns);

std::size_t CountFaults(const std::vector<ServiceClient::Status>& all, std::int64_t from_ns,
                        std::int64_t until_ns);

}  // namespace rwbc::bench::e2e
