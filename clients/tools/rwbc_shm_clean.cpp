// rwbc-shm-clean: removes the shared-memory files of Fast DDS processes that died without
// cleaning up (kill -9, crash): the data-sharing segments
// (rwbc::dds::RemoveDeadDataSharingSegments), through `fastdds shm clean` the shared-memory
// transport's zombie ports and segments, and the ports that neither removes
// (rwbc::dds::RemoveOrphanedTransportPorts).
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cerrno>
#include <chrono>
#include <cstdint>
#include <cstring>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include "rwbc/clients/common.hpp"
#include "rwbc/dds/shm_cleanup.hpp"

extern char** environ;

namespace {
constexpr const char* kTool = "rwbc-shm-clean";
constexpr int kExitRefused = 3;  // rwbc::clients::kExitFailed: decided nothing
using namespace rwbc::clients;

// Runs `fastdds shm clean`. \return its exit code, or -errno if it cannot be started.
int RunFastddsShmClean(bool quiet) {
  std::vector<std::string> args{"fastdds", "shm", "clean"};
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  if (quiet) posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
  pid_t pid = -1;
  const int rc = ::posix_spawnp(&pid, "fastdds", &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) return -rc;
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return -errno;
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}
// Runs one cleanup and lists what it removed; its removal errors set \p code.
// \return the exit code to stop with (it threw or refused), or nullopt to go on.
std::optional<int> RunCleanup(
    rwbc::dds::ShmCleanupReport (*cleanup)(const rwbc::dds::ShmCleanupOptions&),
    const rwbc::dds::ShmCleanupOptions& options, const std::string& refused_prefix, bool quiet,
    rwbc::dds::ShmCleanupReport& report, int& code) {
  try {
    report = cleanup(options);
  } catch (const std::exception& e) {
    return Fail(kTool, e.what());
  }
  if (!report.refused.empty()) {
    return Fail(kTool, refused_prefix + report.refused, kExitRefused);
  }
  if (!quiet) {
    for (const std::string& name : report.removed) {
      std::cout << (options.dry_run ? "would remove " : "removed ") << name << "\n";
    }
  }
  for (const std::string& error : report.errors) code = Fail(kTool, "could not remove " + error);
  return std::nullopt;
}

void PrintSegments(const rwbc::dds::ShmCleanupReport& report, bool dry_run) {
  std::cout << "data-sharing segments: " << report.removed.size()
            << (dry_run ? " of dead processes to remove, " : " of dead processes removed, ")
            << report.kept.size() << " kept (owner alive), " << report.not_ours.size()
            << " of dead processes of other users left" << std::endl;
  if (report.maps_complete) return;
  std::cout << "note: memory maps unreadable (not root, no CAP_SYS_PTRACE, or a process ptrace "
               "may not inspect):";
  for (const std::string& p : report.unreadable_maps) std::cout << " " << p;
  std::cout << "; only the pid rule applied, segments of dead container processes may be kept, "
               "and steps 3 and 4 keep what may be mapped"
            << std::endl;
}

// "N removed, M <kept> kept (mapped, or younger than ...)" of steps 3 and 4.
void PrintUnmapped(const char* what, const char* kept, const rwbc::dds::ShmCleanupReport& report,
                   const rwbc::dds::ShmCleanupOptions& options) {
  std::cout << what << ": " << report.removed.size()
            << (options.dry_run ? " files to remove, " : " files removed, ") << report.kept.size()
            << kept << " kept (mapped, or younger than " << options.unmapped_min_age.count() << " s"
            << (report.maps_complete ? "" : ", or memory maps unreadable") << ")" << std::endl;
}

// Step 2. \return the exit code to stop with, or nullopt to go on.
std::optional<int> CleanWithFastdds(const rwbc::dds::ShmCleanupOptions& options, bool quiet) {
  if (options.shm_dir != rwbc::dds::kShmDirectory) {
    // fastdds shm clean knows only the default directory.
    if (!quiet) std::cout << "fastdds shm clean skipped: --dir is not /dev/shm" << std::endl;
    return std::nullopt;
  }
  const int fastdds = RunFastddsShmClean(quiet);
  if (fastdds < 0) {
    return Fail(kTool, "could not run `fastdds shm clean` (" +
                           std::string(std::strerror(-fastdds)) +
                           "): install fastdds-tools or pass --no-fastdds; the zombie "
                           "fastrtps_* files of the shared-memory transport are still there");
  }
  if (fastdds != 0) {
    return Fail(kTool, "`fastdds shm clean` exited with " + std::to_string(fastdds));
  }
  return std::nullopt;
}

// Steps 1 to 4 (see the help). \return the exit code.
int Clean(const rwbc::dds::ShmCleanupOptions& options, bool quiet, bool no_fastdds) {
  int code = kExitOk;
  rwbc::dds::ShmCleanupReport report;
  if (const auto stop = RunCleanup(rwbc::dds::RemoveDeadDataSharingSegments, options,
                                   "nothing removed: ", quiet, report, code)) {
    return *stop;
  }
  if (!quiet) PrintSegments(report, options.dry_run);
  if (!options.dry_run && !no_fastdds) {
    if (const auto stop = CleanWithFastdds(options, quiet)) return *stop;
  }
  rwbc::dds::ShmCleanupReport ports;
  if (const auto stop = RunCleanup(rwbc::dds::RemoveOrphanedTransportPorts, options,
                                   "orphaned ports left: ", quiet, ports, code)) {
    return *stop;
  }
  if (!quiet)
    PrintUnmapped("orphaned transport ports", " ports without a lock file", ports, options);
  if (options.idle_domain) return code;  // a domain's ports only: no other file is looked at
  rwbc::dds::ShmCleanupReport rest;
  if (const auto stop = RunCleanup(rwbc::dds::RemoveUnmappedFastDdsFiles, options,
                                   "other files left: ", quiet, rest, code)) {
    return *stop;
  }
  if (!quiet) PrintUnmapped("other Fast DDS files", "", rest, options);
  return code;
}
}  // namespace

