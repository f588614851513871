// Data-sharing segment names, the dead/alive decision and the removal of the segments of dead
// processes (rwbc/dds/shm_cleanup.hpp): on names printed by Fast DDS's own operator<<, on a fake
// /proc and /dev/shm in a temp dir, and on real segments of a child process killed with SIGKILL.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fastdds/rtps/common/EntityId_t.hpp>
#include <fastdds/rtps/common/GuidPrefix_t.hpp>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "rwbc/dds/participant.hpp"
#include "rwbc/dds/reader.hpp"
#include "rwbc/dds/shm_cleanup.hpp"
#include "rwbc/dds/topic_name.hpp"
#include "rwbc/dds/writer.hpp"
#include "test_domain.hpp"

namespace rwbc::dds {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

// Set in the environment of the child that ShmCleanup.KilledChildSegmentsAreRemoved starts (this
// test binary again, filtered to ShmCleanupChild.HoldSegmentsUntilKilled).
constexpr const char* kChildEnv = "RWBC_SHM_CLEANUP_TEST_CHILD";

// A segment name as Fast DDS 2.9 prints it (GuidPrefix_t and EntityId_t operator<<).
std::string FastDdsSegmentName(const std::array<std::uint8_t, 12>& prefix,
                               const std::array<std::uint8_t, 4>& entity) {
  eprosima::fastrtps::rtps::GuidPrefix_t p;
  for (std::size_t i = 0; i < prefix.size(); ++i) p.value[i] = prefix[i];
  eprosima::fastrtps::rtps::EntityId_t e;
  for (std::size_t i = 0; i < entity.size(); ++i) e.value[i] = entity[i];
  std::ostringstream s;
  s << "fast_datasharing_" << p << "_" << e;
  return s.str();
}

// A name for a process with pid \p pid (16 low bits), as Fast DDS would create it.
std::string SegmentNameOfPid(std::uint64_t pid, std::uint8_t entity = 1) {
  return FastDdsSegmentName({0x01, 0x0f, 0x78, 0xfd, static_cast<std::uint8_t>(pid & 0xFF),
                             static_cast<std::uint8_t>((pid >> 8) & 0xFF), 0x5e, 0x3e, 0, 0, 0, 0},
                            {0, 0, entity, 3});
}

TEST(ShmCleanup, ParsesTheNamesFastDdsPrints) {
  // Seen in /dev/shm for rwbc-plant with pid 2847 = 0x0b1f.
  const auto seen =
      ParseDataSharingSegmentName("fast_datasharing_01.0f.78.fd.1f.0b.cf.ca.00.00.00.00_0.0.1.3");
  ASSERT_TRUE(seen.has_value());
  EXPECT_EQ(seen->pid_low16, 2847);
  EXPECT_EQ(seen->guid_prefix[6], 0xcf);
  EXPECT_EQ(seen->entity_id[2], 0x01);
  EXPECT_EQ(seen->entity_id[3], 0x03);

  // Fast DDS's own formatting, bytes that need padding (prefix) or none (entity id).
  const std::string name =
      FastDdsSegmentName({0x01, 0x0f, 0x00, 0xab, 0x34, 0x12, 0x0a, 0xff, 0x01, 0x00, 0x00, 0x00},
                         {0x00, 0x1c, 0x0a, 0xc2});
  EXPECT_EQ(name, "fast_datasharing_01.0f.00.ab.34.12.0a.ff.01.00.00.00_0.1c.a.c2");
  const auto parsed = ParseDataSharingSegmentName(name);
  ASSERT_TRUE(parsed.has_value()) << name;
  EXPECT_EQ(parsed->pid_low16, 0x1234);
  EXPECT_EQ(parsed->entity_id, (std::array<std::uint8_t, 4>{0x00, 0x1c, 0x0a, 0xc2}));
  EXPECT_EQ(parsed->guid_prefix[8], 0x01);
}

TEST(ShmCleanup, RejectsEverythingElse) {
  const std::string good = "fast_datasharing_01.0f.78.fd.1f.0b.cf.ca.00.00.00.00_0.0.1.3";
  ASSERT_TRUE(ParseDataSharingSegmentName(good).has_value());
  const std::vector<std::string> bad_names{
      "fastrtps_port7411",
      "fastrtps_43485f42d0a7582a_el",
      "sem.fastrtps_port32415_mutex",
      "fast_datasharing_",
      good + "_el",                                                     // a suffix
      good + ".4",                                                      // 5 entity bytes
      "fast_datasharing_01.0f.78.fd.1f.0b.cf.ca.00.00.00_0.0.1.3",      // 11 prefix bytes
      "fast_datasharing_02.0f.78.fd.1f.0b.cf.ca.00.00.00.00_0.0.1.3",   // another vendor
      "fast_datasharing_01.0F.78.fd.1f.0b.cf.ca.00.00.00.00_0.0.1.3",   // uppercase
      "fast_datasharing_01.0f.78.fd.1f.b.cf.ca.00.00.00.00_0.0.1.3",    // unpadded prefix byte
      "fast_datasharing_01.0f.78.fd.1f.0b.cf.ca.00.00.00.00_0.0.01.3",  // padded entity byte
      "fast_datasharing_01.0f.78.fd.1f.0b.cf.ca.00.00.00.00_0.0.1x.3",  // not hex
      "fast_datasharing_01.0f.78.fd.1f.0b.cf.ca.00.00.00.00-0.0.1.3",   // separator
      "x" + good,
  };
  for (const std::string& bad : bad_names) {
    EXPECT_FALSE(ParseDataSharingSegmentName(bad).has_value()) << bad;
    EXPECT_EQ(ClassifySegment(bad, VisibleProcesses{}), SegmentOwner::kNotASegment) << bad;
  }
}

TEST(ShmCleanup, OwnerIsDeadOnlyIfNoVisibleProcessHasItsPidInAnyNamespace) {
  VisibleProcesses processes;
  processes.AddProcess({2847});
  processes.AddProcess({70000 + 1000});  // 71000 mod 65536 = 5464
  processes.AddProcess({9000, 42});      // in a container: pid 42 there
  EXPECT_EQ(processes.process_count(), 3U);
  EXPECT_EQ(ClassifySegment(SegmentNameOfPid(2847), processes), SegmentOwner::kMayBeAlive);
  EXPECT_EQ(ClassifySegment(SegmentNameOfPid(2848), processes), SegmentOwner::kDeadPid);
  // Only 16 bits are in the name: a pid equal modulo 65536 keeps the segment.
  EXPECT_EQ(ClassifySegment(SegmentNameOfPid(5464), processes), SegmentOwner::kMayBeAlive);
  // The container process's segments carry its container pid.
  EXPECT_EQ(ClassifySegment(SegmentNameOfPid(42), processes), SegmentOwner::kMayBeAlive);
  EXPECT_EQ(ClassifySegment(SegmentNameOfPid(9000), processes), SegmentOwner::kMayBeAlive);
  EXPECT_EQ(ClassifySegment(SegmentNameOfPid(43), processes), SegmentOwner::kDeadPid);
}

TEST(ShmCleanup, AnOldSegmentNoProcessMapsIsDeadEvenIfItsPidIsInUse) {
  // A dead container process's segment named with pid 1, which is alive on the host as init.
  VisibleProcesses processes;
  processes.AddProcess({1});
  processes.AddProcess({3000, 1});  // a live container's init: maps its own segments
  const std::string dead_container = SegmentNameOfPid(1, 1);
  const std::string live_container = SegmentNameOfPid(1, 4);
  processes.AddMappedSegment(live_container);
  processes.AddMappedSegment(live_container);  // mapped by a reader as well
  EXPECT_TRUE(processes.IsMapped(live_container));
  EXPECT_FALSE(processes.IsMapped(dead_container));
  EXPECT_EQ(ClassifySegment(dead_container, processes, /*old_enough=*/true),
            SegmentOwner::kUnmapped);
  EXPECT_EQ(ClassifySegment(live_container, processes, true), SegmentOwner::kMayBeAlive);
  // Too young: the owner may be between creating and mapping it.
  EXPECT_EQ(ClassifySegment(dead_container, processes, false), SegmentOwner::kMayBeAlive);
  // Some process's memory map was unreadable: it might map the file.
  processes.MarkMapsIncomplete();
  EXPECT_EQ(ClassifySegment(dead_container, processes, true), SegmentOwner::kMayBeAlive);
  // The pid rule does not need the maps.
  EXPECT_EQ(ClassifySegment(SegmentNameOfPid(2), processes, true), SegmentOwner::kDeadPid);
}

// A temp dir with a fake /proc and /dev/shm.
class FakeHost : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string pattern = (fs::temp_directory_path() / "rwbc_shm_cleanup_XXXXXX").string();
    ASSERT_NE(::mkdtemp(pattern.data()), nullptr);
    root_ = pattern;
    fs::create_directories(root_ / "proc");
    fs::create_directories(root_ / "shm");
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(root_, ec);
  }
  void Process(std::uint64_t pid, const std::string& nspid,
               const std::vector<std::string>& mapped = {}) {
    const fs::path dir = root_ / "proc" / std::to_string(pid);
    fs::create_directories(dir);
    std::ofstream(dir / "status") << "Name:\tx\nUmask:\t0022\n"
                                  << (nspid.empty() ? "" : "NSpid:\t" + nspid + "\n")
                                  << "NSsid:\t1\n";
    std::ofstream maps(dir / "maps");
    maps << "55d0c0a00000-55d0c0a01000 r--p 00000000 00:1f 123 /usr/bin/x\n";
    for (const std::string& m : mapped) {
      maps << "7f0c2a200000-7f0c2a400000 rw-s 00000000 00:1a 456 /dev/shm/" << m << "\n";
    }
    maps << "7ffd1d5e0000-7ffd1d601000 rw-p 00000000 00:00 0 [stack]\n";
  }
  void Self() { Process(static_cast<std::uint64_t>(::getpid()), std::to_string(::getpid())); }
  void Touch(const std::string& name) { std::ofstream(root_ / "shm" / name) << "x"; }
  bool Exists(const std::string& name) const {
    std::error_code ec;
    return fs::exists(fs::symlink_status(root_ / "shm" / name, ec));
  }
  ShmCleanupOptions Options() const {
    ShmCleanupOptions o;
    o.shm_dir = root_ / "shm";
    o.proc_dir = root_ / "proc";
    o.assume_all_processes_visible = true;  // a fake /proc has no self/ns/pid
    return o;
  }
  fs::path root_;
};

