// The DDS domain blocks of the tests (tests/support/test_domain_block.hpp): a block is held by
// one process at a time, and a test's children see their parent's block.
#include <gtest/gtest.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "test_domain.hpp"

namespace rwbc::dds {
namespace {

constexpr const char* kChildEnv = "RWBC_DOMAIN_BLOCK_TEST_CHILD";

std::string LockFile(std::uint32_t block) {
  return (rwbc::test::DomainLockDir() / ("block-" + std::to_string(block) + ".lock")).string();
}

TEST(TestDomainBlock, TheBlockIsHeldAndHandedToChildren) {
  const std::uint32_t block = rwbc::test::DomainBlock();
  ASSERT_LT(block, rwbc::test::kDomainBlocks);
  EXPECT_EQ(test::TestDomain(3), 10U + 10U * block + 3U);
  EXPECT_EQ(rwbc::test::DomainBlock(), block) << "the same block on every call";

  const char* inherited = std::getenv(rwbc::test::kDomainBlockEnv);
  ASSERT_NE(inherited, nullptr) << "a test's children would not know its block";
  if (std::string(inherited) != std::to_string(block)) {
    GTEST_SKIP() << "started with " << rwbc::test::kDomainBlockEnv << "=" << inherited
                 << " (a parent's block): that block's lock is the parent's";
  }
  // Another open file description of the lock (another test process would have one) cannot
  // take it: flock() locks conflict between descriptions even within one process.
  const int fd = ::open(LockFile(block).c_str(), O_RDONLY);
  ASSERT_GE(fd, 0) << LockFile(block);
  EXPECT_EQ(::flock(fd, LOCK_EX | LOCK_NB), -1) << "block " << block << " is not locked";
  EXPECT_EQ(errno, EWOULDBLOCK);
  ::close(fd);

  // A second test process (this binary again, without the inherited variable) gets another
  // block while this process holds its own.
  char out_pattern[] = "/tmp/rwbc_domain_block_XXXXXX";
  const int out_fd = ::mkstemp(out_pattern);
  ASSERT_GE(out_fd, 0);
  ::close(out_fd);
  std::vector<std::string> env_storage{std::string(kChildEnv) + "=" + out_pattern};
  for (char** e = environ; *e != nullptr; ++e) {
    if (std::string(*e).rfind(std::string(rwbc::test::kDomainBlockEnv) + "=", 0) != 0) {
      env_storage.emplace_back(*e);
    }
  }
  std::vector<char*> envp;
  for (std::string& e : env_storage) envp.push_back(e.data());
  envp.push_back(nullptr);
  std::string filter = "--gtest_filter=TestDomainBlockChild.*";
  std::vector<char*> argv{filter.data(), filter.data(), nullptr};
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ::execve("/proc/self/exe", argv.data(), envp.data());
    ::_exit(127);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "child status " << status;
  std::ifstream in(out_pattern);
  long child_block = -1;
  in >> child_block;
  std::filesystem::remove(out_pattern);
  ASSERT_GE(child_block, 0) << "the child wrote no block";
  EXPECT_LT(child_block, static_cast<long>(rwbc::test::kDomainBlocks));
  EXPECT_NE(child_block, static_cast<long>(block)) << "a second process took this one's block";
}

// Only as the child of TheBlockIsHeldAndHandedToChildren: writes its block to the file named by
// the variable.
TEST(TestDomainBlockChild, WritesItsBlock) {
  const char* out = std::getenv(kChildEnv);
  if (out == nullptr) GTEST_SKIP() << "runs only as a child of TestDomainBlock";
  std::ofstream(out) << rwbc::test::DomainBlock() << "\n";
}

}  // namespace
}  // namespace rwbc::dds
