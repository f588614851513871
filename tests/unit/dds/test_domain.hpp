#pragma once

#include <cstdint>
#include <string>

#include "test_domain_block.hpp"

namespace rwbc::dds::test {

/// A DDS domain id of this test process (10..229), from the block of ids it holds alone among
/// the tests on this host (tests/support/test_domain_block.hpp); \p offset (0..9) separates the
/// tests of one process.
using rwbc::test::TestDomain;

/// The loopback profile shipped in config/dds; tests always name it explicitly.
inline std::string LoopbackProfile() { return std::string(RWBC_CONFIG_DIR) + "/dds/loopback.xml"; }

/// The shared-memory variant, config/dds/loopback-shm.xml, and its participant profile (named,
/// because a process that loads both files has one process-wide default profile).
inline std::string LoopbackShmProfile() {
  return std::string(RWBC_CONFIG_DIR) + "/dds/loopback-shm.xml";
}
inline constexpr const char* kLoopbackShmProfileName = "rwbc_loopback_shm";

}  // namespace rwbc::dds::test