TEST_F(FakeHost, ScanReadsNspidOfEveryProcess) {
  Process(100, "100\t7");
  Process(200, "");                                // no NSpid line (Linux < 4.1)
  fs::create_directories(root_ / "proc" / "300");  // no status: gone meanwhile
  fs::create_directories(root_ / "proc" / "sys");
  const VisibleProcesses p = VisibleProcesses::Scan(root_ / "proc");
  EXPECT_EQ(p.process_count(), 3U);
  EXPECT_TRUE(p.MayBeAlive(100));
  EXPECT_TRUE(p.MayBeAlive(7));
  EXPECT_TRUE(p.MayBeAlive(200));
  EXPECT_TRUE(p.MayBeAlive(300));
  EXPECT_FALSE(p.MayBeAlive(8));
  EXPECT_FALSE(p.namespaces_known());
  EXPECT_THROW(VisibleProcesses::Scan(root_ / "no_such_dir"), std::runtime_error);
}

TEST_F(FakeHost, RemovesOnlySegmentsOfDeadPids) {
  Self();
  Process(100, "100\t7");
  const std::uint64_t self = static_cast<std::uint64_t>(::getpid());
  // A dead pid: none of the fake processes has it (mod 65536).
  std::uint64_t dead = 30001;
  while ((dead & 0xFFFF) == (self & 0xFFFF)) ++dead;
  const std::string alive_self = SegmentNameOfPid(self);
  const std::string alive_container = SegmentNameOfPid(7);
  const std::string dead_a = SegmentNameOfPid(dead, 1);
  const std::string dead_b = SegmentNameOfPid(dead, 4);
  for (const std::string& n : {alive_self, alive_container, dead_a, dead_b}) Touch(n);
  Touch("fastrtps_port7411");
  Touch("fast_datasharing_garbage");
  Touch(SegmentNameOfPid(dead, 5) + "_el");
  const std::string dead_dir = SegmentNameOfPid(dead, 6);  // a directory: not a segment file
  fs::create_directories(root_ / "shm" / dead_dir);
  const std::string dead_link = SegmentNameOfPid(dead, 7);  // a symlink: never followed
  fs::create_symlink(root_ / "shm" / "fastrtps_port7411", root_ / "shm" / dead_link);

  ShmCleanupOptions dry = Options();
  dry.dry_run = true;
  const ShmCleanupReport planned = RemoveDeadDataSharingSegments(dry);
  EXPECT_TRUE(planned.refused.empty()) << planned.refused;
  EXPECT_EQ(planned.removed, (std::vector<std::string>{dead_a, dead_b}));
  EXPECT_TRUE(Exists(dead_a) && Exists(dead_b)) << "a dry run removed files";

  const ShmCleanupReport r = RemoveDeadDataSharingSegments(Options());
  EXPECT_TRUE(r.refused.empty()) << r.refused;
  EXPECT_TRUE(r.errors.empty()) << ::testing::PrintToString(r.errors);
  EXPECT_EQ(r.removed, (std::vector<std::string>{dead_a, dead_b}));
  std::vector<std::string> kept{alive_self, alive_container};
  std::sort(kept.begin(), kept.end());
  EXPECT_EQ(r.kept, kept);
  EXPECT_FALSE(Exists(dead_a));
  EXPECT_FALSE(Exists(dead_b));
  for (const std::string& n : {alive_self, alive_container, std::string("fastrtps_port7411"),
                               std::string("fast_datasharing_garbage"),
                               SegmentNameOfPid(dead, 5) + "_el", dead_dir, dead_link}) {
    EXPECT_TRUE(Exists(n)) << n << " was removed";
  }
  EXPECT_EQ(DataSharingSegmentsOfPid(static_cast<pid_t>(dead), root_ / "shm"),
            std::vector<std::string>{});
  EXPECT_EQ(DataSharingSegmentsOfPid(::getpid(), root_ / "shm"),
            std::vector<std::string>{alive_self});
}

