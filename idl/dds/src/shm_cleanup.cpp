#include "rwbc/dds/shm_cleanup.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <ctime>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <system_error>

namespace rwbc::dds {

namespace {

constexpr std::string_view kSegmentPrefix = "fast_datasharing_";
constexpr std::string_view kPortPrefix = "fastrtps_port";
// Fast DDS's default port numbering (RTPS PB = 7400, DG = 250): a domain's ports.
constexpr std::uint32_t kPortBase = 7400;
constexpr std::uint32_t kDomainGain = 250;
constexpr std::uint8_t kVendorEprosima0 = 0x01;
constexpr std::uint8_t kVendorEprosima1 = 0x0f;
// PROC_PID_INIT_INO in the kernel's include/linux/proc_ns.h: the inode number of the initial
// pid namespace, fixed since Linux 3.8.
constexpr ino_t kInitialPidNamespaceInode = 0xEFFFFFFCU;

int HexDigit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;  // Fast DDS prints lowercase only
}

// Reads one byte of \p digits hex digits (Fast DDS's GUID prefix: always 2, zero-padded) or, with
// \p digits 0, of 1-2 digits without a leading zero (its entity id: no padding). Advances \p s.
bool TakeHexByte(std::string_view& s, std::size_t digits, std::uint8_t& out) {
  std::size_t n = 0;
  int value = 0;
  while (n < s.size() && n < 2 && HexDigit(s[n]) >= 0) {
    value = value * 16 + HexDigit(s[n]);
    ++n;
  }
  if (n == 0) return false;
  if (digits != 0 && n != digits) return false;
  if (digits == 0 && n == 2 && s[0] == '0') return false;
  out = static_cast<std::uint8_t>(value);
  s.remove_prefix(n);
  return true;
}

template <std::size_t N>
bool TakeDottedBytes(std::string_view& s, std::size_t digits, std::array<std::uint8_t, N>& out) {
  for (std::size_t i = 0; i < N; ++i) {
    if (i > 0) {
      if (s.empty() || s.front() != '.') return false;
      s.remove_prefix(1);
    }
    if (!TakeHexByte(s, digits, out[i])) return false;
  }
  return true;
}

std::string ErrnoText(int error) { return std::strerror(error); }

struct Candidate {
  std::string name;
  DataSharingSegmentName decoded;
  uid_t owner{0};
  std::int64_t ctime_s{0};  // inode change time: creation, for a segment Fast DDS never renames
};

// An entry of the shared-memory directory.
struct ShmFile {
  std::string name;
  bool regular{false};  // a regular file (not a link, a directory, gone meanwhile)
  uid_t owner{0};
  std::int64_t ctime_s{0};  // inode change time: creation, for a file Fast DDS never renames
};

// Every entry of \p dir, sorted by name. \throws std::runtime_error if it cannot be listed.
std::vector<ShmFile> ListShmDir(const std::filesystem::path& dir) {
  std::vector<ShmFile> out;
  std::error_code ec;
  std::filesystem::directory_iterator it(dir, ec);
  if (ec) {
    throw std::runtime_error("rwbc::dds: cannot list '" + dir.string() + "': " + ec.message());
  }
  for (const std::filesystem::directory_entry& entry : it) {
    ShmFile f;
    f.name = entry.path().filename().string();
    struct stat st {};
    if (::lstat(entry.path().c_str(), &st) == 0 && S_ISREG(st.st_mode)) {
      f.regular = true;
      f.owner = st.st_uid;
      f.ctime_s = static_cast<std::int64_t>(st.st_ctime);
    }
    out.push_back(std::move(f));
  }
  std::sort(out.begin(), out.end(),
            [](const ShmFile& a, const ShmFile& b) { return a.name < b.name; });
  return out;
}

// The regular files in \p dir whose names decode as data-sharing segments.
std::vector<Candidate> ListSegments(const std::filesystem::path& dir) {
  std::vector<Candidate> out;
  for (ShmFile& f : ListShmDir(dir)) {
    const std::optional<DataSharingSegmentName> decoded = ParseDataSharingSegmentName(f.name);
    if (decoded && f.regular) out.push_back({std::move(f.name), *decoded, f.owner, f.ctime_s});
  }
  return out;
}

// "<pid> (<comm>)" of the process whose /proc entry is \p dir.
std::string ProcessLabel(const std::filesystem::path& dir) {
  std::string comm;
  std::getline(std::ifstream(dir / "comm"), comm);
  return dir.filename().string() + " (" + (comm.empty() ? "?" : comm) + ")";
}

// Records the Fast DDS files (IsFastDdsFileName) that \p maps (a /proc/<pid>/maps file) lists.
void ReadMappedSegments(const std::filesystem::path& maps, VisibleProcesses& out) {
  errno = 0;
  std::ifstream in(maps);
  if (!in) {
    // ENOENT/ESRCH: the process has gone since the listing. Anything else (EACCES: another
    // user's process and we are not root): its mappings are unknown.
    if (errno != ENOENT && errno != ESRCH) out.MarkMapsIncomplete(ProcessLabel(maps.parent_path()));
    return;
  }
  std::string line;
  while (std::getline(in, line)) {
    const std::size_t slash = line.rfind('/');
    if (slash == std::string::npos) continue;
    std::string_view name = std::string_view(line).substr(slash + 1);
    if (const std::size_t sp = name.find(' '); sp != std::string_view::npos) {
      name = name.substr(0, sp);  // " (deleted)"
    }
    if (IsFastDdsFileName(name)) out.AddMappedSegment(name);
  }
  if (in.bad()) out.MarkMapsIncomplete(ProcessLabel(maps.parent_path()));
}

bool AllDigits(std::string_view s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
}

}  // namespace

