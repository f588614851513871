#pragma once
/// \file
/// Small helpers of the service's outgoing messages (internal to rwbc::service).

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <string>

namespace rwbc::service::internal {

/// CLOCK_REALTIME in nanoseconds: the stamp of the service's samples.
inline std::uint64_t RealtimeNs() {
  return static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                        std::chrono::system_clock::now().time_since_epoch())
                                        .count());
}

/// \p s cut to at most \p n characters (the IDL's bounded strings).
inline std::string Truncate(std::string s, std::size_t n) {
  if (s.size() > n) s.resize(n);
  return s;
}

/// A duration for a message: "0.2 s", not std::to_string's "0.200000 s".
inline std::string Seconds(double s) {
  char text[32];
  std::snprintf(text, sizeof text, "%g s", s);
  return text;
}

}  // namespace rwbc::service::internal