// What the other cleanups leave: every Fast DDS file no process maps goes (when every memory map
// was read and the file is old enough); lock files, mapped files, young files and other files
// stay, and so does everything when a memory map could not be read.
TEST_F(FakeHost, RemovesEveryUnmappedFastDdsFileButLocks) {
  const std::vector<std::string> unmapped{"fastrtps_3f2a9c1b", "fastrtps_port7411",
                                          "sem.fastrtps_port7411_mutex",
                                          "sem.fastrtps_3f2a9c1b_mutex"};
  const std::vector<std::string> mapped{"fastrtps_port7413", "sem.fastrtps_port7413_mutex"};
  for (const auto& n : unmapped) Touch(n);
  for (const auto& n : mapped) Touch(n);
  for (const char* n : {"fastrtps_3f2a9c1b_el", "fastrtps_port7411_sl", "libpod_lock"}) Touch(n);
  Self();
  Process(100, "100", mapped);
  ShmCleanupOptions o = Options();
  o.unmapped_min_age = std::chrono::seconds(0);
  const ShmCleanupReport r = RemoveUnmappedFastDdsFiles(o);
  EXPECT_TRUE(r.refused.empty()) << r.refused;
  std::vector<std::string> expected = unmapped;
  std::sort(expected.begin(), expected.end());
  EXPECT_EQ(r.removed, expected);
  for (const auto& n : unmapped) EXPECT_FALSE(Exists(n)) << n;
  for (const auto& n : mapped) EXPECT_TRUE(Exists(n)) << n;
  for (const char* n : {"fastrtps_3f2a9c1b_el", "fastrtps_port7411_sl", "libpod_lock"}) {
    EXPECT_TRUE(Exists(n)) << n;
  }
  // Young files stay.
  Touch("fastrtps_port7415");
  o.unmapped_min_age = std::chrono::seconds(3600);
  EXPECT_TRUE(RemoveUnmappedFastDdsFiles(o).removed.empty());
  EXPECT_TRUE(Exists("fastrtps_port7415"));
}

