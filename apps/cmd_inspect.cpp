// `fixlag inspect FILE`: what a measurement file holds, and what is wrong with it.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "commands.hpp"
#include "fixlag/eval/run.hpp"
#include "fixlag/io/data_reader.hpp"
#include "fixlag/io/line_parser.hpp"
#include "fixlag/io/rinex_obs.hpp"
#include "fixlag/io/truth.hpp"

namespace fixlag::cli {
namespace {

struct InspectOptions {
  std::string file;
  std::string truth;
  bool json = false;
  bool strict = false;
};

struct ConstellationCount {
  long pseudoranges = 0;
  std::set<int> satellites;
};

// Accumulated over the epochs as they stream by (constant memory).
struct Summary {
  long epochs = 0;
  double first_time = 0;
  double last_time = 0;
  long pr_total = 0;
  long pr_min = std::numeric_limits<long>::max();
  long pr_max = 0;
  std::map<int, ConstellationCount> constellations;
  long odometry = 0;
  long imu = 0;
  std::vector<double> epoch_times;  // for the truth coverage
};

nlohmann::json issueJson(const io::Issue& i) {
  return {{"file", i.file}, {"line", i.line}, {"field", i.field}, {"column", i.column},
          {"message", i.message}, {"text", i.toString()}};
}

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

// A RINEX observation file starts with "RINEX VERSION / TYPE" (columns
// 61-80) and an 'O' at column 21.
bool isRinexObservationFile(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  if (!std::getline(in, line) || line.size() < 61) return false;
  return line.compare(60, 20, "RINEX VERSION / TYPE") == 0 && line.size() > 20 && line[20] == 'O';
}

// What a RINEX observation file holds, streamed epoch by epoch (the raw
// observations; modelling them needs navigation: `fixlag convert`).
void inspectRinex(const InspectOptions& opt) {
  io::RinexObsReader reader(opt.file, {.strict = opt.strict});
  if (!reader.ok()) fail(reader.status().message());
  struct SystemCount {
    long records = 0;
    std::set<int> satellites;
  };
  std::map<char, SystemCount> systems;
  std::map<int, long> flags;
  long epochs = 0, with_clock = 0, sat_min = std::numeric_limits<long>::max(), sat_max = 0, sat_total = 0;
  std::optional<io::CivilTime> first, last;
  io::ObservationEpoch e;
  io::ReadStatus st;
  while ((st = reader.next(e)) == io::ReadStatus::kOk) {
    ++flags[static_cast<int>(e.flag)];
    if (e.flag != io::EpochFlag::kOk && e.flag != io::EpochFlag::kPowerFailure) continue;
    ++epochs;
    if (!first) first = e.time;
    last = e.time;
    with_clock += e.clock_offset.has_value();
    const long n = static_cast<long>(e.satellites.size());
    sat_total += n;
    sat_min = std::min(sat_min, n);
    sat_max = std::max(sat_max, n);
    for (const auto& sat : e.satellites) {
      ++systems[sat.system].records;
      systems[sat.system].satellites.insert(sat.prn);
    }
  }
  if (st == io::ReadStatus::kError) fail(reader.status().message());
  const io::ObservationHeader& h = reader.header();
  const io::ObservationStats& stats = reader.stats();
  const double span = first && last ? io::secondsSinceGpsEpoch(*last) - io::secondsSinceGpsEpoch(*first) : 0.0;
  const double mean = epochs ? static_cast<double>(sat_total) / static_cast<double>(epochs) : 0.0;
  if (opt.json) {
    nlohmann::json j;
    j["file"] = opt.file;
    j["format"] = "rinex-observation";
    j["version"] = h.version;
    j["marker"] = h.marker_name;
    j["receiver"] = h.receiver_type;
    j["antenna"] = h.antenna_type;
    j["approx_position"] = h.has_approx_position ? nlohmann::json(h.approx_position) : nlohmann::json(nullptr);
    j["antenna_delta_hen"] = h.antenna_delta_hen;
    j["interval_s"] = h.interval;
    j["observation_types"] = h.observation_types;
    j["epochs"] = epochs;
    j["first"] = first ? nlohmann::json(first->toString()) : nlohmann::json(nullptr);
    j["last"] = last ? nlohmann::json(last->toString()) : nlohmann::json(nullptr);
    j["duration_s"] = span;
    j["epochs_with_receiver_clock"] = with_clock;
    j["satellites_per_epoch"] = {{"min", epochs ? sat_min : 0}, {"mean", mean}, {"max", sat_max}};
    nlohmann::json sys = nlohmann::json::array();
    for (const auto& [c, n] : systems)
      sys.push_back({{"system", std::string(1, c)}, {"records", n.records}, {"satellites", n.satellites.size()}});
    j["systems"] = sys;
    nlohmann::json f = nlohmann::json::object();
    for (const auto& [flag, n] : flags) f[std::to_string(flag)] = n;
    j["epoch_flags"] = f;
    j["skipped_epochs"] = stats.skipped_epochs;
    nlohmann::json list = nlohmann::json::array();
    for (const auto& i : reader.issues()) list.push_back(issueJson(i));
    j["problems"] = {{"count", stats.issues}, {"list", list}};
    std::cout << j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << '\n';
    return;
  }
  std::ostringstream out;
  out << "file:            " << opt.file << " (RINEX " << fmt("%.2f", h.version) << " observations)\n"
      << "marker:          " << (h.marker_name.empty() ? "-" : h.marker_name) << ", receiver "
      << (h.receiver_type.empty() ? "-" : h.receiver_type) << ", antenna "
      << (h.antenna_type.empty() ? "-" : h.antenna_type) << '\n';
  if (h.has_approx_position)
    out << "approx position: " << fmt("%.3f", h.approx_position[0]) << ' ' << fmt("%.3f", h.approx_position[1]) << ' '
        << fmt("%.3f", h.approx_position[2]) << " m (antenna H/E/N " << fmt("%.4f", h.antenna_delta_hen[0]) << ' '
        << fmt("%.4f", h.antenna_delta_hen[1]) << ' ' << fmt("%.4f", h.antenna_delta_hen[2]) << ")\n";
  for (const auto& [c, types] : h.observation_types) {
    out << "types " << c << ":         ";
    for (const auto& t : types) out << ' ' << t;
    out << '\n';
  }
  out << "epochs:          " << epochs << (first ? " from " + first->toString() + " to " + last->toString() : "")
      << " (" << fmt("%.1f", span) << " s";
  if (h.interval > 0) out << ", interval " << fmt("%.3f", h.interval) << " s";
  out << ")\n"
      << "satellites:      per epoch min " << (epochs ? sat_min : 0) << ", mean " << fmt("%.2f", mean) << ", max "
      << sat_max << '\n';
  for (const auto& [c, n] : systems)
    out << "  " << c << ": " << n.records << " records, " << n.satellites.size() << " satellites\n";
  out << "epoch flags:    ";
  for (const auto& [flag, n] : flags) out << ' ' << flag << ":" << n;
  out << "\nreceiver clock:  given in " << with_clock << " epochs\n"
      << "problems:        " << stats.issues << " (" << stats.skipped_epochs << " epochs skipped)\n";
  for (const auto& i : reader.issues()) out << "  " << i.toString() << '\n';
  std::cout << out.str();
}

void runInspect(const InspectOptions& opt) {
  // A directory opens as a stream and fails only at the first read, which the
  // readers would report as an internal error.
  std::error_code ec;
  if (std::filesystem::is_directory(opt.file, ec)) fail(opt.file + ": is a directory, not a data file");
  if (!opt.truth.empty() && std::filesystem::is_directory(opt.truth, ec))
    fail(opt.truth + ": is a directory, not a truth file");
  if (isRinexObservationFile(opt.file)) {
    if (!opt.truth.empty()) fail("--truth is for the text format; a RINEX observation file is inspected alone");
    inspectRinex(opt);
    return;
  }
  io::DataReader reader(opt.file, {.strict = opt.strict});
  if (!reader.ok()) fail(reader.error()->toString());

  Summary s;
  Epoch e;
  io::ReadStatus status;
  while ((status = reader.nextEpoch(e)) == io::ReadStatus::kOk) {
    if (s.epochs == 0) s.first_time = e.time;
    s.last_time = e.time;
    ++s.epochs;
    const long n = static_cast<long>(e.pseudoranges.size());
    s.pr_total += n;
    s.pr_min = std::min(s.pr_min, n);
    s.pr_max = std::max(s.pr_max, n);
    for (const auto& p : e.pseudoranges) {
      auto& c = s.constellations[static_cast<int>(p.system)];
      ++c.pseudoranges;
      c.satellites.insert(p.satellite_id);
    }
    s.odometry += static_cast<long>(e.odometry.size());
    s.imu += static_cast<long>(e.imu.size());
    s.epoch_times.push_back(e.time);
  }
  if (status == io::ReadStatus::kError) fail(reader.error()->toString());
  const io::ReaderStats& st = reader.stats();

  // Ground truth: given, or the _GT.txt beside an _Input.txt.
  std::string truth_file = opt.truth.empty() ? eval::defaultTruthPath(opt.file).value_or("") : opt.truth;
  std::optional<io::LoadedTruth> truth;
  long covered = 0;
  if (!truth_file.empty()) {
    Result<io::LoadedTruth> loaded = io::loadTruth(truth_file, {.strict = opt.strict});
    if (!loaded) fail(loaded.status().message());
    truth = std::move(*loaded);
    for (double t : s.epoch_times) covered += truth->truth.nearest(t) != nullptr;
  }

  const double duration = s.epochs > 0 ? s.last_time - s.first_time : 0.0;
  const double rate = duration > 0 ? static_cast<double>(s.epochs - 1) / duration : 0.0;
  const double pr_mean = s.epochs > 0 ? static_cast<double>(s.pr_total) / static_cast<double>(s.epochs) : 0.0;
  std::vector<io::Issue> problems = reader.issues();
  if (truth) problems.insert(problems.end(), truth->issues.begin(), truth->issues.end());
  const long problem_count = st.issues + (truth ? static_cast<long>(truth->issues.size()) : 0);

  if (opt.json) {
    nlohmann::json j;
    j["file"] = opt.file;
    j["epochs"] = s.epochs;
    j["start_s"] = s.first_time;
    j["end_s"] = s.last_time;
    j["duration_s"] = duration;
    j["rate_hz"] = rate;
    j["pseudoranges"] = {{"total", s.pr_total},
                         {"per_epoch", {{"min", s.epochs ? s.pr_min : 0}, {"mean", pr_mean}, {"max", s.pr_max}}}};
    nlohmann::json cons = nlohmann::json::array();
    for (const auto& [code, c] : s.constellations)
      cons.push_back({{"code", code},
                      {"name", io::constellationName(static_cast<Constellation>(code))},
                      {"pseudoranges", c.pseudoranges},
                      {"satellites", c.satellites.size()}});
    j["constellations"] = cons;
    j["odometry"] = {{"present", s.odometry > 0}, {"count", s.odometry}};
    j["imu"] = {{"present", s.imu > 0}, {"count", s.imu}};
    j["late_records"] = st.late_records;
    j["trailing_records"] = st.trailing_records;
    j["out_of_sequence_lines"] = st.out_of_sequence;
    j["unknown_line_types"] = st.unknown_types;
    if (truth) {
      j["ground_truth"] = {{"file", truth_file},
                           {"points", truth->truth.size()},
                           {"epochs_covered", covered},
                           {"coverage", s.epochs ? double(covered) / double(s.epochs) : 0.0}};
    } else {
      j["ground_truth"] = nullptr;
    }
    nlohmann::json list = nlohmann::json::array();
    for (const auto& i : problems) list.push_back(issueJson(i));
    j["problems"] = {{"count", problem_count}, {"list", list}};
    std::cout << j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << '\n';
    return;
  }

  std::ostringstream out;
  out << "file:            " << opt.file << '\n'
      << "epochs:          " << s.epochs << '\n'
      << "time:            " << fmt("%.3f", s.first_time) << " .. " << fmt("%.3f", s.last_time)
      << " s (" << fmt("%.3f", duration) << " s, " << fmt("%.2f", rate) << " Hz)\n"
      << "pseudoranges:    " << s.pr_total << " (per epoch min " << (s.epochs ? s.pr_min : 0)
      << ", mean " << fmt("%.2f", pr_mean) << ", max " << s.pr_max << ")\n"
      << "constellations:";
  if (s.constellations.empty()) out << " none";
  out << '\n';
  for (const auto& [code, c] : s.constellations)
    out << "  " << io::constellationName(static_cast<Constellation>(code)) << " (" << code
        << "): " << c.pseudoranges << " pseudoranges, " << c.satellites.size() << " satellites\n";
  out << "odometry:        " << (s.odometry ? std::to_string(s.odometry) + " records" : "none") << '\n'
      << "imu:             " << (s.imu ? std::to_string(s.imu) + " records" : "none") << '\n';
  if (st.late_records || st.trailing_records)
    out << "not in an epoch: " << st.late_records << " late, " << st.trailing_records
        << " after the last epoch\n";
  out << "ground truth:    ";
  if (truth)
    out << truth_file << ": " << truth->truth.size() << " points, " << covered << " of " << s.epochs
        << " epochs covered (within 1 ms)\n";
  else
    out << "none (give --truth FILE)\n";
  out << "unknown lines:   ";
  if (st.unknown_types.empty()) out << "none";
  for (const auto& [type, n] : st.unknown_types) out << type << " x" << n << "  ";
  out << '\n' << "problems:        " << problem_count << '\n';
  for (const auto& i : problems) out << "  " << i.toString() << '\n';
  if (problem_count > static_cast<long>(problems.size()))
    out << "  ... " << problem_count - static_cast<long>(problems.size()) << " more\n";
  std::cout << out.str();
}

}  // namespace

void addInspectCommand(CLI::App& app) {
  auto opt = std::make_shared<InspectOptions>();
  CLI::App* cmd = app.add_subcommand("inspect", "Summarize a measurement file and report problems in it");
  cmd->add_option("FILE", opt->file, "Measurement file (pseudorange3/odom3/imu lines) or RINEX observation file")->required();
  cmd->add_option("--truth", opt->truth,
                  "Ground-truth file (point3 lines); default: the _GT.txt beside an _Input.txt")
      ->type_name("FILE");
  cmd->add_flag("--json", opt->json, "Print machine-readable JSON on stdout");
  cmd->add_flag("--strict", opt->strict, "Stop at the first problem (exit status 1)");
  cmd->callback([opt] { runInspect(*opt); });
}

}  // namespace fixlag::cli
