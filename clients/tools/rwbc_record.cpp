// rwbc-record: records rwbc/state and rwbc/diagnostics (optionally the plant's ground truth) to
// CSV, every sample, and checks by sequence numbers that none was lost.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <mutex>
#include <thread>

#include "rwbc/clients/common.hpp"
#include "rwbc/dds/reader.hpp"

namespace {

constexpr const char* kTool = "rwbc-record";
using namespace rwbc::clients;

// Samples received / expected from the header sequence numbers of one writer.
struct SeqCount {
  std::uint64_t received{0};
  std::uint64_t first{0};
  std::uint64_t last{0};
  std::uint64_t out_of_order{0};  // duplicates or older than the newest (best-effort reordering)

  void Add(std::uint64_t seq) {
    if (received == 0) {
      first = last = seq;
    } else if (seq > last) {
      last = seq;
    } else {
      ++out_of_order;
    }
    ++received;
  }
  [[nodiscard]] std::uint64_t expected() const { return received == 0 ? 0 : last - first + 1; }
  [[nodiscard]] std::uint64_t missing() const {
    const std::uint64_t in_order = received - out_of_order;
    return expected() > in_order ? expected() - in_order : 0;
  }
};

// One CSV value: a double (printed with 17 significant digits), or an integer that must stay exact
// (stamps in ns, sequence numbers, steps, goal ids: a double holds integers only up to 2^53, and
// the clients' time-based goal ids are ~1e17).
struct Cell {
  Cell(double v) : value(v) {}  // NOLINT(google-explicit-constructor): rows are lists of doubles
  static Cell Exact(std::uint64_t n) {
    Cell c(0.0);
    c.integer = n;
    c.is_integer = true;
    return c;
  }
  double value;
  std::uint64_t integer{0};
  bool is_integer{false};
};

// What each file covers: the plant steps from the first state (or ground-truth) sample to the
// last one written, in plant time (both are stamped with the plant's simulation time). --count
// closes it after N state samples, --duration at the first sample stamped T s or more after the
// first; diagnostics (stamped in wall time) are kept to the same steps.
class Window {
 public:
  enum class Verdict { kWrite, kDrop, kWait };

  Window(std::uint64_t count, double duration_s)
      : count_(count),
        duration_ns_(duration_s > 0 ? static_cast<std::uint64_t>(std::llround(duration_s * 1e9))
                                    : 0) {}

  /// A state or ground-truth sample: opens the window, extends it, or closes it.
  Verdict Clock(std::uint64_t step, std::uint64_t stamp_ns, bool is_state) {
    if (!started_) {
      started_ = true;
      first_step_ = last_step_ = step;
      first_stamp_ns_ = stamp_ns;
    }
    if (step < first_step_) return Verdict::kDrop;
    if (closed_) return step <= last_step_ ? Verdict::kWrite : Verdict::kDrop;
    if (duration_ns_ > 0 && stamp_ns - first_stamp_ns_ >= duration_ns_) {
      closed_ = true;
      return Verdict::kDrop;
    }
    last_step_ = std::max(last_step_, step);
    if (is_state && count_ > 0 && ++states_ == count_) closed_ = true;
    return Verdict::kWrite;
  }

  /// A diagnostics sample: written inside the window, held until the window reaches its step.
  [[nodiscard]] Verdict Follow(std::uint64_t step) const {
    if (!started_) return Verdict::kWait;
    if (step < first_step_) return Verdict::kDrop;
    if (step <= last_step_) return Verdict::kWrite;
    return closed_ ? Verdict::kDrop : Verdict::kWait;
  }

  /// No more samples will come (stop signal): what waits beyond the window is dropped.
  void Close() { closed_ = true; }
  [[nodiscard]] bool closed() const { return closed_; }

 private:
  std::uint64_t count_;
  std::uint64_t duration_ns_;
  std::uint64_t states_{0};
  bool started_{false};
  bool closed_{false};
  std::uint64_t first_step_{0};
  std::uint64_t last_step_{0};
  std::uint64_t first_stamp_ns_{0};
};

// A topic recorded to one CSV file: the DDS thread queues, the main thread writes what the
// window lets through.
template <class T>
class Recorder {
 public:
  using HeaderFn = std::function<std::vector<std::string>(const T&)>;
  using RowFn = std::function<void(const T&, std::vector<Cell>&)>;
  using VerdictFn = std::function<Window::Verdict(const T&)>;

