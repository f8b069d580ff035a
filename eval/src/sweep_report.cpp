#include "fixlag/eval/sweep_report.hpp"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <optional>
#include <sstream>

namespace fs = std::filesystem;

namespace fixlag::eval {
namespace {

constexpr double kLostTrackM = 300.0;  // a 3D error above this is a lost track
constexpr double kRobustFromLevel = 0.2 - 1e-9;

std::string fmt(double v, const char* f = "%.2f") {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}
std::string fmtOpt(const std::optional<double>& v, const char* f = "%.2f", const char* none = "–") {
  return v ? fmt(*v, f) : std::string(none);
}

bool isL2(const std::string& kernel) { return kernel.substr(0, kernel.find(':')) == "l2"; }

// The statistics a table cell can show.
using Getter = std::function<std::optional<double>(const SweepCell&)>;
std::optional<double> stat3(const SweepCell& c, double io::ErrorStats::*m) {
  return c.err_3d ? std::optional<double>((*c.err_3d).*m) : std::nullopt;
}
std::optional<double> stat2(const SweepCell& c, double io::ErrorStats::*m) {
  return c.err_2d ? std::optional<double>((*c.err_2d).*m) : std::nullopt;
}

struct Quantity {
  const char* title;
  Getter get;
  const char* format;
};

std::vector<Quantity> quantities() {
  return {
      {"3D error median (m)", [](const SweepCell& c) { return stat3(c, &io::ErrorStats::median); }, "%.2f"},
      {"3D error mean (m)", [](const SweepCell& c) { return stat3(c, &io::ErrorStats::mean); }, "%.2f"},
      {"3D error max (m)", [](const SweepCell& c) { return stat3(c, &io::ErrorStats::max); }, "%.1f"},
      {"3D error RMSE (m)", [](const SweepCell& c) { return stat3(c, &io::ErrorStats::rmse); }, "%.2f"},
      {"2D error median (m)", [](const SweepCell& c) { return stat2(c, &io::ErrorStats::median); }, "%.2f"},
      {"2D error mean (m)", [](const SweepCell& c) { return stat2(c, &io::ErrorStats::mean); }, "%.2f"},
      {"2D error max (m)", [](const SweepCell& c) { return stat2(c, &io::ErrorStats::max); }, "%.1f"},
      {"Fault detection precision", [](const SweepCell& c) { return c.fde_precision; }, "%.3f"},
      {"Fault detection recall", [](const SweepCell& c) { return c.fde_recall; }, "%.3f"},
      {"Latency p50 (ms)", [](const SweepCell& c) { return std::optional<double>(c.latency_p50_ms); }, "%.2f"},
      {"Latency p99 (ms)", [](const SweepCell& c) { return std::optional<double>(c.latency_p99_ms); }, "%.2f"},
  };
}

std::string solvedText(const SweepCell& c) {
  std::string s = std::to_string(c.epochs_solved) + "/" + std::to_string(c.epochs_read);
  if (c.runs_failed) s += " (" + std::to_string(c.runs_failed) + " runs failed)";
  return s;
}

std::string joinLevels(const std::vector<double>& levels) {
  std::string s;
  for (double f : levels) s += (s.empty() ? "" : ", ") + levelText(f);
  return s;
}

}  // namespace

std::string formatSweepText(const SweepResult& r) {
  std::ostringstream out;
  char line[512];
  std::snprintf(line, sizeof line, "%-14s %5s %8s %8s %8s %8s %8s %8s %8s %6s %6s %11s %6s %7s %7s\n", "kernel",
                "f", "3D med", "3D mean", "3D max", "3D rmse", "2D med", "2D mean", "2D max", "prec", "recall",
                "solved", "failed", "p50 ms", "p99 ms");
  out << line;
  for (const auto& c : r.cells) {
    auto e3 = [&](double io::ErrorStats::*m) { return fmtOpt(stat3(c, m), "%.2f", "-"); };
    auto e2 = [&](double io::ErrorStats::*m) { return fmtOpt(stat2(c, m), "%.2f", "-"); };
    std::snprintf(line, sizeof line, "%-14s %5s %8s %8s %8s %8s %8s %8s %8s %6s %6s %11s %6ld %7.2f %7.2f\n",
                  c.kernel.c_str(), levelText(c.level).c_str(), e3(&io::ErrorStats::median).c_str(),
                  e3(&io::ErrorStats::mean).c_str(), e3(&io::ErrorStats::max).c_str(),
                  e3(&io::ErrorStats::rmse).c_str(), e2(&io::ErrorStats::median).c_str(),
                  e2(&io::ErrorStats::mean).c_str(), e2(&io::ErrorStats::max).c_str(),
                  fmtOpt(c.fde_precision, "%.3f", "-").c_str(), fmtOpt(c.fde_recall, "%.3f", "-").c_str(),
                  (std::to_string(c.epochs_solved) + "/" + std::to_string(c.epochs_read)).c_str(), c.epochs_failed,
                  c.latency_p50_ms, c.latency_p99_ms);
    out << line;
    for (const auto& e : c.errors) out << "    run failed: " << e << '\n';
  }
  return out.str();
}

std::vector<SweepTarget> checkSweepTargets(const SweepResult& r) {
  std::vector<SweepTarget> targets;
  SweepTarget solved{"every robust kernel solves every epoch at every fault level", true, {}};
  SweepTarget track{"no kernel loses track (3D max < 300 m everywhere)", true, {}};
  SweepTarget beats{"at f >= 0.2 every robust kernel beats l2 on 3D median and mean", true, {}};
  bool any_robust = false, any_beats = false;
  for (const auto& c : r.cells) {
    const std::string where = c.kernel + " f=" + levelText(c.level);
    if (!isL2(c.kernel)) {
      any_robust = true;
      if (c.epochs_failed > 0 || c.runs_failed > 0 || c.epochs_solved < c.epochs_read || !c.err_3d) {
        solved.met = false;
        solved.misses.push_back(where + ": " + solvedText(c) + " epochs solved");
      }
    }
    if (!c.err_3d || c.err_3d->max >= kLostTrackM) {
      track.met = false;
      track.misses.push_back(where + ": 3D max " + (c.err_3d ? fmt(c.err_3d->max, "%.1f") + " m" : "n/a"));
    }
    if (!isL2(c.kernel) && c.level >= kRobustFromLevel) {
      const SweepCell* base = nullptr;
      for (const auto& b : r.cells)
        if (isL2(b.kernel) && levelText(b.level) == levelText(c.level)) base = &b;
      if (!base || !base->err_3d) continue;
      any_beats = true;
      if (!c.err_3d || c.err_3d->median >= base->err_3d->median || c.err_3d->mean >= base->err_3d->mean) {
        beats.met = false;
        beats.misses.push_back(where + ": median " + fmtOpt(stat3(c, &io::ErrorStats::median)) + " vs l2 " +
                               fmt(base->err_3d->median) + ", mean " + fmtOpt(stat3(c, &io::ErrorStats::mean)) +
                               " vs l2 " + fmt(base->err_3d->mean));
      }
    }
  }
  if (any_robust) targets.push_back(solved);
  targets.push_back(track);
  if (any_beats) targets.push_back(beats);
  return targets;
}

std::string formatSweepMarkdown(const SweepResult& r) {
  const auto& o = r.options;
  const RunOptions& ro = o.run;
  std::ostringstream out;
  out << "# Fault sweep: " << fs::path(ro.data_path).filename().string() << "\n\n";
  out << "- data: `" << ro.data_path << "`, truth: `" << ro.truth_path.value_or("") << "`\n";
  out << "- problem: " << r.problem << ", lag " << fmt(ro.lag, "%g") << " s, solver " << ro.solver
      << ", lock-in guard " << (ro.lock_in_guard ? "on" : "off") << ", initial fix "
      << (ro.nlos_aware_initial_fix ? "nlos" : "cauchy");
  if (ro.nlos_aware_initial_fix) out << ", start window " << fmt(ro.start_window_s, "%g") << " s";
  out << ", skew adaptation " << (ro.skew_adaptation ? "on" : "off");
  if (ro.relinearize_horizon > 0 && ro.relinearize_horizon < ro.lag)
    out << ", relinearize horizon " << fmt(ro.relinearize_horizon, "%g") << " s";
  if (ro.iteration_horizon > 0) out << ", iteration horizon " << fmt(ro.iteration_horizon, "%g") << " s";
  if (ro.max_epochs) out << ", first " << *ro.max_epochs << " epochs";
  if (ro.nav_path) out << ", GPS group delays (TGD) from `" << *ro.nav_path << "`";
  out << "\n";
  if (o.faulted_dir.empty())
    out << "- faults: each pseudorange with probability f gets N(0, " << fmt(o.sigma_m, "%g") << "² m²) added; f = ";
  else
    out << "- faults: as in the given copies; f = ";
  out << joinLevels(o.fault_levels) << "; seeds";
  for (auto s : o.seeds) out << ' ' << s;
  out << (o.faulted_dir.empty() ? " (copies made by fixlag)" : " (copies from `" + o.faulted_dir + "`)") << "\n";
  out << "- errors: filtered (causal) estimate against ground truth, pooled over seeds; "
      << r.runs.size() << " runs, wall time " << fmt(r.wall_s, "%.1f") << " s on " << o.jobs << " worker(s)\n\n";

  auto header = [&](const char* title) {
    out << "### " << title << "\n\n| kernel |";
    for (double f : o.fault_levels) out << " f=" << levelText(f) << " |";
    out << "\n|---|";
    for (std::size_t i = 0; i < o.fault_levels.size(); ++i) out << "---:|";
    out << "\n";
  };
  for (const auto& q : quantities()) {
    header(q.title);
    for (const auto& kernel : o.kernels) {
      out << "| " << kernel << " |";
      for (double f : o.fault_levels) {
        const SweepCell* c = r.cell(kernel, f);
        out << ' ' << (c ? fmtOpt(q.get(*c), q.format) : "–") << " |";
      }
      out << "\n";
    }
    out << "\n";
  }
  header("Epochs solved / read");
  for (const auto& kernel : o.kernels) {
    out << "| " << kernel << " |";
    for (double f : o.fault_levels) {
      const SweepCell* c = r.cell(kernel, f);
      out << ' ' << (c ? solvedText(*c) : "–") << " |";
    }
    out << "\n";
  }
  out << "\n## Targets\n\n";
  for (const auto& t : checkSweepTargets(r)) {
    out << "- " << (t.met ? "**met**" : "**not met**") << ": " << t.name << "\n";
    for (const auto& m : t.misses) out << "  - " << m << "\n";
  }
  std::vector<std::string> failures;
  for (const auto& c : r.cells)
    for (const auto& e : c.errors) failures.push_back(c.kernel + " f=" + levelText(c.level) + ": " + e);
  if (!failures.empty()) {
    out << "\n## Failed runs\n\n";
    for (const auto& f : failures) out << "- " << f << "\n";
  }
  return out.str();
}

std::string formatSweepCsv(const SweepResult& r) {
  std::ostringstream out;
  out << "kernel,fault_level,runs,runs_failed,err3d_median,err3d_mean,err3d_max,err3d_rmse,err3d_p95,"
         "err2d_median,err2d_mean,err2d_max,fde_precision,fde_recall,epochs_read,epochs_solved,epochs_failed,"
         "latency_p50_ms,latency_p99_ms\n";
  auto opt = [](const std::optional<double>& v) { return v ? fmt(*v, "%.6g") : std::string(); };
  for (const auto& c : r.cells) {
    // Kernel specs may hold commas (maxmix:w=0.9,0.1): quote them.
    std::string kernel = c.kernel;
    if (kernel.find_first_of(",\"") != std::string::npos) {
      std::string q = "\"";
      for (char ch : kernel) q += ch == '"' ? std::string("\"\"") : std::string(1, ch);
      kernel = q + "\"";
    }
    out << kernel << ',' << levelText(c.level) << ',' << c.runs << ',' << c.runs_failed << ','
        << opt(stat3(c, &io::ErrorStats::median)) << ',' << opt(stat3(c, &io::ErrorStats::mean)) << ','
        << opt(stat3(c, &io::ErrorStats::max)) << ',' << opt(stat3(c, &io::ErrorStats::rmse)) << ','
        << opt(stat3(c, &io::ErrorStats::p95)) << ',' << opt(stat2(c, &io::ErrorStats::median)) << ','
        << opt(stat2(c, &io::ErrorStats::mean)) << ',' << opt(stat2(c, &io::ErrorStats::max)) << ','
        << opt(c.fde_precision) << ',' << opt(c.fde_recall) << ',' << c.epochs_read << ',' << c.epochs_solved << ','
        << c.epochs_failed << ',' << fmt(c.latency_p50_ms, "%.4f") << ',' << fmt(c.latency_p99_ms, "%.4f") << '\n';
  }
  return out.str();
}

nlohmann::json sweepToJson(const SweepResult& r) {
  const auto& o = r.options;
  const RunOptions& ro = o.run;
  nlohmann::json j;
  // The keys of docs/outputs.md: truth as resolved, nav null and max_epochs 0 when unset.
  j["options"] = {{"data", ro.data_path},     {"truth", ro.truth_path.value_or("")},   {"kernels", o.kernels},
                  {"fault_levels", o.fault_levels}, {"sigma_m", o.sigma_m}, {"seeds", o.seeds},
                  {"faulted_dir", o.faulted_dir}, {"problem", ro.problem}, {"lag_s", ro.lag},
                  {"solver", ro.solver}, {"lock_in_guard", ro.lock_in_guard},
                  {"nlos_aware_initial_fix", ro.nlos_aware_initial_fix}, {"start_window_s", ro.start_window_s},
                  {"skew_adaptation", ro.skew_adaptation}, {"relinearize_horizon_s", ro.relinearize_horizon},
                  {"iteration_horizon_s", ro.iteration_horizon},
                  {"reweight_threshold", ro.reweight_threshold},
                  {"iterations", ro.iterations ? nlohmann::json(*ro.iterations) : nlohmann::json(nullptr)},
                  {"nav", ro.nav_path ? nlohmann::json(*ro.nav_path) : nlohmann::json(nullptr)},
                  {"jobs", o.jobs}, {"out_dir", o.out_dir},
                  {"max_epochs", ro.max_epochs.value_or(0)}};
  j["problem"] = r.problem;
  j["wall_s"] = r.wall_s;
  auto optJson = [](const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(nullptr); };
  j["cells"] = nlohmann::json::array();
  for (const auto& c : r.cells) {
    j["cells"].push_back({{"kernel", c.kernel},
                          {"fault_level", c.level},
                          {"runs", c.runs},
                          {"runs_failed", c.runs_failed},
                          {"errors_3d", c.err_3d ? io::toJson(*c.err_3d) : nlohmann::json(nullptr)},
                          {"errors_2d", c.err_2d ? io::toJson(*c.err_2d) : nlohmann::json(nullptr)},
                          {"fde_precision", optJson(c.fde_precision)},
                          {"fde_recall", optJson(c.fde_recall)},
                          {"epochs_read", c.epochs_read},
                          {"epochs_solved", c.epochs_solved},
                          {"epochs_failed", c.epochs_failed},
                          {"latency_p50_ms", c.latency_p50_ms},
                          {"latency_p99_ms", c.latency_p99_ms},
                          {"run_errors", c.errors}});
  }
  j["runs"] = nlohmann::json::array();
  for (const auto& run : r.runs) {
    const auto& s = run.summary;
    j["runs"].push_back({{"kernel", run.job.kernel},
                         {"fault_level", run.job.level},
                         {"seed", run.job.seed},
                         {"data", run.job.data_path},
                         {"faults", run.job.faults_path},
                         {"dir", run.job.run_dir},
                         {"ok", s.ok},
                         {"error", s.error},
                         {"epochs_solved", s.epochs_solved},
                         {"epochs_failed", s.epochs_failed},
                         {"latency_max_ms", s.latency_max_ms},
                         {"wall_s", s.wall_s}});
  }
  j["targets"] = nlohmann::json::array();
  for (const auto& t : checkSweepTargets(r))
    j["targets"].push_back({{"target", t.name}, {"met", t.met}, {"misses", t.misses}});
  return j;
}

Result<std::vector<std::string>> writeSweepReports(const SweepResult& r, const std::string& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) return Status::ioError("cannot create directory '" + dir + "': " + ec.message());
  std::vector<std::string> written;
  auto write = [&](const std::string& name, const std::string& text) {
    const std::string path = (fs::path(dir) / name).string();
    std::ofstream out(path);
    out << text;
    out.flush();
    if (!out) return Status::ioError("cannot write '" + path + "'");
    written.push_back(path);
    return Status::success();
  };
  if (Status s = write("sweep.md", formatSweepMarkdown(r)); !s) return s;
  if (Status s = write("sweep.csv", formatSweepCsv(r)); !s) return s;
  if (Status s = write("sweep.json", sweepToJson(r).dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n");
      !s)
    return s;
  return written;
}

}  // namespace fixlag::eval
