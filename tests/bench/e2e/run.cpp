#include "e2e/run.hpp"

#include <sys/types.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <optional>
#include <thread>

#include "rwbc/dds/participant.hpp"

namespace rwbc::bench::e2e {

// --------------------------------------------------------------------------- plant statistics

double Stat(const std::map<std::string, double>& s, const std::string& key) {
  const auto it = s.find(key);
  return it == s.end() ? -1.0 : it->second;
}

Figures StepCpu(const std::map<std::string, double>& s) {
  return {static_cast<std::size_t>(std::max(0.0, Stat(s, "steps"))), Stat(s, "step_cpu_median_s"),
          Stat(s, "step_cpu_p99_s"), Stat(s, "step_cpu_p999_s")};
}

// --------------------------------------------------------------------------- the runs

namespace {

/// The plant's --stats-file: one `key value` a line.
std::map<std::string, double> ReadStats(const std::string& path) {
  std::map<std::string, double> stats;
  std::ifstream in(path);
  std::string key;
  double value = 0.0;
  while (in >> key >> value) stats[key] = value;
  return stats;
}

/// \return how many mappings of Fast DDS files in /dev/shm process \p pid has, -1 if its memory map
/// cannot be read.
int FastDdsShmMappings(pid_t pid) {
  std::ifstream maps("/proc/" + std::to_string(pid) + "/maps");
  if (!maps.good()) return -1;
  int n = 0;
  for (std::string line; std::getline(maps, line);) {
    if (line.find("/dev/shm/fastrtps_") != std::string::npos ||
        line.find("/dev/shm/fast_datasharing_") != std::string::npos) {
      ++n;
    }
  }
  return n;
}

/// RunLoop's lock-step end: waits (bounded) until the plant has run its \p plant_steps.
/// \return "" or why the run failed.
std::string AwaitLockstepPlant(LoopRun& run, Child& plant, std::uint64_t plant_steps) {
  // Bounded: a healthy run takes ~1-3 ms per step here.
  const auto timeout = 120s + std::chrono::milliseconds(20 * plant_steps);
  if (!plant.Wait(std::chrono::duration_cast<std::chrono::milliseconds>(timeout))) {
    return "the lock-step plant did not finish";
  }
  run.end_ns = RealtimeNs();
  return "";
}

/// RunLoop's real-time window: \p realtime_s seconds with the service kept ACTIVE, then the
/// plant stopped. \return "" or why the run failed.
std::string RecordRealtimeWindow(LoopRun& run, ServiceClient& client, Child& plant,
                                 double realtime_s) {
  // Settle for 0.5 s after ACTIVE, then measure; re-activate after a watchdog FAULT.
  WaitUntil([] { return false; }, 500ms);
  if (StopFlag().load()) return "stopped by a signal";
  run.window_begin_ns = RealtimeNs();
  const auto end = Clock::now() + std::chrono::duration<double>(realtime_s);
  while (Clock::now() < end && !StopFlag().load()) {
    if (!plant.running()) return "the real-time plant stopped early";
    const auto s = client.Latest();
    if (s && s->mode() != rwbc::SERVICE_MODE_ACTIVE && s->plant_link_ok()) {
      if (s->mode() == rwbc::SERVICE_MODE_FAULT) client.Send(rwbc::COMMAND_KIND_CLEAR_FAULT);
      client.Send(rwbc::COMMAND_KIND_ACTIVATE);
      ++run.reactivations;
      client.WaitForMode(rwbc::SERVICE_MODE_ACTIVE, 5s);
    }
    std::this_thread::sleep_for(50ms);
  }
  run.window_end_ns = RealtimeNs();
  run.end_ns = run.window_end_ns;
  run.plant_exit = plant.Stop(20s);
  return "";
}

}  // namespace

LoopRun RunLoop(const Options& o, const std::string& dir, bool lockstep, std::uint64_t plant_steps,
                double realtime_s, bool tapped) {
  LoopRun run;
  const std::string tag =
      std::string(lockstep ? "lockstep" : "realtime") + (tapped ? "" : "_untapped");
  const std::string stats_file = dir + "/" + tag + "_plant_stats.txt";
  auto fail = [&](const std::string& why) {
    run.failure = why + " (logs in " + dir + ")";
    return run;
  };
  Child service(
      RWBC_SERVICE_EXE,
      {"--domain", std::to_string(o.domain), "--watchdog-ms", std::to_string(o.watchdog_ms)},
      dir + "/" + tag + "_service.log");
  std::unique_ptr<Child> plant;
  {
    rwbc::dds::Participant participant(o.domain, {Profile(), ProfileName(), "bench_e2e"});
    ServiceClient client(participant);
    client.alive = [&] { return service.running() && (!plant || plant->running()); };
    if (!client.WaitFor([](const rwbc::ServiceStatus&) { return true; }, 120s)) {
      return fail("no rwbc/status from the service");
    }
    std::vector<std::string> args{"--domain",     std::to_string(o.domain),
                                  "--stats-file", stats_file,
                                  "--steps",      std::to_string(plant_steps)};
    // Lock-step: a generous timeout, so a timeout means an unanswered step, not a host stall.
    if (lockstep) args.insert(args.end(), {"--lockstep", "--lockstep-timeout-ms", "1000"});
    run.plant_log = dir + "/" + tag + "_plant.log";
    plant = std::make_unique<Child>(RWBC_PLANT_EXE, args, run.plant_log);
    if (!client.WaitFor([](const rwbc::ServiceStatus& s) { return s.plant_link_ok(); }, 120s)) {
      return fail("the service never saw the plant's sensors");
    }
    // The tap joins once the plant is stepping (so it cannot be the reader that lets a lock-step
    // plant start before the service's reader has matched).
    std::optional<LoopTap> tap;
    if (tapped) {
      tap.emplace(participant, static_cast<std::size_t>(plant_steps) + 1);
      if (!WaitUntil([&] { return tap->Matched() && tap->sensor_samples() > 10; }, 60s) ||
          !client.alive()) {
        return fail("the tap did not match the plant and the service");
      }
    }
    if (!client.Send(rwbc::COMMAND_KIND_ACTIVATE) ||
        !client.WaitForMode(rwbc::SERVICE_MODE_ACTIVE, 60s)) {
      return fail("the service did not become ACTIVE");
    }
    run.active_ns = RealtimeNs();
    run.service_shm_maps = FastDdsShmMappings(service.pid());
    run.plant_shm_maps = FastDdsShmMappings(plant->pid());
    client.alive = [&] { return service.running(); };

    const std::string failed = lockstep ? AwaitLockstepPlant(run, *plant, plant_steps)
                                        : RecordRealtimeWindow(run, client, *plant, realtime_s);
    if (!failed.empty()) return fail(failed);
    if (StopFlag().load()) return fail("stopped by a signal");
    std::this_thread::sleep_for(200ms);  // late samples reach the tap
    if (tap) {
      run.have_samples = tap->Samples(run.sensor_sample, run.command_sample);
      run.steps = tap->Records();
    }
    run.diagnostics = client.Diagnostics();
    run.statuses = client.Statuses();
  }
  if (lockstep) run.plant_exit = plant->Wait(0ms).value_or(-1);
  run.service_exit = service.Stop(20s);
  run.plant_stats = ReadStats(stats_file);
  run.ok = true;
  return run;
}

}  // namespace rwbc::bench::e2e