bool IsFastDdsFileName(std::string_view file_name) {
  for (const std::string_view prefix :
       {kSegmentPrefix, std::string_view("fastrtps_"), std::string_view("sem.fastrtps_")}) {
    if (file_name.substr(0, prefix.size()) == prefix && file_name.size() > prefix.size()) {
      return true;
    }
  }
  return false;
}

void VisibleProcesses::MarkMapsIncomplete(std::string process) {
  maps_complete_ = false;
  if (!process.empty()) unreadable_maps_.push_back(std::move(process));
}

std::optional<DataSharingSegmentName> ParseDataSharingSegmentName(std::string_view file_name) {
  if (file_name.substr(0, kSegmentPrefix.size()) != kSegmentPrefix) return std::nullopt;
  std::string_view s = file_name.substr(kSegmentPrefix.size());
  DataSharingSegmentName out;
  if (!TakeDottedBytes(s, 2, out.guid_prefix)) return std::nullopt;
  if (s.empty() || s.front() != '_') return std::nullopt;
  s.remove_prefix(1);
  if (!TakeDottedBytes(s, 0, out.entity_id)) return std::nullopt;
  if (!s.empty()) return std::nullopt;
  if (out.guid_prefix[0] != kVendorEprosima0 || out.guid_prefix[1] != kVendorEprosima1) {
    return std::nullopt;
  }
  out.pid_low16 = static_cast<std::uint16_t>(out.guid_prefix[4] | (out.guid_prefix[5] << 8));
  return out;
}

VisibleProcesses VisibleProcesses::Scan(const std::filesystem::path& proc_dir) {
  VisibleProcesses out;
  std::error_code ec;
  std::filesystem::directory_iterator it(proc_dir, ec);
  if (ec) {
    throw std::runtime_error("rwbc::dds: cannot list '" + proc_dir.string() + "': " + ec.message());
  }
  for (const std::filesystem::directory_entry& entry : it) {
    const std::string name = entry.path().filename().string();
    if (!AllDigits(name)) continue;
    const std::uint64_t pid = std::stoull(name);
    std::ifstream status(entry.path() / "status");
    if (!status) {
      // Gone since the listing, or unreadable: record the pid we know, conservatively.
      out.AddProcess({pid});
      continue;
    }
    std::vector<std::uint64_t> pids;
    std::string line;
    bool have_nspid = false;
    while (std::getline(status, line)) {
      if (line.rfind("NSpid:", 0) != 0) continue;
      have_nspid = true;
      std::istringstream values(line.substr(6));
      std::uint64_t v = 0;
      while (values >> v) pids.push_back(v);
      break;
    }
    if (!have_nspid) out.namespaces_known_ = false;
    if (std::find(pids.begin(), pids.end(), pid) == pids.end()) pids.push_back(pid);
    out.AddProcess(pids);
    ReadMappedSegments(entry.path() / "maps", out);
  }
  return out;
}

void VisibleProcesses::AddProcess(const std::vector<std::uint64_t>& pids) {
  for (const std::uint64_t pid : pids) live_low16_.set(static_cast<std::size_t>(pid & 0xFFFFU));
  ++process_count_;
}

void VisibleProcesses::AddMappedSegment(std::string_view file_name) {
  const auto it = std::lower_bound(mapped_segments_.begin(), mapped_segments_.end(), file_name);
  if (it == mapped_segments_.end() || *it != file_name) mapped_segments_.emplace(it, file_name);
}

