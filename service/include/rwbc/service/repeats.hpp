#pragma once
/// \file
/// Recognising a request that a client wrote again.
///
/// rwbc-goal, rwbc-cmd and rwbc-gains write an unanswered request again, unchanged, until the
/// service answers: a reliable volatile reader that has not matched the writer yet drops a sample
/// written right after the writer matched it (the writer sees the match first), for good. The
/// service must then answer a repeat instead of executing it again: a repeated TcpGoal would
/// preempt itself and restart its trajectory, a repeated HOLD would abort a goal sent since.
///
/// The IDL has no client identity (and rwbc::dds::Reader hands over no SampleInfo, so no writer
/// GUID): a repeat is recognised by its id plus a key over the sample's content, header.stamp_ns
/// included and header.seq left out. Our clients write the very same sample again; a client
/// that restarts and numbers its goals from 1 again sends a new stamp, so its "goal 1" is a new
/// goal and is executed. Two clients that send the same id, stamp and content are one request.

#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "rwbc.h"  // generated from idl/rwbc.idl

namespace rwbc::service {

/// 64-bit FNV-1a over the fields fed to it (doubles by their bit pattern, strings with their
/// length so that ("ab", "c") and ("a", "bc") differ).
class ContentHash {
 public:
  ContentHash& Add(std::uint64_t v) {
    for (int i = 0; i < 8; ++i) Byte(static_cast<std::uint8_t>(v >> (8 * i)));
    return *this;
  }
  ContentHash& Add(double v) { return Add(std::bit_cast<std::uint64_t>(v)); }
  ContentHash& Add(bool v) { return Add(static_cast<std::uint64_t>(v ? 1 : 0)); }
  ContentHash& Add(std::string_view s) {
    Add(static_cast<std::uint64_t>(s.size()));
    for (char c : s) Byte(static_cast<std::uint8_t>(c));
    return *this;
  }
  ContentHash& Add(const rwbc::Vector3& v) { return Add(v.x()).Add(v.y()).Add(v.z()); }
  ContentHash& Add(const rwbc::Pose& p) {
    const rwbc::Quaternion& q = p.orientation();
    return Add(p.position_m()).Add(q.x()).Add(q.y()).Add(q.z()).Add(q.w());
  }
  [[nodiscard]] std::uint64_t value() const { return h_; }

 private:
  void Byte(std::uint8_t b) {
    h_ ^= b;
    h_ *= 0x100000001b3ULL;
  }
  std::uint64_t h_{0xcbf29ce484222325ULL};
};

/// \return the repeat key of \p g: every field but header.seq (goal_id included). Allocation-free.
inline std::uint64_t RepeatKey(const rwbc::TcpGoal& g) {
  ContentHash h;
  h.Add(g.header().stamp_ns()).Add(g.goal_id()).Add(std::string_view(g.tcp_name().c_str()));
  h.Add(g.target_pose()).Add(std::string_view(g.reference_frame().c_str()));
  h.Add(g.duration_s()).Add(static_cast<std::uint64_t>(g.interpolation()));
  return h.value();
}

/// \return the repeat key of \p g: every field but header.seq. Allocation-free.
inline std::uint64_t RepeatKey(const rwbc::PostureGoal& g) {
  ContentHash h;
  h.Add(g.header().stamp_ns()).Add(g.goal_id());
  h.Add(g.use_torso_pose()).Add(g.torso_pose());
  h.Add(g.use_base_pose()).Add(g.base_pose().x_m()).Add(g.base_pose().y_m());
  h.Add(g.base_pose().theta_rad());
  h.Add(static_cast<std::uint64_t>(g.joint_names().size()));
  for (const rwbc::Name& n : g.joint_names()) h.Add(std::string_view(n.c_str()));
  h.Add(static_cast<std::uint64_t>(g.joint_positions_rad().size()));
  for (double q : g.joint_positions_rad()) h.Add(q);
  h.Add(g.use_gaze_point()).Add(g.gaze_point_m());
  h.Add(g.duration_s()).Add(static_cast<std::uint64_t>(g.interpolation()));
  return h.value();
}

/// \return the repeat key of \p c: every field but header.seq. Allocation-free.
inline std::uint64_t RepeatKey(const rwbc::ServiceCommand& c) {
  ContentHash h;
  h.Add(c.header().stamp_ns()).Add(c.request_id()).Add(static_cast<std::uint64_t>(c.command()));
  h.Add(std::string_view(c.task_name().c_str()));
  return h.value();
}

/// \return the repeat key of \p u: every field but header.seq. Allocation-free.
inline std::uint64_t RepeatKey(const rwbc::GainUpdate& u) {
  ContentHash h;
  h.Add(u.header().stamp_ns()).Add(u.request_id()).Add(u.ramp_time_s());
  h.Add(static_cast<std::uint64_t>(u.parameters().size()));
  for (const rwbc::Parameter& p : u.parameters()) {
    h.Add(std::string_view(p.name().c_str())).Add(static_cast<std::uint64_t>(p.values().size()));
    for (double v : p.values()) h.Add(v);
  }
  return h.value();
}

/// The answers to the last \p N requests, by (id, repeat key); the oldest is forgotten first.
/// Fixed size: Find and Remember never allocate (given an \p Answer that does not, e.g.
/// rwbc::GoalStatus, whose strings are fixed_string).
template <class Answer, std::size_t N>
class RecentRequests {
 public:
  /// \return the answer remembered for (\p id, \p key), or nullptr. The newest match wins.
  Answer* Find(std::uint64_t id, std::uint64_t key) {
    for (std::size_t i = 0; i < N; ++i) {
      Entry& e = entries_[(next_ + N - 1 - i) % N];
      if (e.used && e.id == id && e.key == key) return &e.answer;
    }
    return nullptr;
  }

  /// Remembers \p answer for (\p id, \p key) in place of the oldest entry. \return the stored
  /// answer (valid until N more requests are remembered).
  Answer& Remember(std::uint64_t id, std::uint64_t key, const Answer& answer) {
    Entry& e = entries_[next_];
    next_ = (next_ + 1) % N;
    e.used = true;
    e.id = id;
    e.key = key;
    e.answer = answer;
    return e.answer;
  }

 private:
  struct Entry {
    bool used{false};
    std::uint64_t id{0};
    std::uint64_t key{0};
    Answer answer{};
  };
  std::array<Entry, N> entries_{};
  std::size_t next_{0};
};

}  // namespace rwbc::service