int main(int argc, char** argv) {
  rwbc::dds::ShmCleanupOptions options;
  std::string shm_dir = options.shm_dir.string();
  bool no_fastdds = false;
  bool quiet = false;

  CLI::App app{
      "rwbc-shm-clean: remove the /dev/shm files that Fast DDS processes killed with SIGKILL (or\n"
      "crashed) leave behind; safe while other DDS processes run.\n"
      "1. fast_datasharing_<GUID prefix>_<entity id> (data-sharing segments, which `fastdds shm\n"
      "   clean` does not remove): removed if no process on this host, in any pid namespace, has\n"
      "   the pid that the name encodes (its 16 low bits), or if no process maps it and it is\n"
      "   older than 10 s (needs every /proc/<pid>/maps readable: root); only this user's files\n"
      "   (root: all).\n"
      "   Run on the host: inside a container with its own pid namespace it refuses, since the\n"
      "   host's processes are invisible there (--assume-all-processes-visible overrides it for a\n"
      "   private /dev/shm).\n"
      "2. then `fastdds shm clean` (zombie fastrtps_* ports and segments), unless --no-fastdds.\n"
      "3. then fastrtps_port<N> files without a lock file (_el, _sl) that no process maps and\n"
      "   older than 10 s, with their sem.*_mutex: a peer killed while it had a live port open\n"
      "   leaves it behind when the port's owner closes it, and `fastdds shm clean` only looks\n"
      "   at ports with a lock file (needs every /proc/<pid>/maps readable: root; or\n"
      "   --idle-domain).\n"
      "4. then every other Fast DDS file of this user (fastrtps_*, sem.fastrtps_*,\n"
      "   fast_datasharing_*; not the _el/_sl lock files, held open rather than mapped) that no\n"
      "   process maps and older than 10 s (needs every /proc/<pid>/maps readable; not with\n"
      "   --idle-domain).\n"
      "Exit codes: 0 done (also when nothing was stale), 1 error (bad arguments, a file that "
      "could\n"
      "not be removed, fastdds failed or missing), 3 refused to decide (nothing removed).",
      kTool};
  app.add_flag("-n,--dry-run", options.dry_run,
               "only list the files that steps 1, 3 and 4 would remove (skips fastdds)");
  app.add_option("--dir", shm_dir, "directory of the shared-memory files")
      ->capture_default_str()
      ->check(CLI::ExistingDirectory);
  app.add_flag("--assume-all-processes-visible", options.assume_all_processes_visible,
               "decide even outside the initial pid namespace (only for a /dev/shm private to "
               "this pid namespace)");
  app.add_flag("--no-fastdds", no_fastdds, "do not run `fastdds shm clean` afterwards");
  double min_age_s = static_cast<double>(options.unmapped_min_age.count());
  app.add_option("--min-age", min_age_s,
                 "seconds: unmapped files younger than this are kept (one being set up is not "
                 "mapped yet); 0 only when no DDS process is starting on the ports concerned")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 86400.0));
  std::uint32_t domain = 0;
  CLI::Option* domain_option =
      app.add_option("--idle-domain", domain,
                     "no process uses this DDS domain any more (you stopped them all): step 3 "
                     "then looks only at its ports (7400 + 250 domain + 0..249), of any age and "
                     "even where some memory maps are unreadable")
          ->check(CLI::Range(0, 232));
  app.add_flag("-q,--quiet", quiet, "print errors only");
  if (auto code = ParseCommandLine(app, argc, argv)) return *code;
  options.shm_dir = shm_dir;
  options.unmapped_min_age = std::chrono::seconds(static_cast<std::int64_t>(min_age_s));
  if (domain_option->count() > 0) options.idle_domain = domain;

  return Clean(options, quiet, no_fastdds);
}
