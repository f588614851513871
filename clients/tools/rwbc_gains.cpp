// rwbc-gains: reads the controller parameters in force (get) or changes them (set).
#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>

#include "rwbc/clients/common.hpp"
#include "rwbc/dds/reader.hpp"
#include "rwbc/dds/writer.hpp"

namespace {

constexpr const char* kTool = "rwbc-gains";
/// An unanswered GainUpdate is written again after this long (same request id).
constexpr std::chrono::milliseconds kResendPeriod{500};
using namespace rwbc::clients;

// "NAME=VALUE" → a Parameter (every parameter of the table is one number). \return "" or why not.
std::string ParseAssignment(const std::string& text, rwbc::Parameter& out) {
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0) return "expected NAME=VALUE, got '" + text + "'";
  const std::string name = text.substr(0, eq);
  if (name.size() > 64) return "parameter name longer than 64 characters: " + name;
  out.name(name.c_str());
  out.values().clear();
  const std::string item = text.substr(eq + 1);
  if (item.empty()) return name + ": no value";
  if (item.find(',') != std::string::npos) {
    return name + ": '" + item + "': one value expected (every parameter is one number)";
  }
  try {
    std::size_t used = 0;
    // nan/inf are passed on: the service validates values, and says why it rejects them.
    const double v = std::stod(item, &used);
    if (used != item.size()) throw std::invalid_argument("trailing");
    out.values().push_back(v);
  } catch (const std::exception&) {
    return name + ": '" + item + "' is not a number";
  }
  return "";
}

/// Prints the answer and the parameters whose names are in \p only (all when empty).
void Print(const rwbc::GainStatus& s, bool json, const std::vector<std::string>& only = {}) {
  if (json) {
    std::cout << ToJson(s).dump() << std::endl;
    return;
  }
  std::printf("request %llu %s%s%s\n", static_cast<unsigned long long>(s.request_id()),
              s.accepted() ? "ACCEPTED" : "REJECTED", s.reason().size() > 0 ? ": " : "",
              s.reason().c_str());
  for (const rwbc::Parameter& p : s.parameters()) {
    if (!only.empty() && std::find(only.begin(), only.end(), p.name().to_string()) == only.end()) {
      continue;
    }
    std::printf("  %-48s", p.name().c_str());
    for (std::size_t i = 0; i < p.values().size(); ++i) {
      std::printf("%s%.10g", i == 0 ? " " : ", ", p.values()[i]);
    }
    std::printf("\n");
  }
}

int Get(rwbc::dds::Reader<rwbc::GainStatus>& status_reader, const ConnectionOptions& connection,
        const std::string& filter, bool json) {
  rwbc::GainStatus status;
  const Deadline deadline(connection.timeout_s);
  while (!StopRequested() && !deadline.expired()) {
    if (status_reader.Take(status)) {
      if (!filter.empty()) {
        std::erase_if(status.parameters(), [&](const rwbc::Parameter& p) {
          return p.name().to_string().find(filter) == std::string::npos;
        });
      }
      Print(status, json);
      return kExitOk;
    }
    status_reader.WaitForData(deadline.Remaining());
  }
  return Fail(kTool,
              "no GainStatus on " + Topic(connection, rwbc::dds::topics::kGainsStatus) +
                  " within " + Num(connection.timeout_s) + " s",
              kExitTimeout);
}

