// rwbc-echo: prints the samples of any rwbc topic as JSON, one object per line.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>

#include "rwbc/clients/common.hpp"

namespace {
constexpr const char* kTool = "rwbc-echo";
}

int main(int argc, char** argv) {
  using namespace rwbc::clients;
  ConnectionOptions connection;
  std::string topic_name;
  std::uint64_t count = 0;
  bool pretty = false;
  bool with_urdf = false;
  bool list = false;

  CLI::App app{
      "rwbc-echo: print the samples of an rwbc topic as JSON (one object per line).\n"
      "TOPIC is a suffix of the topic table (e.g. state, goal/status, plant/ground_truth) or the\n"
      "full name with the namespace; --list prints the table. Waits --timeout seconds for each\n"
      "sample; fails (exit 4) if one does not come.",
      kTool};
  app.add_option("topic", topic_name, "topic to print");
  app.add_option("--count,-n", count, "stop after N samples (0 = until SIGINT)")
      ->check(NonNegative())
      ->capture_default_str();
  app.add_flag("--pretty", pretty, "indent the JSON");
  app.add_flag("--urdf", with_urdf, "include the URDF text of robot_description samples");
  app.add_flag("--list", list, "list the topics and exit");
  if (auto code = ParseCommandLine(app, connection, argc, argv)) return *code;

  if (list) {
    for (const TopicEntry& e : TopicTable()) {
      std::printf("%-22.*s %-18.*s %.*s\n", static_cast<int>(e.suffix.size()), e.suffix.data(),
                  static_cast<int>(e.type_name.size()), e.type_name.data(),
                  static_cast<int>(e.purpose.size()), e.purpose.data());
    }
    return kExitOk;
  }
  if (topic_name.empty()) return Fail(kTool, "a TOPIC is required (see --list)");
  const TopicEntry* entry = FindTopic(topic_name, connection.robot_namespace);
  if (entry == nullptr) {
    return Fail(kTool, "unknown topic '" + topic_name + "' (see --list for the topics)");
  }

  InstallStopHandlers();
  try {
    auto participant = MakeParticipant(connection, kTool);
    auto reader = MakeJsonReader(*participant, *entry, connection.robot_namespace, with_urdf);
    std::uint64_t printed = 0;
    nlohmann::json sample;
    while (!StopRequested() && (count == 0 || printed < count)) {
      const Deadline deadline(connection.timeout_s);
      bool got = false;
      while (!StopRequested() && !deadline.expired()) {
        if (reader->Take(sample)) {
          got = true;
          break;
        }
        reader->WaitForData(deadline.Remaining());
      }
      if (StopRequested()) break;
      if (!got) {
        return Fail(kTool,
                    "no sample on " + Topic(connection, entry->suffix) + " within " +
                        Num(connection.timeout_s) + " s (" +
                        std::to_string(reader->matched_count()) + " writer(s) matched, domain " +
                        std::to_string(connection.domain_id) + ")",
                    kExitTimeout);
      }
      std::cout << (pretty ? sample.dump(2) : sample.dump()) << '\n';
      std::cout.flush();
      ++printed;
    }
  } catch (const std::exception& e) {
    return Fail(kTool, e.what());
  }
  return kExitOk;
}
