// rwbc-push: applies an external wrench to a link of the plant (rwbc/plant/disturbance).
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <optional>
#include <string>
#include <vector>

#include "rwbc/clients/common.hpp"
#include "rwbc/dds/reader.hpp"
#include "rwbc/dds/writer.hpp"

namespace {
constexpr const char* kTool = "rwbc-push";

/// The names of the <link> elements of a URDF text (a scan, not a parser: enough to tell a
/// mistyped link before the plant drops the push with only a line in its own log). Empty if any
/// <link> element's name could not be read, so that a text this scan does not follow is never
/// used to refuse a link.
std::vector<std::string> UrdfLinkNames(const std::string& urdf) {
  std::vector<std::string> names;
  const auto space = [&](std::size_t i) {
    while (i < urdf.size() && std::isspace(static_cast<unsigned char>(urdf[i]))) ++i;
    return i;
  };
  for (std::size_t at = urdf.find("<link"); at != std::string::npos;
       at = urdf.find("<link", at + 5)) {
    const std::size_t after = at + 5;
    if (after >= urdf.size() || !std::isspace(static_cast<unsigned char>(urdf[after]))) {
      continue;  // <links>, <link_...>: another element
    }
    const std::size_t end = urdf.find('>', at);
    std::size_t i = urdf.find("name", after);
    if (end == std::string::npos || i == std::string::npos || i > end) return {};
    i = space(i + 4);
    if (i >= end || urdf[i] != '=') return {};
    i = space(i + 1);
    if (i >= end || (urdf[i] != '"' && urdf[i] != '\'')) return {};
    const std::size_t close = urdf.find(urdf[i], i + 1);
    if (close == std::string::npos || close > end) return {};
    names.push_back(urdf.substr(i + 1, close - i - 1));
  }
  return names;
}
}  // namespace

