#pragma once
// A child process for integration tests: started with execv, stdout/stderr captured in files,
// stopped (SIGTERM, then SIGKILL) and reaped in every path (destructor), shared memory of a
// killed child cleaned, none left by a child that stopped cleanly (checked).
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "rwbc/dds/shm_cleanup.hpp"
#include "test_domain_block.hpp"

namespace rwbc::test {

/// A DDS domain id for one test, in 10..229: from the block of ids this test process holds alone
/// among the tests on this host (test_domain_block.hpp), plus \p offset (0..9).
inline std::uint32_t IntegrationDomain(std::uint32_t offset) { return TestDomain(offset); }

inline std::string LoopbackProfile() { return std::string(RWBC_CONFIG_DIR) + "/dds/loopback.xml"; }
/// The shared-memory variant of the loopback profile (for the tests of shared-memory cleanup).
inline std::string LoopbackShmProfile() {
  return std::string(RWBC_CONFIG_DIR) + "/dds/loopback-shm.xml";
}

/// A fresh directory under the system temp dir, removed with the object.
class TempDir {
 public:
  TempDir() {
    std::string pattern =
        (std::filesystem::temp_directory_path() / "rwbc_integration_XXXXXX").string();
    if (::mkdtemp(pattern.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
    path_ = pattern;
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  TempDir(TempDir&&) = delete;
  TempDir& operator=(TempDir&&) = delete;
  [[nodiscard]] std::string File(const std::string& name) const { return (path_ / name).string(); }
  /// Writes \p text to \p name. \return its path.
  std::string Write(const std::string& name, const std::string& text) const {
    std::ofstream(File(name)) << text;
    return File(name);
  }

 private:
  std::filesystem::path path_;
};

inline std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// \return the "key value" lines of an rwbc-plant --stats-file.
inline std::map<std::string, double> ReadStats(const std::string& path) {
  std::map<std::string, double> stats;
  std::istringstream in(ReadFile(path));
  std::string key;
  double value = 0.0;
  while (in >> key >> value) stats[key] = value;
  return stats;
}

/// Removes the shared-memory files of dead processes (what `rwbc-shm-clean` does): their
/// data-sharing segments (rwbc::dds::RemoveDeadDataSharingSegments), the shared-memory
/// transport's zombie files (`fastdds shm clean`), then its orphaned ports
/// (rwbc::dds::RemoveOrphanedTransportPorts). Safe while other tests run.
/// \return failure if the cleanup refused, a removal failed or `fastdds shm clean` failed.
inline ::testing::AssertionResult CleanSharedMemoryOfDeadProcesses() {
  const rwbc::dds::ShmCleanupReport r = rwbc::dds::RemoveDeadDataSharingSegments();
  if (!r.refused.empty()) return ::testing::AssertionFailure() << r.refused;
  if (!r.errors.empty()) {
    return ::testing::AssertionFailure() << ::testing::PrintToString(r.errors);
  }
  const int rc = std::system("fastdds shm clean > /dev/null 2>&1");
  if (rc != 0) return ::testing::AssertionFailure() << "fastdds shm clean returned " << rc;
  const rwbc::dds::ShmCleanupReport ports = rwbc::dds::RemoveOrphanedTransportPorts();
  if (!ports.refused.empty()) return ::testing::AssertionFailure() << ports.refused;
  if (!ports.errors.empty()) {
    return ::testing::AssertionFailure() << ::testing::PrintToString(ports.errors);
  }
  return ::testing::AssertionSuccess();
}

/// Removes, when this process exits, the shared-memory transport ports of \p domain that lost
/// their lock file (rwbc::dds::RemoveOrphanedTransportPorts with idle_domain): a child killed
/// with SIGKILL held the ports of its peers open, this process's among them, so those stay
/// behind when their owners close them, and this process closes its own only at exit. Call it
/// before this process first uses DDS: the handler then runs after Fast DDS's static objects
/// are destroyed. By then every process of \p domain must have stopped (the children are
/// stopped with their test), as each test has a domain of its own.
inline void CleanOrphanedPortsAtExit(std::uint32_t domain) {
  static std::mutex mutex;
  static std::vector<std::uint32_t> domains;
  const std::lock_guard<std::mutex> lock(mutex);
  if (domains.empty()) {
    std::atexit([] {
      for (const std::uint32_t d : domains) {
        rwbc::dds::ShmCleanupOptions options;
        options.idle_domain = d;
        try {
          (void)rwbc::dds::RemoveOrphanedTransportPorts(options);
        } catch (const std::exception&) {  // at exit: nothing to report to
        }
      }
    });
  }
  domains.push_back(domain);
}

/// \return success if no data-sharing segment named with \p pid is in /dev/shm.
/// \warning Call only after the process has been reaped, before its pid can be reused.
inline ::testing::AssertionResult NoDataSharingSegmentsOf(pid_t pid) {
  const std::vector<std::string> left = rwbc::dds::DataSharingSegmentsOfPid(pid);
  if (left.empty()) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << left.size() << " data-sharing segment(s) of pid " << pid
                                       << " in /dev/shm: " << ::testing::PrintToString(left);
}

/// After a child was killed with SIGKILL and reaped: cleans the shared memory of dead processes
/// and checks that no data-sharing segment of \p pid is left.
inline ::testing::AssertionResult CleanSharedMemoryAfterKill(pid_t pid) {
  if (::testing::AssertionResult r = CleanSharedMemoryOfDeadProcesses(); !r) return r;
  return NoDataSharingSegmentsOf(pid);
}

/// A started child. Not copyable. The destructor stops a child still running (SIGTERM, then
/// SIGKILL after a grace period) and reaps it; a child that had to be killed gets the shared
/// memory of dead processes cleaned; a child that exited with 0 must have left no data-sharing
/// segment (a test failure otherwise: it did not delete its DDS entities).
class ChildProcess {
 public:
  /// Starts \p exe with \p args; FASTRTPS_DEFAULT_PROFILES_FILE = \p profile (the loopback
  /// profile unless named); stdout and stderr go to \p out_file and \p err_file.
  ChildProcess(const std::string& exe, const std::vector<std::string>& args,
               const std::string& out_file, const std::string& err_file,
               const std::string& profile = LoopbackProfile()) {
    std::vector<std::string> argv_storage{exe};
    argv_storage.insert(argv_storage.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (std::string& a : argv_storage) argv.push_back(a.data());
    argv.push_back(nullptr);
    // The environment is built before fork(): this process runs DDS threads, so the child may
    // call only async-signal-safe functions (no setenv, no malloc) until execve.
    const std::string profile_var = "FASTRTPS_DEFAULT_PROFILES_FILE=";
    std::vector<std::string> env_storage{profile_var + profile};
    for (char** e = environ; *e != nullptr; ++e) {
      if (std::string_view(*e).substr(0, profile_var.size()) != profile_var) {
        env_storage.emplace_back(*e);
      }
    }
    std::vector<char*> envp;
    for (std::string& e : env_storage) envp.push_back(e.data());
    envp.push_back(nullptr);
    const pid_t parent = ::getpid();
    pid_ = ::fork();
    if (pid_ < 0) throw std::runtime_error("fork failed");
    if (pid_ == 0) {
      // A test killed by ctest's timeout runs no destructor: the child must not outlive it (an
      // orphaned lock-step plant once grew to 16.7 GB and swapped the machine).
      ::prctl(PR_SET_PDEATHSIG, SIGTERM);
      if (::getppid() != parent) ::_exit(127);  // the parent died before prctl
      const int out = ::open(out_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      const int err = ::open(err_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (out >= 0) ::dup2(out, STDOUT_FILENO);
      if (err >= 0) ::dup2(err, STDERR_FILENO);
      ::execve(exe.c_str(), argv.data(), envp.data());
      ::_exit(127);
    }
  }
  ~ChildProcess() {
    if (pid_ <= 0) return;
    if (running()) {
      ::kill(pid_, SIGTERM);
      if (!Wait(kStopGrace).has_value()) {
        ADD_FAILURE() << "child " << pid_ << " did not exit within "
                      << std::chrono::duration<double>(kStopGrace).count()
                      << " s of SIGTERM: killed";
        ::kill(pid_, SIGKILL);
        Wait(kStopGrace);
      }
    }
    if (!exit_status_.has_value()) return;  // not reaped: its pid may still be in use
    if (signaled_ || *exit_status_ != 0) {
      // A Fast DDS process that was killed (here or by the test) leaves its /dev/shm files;
      // this removes those of dead processes only.
      EXPECT_TRUE(CleanSharedMemoryOfDeadProcesses());
    } else {
      EXPECT_TRUE(NoDataSharingSegmentsOf(pid_)) << "child " << pid_ << " exited with 0";
    }
  }
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;
  ChildProcess(ChildProcess&&) = delete;
  ChildProcess& operator=(ChildProcess&&) = delete;

  [[nodiscard]] bool running() const { return pid_ > 0 && !exit_status_.has_value(); }
  [[nodiscard]] pid_t pid() const { return pid_; }

  /// Sends \p signal (e.g. SIGTERM).
  void Signal(int signal) const {
    if (running()) ::kill(pid_, signal);
  }

  /// Waits up to \p timeout for the child to end.
  /// \return its exit code (128 + n if killed by signal n), or nullopt on timeout.
  std::optional<int> Wait(std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (!exit_status_.has_value()) {
      int status = 0;
      const pid_t r = ::waitpid(pid_, &status, WNOHANG);
      if (r == pid_) {
        exit_status_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
        signaled_ = WIFSIGNALED(status);
        break;
      }
      if (std::chrono::steady_clock::now() > deadline) return std::nullopt;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));  // polling a condition
    }
    return exit_status_;
  }

 private:
  static constexpr std::chrono::seconds kStopGrace{20};
  pid_t pid_{-1};
  std::optional<int> exit_status_;
  bool signaled_{false};
};

}  // namespace rwbc::test
