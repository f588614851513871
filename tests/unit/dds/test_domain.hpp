#pragma once

#include <unistd.h>

#include <cstdint>
#include <string>

namespace rwbc::dds::test {

/// A DDS domain id for process \p pid: 10 + 10 * (pid mod 22) + offset, in 10..229.
/// Unicast discovery on 127.0.0.1 finds every participant of a domain on the host, so two test
/// processes (ctest -j, another engineer's run) must not share a domain; the pid spreads them over
/// 22 blocks of 10 ids and \p offset (0..9) separates the tests of one process.
inline std::uint32_t TestDomainOf(pid_t pid, std::uint32_t offset) {
  return 10U + 10U * (static_cast<std::uint32_t>(pid) % 22U) + (offset % 10U);
}
/// TestDomainOf() this process.
inline std::uint32_t TestDomain(std::uint32_t offset) { return TestDomainOf(::getpid(), offset); }

/// The loopback profile shipped in config/dds; tests always name it explicitly.
inline std::string LoopbackProfile() { return std::string(RWBC_CONFIG_DIR) + "/dds/loopback.xml"; }

/// The shared-memory variant, config/dds/loopback-shm.xml, and its participant profile (named,
/// because a process that loads both files has one process-wide default profile).
inline std::string LoopbackShmProfile() {
  return std::string(RWBC_CONFIG_DIR) + "/dds/loopback-shm.xml";
}
inline constexpr const char* kLoopbackShmProfileName = "rwbc_loopback_shm";

}  // namespace rwbc::dds::test