int main(int argc, char** argv) {
  using namespace rwbc::clients;
  ConnectionOptions connection;
  std::string link;
  std::vector<double> force{0.0, 0.0, 0.0};
  std::vector<double> torque{0.0, 0.0, 0.0};
  std::vector<double> point{0.0, 0.0, 0.0};
  double duration_s = 0.5;
  double at_time_s = -1.0;

  CLI::App app{
      "rwbc-push: apply an external wrench (world frame) to a link of rwbc-plant for a duration,\n"
      "like a human pushing the robot. Waits for the plant's disturbance reader, writes one\n"
      "Disturbance and waits until the plant acknowledged it. With --at-time the plant holds it\n"
      "until its simulated time reaches T (it starts on arrival if the plant is past T), and the\n"
      "client returns once rwbc/plant/ground_truth shows T.",
      kTool};
  app.add_option("--link", link, "URDF link the wrench acts on (a link of the plant's robot)")
      ->required();
  app.add_option("--force", force, "force fx fy fz, N, world frame")->expected(3);
  app.add_option("--torque", torque, "torque tx ty tz, N m, world frame")->expected(3);
  app.add_option("--point", point, "application point in the link frame, m")->expected(3);
  app.add_option("--duration", duration_s, "seconds of plant time the wrench lasts (0 = one step)")
      ->check(CLI::Range(0.0, 3600.0))
      ->capture_default_str();
  app.add_option("--at-time", at_time_s, "start when the plant's sim time reaches T seconds")
      ->check(NonNegative());
  if (auto code = ParseCommandLine(app, connection, argc, argv)) return *code;
  if (!AllFinite(force) || !AllFinite(torque) || !AllFinite(point)) {
    return Fail(kTool, "--force, --torque and --point must be finite numbers");
  }
  if (link.empty() || link.size() > 64) {
    return Fail(kTool, "--link must have 1..64 characters, got " + std::to_string(link.size()));
  }
  if (app.count("--force") == 0 && app.count("--torque") == 0) {
    return Fail(kTool, "give --force and/or --torque: without either the push is a zero wrench");
  }

  InstallStopHandlers();
  try {
    auto participant = MakeParticipant(connection, kTool);
    rwbc::dds::Writer<rwbc::Disturbance> writer(
        *participant, Topic(connection, rwbc::dds::topics::kPlantDisturbance),
        rwbc::dds::LatchedQos());
    const Deadline match_deadline(connection.timeout_s);
    while (!StopRequested() && !writer.WaitForMatch(match_deadline.Remaining())) {
      if (match_deadline.expired()) {
        return Fail(kTool,
                    "no plant reads " + Topic(connection, rwbc::dds::topics::kPlantDisturbance) +
                        " on domain " + std::to_string(connection.domain_id) + " within " +
                        Num(connection.timeout_s) + " s",
                    kExitTimeout);
      }
    }
    if (StopRequested()) return kExitError;

    // The plant drops a push on a link it does not have (with a line in its own log only), so
    // the link is looked up first in the URDF of the plant's description (latched).
    {
      rwbc::dds::Reader<rwbc::RobotDescription> description(
          *participant, Topic(connection, rwbc::dds::topics::kPlantDescription),
          rwbc::dds::LatchedQos());
      rwbc::RobotDescription d;
      const Deadline deadline(std::min(connection.timeout_s, 3.0));
      bool have = false;
      while (!StopRequested() && !(have = description.Take(d)) && !deadline.expired()) {
        description.WaitForData(deadline.Remaining(std::chrono::milliseconds(50)));
      }
      if (have) {
        const std::string urdf(d.urdf_utf8().begin(), d.urdf_utf8().end());
        const std::vector<std::string> links = UrdfLinkNames(urdf);
        if (!links.empty() && std::find(links.begin(), links.end(), link) == links.end()) {
          std::string known;
          for (const std::string& l : links) known += (known.empty() ? "" : ", ") + l;
          return Fail(kTool, "--link '" + link +
                                 "': the plant has no such link (its links: " + known + ")");
        }
      } else {
        std::fprintf(stderr, "%s: warning: no %s from the plant: --link '%s' not checked\n", kTool,
                     Topic(connection, rwbc::dds::topics::kPlantDescription).c_str(), link.c_str());
      }
    }

    // --at-time: the plant holds the push until its sim time reaches T (start_time_s), so it
    // starts at T however long discovery took, provided it arrives before T. The plant's time
    // when it was written tells whether it did.
    std::optional<rwbc::dds::Reader<rwbc::PlantGroundTruth>> truth;
    double sim_time = -1.0;
    const auto wait_for_sim_time = [&](double until_s) -> int {
      rwbc::PlantGroundTruth sample;
      Deadline silence(connection.timeout_s);
      while (!StopRequested()) {
        bool fresh = false;
        while (truth->Take(sample)) {  // all that waits: sim_time is the newest
          sim_time = sample.sim_time_s();
          fresh = true;
        }
        if (fresh) silence = Deadline(connection.timeout_s);
        if (sim_time >= until_s) break;
        if (silence.expired()) {
          return Fail(kTool,
                      "waiting for sim time " + Num(until_s) +
                          " s: no ground truth from the plant for " + Num(connection.timeout_s) +
                          " s (last sim time " + std::to_string(sim_time) + " s)",
                      kExitTimeout);
        }
        truth->WaitForData(silence.Remaining(std::chrono::milliseconds(50)));
      }
      return StopRequested() ? kExitError : kExitOk;
    };
    if (at_time_s >= 0.0) {
      truth.emplace(*participant, Topic(connection, rwbc::dds::topics::kPlantGroundTruth),
                    rwbc::dds::Qos{rwbc::dds::QosKind::kBestEffort, 16, false});
      if (const int code = wait_for_sim_time(0.0); code != kExitOk) return code;
    }

    rwbc::Disturbance d;
    d.header().stamp_ns(RealtimeNs());
    d.header().seq(0);
    d.link_name(link.c_str());
    d.wrench_world().force_n(ToVector3(force));
    d.wrench_world().torque_nm(ToVector3(torque));
    d.point_on_link_m(ToVector3(point));
    d.duration_s(duration_s);
    d.start_time_s(std::max(at_time_s, 0.0));
    if (!writer.Write(d)) return Fail(kTool, "Fast DDS refused the Disturbance sample");
    const double wait_s = std::max(connection.timeout_s, 0.1);
    const eprosima::fastrtps::Duration_t ack_timeout(wait_s);
    if (writer.native().wait_for_acknowledgments(ack_timeout) != ReturnCode_t::RETCODE_OK) {
      return Fail(kTool,
                  "the plant did not acknowledge the disturbance within " + Num(wait_s) + " s",
                  kExitTimeout);
    }
    if (at_time_s >= 0.0) {
      // Newest plant time seen before the write: the push starts at T, or on arrival if the
      // plant was past T already.
      const double written_at = sim_time;
      if (const int code = wait_for_sim_time(at_time_s); code != kExitOk) return code;
      std::printf("starts at sim time %.3f s (plant at %.3f s when written)%s\n",
                  std::max(at_time_s, written_at), written_at,
                  written_at > at_time_s ? ": late, it starts on arrival" : "");
    }
    std::printf(
        "pushed %s: force [%.3f %.3f %.3f] N, torque [%.3f %.3f %.3f] N m, point [%.3f %.3f "
        "%.3f] m, %.3f s\n",
        link.c_str(), force[0], force[1], force[2], torque[0], torque[1], torque[2], point[0],
        point[1], point[2], duration_s);
  } catch (const std::exception& e) {
    return Fail(kTool, e.what());
  }
  return kExitOk;
}