bool VisibleProcesses::IsMapped(std::string_view file_name) const {
  return std::binary_search(mapped_segments_.begin(), mapped_segments_.end(), file_name);
}

SegmentOwner ClassifySegment(std::string_view file_name, const VisibleProcesses& processes,
                             bool old_enough) {
  const std::optional<DataSharingSegmentName> decoded = ParseDataSharingSegmentName(file_name);
  if (!decoded) return SegmentOwner::kNotASegment;
  if (!processes.MayBeAlive(decoded->pid_low16)) return SegmentOwner::kDeadPid;
  if (old_enough && processes.maps_complete() && !processes.IsMapped(file_name)) {
    return SegmentOwner::kUnmapped;
  }
  return SegmentOwner::kMayBeAlive;
}

bool InInitialPidNamespace(const std::filesystem::path& proc_dir) {
  struct stat st {};
  if (::stat((proc_dir / "self" / "ns" / "pid").c_str(), &st) != 0) return false;
  return st.st_ino == kInitialPidNamespaceInode;
}

namespace {

// The checks both cleanups make before deciding anything. \return false (with report.refused)
// if the process table cannot be trusted.
bool ProcessTableUsable(const ShmCleanupOptions& options, const VisibleProcesses& processes,
                        ShmCleanupReport& report) {
  const auto self = static_cast<std::uint16_t>(static_cast<std::uint64_t>(::getpid()) & 0xFFFFU);
  if (!processes.MayBeAlive(self)) {
    report.refused = "this process (pid " + std::to_string(::getpid()) + ") is not listed in " +
                     options.proc_dir.string() + ": no process table to decide on";
    return false;
  }
  if (!processes.namespaces_known() && !options.assume_all_processes_visible) {
    report.refused = options.proc_dir.string() +
                     "/<pid>/status has no NSpid line (Linux < 4.1): processes in containers "
                     "cannot be told apart";
    return false;
  }
  report.maps_complete = processes.maps_complete();
  report.unreadable_maps = processes.unreadable_maps();
  return true;
}

bool RefusedOutsideTheHost(const ShmCleanupOptions& options, ShmCleanupReport& report) {
  if (options.assume_all_processes_visible || InInitialPidNamespace(options.proc_dir)) {
    return false;
  }
  report.refused =
      "this process is not in the initial pid namespace (a container?): processes sharing " +
      options.shm_dir.string() +
      " may be invisible here and their segments look dead; run it on the host, or assume all "
      "processes are visible if " +
      options.shm_dir.string() + " is private to this namespace";
  return true;
}

// Removes shm_dir/name (dry run: only reports it); a failure goes to report.errors.
void Remove(const ShmCleanupOptions& options, const std::string& name, ShmCleanupReport& report) {
  if (options.dry_run) {
    report.removed.push_back(name);
    return;
  }
  if (::unlink((options.shm_dir / name).c_str()) == 0) {
    report.removed.push_back(name);
    return;
  }
  const int error = errno;
  if (error != ENOENT) {  // ENOENT: removed meanwhile (another cleaner)
    report.errors.push_back(name + ": " + ErrnoText(error));
  }
}

}  // namespace

ShmCleanupReport RemoveDeadDataSharingSegments(const ShmCleanupOptions& options) {
  ShmCleanupReport report;
  if (RefusedOutsideTheHost(options, report)) return report;
  // List first, then scan: a segment listed here was created by a process that exists now or
  // has died, and a live one is in the scan that follows.
  const std::vector<Candidate> segments = ListSegments(options.shm_dir);
  const VisibleProcesses processes = VisibleProcesses::Scan(options.proc_dir);
  if (!ProcessTableUsable(options, processes, report)) return report;
  const uid_t euid = ::geteuid();
  const std::int64_t now_s = static_cast<std::int64_t>(std::time(nullptr));
  for (const Candidate& c : segments) {
    const bool old_enough = now_s - c.ctime_s >= options.unmapped_min_age.count();
    if (ClassifySegment(c.name, processes, old_enough) == SegmentOwner::kMayBeAlive) {
      report.kept.push_back(c.name);
      continue;
    }
    if (euid != 0 && c.owner != euid) {
      report.not_ours.push_back(c.name);
      continue;
    }
    Remove(options, c.name, report);
  }
  return report;
}

std::optional<std::uint32_t> TransportPortNumber(std::string_view file_name) {
  if (file_name.substr(0, kPortPrefix.size()) != kPortPrefix) return std::nullopt;
  const std::string_view digits = file_name.substr(kPortPrefix.size());
  if (digits.size() > 5 || !AllDigits(digits)) return std::nullopt;
  std::uint32_t port = 0;
  for (const char c : digits) port = 10 * port + static_cast<std::uint32_t>(c - '0');
  if (port > 65535) return std::nullopt;
  return port;
}

