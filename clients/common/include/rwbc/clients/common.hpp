#pragma once
/// \file
/// Shared pieces of the rwbc command-line clients: connection options, stop flag, deadlines,
/// enum names, JSON rendering of every message, quaternion helpers and the topic table used by
/// rwbc-echo.

#include <array>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "rwbc/dds/participant.hpp"
#include "rwbc/dds/qos.hpp"
#include "rwbc/dds/topics.hpp"

namespace CLI {
class App;
class Validator;
}  // namespace CLI

namespace rwbc::clients {

/// Exit codes shared by every client (documented in each --help).
enum ExitCode : int {
  kExitOk = 0,
  kExitError = 1,     ///< bad arguments, DDS setup failure, I/O error
  kExitRejected = 2,  ///< the service answered with a rejection
  kExitFailed = 3,    ///< goal aborted/preempted, or record's gap check failed
  kExitTimeout = 4,   ///< no peer matched / no answer within the timeout
};

/// Where a client connects: DDS domain, robot namespace and how long it waits for peers and
/// answers.
struct ConnectionOptions {
  std::uint32_t domain_id{0};
  std::string robot_namespace;
  double timeout_s{10.0};
};

/// Adds --domain, --namespace and --timeout to \p app, bound to \p options.
void AddConnectionOptions(CLI::App& app, ConnectionOptions& options);

/// CLI11 checks with short messages ("-3: expected a number >= 0"; CLI11's own range checks print
/// the largest double in full).
CLI::Validator NonNegative();
CLI::Validator Positive();

/// \p v as a short number ("%g": 10, 0.25, 1.8e+308).
std::string Num(double v);

/// Epilog for --help: the profile rule and the exit codes.
std::string HelpFooter();

/// Parses the command line. \return nullopt to go on, else the exit code (--help: 0, a parse
/// error: 1, after CLI11 printed it).
std::optional<int> ParseCommandLine(CLI::App& app, int argc, char** argv);
/// Adds the connection options and the help footer to \p app, then parses as above.
std::optional<int> ParseCommandLine(CLI::App& app, ConnectionOptions& connection, int argc,
                                    char** argv);

/// Validates \p options (namespace syntax) and creates the participant named \p client_name.
/// \throws std::runtime_error naming the problem.
std::unique_ptr<rwbc::dds::Participant> MakeParticipant(const ConnectionOptions& options,
                                                        const std::string& client_name);

/// \return the full topic name of \p suffix in \p options' namespace.
std::string Topic(const ConnectionOptions& options, std::string_view suffix);

/// Installs SIGINT/SIGTERM handlers that only set a flag (see StopRequested()).
void InstallStopHandlers();
/// \return true once SIGINT or SIGTERM arrived.
bool StopRequested();

/// A wall-clock deadline.
class Deadline {
 public:
  explicit Deadline(double seconds);
  [[nodiscard]] bool expired() const;
  /// \return the time left, at most \p cap.
  [[nodiscard]] std::chrono::milliseconds Remaining(
      std::chrono::milliseconds cap = std::chrono::milliseconds(100)) const;