TEST_F(FakeHost, ScanNamesTheProcessesWhoseMapsAreUnreadable) {
  Self();
  Process(100, "100");
  // A maps file that cannot be read as a file: a directory.
  fs::create_directories(root_ / "proc" / "200");
  std::ofstream(root_ / "proc" / "200" / "status") << "Name:\tx\nNSpid:\t200\n";
  std::ofstream(root_ / "proc" / "200" / "comm") << "init\n";
  fs::create_directories(root_ / "proc" / "200" / "maps");
  const VisibleProcesses p = VisibleProcesses::Scan(root_ / "proc");
  EXPECT_FALSE(p.maps_complete());
  EXPECT_EQ(p.unreadable_maps(), std::vector<std::string>{"200 (init)"});
  Touch("fastrtps_port7411");
  ShmCleanupOptions o = Options();
  o.unmapped_min_age = std::chrono::seconds(0);
  const ShmCleanupReport r = RemoveUnmappedFastDdsFiles(o);
  EXPECT_TRUE(r.removed.empty());
  EXPECT_EQ(r.kept, std::vector<std::string>{"fastrtps_port7411"});
  EXPECT_EQ(r.unreadable_maps, std::vector<std::string>{"200 (init)"});
}

TEST_F(FakeHost, ScanReadsMappedSegments) {
  const std::string a = SegmentNameOfPid(1, 1);
  const std::string b = SegmentNameOfPid(1, 4);
  Process(100, "100\t1", {a});
  Process(101, "101", {b + " (deleted)"});
  const VisibleProcesses p = VisibleProcesses::Scan(root_ / "proc");
  EXPECT_TRUE(p.maps_complete());
  EXPECT_TRUE(p.IsMapped(a));
  EXPECT_TRUE(p.IsMapped(b));
  EXPECT_FALSE(p.IsMapped(SegmentNameOfPid(1, 5)));
}