int Set(rwbc::dds::Participant& participant, rwbc::dds::Reader<rwbc::GainStatus>& status_reader,
        const ConnectionOptions& connection, rwbc::GainUpdate& update, bool json) {
  rwbc::dds::Writer<rwbc::GainUpdate> writer(
      participant, Topic(connection, rwbc::dds::topics::kGainsUpdate), rwbc::dds::ReliableQos(16));
  if (auto code = WaitForService(writer, status_reader, connection, kTool)) return *code;
  update.header().stamp_ns(RealtimeNs());
  update.header().seq(0);
  update.request_id(NewRequestId());
  if (!writer.Write(update)) return Fail(kTool, "Fast DDS refused the GainUpdate sample");
  std::vector<std::string> changed;
  for (const rwbc::Parameter& p : update.parameters()) changed.push_back(p.name().to_string());
  // Matching is seen per side: our writer can match the service's reader before that reader
  // has matched our writer, and a reliable volatile reader then drops the update for good
  // (the flake of clients.goal). So the same update (same request id) is written again until
  // its answer arrives; the service answers a repeated request id with its first answer
  // instead of applying it twice.
  rwbc::GainStatus status;
  const Deadline deadline(connection.timeout_s);
  auto next_send = std::chrono::steady_clock::now() + kResendPeriod;
  int sends = 1;
  while (!StopRequested() && !deadline.expired()) {
    if (!status_reader.Take(status)) {
      if (std::chrono::steady_clock::now() >= next_send) {
        writer.Write(update);
        ++sends;
        next_send = std::chrono::steady_clock::now() + kResendPeriod;
      }
      status_reader.WaitForData(deadline.Remaining());
      continue;
    }
    if (status.request_id() != update.request_id()) continue;  // the latched previous answer
    Print(status, json, changed);
    if (!status.accepted()) {
      return Fail(kTool, "update rejected: " + status.reason().to_string(), kExitRejected);
    }
    return kExitOk;
  }
  return Fail(kTool,
              "no answer to gain update " + std::to_string(update.request_id()) + " within " +
                  Num(connection.timeout_s) + " s (sent " + std::to_string(sends) + " times)",
              kExitTimeout);
}

}  // namespace

int main(int argc, char** argv) {
  ConnectionOptions connection;
  std::vector<std::string> assignments;
  double ramp_s = 0.0;
  bool json = false;
  std::string filter;

  CLI::App app{
      "rwbc-gains: controller parameters of rwbc-service.\n"
      "  get: print the parameters in force (rwbc/gains/status, latched)\n"
      "  set NAME=VALUE ...: one atomic GainUpdate (all or nothing), ramped over --ramp seconds;\n"
      "      waits for the service's answer, prints the parameters it set (--json: the whole\n"
      "      GainStatus) and exits 2 if it rejects the set.\n"
      "Names as in controller.yaml, e.g. cartesian.right.stiffness_translational.",
      kTool};
  app.require_subcommand(1);
  app.footer(HelpFooter());
  CLI::App* get = app.add_subcommand("get", "print the parameters in force");
  get->add_option("--filter", filter, "print only parameters whose name contains this");
  CLI::App* set = app.add_subcommand("set", "change parameters");
  set->add_option("assignments", assignments, "NAME=VALUE")->required();
  set->add_option("--ramp", ramp_s, "ramp time, s")
      ->check(CLI::Range(0.0, 600.0))
      ->capture_default_str();
  for (CLI::App* sub : {get, set}) {
    sub->add_flag("--json", json, "print the GainStatus as JSON");
    AddConnectionOptions(*sub, connection);
  }
  if (auto code = ParseCommandLine(app, argc, argv)) return *code;

  rwbc::GainUpdate update;
  if (set->parsed()) {
    if (assignments.size() > 64) return Fail(kTool, "more than 64 parameters in one update");
    for (const std::string& a : assignments) {
      rwbc::Parameter p;
      const std::string error = ParseAssignment(a, p);
      if (!error.empty()) return Fail(kTool, error);
      update.parameters().push_back(p);
    }
    update.ramp_time_s(ramp_s);
  }

  InstallStopHandlers();
  try {
    auto participant = MakeParticipant(connection, kTool);
    rwbc::dds::Reader<rwbc::GainStatus> status_reader(
        *participant, Topic(connection, rwbc::dds::topics::kGainsStatus), rwbc::dds::LatchedQos());
    if (get->parsed()) return Get(status_reader, connection, filter, json);
    return Set(*participant, status_reader, connection, update, json);
  } catch (const std::exception& e) {
    return Fail(kTool, e.what());
  }
}