 private:
  std::chrono::steady_clock::time_point end_;
};

/// \return CLOCK_REALTIME in nanoseconds (the stamp of client samples).
std::uint64_t RealtimeNs();

/// \return a request / goal id: > 0 and, in practice, unique per client invocation (time based).
std::uint64_t NewRequestId();

/// Prints "<tool>: error: <reason>" to stderr. \return \p code.
int Fail(std::string_view tool, std::string_view reason, int code = kExitError);

/// Waits until a request writer and its answer reader both match rwbc-service (reliable and
/// volatile: a request is written only once both directions are matched).
/// \return nullopt once they are, else kExitTimeout after printing what was not matched.
template <class Writer, class Reader>
std::optional<int> WaitForService(const Writer& writer, const Reader& answer_reader,
                                  const ConnectionOptions& connection, std::string_view tool) {
  const Deadline match(connection.timeout_s);
  while (!StopRequested() && !match.expired() &&
         !(writer.matched_count() > 0 && answer_reader.matched_count() > 0)) {
    writer.WaitForMatch(match.Remaining(std::chrono::milliseconds(20)));
  }
  if (writer.matched_count() > 0 && answer_reader.matched_count() > 0) return std::nullopt;
  return Fail(tool,
              "rwbc-service not found on domain " + std::to_string(connection.domain_id) +
                  " within " + Num(connection.timeout_s) +
                  " s (request readers: " + std::to_string(writer.matched_count()) +
                  ", answer writers: " + std::to_string(answer_reader.matched_count()) + ")",
              kExitTimeout);
}

// ---- enum names -----------------------------------------------------------------------------

std::string_view ModeName(rwbc::ServiceMode mode);
std::string_view GoalStateName(rwbc::GoalState state);
std::string_view GoalKindName(rwbc::GoalKind kind);
std::string_view InterpolationName(rwbc::Interpolation interpolation);
std::string_view CommandKindName(rwbc::CommandKind kind);
std::string_view CommandResultName(rwbc::CommandResult result);
std::string_view JointModeName(rwbc::JointMode mode);

// ---- JSON rendering (one object per sample; rwbc-echo, rwbc-goal --json) ---------------------

nlohmann::json ToJson(const rwbc::Pose& pose);
nlohmann::json ToJson(const rwbc::Vector3& v);
nlohmann::json ToJson(const rwbc::Quaternion& q);
nlohmann::json ToJson(const rwbc::Pose2D& p);
nlohmann::json ToJson(const rwbc::Twist2D& t);
nlohmann::json ToJson(const rwbc::Wrench& w);
nlohmann::json ToJson(const rwbc::SensorState& m);
nlohmann::json ToJson(const rwbc::ActuatorCommand& m);
nlohmann::json ToJson(const rwbc::Disturbance& m);
nlohmann::json ToJson(const rwbc::ObstacleArray& m);
nlohmann::json ToJson(const rwbc::RobotState& m);
nlohmann::json ToJson(const rwbc::Diagnostics& m);
/// The URDF text is summarised as its byte count unless \p with_urdf.
nlohmann::json ToJson(const rwbc::RobotDescription& m, bool with_urdf = false);
nlohmann::json ToJson(const rwbc::TcpGoal& m);
nlohmann::json ToJson(const rwbc::PostureGoal& m);
nlohmann::json ToJson(const rwbc::GoalStatus& m);
nlohmann::json ToJson(const rwbc::GainUpdate& m);
nlohmann::json ToJson(const rwbc::GainStatus& m);
nlohmann::json ToJson(const rwbc::ServiceCommand& m);
nlohmann::json ToJson(const rwbc::ServiceStatus& m);
nlohmann::json ToJson(const rwbc::PlantGroundTruth& m);
nlohmann::json ToJson(const rwbc::ContactArray& m);

/// One-line human summary of a goal status ("goal 17 SUCCEEDED progress 1.00 ...").
std::string Describe(const rwbc::GoalStatus& m);
/// One-line human summary of a service status.
std::string Describe(const rwbc::ServiceStatus& m);

// ---- quaternions (x, y, z, w; Hamilton) -----------------------------------------------------

/// \return the quaternion of roll-pitch-yaw (URDF convention: R = Rz(yaw) Ry(pitch) Rx(roll)).
rwbc::Quaternion QuaternionFromRpy(double roll, double pitch, double yaw);
/// \return true if every element of \p v is finite.
bool AllFinite(const std::vector<double>& v);
/// \return v[0..2] as a vector (command-line options checked for three elements).
rwbc::Vector3 ToVector3(const std::vector<double>& v);
/// \return v[0..3] as a quaternion x, y, z, w (command-line options checked for four elements).
rwbc::Quaternion ToQuaternion(const std::vector<double>& v);
/// \return a * b.
rwbc::Quaternion Multiply(const rwbc::Quaternion& a, const rwbc::Quaternion& b);
/// \return |q|.
double Norm(const rwbc::Quaternion& q);
/// \return q / |q|. \throws std::invalid_argument if |q| is 0 or not finite.
rwbc::Quaternion Normalized(const rwbc::Quaternion& q);
/// \return the angle (rad, 0..pi) of the rotation taking \p a to \p b.
double AngleBetween(const rwbc::Quaternion& a, const rwbc::Quaternion& b);

/// \return the index in \p state.tcps() of the TCP named \p name (as the service names it, the
/// name the goal is sent with), or -1.
int FindTcp(const rwbc::RobotState& state, const std::string& name);

// ---- the topic table ------------------------------------------------------------------------

/// A topic of the topic table (docs/api.md) as clients read it.
struct TopicEntry {
  std::string_view suffix;     ///< e.g. "state"
  std::string_view type_name;  ///< e.g. "RobotState"
  rwbc::dds::Qos reader_qos;   ///< compatible with the writer's offered QoS
  std::string_view purpose;
};

/// \return every topic rwbc-echo can print.
const std::vector<TopicEntry>& TopicTable();
/// \return the entry whose suffix is \p name, or whose full name (with the namespace) is \p name;
/// nullptr if none.
const TopicEntry* FindTopic(std::string_view name, std::string_view robot_namespace);

/// A reader of any table topic that hands every sample over as JSON.
class JsonReader {
 public:
  virtual ~JsonReader() = default;
  JsonReader() = default;
  JsonReader(const JsonReader&) = delete;
  JsonReader& operator=(const JsonReader&) = delete;
  JsonReader(JsonReader&&) = delete;
  JsonReader& operator=(JsonReader&&) = delete;
  /// Takes the next sample. \return false if none is unread.
  virtual bool Take(nlohmann::json& out) = 0;
  /// Waits up to \p timeout for an unread sample.
  virtual bool WaitForData(std::chrono::milliseconds timeout) = 0;
  [[nodiscard]] virtual std::int32_t matched_count() const = 0;
};

/// \return a polled reader of \p entry's topic in \p robot_namespace.
/// \param with_urdf include the URDF text of RobotDescription samples.
std::unique_ptr<JsonReader> MakeJsonReader(rwbc::dds::Participant& participant,
                                           const TopicEntry& entry,
                                           std::string_view robot_namespace, bool with_urdf);

}  // namespace rwbc::clients