  /// \param reliable a reliable reader (every sample; the service's state and diagnostics
  ///   writers are reliable keep-last) or a best-effort one (the plant's debug topics).
  Recorder(rwbc::dds::Participant& participant, const std::string& topic, const std::string& path,
           HeaderFn header, RowFn row, bool reliable)
      : topic_(topic),
        path_(path),
        header_(std::move(header)),
        row_(std::move(row)),
        reader_(participant, topic,
                rwbc::dds::Qos{
                    reliable ? rwbc::dds::QosKind::kReliable : rwbc::dds::QosKind::kBestEffort, 256,
                    false},
                [this](const T& sample) {
                  const std::lock_guard lock(mutex_);
                  queue_.push_back(sample);
                }) {
    out_.open(path_);
    if (!out_) throw std::runtime_error(path_ + ": cannot open for writing");
  }

  /// Writes the queued samples \p verdict lets through, in order, up to the first it holds back.
  /// \return whether any sample arrived since the last call.
  bool Drain(const VerdictFn& verdict) {
    {
      const std::lock_guard lock(mutex_);
      for (T& s : queue_) pending_.push_back(std::move(s));
      queue_.clear();
    }
    const bool arrived = pending_.size() > held_;
    while (!pending_.empty()) {
      const Window::Verdict v = verdict(pending_.front());
      if (v == Window::Verdict::kWait) break;
      if (v == Window::Verdict::kWrite) Write(pending_.front());
      pending_.pop_front();
    }
    held_ = pending_.size();
    out_.flush();
    if (!out_) throw std::runtime_error(path_ + ": write failed");
    return arrived;
  }

  [[nodiscard]] const SeqCount& count() const { return count_; }
  [[nodiscard]] const std::string& topic() const { return topic_; }
  [[nodiscard]] const std::string& path() const { return path_; }
  [[nodiscard]] std::uint64_t shape_changes() const { return shape_changes_; }

 private:
  void Write(const T& s) {
    count_.Add(s.header().seq());
    if (columns_ == 0) {
      const std::vector<std::string> names = header_(s);
      columns_ = names.size();
      for (std::size_t i = 0; i < names.size(); ++i) out_ << (i ? "," : "") << names[i];
      out_ << '\n';
    }
    values_.clear();
    row_(s, values_);
    // The header is fixed by the first sample; a sample of another shape is padded / cut.
    if (values_.size() != columns_) ++shape_changes_;
    values_.resize(columns_, Cell(std::numeric_limits<double>::quiet_NaN()));
    char buf[32];
    for (std::size_t i = 0; i < values_.size(); ++i) {
      if (values_[i].is_integer) {
        std::snprintf(buf, sizeof buf, "%llu", static_cast<unsigned long long>(values_[i].integer));
      } else {
        std::snprintf(buf, sizeof buf, "%.17g", values_[i].value);
      }
      out_ << (i ? "," : "") << buf;
    }
    out_ << '\n';
  }

