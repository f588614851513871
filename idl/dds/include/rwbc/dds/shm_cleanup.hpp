#pragma once
// Removal of the data-sharing segments that Fast DDS 2.x leaves in /dev/shm when a process dies
// without deleting its entities (kill -9, crash). `fastdds shm clean` removes only the
// shared-memory transport's port and segment files, not these (Fast DDS issue #5308).
//
// Fast DDS names a data-sharing segment (a writer's payload pool, or a reader's notification
// segment) `fast_datasharing_<GUID prefix>_<entity id>`: the prefix as 12 two-digit hex bytes
// joined by '.', the entity id as 4 hex bytes without padding, e.g.
// `fast_datasharing_01.0f.78.fd.1f.0b.cf.ca.00.00.00.00_0.0.1.3`. In the prefix, bytes 0-1 are the
// vendor (01.0f, eProsima), 2-3 a host id, 4-5 the 16 low bits of the creating process's pid in
// little endian (getpid() in that process's own pid namespace; 1f.0b is pid 2847), 6-7 random,
// 8-11 the participant id. So a name tells the owner's pid modulo 65536, nothing more.

#include <sys/types.h>

#include <array>
#include <bitset>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace rwbc::dds {

/// Directory of Fast DDS's shared-memory files on Linux.
inline constexpr const char* kShmDirectory = "/dev/shm";

/// What the file name of a Fast DDS data-sharing segment says about the entity that created it.
struct DataSharingSegmentName {
  std::array<std::uint8_t, 12> guid_prefix{};  ///< GUID prefix of the entity's participant
  std::array<std::uint8_t, 4> entity_id{};     ///< entity id of the writer or reader
  /// 16 low bits of the creating process's pid, in that process's pid namespace.
  std::uint16_t pid_low16{0};
};

/// Decodes a data-sharing segment's file name (no directory).
/// \param file_name e.g. "fast_datasharing_01.0f.78.fd.1f.0b.cf.ca.00.00.00.00_0.0.1.3".
/// \return the decoded name, or nullopt for anything else: another prefix, a vendor other than
///   eProsima (01.0f), not exactly 12 + 4 bytes, uppercase or non-hex digits, a trailing suffix.
std::optional<DataSharingSegmentName> ParseDataSharingSegmentName(std::string_view file_name);

/// The processes this process can see, reduced to what a segment can be checked against:
/// - the 16 low bits of every pid of every visible process in every pid namespace it belongs to
///   (the `NSpid` line of /proc/<pid>/status), so that a process in a container, whose segment
///   names carry its container pid, counts as alive too;
/// - the data-sharing segments mapped by any visible process (/proc/<pid>/maps): a live owner
///   keeps its segment mapped for the life of the writer or reader that created it.
class VisibleProcesses {
 public:
  /// Reads \p proc_dir (normally "/proc").
  /// \throws std::runtime_error if \p proc_dir cannot be listed.
  static VisibleProcesses Scan(const std::filesystem::path& proc_dir = "/proc");

  /// Records one process.
  /// \param pids its pid in each pid namespace it belongs to (NSpid order: outermost first).
  void AddProcess(const std::vector<std::uint64_t>& pids);
  /// Records that some visible process maps the segment file \p file_name (a data-sharing
  /// segment or a transport port, TransportPortNumber).
  void AddMappedSegment(std::string_view file_name);
  /// Records that the memory map of some process (\p process: "pid (comm)", if known) could not
  /// be read (not root, another user's, or a process ptrace may not inspect).
  void MarkMapsIncomplete(std::string process = {});

  /// \return false only if no recorded process has a pid whose 16 low bits are \p pid_low16.
  [[nodiscard]] bool MayBeAlive(std::uint16_t pid_low16) const { return live_low16_[pid_low16]; }
  /// \return true if a recorded process maps \p file_name.
  [[nodiscard]] bool IsMapped(std::string_view file_name) const;