ShmCleanupReport RemoveOrphanedTransportPorts(const ShmCleanupOptions& options) {
  ShmCleanupReport report;
  if (RefusedOutsideTheHost(options, report)) return report;
  // List first, then scan (as above): a port listed here and in use is mapped in the scan.
  struct Port {
    std::string name;
    std::uint32_t number{0};
    uid_t owner{0};
    std::int64_t ctime_s{0};
  };
  std::vector<Port> ports;
  std::vector<std::string> names;  // sorted, as listed
  for (const ShmFile& f : ListShmDir(options.shm_dir)) {
    names.push_back(f.name);
    const std::optional<std::uint32_t> number = TransportPortNumber(f.name);
    if (number && f.regular) ports.push_back({f.name, *number, f.owner, f.ctime_s});
  }
  const VisibleProcesses processes = VisibleProcesses::Scan(options.proc_dir);
  if (!ProcessTableUsable(options, processes, report)) return report;
  const auto listed = [&names](const std::string& name) {
    return std::binary_search(names.begin(), names.end(), name);
  };
  const uid_t euid = ::geteuid();
  const std::int64_t now_s = static_cast<std::int64_t>(std::time(nullptr));
  for (const Port& port : ports) {
    const bool idle = options.idle_domain.has_value();
    if (idle) {
      const std::uint32_t first = kPortBase + kDomainGain * *options.idle_domain;
      if (port.number < first || port.number >= first + kDomainGain) continue;
    }
    // A lock file: the owner's, live or dead; `fastdds shm clean` decides on those.
    if (listed(port.name + "_el") || listed(port.name + "_sl")) continue;
    const bool old_enough = idle || now_s - port.ctime_s >= options.unmapped_min_age.count();
    const bool maps_known = idle || processes.maps_complete();
    if (!maps_known || processes.IsMapped(port.name) || !old_enough) {
      report.kept.push_back(port.name);
      continue;
    }
    if (euid != 0 && port.owner != euid) {
      report.not_ours.push_back(port.name);
      continue;
    }
    Remove(options, port.name, report);
    const std::string mutex = "sem." + port.name + "_mutex";
    if (listed(mutex)) Remove(options, mutex, report);
  }
  std::sort(report.removed.begin(), report.removed.end());
  return report;
}

ShmCleanupReport RemoveUnmappedFastDdsFiles(const ShmCleanupOptions& options) {
  ShmCleanupReport report;
  if (RefusedOutsideTheHost(options, report)) return report;
  std::vector<ShmFile> files;
  for (ShmFile& f : ListShmDir(options.shm_dir)) {
    // Lock files are held open (flock), not mapped: `fastdds shm clean` decides on those.
    const bool lock = f.name.ends_with("_el") || f.name.ends_with("_sl");
    if (f.regular && IsFastDdsFileName(f.name) && !lock) files.push_back(std::move(f));
  }
  const VisibleProcesses processes = VisibleProcesses::Scan(options.proc_dir);
  if (!ProcessTableUsable(options, processes, report)) return report;
  const uid_t euid = ::geteuid();
  const std::int64_t now_s = static_cast<std::int64_t>(std::time(nullptr));
  for (const ShmFile& f : files) {
    const bool old_enough = now_s - f.ctime_s >= options.unmapped_min_age.count();
    if (!processes.maps_complete() || processes.IsMapped(f.name) || !old_enough) {
      report.kept.push_back(f.name);
    } else if (euid != 0 && f.owner != euid) {
      report.not_ours.push_back(f.name);
    } else {
      Remove(options, f.name, report);
    }
  }
  return report;
}

std::vector<std::string> DataSharingSegmentsOfPid(pid_t pid, const std::filesystem::path& shm_dir) {
  std::vector<std::string> out;
  const auto low16 = static_cast<std::uint16_t>(static_cast<std::uint64_t>(pid) & 0xFFFFU);
  std::error_code ec;
  std::filesystem::directory_iterator it(shm_dir, ec);
  if (ec) return out;
  for (const std::filesystem::directory_entry& entry : it) {
    const std::string name = entry.path().filename().string();
    const std::optional<DataSharingSegmentName> decoded = ParseDataSharingSegmentName(name);
    if (!decoded || decoded->pid_low16 != low16) continue;
    struct stat st {};
    if (::lstat(entry.path().c_str(), &st) == 0 && S_ISREG(st.st_mode)) out.push_back(name);
  }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace rwbc::dds