  std::string topic_;
  std::string path_;
  HeaderFn header_;
  RowFn row_;
  std::ofstream out_;
  std::size_t columns_{0};
  std::vector<Cell> values_;
  SeqCount count_;
  std::uint64_t shape_changes_{0};
  std::deque<T> pending_;  // main thread only
  std::size_t held_{0};    // samples left in pending_ by the last Drain
  std::mutex mutex_;
  std::deque<T> queue_;
  rwbc::dds::Reader<T> reader_;  // last: destroyed first, so no callback sees a dead member
};

void PushPose(const rwbc::Pose& p, std::vector<Cell>& v) {
  v.insert(v.end(),
           {p.position_m().x(), p.position_m().y(), p.position_m().z(), p.orientation().x(),
            p.orientation().y(), p.orientation().z(), p.orientation().w()});
}

void PoseNames(const std::string& prefix, std::vector<std::string>& n) {
  for (const char* c : {"x", "y", "z", "qx", "qy", "qz", "qw"}) n.push_back(prefix + c);
}

std::string Sanitize(std::string s) {
  for (char& c : s) {
    if (c == ',' || c == ' ' || c == '\n' || c == '"') c = '_';
  }
  return s;
}

std::vector<std::string> StateHeader(const rwbc::RobotState& s,
                                     const std::vector<std::string>& joint_names) {
  std::vector<std::string> n{"t_s",    "stamp_ns",   "seq",     "step",    "mode",       "base_x",
                             "base_y", "base_theta", "base_vx", "base_vy", "base_vtheta"};
  for (const rwbc::TcpState& t : s.tcps()) {
    const std::string p = Sanitize(t.name().to_string()) + "_";
    PoseNames(p, n);
    PoseNames(p + "des_", n);
    for (const char* c : {"ex", "ey", "ez", "erx", "ery", "erz", "pos_err", "rot_err", "goal_id"}) {
      n.push_back(p + c);
    }
  }
  const std::size_t joints = s.positions_rad().size();
  for (const char* kind : {"q_", "tau_cmd_", "tau_meas_"}) {
    for (std::size_t i = 0; i < joints; ++i) {
      n.push_back(kind +
                  (joint_names.size() == joints ? Sanitize(joint_names[i]) : std::to_string(i)));
    }
  }
  return n;
}

void StateRow(const rwbc::RobotState& s, std::vector<Cell>& v) {
  v.insert(v.end(), {static_cast<double>(s.header().stamp_ns()) * 1e-9,
                     Cell::Exact(s.header().stamp_ns()), Cell::Exact(s.header().seq()),
                     Cell::Exact(s.step()), static_cast<double>(s.mode()), s.base_pose().x_m(),
                     s.base_pose().y_m(), s.base_pose().theta_rad(), s.base_twist().vx_m_per_s(),
                     s.base_twist().vy_m_per_s(), s.base_twist().vtheta_rad_per_s()});
  for (const rwbc::TcpState& t : s.tcps()) {
    PushPose(t.actual_pose(), v);
    PushPose(t.desired_pose(), v);
    const rwbc::Vector3& e = t.position_error_m();
    const rwbc::Vector3& r = t.orientation_error_rad();
    v.insert(v.end(),
             {e.x(), e.y(), e.z(), r.x(), r.y(), r.z(),
              std::sqrt(e.x() * e.x() + e.y() * e.y() + e.z() * e.z()),
              std::sqrt(r.x() * r.x() + r.y() * r.y() + r.z() * r.z()), Cell::Exact(t.goal_id())});
  }
  // Sequences of another length than the first sample's are padded or cut by the recorder.
  v.insert(v.end(), s.positions_rad().begin(), s.positions_rad().end());
  std::vector<double> tau = s.commanded_torques_nm();
  tau.resize(s.positions_rad().size(), std::numeric_limits<double>::quiet_NaN());
  v.insert(v.end(), tau.begin(), tau.end());
  tau = s.measured_torques_nm();
  tau.resize(s.positions_rad().size(), std::numeric_limits<double>::quiet_NaN());
  v.insert(v.end(), tau.begin(), tau.end());
}

std::vector<std::string> DiagnosticsHeader(const rwbc::Diagnostics& d) {
  std::vector<std::string> n{"t_s",
                             "stamp_ns",
                             "seq",
                             "step",
                             "compute_time_s",
                             "compute_time_max_s",
                             "excess_power_max_w",
                             "injected_energy_j",
                             "tank_energy_j",
                             "tank_blend_max",
                             "potential_energy_j",
                             "collision_potential_energy_j",
                             "min_self_collision_distance_m",
                             "min_obstacle_distance_m",
                             "icr_x",
                             "icr_y",
                             "icr_z",
                             "icr_singularity_distance",
                             "active_collision_pairs"};
  for (std::size_t i = 0; i < d.manipulability().size(); ++i) {
    n.push_back("manipulability_" + std::to_string(i));
  }
  for (const rwbc::TaskDiagnostics& t : d.tasks()) {
    const std::string name = Sanitize(t.name().to_string());
    n.push_back("task_" + name + "_torque_nm");
    n.push_back("task_" + name + "_active");
    n.push_back("task_" + name + "_level");
  }
  return n;
}

void DiagnosticsRow(const rwbc::Diagnostics& d, std::vector<Cell>& v) {
  v.insert(v.end(),
           {static_cast<double>(d.header().stamp_ns()) * 1e-9, Cell::Exact(d.header().stamp_ns()),
            Cell::Exact(d.header().seq()), Cell::Exact(d.step()), d.compute_time_s(),
            d.compute_time_max_s(), d.excess_power_max_w(), d.injected_energy_j(),
            d.tank_energy_j(), d.tank_blend_max(), d.potential_energy_j(),
            d.collision_potential_energy_j(), d.min_self_collision_distance_m(),
            d.min_obstacle_distance_m(), d.icr_sphere().x(), d.icr_sphere().y(), d.icr_sphere().z(),
            d.icr_singularity_distance(), static_cast<double>(d.active_collision_pairs().size())});
  v.insert(v.end(), d.manipulability().begin(), d.manipulability().end());
  for (const rwbc::TaskDiagnostics& t : d.tasks()) {
    v.insert(v.end(),
             {t.torque_norm_nm(), t.active() ? 1.0 : 0.0, static_cast<double>(t.priority_level())});
  }
}

std::vector<std::string> TruthHeader(const rwbc::PlantGroundTruth& g) {
  std::vector<std::string> n{"t_s", "stamp_ns", "seq", "step"};
  PoseNames("base_", n);
  for (const rwbc::NamedPose& l : g.links()) PoseNames(Sanitize(l.name().to_string()) + "_", n);
  return n;
}

void TruthRow(const rwbc::PlantGroundTruth& g, std::vector<Cell>& v) {
  v.insert(v.end(), {g.sim_time_s(), Cell::Exact(g.header().stamp_ns()),
                     Cell::Exact(g.header().seq()), Cell::Exact(g.step())});
  PushPose(g.base_pose(), v);
  for (const rwbc::NamedPose& l : g.links()) PushPose(l.pose(), v);
}

template <class T>
nlohmann::json Summary(const Recorder<T>& r) {
  const SeqCount& c = r.count();
  return {
      {"topic", r.topic()},       {"file", r.path()},       {"received", c.received},
      {"expected", c.expected()}, {"missing", c.missing()}, {"out_of_order", c.out_of_order},
      {"first_seq", c.first},     {"last_seq", c.last},     {"shape_changes", r.shape_changes()}};
}

template <class T>
void PrintSummary(const Recorder<T>& r) {
  const SeqCount& c = r.count();
  std::printf(
      "%s: received %llu of %llu expected (seq %llu..%llu), %llu missing, %llu out of "
      "order -> %s\n",
      r.topic().c_str(), static_cast<unsigned long long>(c.received),
      static_cast<unsigned long long>(c.expected()), static_cast<unsigned long long>(c.first),
      static_cast<unsigned long long>(c.last), static_cast<unsigned long long>(c.missing()),
      static_cast<unsigned long long>(c.out_of_order), r.path().c_str());
}

struct Options {
  ConnectionOptions connection;
  std::string out_dir = ".";
  std::string prefix;
  std::uint64_t count = 0;
  double duration_s = 0.0;
  bool check = false;
  bool no_diagnostics = false;
  bool ground_truth = false;
  std::string summary_path;
};

struct Recorders {
  std::unique_ptr<Recorder<rwbc::RobotState>> state;
  std::unique_ptr<Recorder<rwbc::Diagnostics>> diagnostics;
  std::unique_ptr<Recorder<rwbc::PlantGroundTruth>> truth;
};

/// Drains every recorder through \p window. \return whether any clock sample arrived.
bool DrainAll(Recorders& r, Window& window) {
  bool clock = r.state->Drain([&](const rwbc::RobotState& s) {
    return window.Clock(s.step(), s.header().stamp_ns(), true);
  });
  if (r.truth) {
    clock = r.truth->Drain([&](const rwbc::PlantGroundTruth& g) {
      return window.Clock(g.step(), g.header().stamp_ns(), false);
    }) || clock;
  }
  if (r.diagnostics) {
    r.diagnostics->Drain([&](const rwbc::Diagnostics& d) { return window.Follow(d.step()); });
  }
  return clock;
}

/// Records until the window closes or a stop signal. \return the exit code.
int Record(Recorders& r, const Options& o) {
  Window window(o.count, o.duration_s);
  const Deadline first_sample(o.connection.timeout_s);
  bool any = false;
  while (!StopRequested() && !window.closed()) {
    any = DrainAll(r, window) || any;
    if (!any && first_sample.expired()) {
      return Fail(kTool,
                  "no sample on " + r.state->topic() + " within " + Num(o.connection.timeout_s) +
                      " s (domain " + std::to_string(o.connection.domain_id) + ")",
                  kExitTimeout);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));  // batch the file writes
  }
  // Samples in flight at the stop are still written if they are inside the window.
  window.Close();
  DrainAll(r, window);