  /// \return how many processes were recorded.
  [[nodiscard]] std::size_t process_count() const { return process_count_; }

  /// \return false if some process's pid namespaces could not be read (kernel without `NSpid`):
  ///   processes in other pid namespaces may then be missed.
  [[nodiscard]] bool namespaces_known() const { return namespaces_known_; }
  /// \return true if the memory map of every recorded process was read.
  [[nodiscard]] bool maps_complete() const { return maps_complete_; }
  /// \return "pid (comm)" of each process whose memory map could not be read.
  [[nodiscard]] const std::vector<std::string>& unreadable_maps() const { return unreadable_maps_; }

 private:
  std::bitset<65536> live_low16_;
  std::vector<std::string> mapped_segments_;  // sorted, unique
  std::vector<std::string> unreadable_maps_;
  std::size_t process_count_{0};
  bool namespaces_known_{true};
  bool maps_complete_{true};
};

/// Whether the owner of a file in /dev/shm is known to be dead.
enum class SegmentOwner {
  kNotASegment,  ///< not a data-sharing segment name: never touched
  kMayBeAlive,   ///< neither rule below holds
  kDeadPid,      ///< no visible process has the encoded pid (mod 65536) in any pid namespace
  kUnmapped,     ///< old enough, and no process maps it although every memory map was read
};

/// The decision for one file name against a snapshot of the visible processes.
/// \param old_enough the file was created long enough ago that a live owner would have mapped it
///   by now (ShmCleanupOptions::unmapped_min_age); false disables the kUnmapped rule.
SegmentOwner ClassifySegment(std::string_view file_name, const VisibleProcesses& processes,
                             bool old_enough = false);

/// How RemoveDeadDataSharingSegments looks and what it may do.
struct ShmCleanupOptions {
  std::filesystem::path shm_dir{kShmDirectory};
  std::filesystem::path proc_dir{"/proc"};
  /// Only report what would be removed.
  bool dry_run{false};
  /// The kUnmapped rule applies to files created at least this long ago: Fast DDS maps a segment
  /// right after creating it, so a younger unmapped file may be one being set up.
  std::chrono::seconds unmapped_min_age{10};
  /// Decide even when this process is not in the host's initial pid namespace. Off by default:
  /// inside a container with its own pid namespace the host's processes are invisible, and with a
  /// /dev/shm shared with the host (`--ipc=host`) their live segments would look dead. Turn it on
  /// only where /dev/shm is private to the processes this one can see.
  bool assume_all_processes_visible{false};
  /// RemoveOrphanedTransportPorts only: the caller states that no process uses this DDS domain
  /// any more (a test, a robot run it has stopped). Then only the ports of that domain (Fast
  /// DDS's port numbers 7400 + 250 domain + 0..249) are considered, and without the age rule or
  /// the need for every memory map: a port without a lock file is removed unless a process
  /// whose map could be read maps it.
  std::optional<std::uint32_t> idle_domain;
};

/// What RemoveDeadDataSharingSegments did.
struct ShmCleanupReport {
  /// File names removed (dry run: that would have been removed), sorted.
  std::vector<std::string> removed;
  /// Data-sharing segments kept because their owner may be alive, sorted.
  std::vector<std::string> kept;
  /// Data-sharing segments of dead owners that belong to another user (left for root or that
  /// user: /dev/shm is sticky), sorted.
  std::vector<std::string> not_ours;
  /// "file: reason" for each removal that failed.
  std::vector<std::string> errors;
  /// Non-empty if nothing was decided at all, and why (e.g. not the initial pid namespace).
  std::string refused;
  /// Whether every process's memory map was read (else the kUnmapped rule was off).
  bool maps_complete{false};
  /// "pid (comm)" of each process whose memory map could not be read.
  std::vector<std::string> unreadable_maps;
};

