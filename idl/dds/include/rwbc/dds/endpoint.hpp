#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>

#include "rwbc/dds/cdr_check.hpp"
#include "rwbc/dds/participant.hpp"
#include "rwbc/dds/qos.hpp"

namespace eprosima::fastdds::dds {
class DataWriter;
class DataReader;
class SampleInfo;
}  // namespace eprosima::fastdds::dds

/// Untyped cores of Writer<T> and Reader<T>; use those instead.
namespace rwbc::dds::detail {

/// Matched-endpoint count updated from a DDS listener; waited on by setup code.
class MatchCounter {
 public:
  void Set(std::int32_t count);
  [[nodiscard]] std::int32_t count() const;
  bool WaitFor(std::int32_t at_least, std::chrono::milliseconds timeout) const;

 private:
  mutable std::mutex mutex_;
  mutable std::condition_variable changed_;
  std::int32_t count_{0};
};

class WriterCore {
 public:
  WriterCore(Participant& participant, const std::string& topic_name,
             std::unique_ptr<eprosima::fastdds::dds::TopicDataType> type, const Qos& qos);
  ~WriterCore();
  WriterCore(const WriterCore&) = delete;
  WriterCore& operator=(const WriterCore&) = delete;
  WriterCore(WriterCore&&) = delete;
  WriterCore& operator=(WriterCore&&) = delete;

  bool Write(const void* sample);
  [[nodiscard]] const MatchCounter& matches() const { return matches_; }
  eprosima::fastdds::dds::DataWriter& native() { return *writer_; }

 private:
  class Listener;
  Participant& participant_;
  MatchCounter matches_;
  std::unique_ptr<Listener> listener_;
  eprosima::fastdds::dds::DataWriter* writer_{nullptr};
};

class ReaderCore {
 public:
  /// \param buffer sample the listener takes into (an object of the topic's type), or nullptr
  ///   for a reader that is only polled.
  /// \param on_sample called on the DDS thread with each valid sample taken into \p buffer.
  ReaderCore(Participant& participant, const std::string& topic_name,
             std::unique_ptr<eprosima::fastdds::dds::TopicDataType> type, const Qos& qos,
             void* buffer, std::function<void()> on_sample);
  ~ReaderCore();
  ReaderCore(const ReaderCore&) = delete;
  ReaderCore& operator=(const ReaderCore&) = delete;
  ReaderCore(ReaderCore&&) = delete;
  ReaderCore& operator=(ReaderCore&&) = delete;

  /// Takes the next valid sample into \p out (skipping disposals and samples that do not
  /// decode). \return false if none.
  bool Take(void* out);
  /// Blocks up to \p timeout for an unread sample. \return true if one is there.
  bool WaitForData(std::chrono::milliseconds timeout);
  [[nodiscard]] const MatchCounter& matches() const { return matches_; }
  /// \return the samples of this reader's topic that did not decode and were dropped.
  [[nodiscard]] std::uint64_t undecodable_samples() const { return undecodable_.load(); }
  eprosima::fastdds::dds::DataReader& native() { return *reader_; }

 private:
  class Listener;
  /// take_next_sample, counting (and logging, at most once a second) what did not decode.
  /// \return true if it took a sample into \p out with valid data.
  bool TakeNext(eprosima::fastdds::dds::DataReader& reader, void* out);
  void NoteUndecodable(std::uint64_t count, const CdrProblem& problem);

  Participant& participant_;
  std::string topic_name_;
  MatchCounter matches_;
  std::atomic<std::uint64_t> undecodable_{0};
  std::mutex log_mutex_;  // taken only when a sample did not decode
  std::uint64_t undecodable_logged_{0};
  std::chrono::steady_clock::time_point last_log_{};
  std::unique_ptr<Listener> listener_;
  eprosima::fastdds::dds::DataReader* reader_{nullptr};
};

}  // namespace rwbc::dds::detail
