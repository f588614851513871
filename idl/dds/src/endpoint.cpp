#include "rwbc/dds/endpoint.hpp"

#include <cstdio>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TopicDataType.hpp>
#include <stdexcept>
#include <utility>

#include "rwbc/dds/checked_type.hpp"

namespace rwbc::dds::detail {

namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

void MatchCounter::Set(std::int32_t count) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    count_ = count;
  }
  changed_.notify_all();
}

std::int32_t MatchCounter::count() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return count_;
}

bool MatchCounter::WaitFor(std::int32_t at_least, std::chrono::milliseconds timeout) const {
  std::unique_lock<std::mutex> lock(mutex_);
  return changed_.wait_for(lock, timeout, [&] { return count_ >= at_least; });
}

// ---- writer ------------------------------------------------------------------------------------

namespace {
// Three heartbeat periods (qos.cpp: 50 ms): room for a reader to match and acknowledge.
const eprosima::fastrtps::Duration_t kFlushTimeout{0, 150'000'000};
}  // namespace

class WriterCore::Listener final : public fdds::DataWriterListener {
 public:
  explicit Listener(MatchCounter& matches) : matches_(matches) {}
  void on_publication_matched(fdds::DataWriter* /*writer*/,
                              const fdds::PublicationMatchedStatus& status) override {
    matches_.Set(status.current_count);
  }

 private:
  MatchCounter& matches_;
};

WriterCore::WriterCore(Participant& participant, const std::string& topic_name,
                       std::unique_ptr<fdds::TopicDataType> type, const Qos& qos)
    : participant_(participant), listener_(std::make_unique<Listener>(matches_)) {
  fdds::Topic& topic = participant_.GetTopic(topic_name, std::move(type));
  writer_ = participant_.publisher().create_datawriter(
      &topic, MakeWriterQos(qos, participant_.data_sharing()), listener_.get(),
      fdds::StatusMask::publication_matched());
  if (writer_ == nullptr) {
    throw std::runtime_error("rwbc::dds::Writer: cannot create a writer on '" + topic_name + "'");
  }
  participant_.AddEndpoint();
}

WriterCore::~WriterCore() {
  // A reliable sample written just before the writer goes (a lock-step plant's last sensor
  // sample before it exits) can be lost if the writer is deleted at once, and nobody is left to
  // repair it. A reader that has not matched the writer yet drops it (PubSub.ReliableSample...:
  // 4 runs of 10 without this wait); and PlantProcess.MalformedCommands... lost step 40 in about
  // one run of five although both sides had long matched, presumably because the reader
  // processed the writer's removal (discovery traffic: another socket and thread) before the
  // data. So wait, bounded, until every matched reader has acknowledged what was written; both
  // tests then passed every time (10 and 180 runs). An acknowledgement is not proof of delivery:
  // a volatile reader that matches late may acknowledge a sample as history and drop it (see
  // plant_node.cpp's disturbance reader). A dead reader costs at most kFlushTimeout, silently; a
  // best-effort writer or one without readers returns at once.
  // Not with shared memory (loopback-shm.xml): after a peer's kill -9 the wait for its
  // acknowledgements made the plant's teardown crash inside Fast DDS's shared-memory transport
  // (SIGSEGV in SharedMemTransport::delete_input_channel) in 2 of 30 clients.shm_clean rounds,
  // against 1 in 85 without it. That profile keeps the loss the wait prevents.
  Teardown("DataWriter", [&] {
    if (!participant_.shared_memory()) {
      (void)writer_->wait_for_acknowledgments(kFlushTimeout);  // a timeout is no error here
    }
    participant_.publisher().delete_datawriter(writer_);
  });
  participant_.RemoveEndpoint();
}

bool WriterCore::Write(const void* sample) {
  // Fast DDS takes a non-const pointer but only reads the sample.
  return writer_->write(const_cast<void*>(sample));
}

// ---- reader ------------------------------------------------------------------------------------