TEST_F(FakeHost, RemovesOldUnmappedSegmentsOfAReusedPid) {
  const std::string live = SegmentNameOfPid(1, 1);  // a live container process, pid 1 there
  const std::string dead = SegmentNameOfPid(1, 4);  // a dead one, pid 1 too
  Process(static_cast<std::uint64_t>(::getpid()), std::to_string(::getpid()));
  Process(3000, "3000\t1", {live});
  Touch(live);
  Touch(dead);
  ShmCleanupOptions o = Options();
  // Just created: the owner might not have mapped it yet.
  const ShmCleanupReport young = RemoveDeadDataSharingSegments(o);
  EXPECT_TRUE(young.removed.empty()) << ::testing::PrintToString(young.removed);
  o.unmapped_min_age = std::chrono::seconds(0);
  const ShmCleanupReport r = RemoveDeadDataSharingSegments(o);
  EXPECT_TRUE(r.refused.empty()) << r.refused;
  EXPECT_EQ(r.removed, std::vector<std::string>{dead});
  EXPECT_EQ(r.kept, std::vector<std::string>{live});
  EXPECT_TRUE(Exists(live));
  EXPECT_FALSE(Exists(dead));
}

TEST(ShmCleanup, ParsesTransportPortNames) {
  EXPECT_EQ(TransportPortNumber("fastrtps_port7411"), 7411U);
  EXPECT_EQ(TransportPortNumber("fastrtps_port65535"), 65535U);
  for (const char* other :
       {"fastrtps_port7411_el", "fastrtps_port7411_sl", "sem.fastrtps_port7411_mutex",
        "fastrtps_port", "fastrtps_port65536", "fastrtps_port123456", "fastrtps_port74a1",
        "fastrtps_1b50f166b98d5553", "xfastrtps_port7411"}) {
    EXPECT_FALSE(TransportPortNumber(other).has_value()) << other;
  }
}

