#pragma once

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <thread>

namespace rwbc::test {

/// Number of blocks of ten DDS domain ids the tests share out: ids 10 + 10 b .. 19 + 10 b.
inline constexpr std::uint32_t kDomainBlocks = 22;

/// Environment variable through which a test hands its block to the processes it starts.
inline constexpr const char* kDomainBlockEnv = "RWBC_TEST_DOMAIN_BLOCK";

/// Where the blocks' lock files are: `<tmp>/rwbc-test-domains`, with /tmp if TMPDIR names no
/// directory (rather than the working directory).
inline std::filesystem::path DomainLockDir() {
  std::error_code ec;
  std::filesystem::path tmp = std::filesystem::temp_directory_path(ec);
  if (ec) tmp = "/tmp";
  return tmp / "rwbc-test-domains";
}

/// The block of DDS domain ids this test process holds, the same on every call.
///
/// Unicast discovery on 127.0.0.1 finds every participant of a domain on the host, so two test
/// processes running at once (ctest -j, another engineer's run) must not share a domain: a
/// reader of one would take the other's samples. A block is held with an exclusive flock() on
/// `<tmp>/rwbc-test-domains/block-<b>.lock`, from the first call until the process and every
/// child that inherited the descriptor have exited (the kernel releases it, also after kill -9).
/// The search starts at pid mod 22 and takes the first free block; the client tests' driver
/// (tests/integration/clients/client_tests.py) takes its blocks from the same files.
///
/// A process started with `RWBC_TEST_DOMAIN_BLOCK` set uses that block without locking it: a
/// test sets it when it takes its block, so the test programs it starts share their parent's
/// block (and the parent's lock keeps it theirs).
///
/// If every block is held for two minutes, or the lock files cannot be opened, the block is
/// pid mod 22 (the old spread, collisions possible), with a line on stderr saying so.
inline std::uint32_t DomainBlock() {
  static const std::uint32_t block = [] {
    if (const char* inherited = std::getenv(kDomainBlockEnv); inherited != nullptr) {
      char* end = nullptr;
      const unsigned long b = std::strtoul(inherited, &end, 10);
      if (end != inherited && *end == '\0' && b < kDomainBlocks) {
        return static_cast<std::uint32_t>(b);
      }
      std::fprintf(stderr, "%s=\"%s\": not a block 0..%u, ignored\n", kDomainBlockEnv, inherited,
                   kDomainBlocks - 1);
    }
    const auto pid = static_cast<std::uint32_t>(::getpid());
    const std::filesystem::path dir = DomainLockDir();
    std::error_code ec;
    if (std::filesystem::create_directories(dir, ec)) {
      ::chmod(dir.c_str(), 01777);  // any user's tests share the blocks
    }
    bool opened_any = false;
    const auto give_up = std::chrono::steady_clock::now() + std::chrono::minutes(2);
    do {
      for (std::uint32_t i = 0; i < kDomainBlocks; ++i) {
        const std::uint32_t b = (pid + i) % kDomainBlocks;
        const std::string file = (dir / ("block-" + std::to_string(b) + ".lock")).string();
        // Not O_CLOEXEC: a child the test leaves running keeps the block held while it lives.
        int fd = ::open(file.c_str(), O_RDWR | O_CREAT, 0666);
        if (fd < 0) fd = ::open(file.c_str(), O_RDONLY);
        if (fd < 0) continue;
        opened_any = true;
        if (::flock(fd, LOCK_EX | LOCK_NB) == 0) {
          ::setenv(kDomainBlockEnv, std::to_string(b).c_str(), 1);
          return b;  // fd stays open: the lock lasts as long as the process
        }
        ::close(fd);
      }
      if (!opened_any) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    } while (std::chrono::steady_clock::now() < give_up);
    std::fprintf(stderr,
                 "rwbc test: no DDS domain block free or lockable in %s; using pid mod %u, which "
                 "another test may share\n",
                 dir.c_str(), kDomainBlocks);
    return pid % kDomainBlocks;
  }();
  return block;
}

/// A DDS domain id of this test process: 10 + 10 * DomainBlock() + offset, in 10..229; \p offset
/// (0..9) separates the tests of one process.
inline std::uint32_t TestDomain(std::uint32_t offset) {
  return 10U + 10U * DomainBlock() + (offset % 10U);
}

}  // namespace rwbc::test