class ReaderCore::Listener final : public fdds::DataReaderListener {
 public:
  Listener(ReaderCore& core, MatchCounter& matches, void* buffer, std::function<void()> on_sample)
      : core_(core), matches_(matches), buffer_(buffer), on_sample_(std::move(on_sample)) {}

  void on_subscription_matched(fdds::DataReader* /*reader*/,
                               const fdds::SubscriptionMatchedStatus& status) override {
    matches_.Set(status.current_count);
  }

  void on_data_available(fdds::DataReader* reader) override {
    while (core_.TakeNext(*reader, buffer_)) on_sample_();
  }

 private:
  ReaderCore& core_;
  MatchCounter& matches_;
  void* buffer_{nullptr};
  std::function<void()> on_sample_;
};

ReaderCore::ReaderCore(Participant& participant, const std::string& topic_name,
                       std::unique_ptr<fdds::TopicDataType> type, const Qos& qos, void* buffer,
                       std::function<void()> on_sample)
    : participant_(participant),
      topic_name_(topic_name),
      listener_(std::make_unique<Listener>(*this, matches_, buffer, std::move(on_sample))) {
  fdds::Topic& topic = participant_.GetTopic(topic_name, std::move(type));
  fdds::StatusMask mask = fdds::StatusMask::subscription_matched();
  if (buffer != nullptr) {
    mask << fdds::StatusMask::data_available();
  }
  reader_ = participant_.subscriber().create_datareader(
      &topic, MakeReaderQos(qos, participant_.data_sharing()), listener_.get(), mask);
  if (reader_ == nullptr) {
    throw std::runtime_error("rwbc::dds::Reader: cannot create a reader on '" + topic_name + "'");
  }
  participant_.AddEndpoint();
}

ReaderCore::~ReaderCore() {
  Teardown("DataReader", [&] { participant_.subscriber().delete_datareader(reader_); });
  participant_.RemoveEndpoint();
}

bool ReaderCore::Take(void* out) { return TakeNext(*reader_, out); }

bool ReaderCore::TakeNext(fdds::DataReader& reader, void* out) {
  DecodeFailures& failures = ThisThreadDecodeFailures();
  for (;;) {
    const std::uint64_t before = failures.count;
    fdds::SampleInfo info;
    const bool took = reader.take_next_sample(out, &info) == ReturnCode_t::RETCODE_OK;
    if (failures.count != before) {
      NoteUndecodable(failures.count - before, failures.last);
      // Fast DDS 2.9 removes a sample that does not decode and goes on to the next one in the
      // same call, so what it returned (if anything) decoded (ReaderCore.DropsWhatDoesNotDecode).
    }
    if (!took) return false;
    if (info.valid_data) return true;
  }
}

void ReaderCore::NoteUndecodable(std::uint64_t count, const CdrProblem& problem) {
  undecodable_.fetch_add(count);
  participant_.AddUndecodable(count);
  const auto now = std::chrono::steady_clock::now();
  std::lock_guard<std::mutex> lock(log_mutex_);
  const std::uint64_t total = undecodable_.load();
  if (undecodable_logged_ != 0 && now - last_log_ < std::chrono::seconds(1)) return;
  const std::uint64_t unlogged = total - undecodable_logged_ - 1;
  std::fprintf(stderr,
               "rwbc::dds: %s: dropped a sample that does not decode: %s [%llu dropped on this "
               "topic; %llu more since the last line]\n",
               topic_name_.c_str(), problem.text, static_cast<unsigned long long>(total),
               static_cast<unsigned long long>(unlogged));
  undecodable_logged_ = total;
  last_log_ = now;
}

bool ReaderCore::WaitForData(std::chrono::milliseconds timeout) {
  const auto ms = timeout.count();
  const eprosima::fastrtps::Duration_t duration(
      static_cast<std::int32_t>(ms / 1000), static_cast<std::uint32_t>((ms % 1000) * 1'000'000));
  return reader_->wait_for_unread_message(duration);
}

}  // namespace rwbc::dds::detail