// A port whose owner closed it while a killed process still held a reference: no lock file, no
// process maps it. Removed with its mutex once old enough; a mapped port and a locked one
// (fastdds shm clean's) are kept; idle_domain limits the rule to one domain's port numbers and
// waives the age (and the need for every memory map).
TEST_F(FakeHost, RemovesOrphanedTransportPortsOnly) {
  Self();
  Process(100, "100", {"fastrtps_port7413"});
  for (const char* n :
       {"fastrtps_port7411", "sem.fastrtps_port7411_mutex",   // orphaned, domain 0
        "fastrtps_port7413", "sem.fastrtps_port7413_mutex",   // mapped by pid 100
        "fastrtps_port7415", "fastrtps_port7415_el",          // a listener's lock
        "fastrtps_port7417", "fastrtps_port7417_sl",          // a shared listener's lock
        "fastrtps_port7661", "fastrtps_1b50f166b98d5553"}) {  // orphaned, domain 1; segment
    Touch(n);
  }
  ShmCleanupOptions o = Options();
  const ShmCleanupReport young = RemoveOrphanedTransportPorts(o);
  EXPECT_TRUE(young.refused.empty()) << young.refused;
  EXPECT_TRUE(young.removed.empty()) << ::testing::PrintToString(young.removed);
  EXPECT_EQ(young.kept, (std::vector<std::string>{"fastrtps_port7411", "fastrtps_port7413",
                                                  "fastrtps_port7661"}));
  o.idle_domain = 0;
  o.dry_run = true;
  const ShmCleanupReport planned = RemoveOrphanedTransportPorts(o);
  const std::vector<std::string> domain0{"fastrtps_port7411", "sem.fastrtps_port7411_mutex"};
  EXPECT_EQ(planned.removed, domain0);
  EXPECT_TRUE(Exists("fastrtps_port7411")) << "a dry run removed files";
  o.dry_run = false;
  const ShmCleanupReport r = RemoveOrphanedTransportPorts(o);
  EXPECT_TRUE(r.errors.empty()) << ::testing::PrintToString(r.errors);
  EXPECT_EQ(r.removed, domain0);
  EXPECT_EQ(r.kept, std::vector<std::string>{"fastrtps_port7413"});
  for (const std::string& n : domain0) EXPECT_FALSE(Exists(n)) << n;
  for (const char* n : {"fastrtps_port7413", "sem.fastrtps_port7413_mutex", "fastrtps_port7415",
                        "fastrtps_port7415_el", "fastrtps_port7417", "fastrtps_port7417_sl",
                        "fastrtps_port7661", "fastrtps_1b50f166b98d5553"}) {
    EXPECT_TRUE(Exists(n)) << n << " was removed";
  }
  o.idle_domain.reset();
  EXPECT_TRUE(RemoveOrphanedTransportPorts(o).removed.empty()) << "too young for the host rule";
  o.unmapped_min_age = std::chrono::seconds(0);
  const ShmCleanupReport host = RemoveOrphanedTransportPorts(o);
  EXPECT_EQ(host.removed, std::vector<std::string>{"fastrtps_port7661"});
  EXPECT_EQ(host.kept, std::vector<std::string>{"fastrtps_port7413"});
}

TEST_F(FakeHost, RefusesWithoutAUsableProcessTable) {
  Touch(SegmentNameOfPid(30001));
  // This process is not in the fake /proc: the table cannot be trusted.
  Process(100, "100");
  const ShmCleanupReport no_self = RemoveDeadDataSharingSegments(Options());
  EXPECT_NE(no_self.refused.find("is not listed in"), std::string::npos) << no_self.refused;
  EXPECT_TRUE(no_self.removed.empty());
  // Pid namespaces unknown (no NSpid line).
  Process(static_cast<std::uint64_t>(::getpid()), "");
  ShmCleanupOptions strict = Options();
  strict.assume_all_processes_visible = false;
  const ShmCleanupReport not_initial = RemoveDeadDataSharingSegments(strict);
  EXPECT_NE(not_initial.refused.find("initial pid namespace"), std::string::npos)
      << not_initial.refused;
  EXPECT_TRUE(Exists(SegmentNameOfPid(30001)));
  EXPECT_THROW(
      {
        ShmCleanupOptions o = Options();
        Self();
        o.shm_dir = root_ / "no_such_dir";
        RemoveDeadDataSharingSegments(o);
      },
      std::runtime_error);
}

// Creates a data-sharing writer and reader (loopback-shm.xml: data sharing is used only with a
// shared-memory profile) and waits to be killed; only as the child of
// KilledChildSegmentsAreRemoved.
TEST(ShmCleanupChild, HoldSegmentsUntilKilled) {
  if (std::getenv(kChildEnv) == nullptr) GTEST_SKIP() << "runs only as a child of ShmCleanup";
  // Not the parent's domain: the two must not be peers, or a shared-memory mutex the child holds
  // when it is killed could make the parent terminate (why loopback.xml has no shared memory).
  // The child inherits the parent's block through the environment; the parent uses offset 8.
  Participant p(test::TestDomain(9),
                {test::LoopbackShmProfile(), test::kLoopbackShmProfileName, "shm_cleanup_child"});
  Writer<rwbc::SensorState> writer(p, TopicName("shm_cleanup", topics::kPlantSensors),
                                   SensorQos(true));
  Reader<rwbc::ActuatorCommand> reader(p, TopicName("shm_cleanup", topics::kPlantCommand),
                                       SensorQos(true));
  std::this_thread::sleep_for(120s);  // killed long before
  ADD_FAILURE() << "not killed";
}

