#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <utility>

#include "rwbc/dds/endpoint.hpp"
#include "rwbc/dds/latest_value.hpp"
#include "rwbc/dds/participant.hpp"
#include "rwbc/dds/qos.hpp"
#include "rwbc/dds/topics.hpp"

namespace rwbc::dds {

/// Typed DDS data reader (RAII) for topic type \p T.
///
/// Three ways to consume, chosen at construction:
///  - polled: Take() from the consuming thread (it briefly takes Fast DDS's reader lock, so not on
///    a real-time thread);
///  - into a LatestValue<T>: the DDS thread copies each valid sample into it; a real-time thread
///    takes from it without ever blocking;
///  - a callback, run on the DDS thread for each valid sample: it must only copy (e.g. into a
///    queue), never compute or block.
/// Invalid samples (disposals, unregistrations; SampleInfo::valid_data false) are skipped, and
/// so are samples that do not decode: counted, with a log line on stderr at most once a second
/// naming the topic and the reason.
/// \warning Destroy before its Participant; a LatestValue or callback target must outlive it.
template <class T, class PubSubT = typename TopicTraits<T>::PubSubType>
class Reader {
 public:
  /// Polled reader. \throws std::runtime_error if the topic or the reader cannot be created.
  Reader(Participant& participant, const std::string& topic_name, const Qos& qos)
      : core_(participant, topic_name, std::make_unique<PubSubT>(), qos, nullptr, {}) {}

  /// Reader that publishes every valid sample into \p sink.
  Reader(Participant& participant, const std::string& topic_name, const Qos& qos,
         LatestValue<T>& sink)
      : core_(participant, topic_name, std::make_unique<PubSubT>(), qos, &buffer_,
              [this, &sink] { sink.Publish(buffer_); }) {}

  /// Reader that calls \p on_sample(sample) on the DDS thread for every valid sample.
  Reader(Participant& participant, const std::string& topic_name, const Qos& qos,
         std::function<void(const T&)> on_sample)
      : callback_(std::move(on_sample)),
        core_(participant, topic_name, std::make_unique<PubSubT>(), qos, &buffer_,
              [this] { callback_(buffer_); }) {}

  /// Takes the oldest unread valid sample into \p out. Polled readers only. \return false if none.
  bool Take(T& out) { return core_.Take(&out); }

  /// Blocks up to \p timeout for an unread sample (polled readers). \return true if one is there.
  bool WaitForData(std::chrono::milliseconds timeout) { return core_.WaitForData(timeout); }

  /// Blocks until at least \p count writers match or \p timeout passes. \return true if matched.
  bool WaitForMatch(std::chrono::milliseconds timeout, std::int32_t count = 1) const {
    return core_.matches().WaitFor(count, timeout);
  }
  /// \return the number of matched writers now.
  [[nodiscard]] std::int32_t matched_count() const { return core_.matches().count(); }
  /// \return the samples that did not decode and were dropped (see CheckedType).
  [[nodiscard]] std::uint64_t undecodable_samples() const { return core_.undecodable_samples(); }

  eprosima::fastdds::dds::DataReader& native() { return core_.native(); }

 private:
  // Declared before core_: constructed before the DDS reader exists, destroyed after it is gone.
  T buffer_{};
  std::function<void(const T&)> callback_;
  detail::ReaderCore core_;
};

}  // namespace rwbc::dds
