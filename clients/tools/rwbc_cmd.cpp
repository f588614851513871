// rwbc-cmd: lifecycle commands to rwbc-service (rwbc/command), answered on rwbc/status.
#include <CLI/CLI.hpp>
#include <cctype>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <map>

#include "rwbc/clients/common.hpp"
#include "rwbc/dds/enum_names.hpp"
#include "rwbc/dds/reader.hpp"
#include "rwbc/dds/writer.hpp"

namespace {
constexpr const char* kTool = "rwbc-cmd";
/// An unanswered command is written again after this long (the same sample: same request id).
constexpr std::chrono::milliseconds kResendPeriod{500};
using namespace rwbc::clients;

const std::map<std::string, rwbc::CommandKind>& Commands() {
  static const std::map<std::string, rwbc::CommandKind> m = [] {
    std::map<std::string, rwbc::CommandKind> names;
    for (const rwbc::CommandKind kind : rwbc::dds::kCommandKinds) {
      names.emplace(std::string(CommandKindName(kind)), kind);
    }
    return names;
  }();
  return m;
}

// The mode a command should end in, if it names one.
std::optional<rwbc::ServiceMode> ExpectedMode(rwbc::CommandKind kind) {
  switch (kind) {
    case rwbc::COMMAND_KIND_ACTIVATE:
      return rwbc::SERVICE_MODE_ACTIVE;
    case rwbc::COMMAND_KIND_DEACTIVATE:
      return rwbc::SERVICE_MODE_INACTIVE;
    case rwbc::COMMAND_KIND_GRAVITY_COMPENSATION:
      return rwbc::SERVICE_MODE_GRAVITY_COMPENSATION;
    default:
      return std::nullopt;
  }
}

void Print(const rwbc::ServiceStatus& s, bool json) {
  if (json) {
    std::cout << ToJson(s).dump() << std::endl;
  } else {
    std::cout << Describe(s) << std::endl;
  }
}
}  // namespace

int main(int argc, char** argv) {
  ConnectionOptions connection;
  std::string command;
  std::string task;
  bool json = false;

  CLI::App app{
      "rwbc-cmd: send a lifecycle command to rwbc-service and wait until rwbc/status answers it.\n"
      "COMMAND: activate, deactivate, gravity-compensation, hold, clear-fault,\n"
      "         enable-task NAME, disable-task NAME, or status (print the current status only).\n"
      "Exits 2 if the service rejects the command (the reason is printed).\n"
      "Until rwbc/status answers it the same command (same request id and stamp) is written again\n"
      "every 0.5 s: a command written right after discovery can be dropped by a service reader\n"
      "that has not matched this writer yet. The service answers a repeat with its first answer\n"
      "and does not run it again (a repeated hold would abort a goal sent since).",
      kTool};
  app.add_option("command", command, "the command")->required();
  app.add_option("task", task, "task name for enable-task / disable-task");
  app.add_flag("--json", json, "print the ServiceStatus as JSON");
  if (auto code = ParseCommandLine(app, connection, argc, argv)) return *code;
  const bool status_only = command == "status";
  const auto it = Commands().find(command);
  if (!status_only && it == Commands().end()) {
    return Fail(kTool, "unknown command '" + command +
                           "' (activate, deactivate, gravity-compensation, hold, clear-fault, "
                           "enable-task NAME, disable-task NAME, status)");
  }
  const bool needs_task = !status_only && (it->second == rwbc::COMMAND_KIND_ENABLE_TASK ||
                                           it->second == rwbc::COMMAND_KIND_DISABLE_TASK);
  if (needs_task && task.empty()) return Fail(kTool, command + " needs a task NAME");
  if (!needs_task && !task.empty()) return Fail(kTool, command + " takes no task name");
  if (task.size() > 64) return Fail(kTool, "task name longer than 64 characters");

  InstallStopHandlers();
  try {
    auto participant = MakeParticipant(connection, kTool);
    rwbc::dds::Reader<rwbc::ServiceStatus> status_reader(
        *participant, Topic(connection, rwbc::dds::topics::kStatus), rwbc::dds::LatchedQos());
    rwbc::ServiceStatus status;
    if (status_only) {
      const Deadline deadline(connection.timeout_s);
      while (!StopRequested() && !deadline.expired()) {
        if (status_reader.Take(status)) {
          Print(status, json);
          return kExitOk;
        }
        status_reader.WaitForData(deadline.Remaining());
      }
      return Fail(kTool, "no ServiceStatus within " + Num(connection.timeout_s) + " s",
                  kExitTimeout);
    }

    rwbc::dds::Writer<rwbc::ServiceCommand> writer(
        *participant, Topic(connection, rwbc::dds::topics::kCommand), rwbc::dds::ReliableQos(16));
    if (auto code = WaitForService(writer, status_reader, connection, kTool)) return *code;
    rwbc::ServiceCommand cmd;
    cmd.header().stamp_ns(RealtimeNs());
    cmd.header().seq(0);
    cmd.request_id(NewRequestId());
    cmd.command(it->second);
    cmd.task_name(task.c_str());
    if (!writer.Write(cmd)) return Fail(kTool, "Fast DDS refused the ServiceCommand sample");

    // Matching is seen per side: our writer can match the service's reader before that reader
    // has matched our writer, and a reliable volatile reader then drops the command for good.
    const std::optional<rwbc::ServiceMode> expected = ExpectedMode(it->second);
    const Deadline deadline(connection.timeout_s);
    bool answered = false;
    int sends = 1;
    auto next_send = std::chrono::steady_clock::now() + kResendPeriod;
    while (!StopRequested() && !deadline.expired()) {
      if (!answered && std::chrono::steady_clock::now() >= next_send) {
        if (!writer.Write(cmd)) return Fail(kTool, "Fast DDS refused the ServiceCommand sample");
        ++sends;
        next_send = std::chrono::steady_clock::now() + kResendPeriod;
      }
      if (!status_reader.Take(status)) {
        status_reader.WaitForData(deadline.Remaining(kResendPeriod / 5));
        continue;
      }
      if (status.last_request_id() != cmd.request_id()) continue;
      answered = true;
      if (status.last_command_result() == rwbc::COMMAND_RESULT_REJECTED) {
        Print(status, json);
        // Most of the service's reasons start with the command's name ("HOLD rejected: ...",
        // "ACTIVATE failed: ..."): those are printed as they are, the others after the command.
        const std::string reason = status.last_command_reason().to_string();
        std::string upper = command;
        for (char& ch : upper) ch = ch == '-' ? '_' : static_cast<char>(std::toupper(ch));
        return Fail(kTool,
                    reason.rfind(upper + " ", 0) == 0 ? reason : command + " rejected: " + reason,
                    kExitRejected);
      }
      // Accepted: a mode change may be published a sample later; wait for it.
      if (!expected || status.mode() == *expected) {
        Print(status, json);
        return kExitOk;
      }
    }
    if (answered) {
      Print(status, json);
      return Fail(kTool,
                  command + " accepted but the mode is " + std::string(ModeName(status.mode())) +
                      " after " + Num(connection.timeout_s) + " s",
                  kExitFailed);
    }
    return Fail(kTool,
                "no answer to " + command + " (request " + std::to_string(cmd.request_id()) +
                    ") within " + Num(connection.timeout_s) + " s (sent " + std::to_string(sends) +
                    " times)",
                kExitTimeout);
  } catch (const std::exception& e) {
    return Fail(kTool, e.what());
  }
}