  PrintSummary(*r.state);
  nlohmann::json summary{{"state", Summary(*r.state)}};
  std::uint64_t missing = r.state->count().missing();
  if (r.diagnostics) {
    PrintSummary(*r.diagnostics);
    summary["diagnostics"] = Summary(*r.diagnostics);
    missing += r.diagnostics->count().missing();
  }
  if (r.truth) {
    PrintSummary(*r.truth);
    summary["ground_truth"] = Summary(*r.truth);
    missing += r.truth->count().missing();
  }
  if (!o.summary_path.empty()) {
    std::ofstream(o.summary_path) << summary.dump(2) << '\n';
  }
  if (o.check && missing > 0) {
    return Fail(kTool, "count check failed: " + std::to_string(missing) + " sample(s) missing",
                kExitFailed);
  }
  if (o.check) std::printf("count check passed: no sample missing\n");
  return kExitOk;
}

int Run(const Options& o) {
  std::filesystem::create_directories(o.out_dir);
  const auto file = [&](const char* name) {
    return (std::filesystem::path(o.out_dir) / (o.prefix + name)).string();
  };
  auto participant = MakeParticipant(o.connection, kTool);
  namespace t = rwbc::dds::topics;

  // Joint names for the column headers, if the latched description is there in time.
  rwbc::dds::Reader<rwbc::RobotDescription> description(
      *participant, Topic(o.connection, t::kRobotDescription), rwbc::dds::LatchedQos());
  std::vector<std::string> joint_names;
  bool have_description = false;
  const auto poll_description = [&] {
    rwbc::RobotDescription d;
    if (have_description || !description.Take(d)) return;
    have_description = true;
    for (const auto& n : d.joint_names()) joint_names.push_back(n.to_string());
  };

  Recorders r;
  r.state = std::make_unique<Recorder<rwbc::RobotState>>(
      *participant, Topic(o.connection, t::kState), file("state.csv"),
      [&](const rwbc::RobotState& s) {
        poll_description();
        return StateHeader(s, joint_names);
      },
      StateRow, true);
  if (!o.no_diagnostics) {
    r.diagnostics = std::make_unique<Recorder<rwbc::Diagnostics>>(
        *participant, Topic(o.connection, t::kDiagnostics), file("diagnostics.csv"),
        DiagnosticsHeader, DiagnosticsRow, true);
  }
  if (o.ground_truth) {
    r.truth = std::make_unique<Recorder<rwbc::PlantGroundTruth>>(
        *participant, Topic(o.connection, t::kPlantGroundTruth), file("ground_truth.csv"),
        TruthHeader, TruthRow, false);
  }
  std::printf("recording %s%s%s into %s\n", r.state->topic().c_str(),
              r.diagnostics ? (", " + r.diagnostics->topic()).c_str() : "",
              r.truth ? (", " + r.truth->topic()).c_str() : "", o.out_dir.c_str());
  std::fflush(stdout);
  poll_description();
  return Record(r, o);
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app{
      "rwbc-record: record every sample of rwbc/state and rwbc/diagnostics (and, with\n"
      "--ground-truth, rwbc/plant/ground_truth) to CSV files <out-dir>/<prefix>state.csv,\n"
      "diagnostics.csv, ground_truth.csv. The files cover the same plant steps, from the first\n"
      "state (or ground-truth) sample on, in plant time: --count N writes exactly N state\n"
      "samples, --duration T the samples stamped less than T s of plant time after the first\n"
      "(T x state_hz state samples); without either, until SIGINT/SIGTERM. Then reports\n"
      "received vs expected samples by sequence number; with --check, exits 3 if any sample is\n"
      "missing. --timeout bounds the wait for the first sample (exit 4).",
      kTool};
  app.add_option("--out-dir,-o", o.out_dir, "output folder (created)")->capture_default_str();
  app.add_option("--prefix", o.prefix, "file name prefix");
  app.add_option("--count,-n", o.count, "write exactly N state samples (0 = no limit)")
      ->check(NonNegative());
  app.add_option("--duration", o.duration_s,
                 "record this many seconds of plant time (the samples' stamps; 0 = no limit)")
      ->check(NonNegative());
  app.add_flag("--check", o.check, "exit 3 if a sample is missing (sequence gaps)");
  app.add_flag("--no-diagnostics", o.no_diagnostics, "do not record rwbc/diagnostics");
  app.add_flag("--ground-truth", o.ground_truth, "also record rwbc/plant/ground_truth");
  app.add_option("--summary", o.summary_path, "write the counts as JSON to this file");
  if (auto code = ParseCommandLine(app, o.connection, argc, argv)) return *code;

  InstallStopHandlers();
  try {
    return Run(o);
  } catch (const std::exception& e) {
    return Fail(kTool, e.what());
  }
}