TEST(ShmCleanup, OwnSegmentsAreKeptAndAKilledChildsAreRemoved) {
  // This process's own live segments: created by Fast DDS, decoded as ours, never removed.
  Participant p(test::TestDomain(8),
                {test::LoopbackShmProfile(), test::kLoopbackShmProfileName, "shm_cleanup_parent"});
  Writer<rwbc::SensorState> writer(p, TopicName("shm_cleanup", topics::kPlantSensors),
                                   SensorQos(true));
  const std::vector<std::string> own = DataSharingSegmentsOfPid(::getpid());
  ASSERT_FALSE(own.empty()) << "Fast DDS created no data-sharing segment named with pid "
                            << ::getpid() << " for a SensorState writer";
  // The real /proc: this process's pid and its mappings of its own segments are seen.
  const VisibleProcesses seen = VisibleProcesses::Scan();
  EXPECT_TRUE(seen.MayBeAlive(static_cast<std::uint16_t>(::getpid() & 0xFFFF)));
  // maps_complete() may be false even as root (without CAP_SYS_PTRACE, e.g. pid 1 of a sandbox):
  // the unmapped rule is then off, the pid rule still applies.
  std::printf("real /proc: %zu processes, all memory maps read: %s\n", seen.process_count(),
              seen.maps_complete() ? "yes" : "no");
  for (const std::string& n : own) EXPECT_TRUE(seen.IsMapped(n)) << n;
  ShmCleanupOptions dry;
  dry.dry_run = true;
  dry.unmapped_min_age = std::chrono::seconds(0);  // both rules
  const ShmCleanupReport planned = RemoveDeadDataSharingSegments(dry);
  ASSERT_TRUE(planned.refused.empty()) << planned.refused;
  for (const std::string& n : own) {
    EXPECT_EQ(std::count(planned.removed.begin(), planned.removed.end(), n), 0) << n;
    EXPECT_EQ(std::count(planned.kept.begin(), planned.kept.end(), n), 1) << n;
  }

  // A child (this binary, one test) that holds segments and is killed with SIGKILL. Everything
  // the child needs is prepared before fork(): this process has DDS threads, so the child calls
  // only async-signal-safe functions until execve.
  std::vector<std::string> env_storage{std::string(kChildEnv) + "=1"};
  for (char** e = environ; *e != nullptr; ++e) env_storage.emplace_back(*e);
  std::vector<char*> envp;
  for (std::string& e : env_storage) envp.push_back(e.data());
  envp.push_back(nullptr);
  std::string arg0 = "test_dds";
  std::string arg1 = "--gtest_filter=ShmCleanupChild.HoldSegmentsUntilKilled";
  std::vector<char*> argv{arg0.data(), arg1.data(), nullptr};
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    const int devnull = ::open("/dev/null", O_WRONLY);
    if (devnull >= 0) ::dup2(devnull, STDOUT_FILENO);
    ::execve("/proc/self/exe", argv.data(), envp.data());
    ::_exit(127);
  }
  const auto deadline = std::chrono::steady_clock::now() + 30s;
  while (DataSharingSegmentsOfPid(child).empty() && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(20ms);
  }
  ::kill(child, SIGKILL);
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFSIGNALED(status)) << "child exited with " << status;
  // What SIGKILL left behind.
  const std::vector<std::string> child_segments = DataSharingSegmentsOfPid(child);
  ASSERT_FALSE(child_segments.empty()) << "the child made no data-sharing segment in 30 s";

  const ShmCleanupReport r = RemoveDeadDataSharingSegments();
  ASSERT_TRUE(r.refused.empty()) << r.refused;
  EXPECT_TRUE(r.errors.empty()) << ::testing::PrintToString(r.errors);
  for (const std::string& n : child_segments) {
    EXPECT_EQ(std::count(r.removed.begin(), r.removed.end(), n), 1) << n << " not removed";
  }
  EXPECT_TRUE(DataSharingSegmentsOfPid(child).empty())
      << ::testing::PrintToString(DataSharingSegmentsOfPid(child));
  for (const std::string& n : own) {
    EXPECT_TRUE(fs::exists(fs::path(kShmDirectory) / n)) << "own live segment " << n << " removed";
  }
  // The killed child's transport files (its port and segment, with their lock files) are
  // `fastdds shm clean`'s part, not under test here: remove them so that the test leaves nothing.
  EXPECT_EQ(std::system("fastdds shm clean > /dev/null 2>&1"), 0);
}

}  // namespace
}  // namespace rwbc::dds