/// Removes the data-sharing segments in \p options.shm_dir whose owning process is dead.
///
/// Conservative: only regular files whose name ParseDataSharingSegmentName decodes; only files of
/// this user (any user's as root); by default only from the initial pid namespace, where every
/// process on the host is visible; and only if the owner is dead by one of two rules
/// (ClassifySegment): no visible process, in any pid namespace, has a pid equal to the encoded one
/// modulo 65536; or the memory maps of all processes could be read (root), none maps the file and
/// it is older than unmapped_min_age. The second rule finds the segments of dead container
/// processes, whose small container pids are usually alive on the host as other processes. The
/// directory is listed before the processes are scanned, so a segment created during the call
/// belongs to a process the scan sees. A reader still mapping a removed segment keeps its mapping
/// (the name goes, the memory stays until unmapped). Does not touch `fastrtps_*` files: `fastdds
/// shm clean` handles those. \return what was removed, kept and refused. \throws std::runtime_error
/// if shm_dir or proc_dir cannot be listed.
ShmCleanupReport RemoveDeadDataSharingSegments(const ShmCleanupOptions& options = {});

/// \return the port number of a shared-memory transport port file name, `fastrtps_port<N>` (1-5
///   digits, N < 65536), or nullopt for anything else (its `_el`/`_sl` lock files, the
///   `sem.` mutex, segments).
std::optional<std::uint32_t> TransportPortNumber(std::string_view file_name);

/// Removes the shared-memory transport ports in \p options.shm_dir that no process owns or uses,
/// with their mutex (`sem.fastrtps_port<N>_mutex`): `fastrtps_port<N>` regular files that have
/// no lock file (`_el`, `_sl`: the owning listener's, which `fastdds shm clean` checks), that no
/// visible process maps, and that are older than unmapped_min_age. They are what `fastdds shm
/// clean` cannot see: a process killed while it held a live peer's port open leaves that port's
/// reference count up, so when the peer closes it the peer removes its lock file but not the
/// port (seen after every run of the kill-and-restart integration test, 52 KB each). Needs every
/// memory map readable (root), else keeps everything (report.maps_complete false), unless
/// options.idle_domain says that no process uses the port's domain; the same pid-namespace
/// rules as RemoveDeadDataSharingSegments. \return what was removed (ports and
/// mutexes) and kept (ports still in use or too young). \throws std::runtime_error if shm_dir or
/// proc_dir cannot be listed.
ShmCleanupReport RemoveOrphanedTransportPorts(const ShmCleanupOptions& options = {});

/// \return true for the name of a Fast DDS file in /dev/shm: `fast_datasharing_*`, `fastrtps_*`
///   (transport ports and segments, their lock files), `sem.fastrtps_*` (their mutexes).
bool IsFastDdsFileName(std::string_view file_name);

/// What is left after the cleanups above: every Fast DDS file (IsFastDdsFileName, but the lock
/// files `*_el`/`*_sl`, which are held open rather than mapped) of this user (root: any) that no
/// visible process maps and that is older than unmapped_min_age. Needs every memory map readable,
/// else keeps everything (report.maps_complete false, report.unreadable_maps says whose); the
/// same pid-namespace rules as RemoveDeadDataSharingSegments. \throws std::runtime_error if
/// shm_dir or proc_dir cannot be listed.
ShmCleanupReport RemoveUnmappedFastDdsFiles(const ShmCleanupOptions& options = {});

/// \return the names of the data-sharing segment files (regular files) in \p shm_dir whose name
///   encodes \p pid (its 16 low bits), sorted. For tests: which files a given child left behind.
std::vector<std::string> DataSharingSegmentsOfPid(
    pid_t pid, const std::filesystem::path& shm_dir = kShmDirectory);

/// \return true if this process is in the initial (host) pid namespace, read from
///   \p proc_dir/self/ns/pid (the kernel gives the initial namespace a fixed inode number).
bool InInitialPidNamespace(const std::filesystem::path& proc_dir = "/proc");

}  // namespace rwbc::dds
