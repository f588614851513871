#pragma once
// A child process for integration tests: started with execv, stdout/stderr captured in files,
// killed and reaped in every path (destructor), shared memory of a killed child cleaned.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace rwbc::test {

/// A DDS domain id for one test: pid-spread like tests/unit/dds/test_domain.hpp, in 10..229.
inline std::uint32_t IntegrationDomain(std::uint32_t offset) {
  return 10U + 10U * (static_cast<std::uint32_t>(::getpid()) % 22U) + (offset % 10U);
}

inline std::string LoopbackProfile() { return std::string(RWBC_CONFIG_DIR) + "/dds/loopback.xml"; }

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

/// A started child. Not copyable; the destructor kills (SIGKILL) and reaps a child still running
/// and then removes the shared-memory files of dead processes (`fastdds shm clean`).
class ChildProcess {
 public:
  /// Starts \p exe with \p args; FASTRTPS_DEFAULT_PROFILES_FILE = the loopback profile;
  /// stdout and stderr go to \p out_file and \p err_file.
  ChildProcess(const std::string& exe, const std::vector<std::string>& args,
               const std::string& out_file, const std::string& err_file) {
    std::vector<std::string> argv_storage{exe};
    argv_storage.insert(argv_storage.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (std::string& a : argv_storage) argv.push_back(a.data());
    argv.push_back(nullptr);
    const std::string profile = LoopbackProfile();
    pid_ = ::fork();
    if (pid_ < 0) throw std::runtime_error("fork failed");
    if (pid_ == 0) {
      const int out = ::open(out_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      const int err = ::open(err_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (out >= 0) ::dup2(out, STDOUT_FILENO);
      if (err >= 0) ::dup2(err, STDERR_FILENO);
      ::setenv("FASTRTPS_DEFAULT_PROFILES_FILE", profile.c_str(), 1);
      ::execv(exe.c_str(), argv.data());
      ::_exit(127);
    }
  }
  ~ChildProcess() {
    if (running()) {
      ::kill(pid_, SIGKILL);
      int status = 0;
      ::waitpid(pid_, &status, 0);
      // A SIGKILLed Fast DDS process leaves its /dev/shm files; this removes those of dead
      // processes only.
      [[maybe_unused]] const int rc = std::system("fastdds shm clean > /dev/null 2>&1");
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
        break;
      }
      if (std::chrono::steady_clock::now() > deadline) return std::nullopt;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));  // polling a condition
    }
    return exit_status_;
  }

 private:
  pid_t pid_{-1};
  std::optional<int> exit_status_;
};

}  // namespace rwbc::test
