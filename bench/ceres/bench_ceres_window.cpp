// bench_ceres_window: problem gnss-cv solved by a Ceres sliding window
// (ceres_window.hpp) and by fixlag (eval::run) on the same data file, kernel
// and lag, timed and scored in the same run; prints both side by side
// (docs/ceres_baseline.md). fixlag runs twice: on the pure problem (every
// robustness policy off) and with `fixlag run`'s defaults.
//
// Usage: bench_ceres_window [--data FILE] [--truth FILE] [--kernels l2,huber,cauchy]
//        [--lags 1,10,60] [--max-epochs N] [--repeats N] [--json FILE]
//        [--iterations N] [--lm] [--check-epochs N] [--fifo]
//        [--fixlag-iterations N] [--relinearize-horizon S] [--reweight-threshold X]
// --check-epochs N (default 200, 0: none): first, on the first N epochs, the
// Ceres window with a lag longer than the data (and with lag 10 s) iterated
// to convergence against fixlag's batch smoother; the largest filtered
// position difference is printed.
// --fifo: run under SCHED_FIFO priority 1 (needs CAP_SYS_NICE), so that other
// jobs of a shared machine do not preempt the timed epochs.
// --fixlag-iterations, --relinearize-horizon, --reweight-threshold: fixlag's
// solver options (RunOptions), for both fixlag runs; unset: `fixlag run`'s.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <cerrno>
#include <chrono>
#include <ctime>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <sched.h>

#include <nlohmann/json.hpp>

#include "ceres_window.hpp"
#include "fixlag/eval/run.hpp"
#include "fixlag/eval/scoring.hpp"
#include "fixlag/io/load.hpp"
#include "fixlag/io/summary_writer.hpp"
#include "fixlag/io/truth.hpp"
#include "fixlag/plugins/plugin_loader.hpp"

using namespace fixlag;

namespace {

struct Args {
  std::string data = FIXLAG_REPO_DATA_DIR "/Berlin_Potsdamer_Platz_Input.txt";
  std::optional<std::string> truth;
  std::vector<std::string> kernels{"l2", "huber", "cauchy"};
  std::vector<double> lags{1, 10, 60};
  std::optional<long> max_epochs;
  int repeats = 3;
  std::optional<std::string> json;
  int iterations = 10;
  bool dogleg = true;
  long check_epochs = 200;
  bool fifo = false;
  std::optional<int> fixlag_iterations;
  std::optional<double> relinearize_horizon;
  std::optional<double> reweight_threshold;
};

std::vector<std::string> splitList(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ','))
    if (!item.empty()) out.push_back(item);
  return out;
}

bool parseArgs(int argc, char** argv, Args& a) {
  for (int i = 1; i < argc; ++i) {
    const std::string o = argv[i];
    const auto value = [&]() -> const char* { return i + 1 < argc ? argv[++i] : nullptr; };
    const char* v = nullptr;
    if (o == "--lm") {
      a.dogleg = false;
      continue;
    }
    if (o == "--fifo") {
      a.fifo = true;
      continue;
    }
    if (o == "--help" || o == "-h") return false;
    v = value();
    if (!v) {
      std::fprintf(stderr, "%s needs a value\n", o.c_str());
      return false;
    }
    char* end = nullptr;
    if (o == "--data") a.data = v;
    else if (o == "--truth") a.truth = std::string(v);
    else if (o == "--kernels") a.kernels = splitList(v);
    else if (o == "--lags") {
      a.lags.clear();
      for (const auto& s : splitList(v)) {
        const double l = std::strtod(s.c_str(), &end);
        if (*end != '\0' || !(l > 0)) {
          std::fprintf(stderr, "bad lag '%s'\n", s.c_str());
          return false;
        }
        a.lags.push_back(l);
      }
    } else if (o == "--max-epochs") a.max_epochs = std::strtol(v, &end, 10);
    else if (o == "--repeats") a.repeats = static_cast<int>(std::strtol(v, &end, 10));
    else if (o == "--json") a.json = std::string(v);
    else if (o == "--iterations") a.iterations = static_cast<int>(std::strtol(v, &end, 10));
    else if (o == "--check-epochs") a.check_epochs = std::strtol(v, &end, 10);
    else if (o == "--fixlag-iterations") a.fixlag_iterations = static_cast<int>(std::strtol(v, &end, 10));
    else if (o == "--relinearize-horizon") a.relinearize_horizon = std::strtod(v, &end);
    else if (o == "--reweight-threshold") a.reweight_threshold = std::strtod(v, &end);
    else {
      std::fprintf(stderr, "unknown option %s\n", o.c_str());
      return false;
    }
    if (end && *end != '\0') {
      std::fprintf(stderr, "bad number for %s: '%s'\n", o.c_str(), v);
      return false;
    }
  }
  if (a.repeats < 1 || a.iterations < 1 || (a.max_epochs && *a.max_epochs < 1) || a.check_epochs < 0 ||
      (a.fixlag_iterations && *a.fixlag_iterations < 1) || (a.relinearize_horizon && !(*a.relinearize_horizon >= 0)) ||
      (a.reweight_threshold && !(*a.reweight_threshold >= 0))) {
    std::fprintf(stderr,
                 "--repeats, --iterations, --max-epochs, --fixlag-iterations must be >= 1, --check-epochs, "
                 "--relinearize-horizon, --reweight-threshold >= 0\n");
    return false;
  }
  return true;
}

double loadAverage() {
  std::ifstream in("/proc/loadavg");
  double l = -1;
  in >> l;
  return l;
}

// Under a real-time policy (--fifo) the kernel throttles a task that runs
// longer than sched_rt_runtime_us (0.95 s) of every second for the rest of
// that second, a stall inside some timed epoch. So both solvers pause 5 ms
// after every 50 ms, between epochs (outside the timed span).
class RealtimePause {
 public:
  RealtimePause() {
    const int policy = sched_getscheduler(0);
    realtime_ = policy == SCHED_FIFO || policy == SCHED_RR;
  }
  void betweenEpochs() {
    if (!realtime_) return;
    const auto now = std::chrono::steady_clock::now();
    if (now - last_ > std::chrono::milliseconds(50)) {
      const timespec pause{0, 5'000'000};
      nanosleep(&pause, nullptr);
      last_ = std::chrono::steady_clock::now();
    }
  }

 private:
  bool realtime_ = false;
  std::chrono::steady_clock::time_point last_ = std::chrono::steady_clock::now();
};

// ---- statistics ------------------------------------------------------------

struct Latency {
  double p50 = 0, p90 = 0, p99 = 0, max = 0;
};

Latency latencyOf(std::vector<double> us) {
  Latency l;
  if (us.empty()) return l;
  std::sort(us.begin(), us.end());
  l.p50 = io::quantileSorted(us, 0.5);
  l.p90 = io::quantileSorted(us, 0.9);
  l.p99 = io::quantileSorted(us, 0.99);
  l.max = us.back();
  return l;
}

// Each statistic the median over the repeats.
Latency medianOf(const std::vector<Latency>& runs) {
  const auto med = [&](double Latency::*f) {
    std::vector<double> v;
    for (const auto& r : runs) v.push_back(r.*f);
    std::sort(v.begin(), v.end());
    return io::quantileSorted(v, 0.5);
  };
  return {med(&Latency::p50), med(&Latency::p90), med(&Latency::p99), med(&Latency::max)};
}

// One estimate of an epoch, for scoring and comparing.
struct Estimate {
  double time = 0;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
};

struct Scores {
  std::optional<io::ErrorStats> horizontal, spatial;
};

Scores score(const std::vector<Estimate>& estimates, const io::Truth& truth) {
  std::vector<double> h, s;
  for (const auto& e : estimates)
    if (const PointRecord* p = truth.nearest(e.time, 1e-3)) {
      const eval::TruthError err =
          eval::truthError(e.position, Eigen::Vector3d(p->position[0], p->position[1], p->position[2]));
      h.push_back(err.horizontal_m);
      s.push_back(err.spatial_m);
    }
  return {io::computeErrorStats(h), io::computeErrorStats(s)};
}

// One solver's result on one configuration.
struct Outcome {
  std::string solver;
  long solved = 0, failed = 0;
  std::vector<Estimate> estimates;  ///< the first run's (runs are deterministic)
  std::vector<Latency> runs;
  Scores scores;
  std::string note;  ///< what else the run reports (policies used, clock jumps)
};

// ---- the two solvers -----------------------------------------------------

struct CeresRun {
  std::vector<Estimate> estimates;
  std::vector<double> latency_us;
  long failed = 0;
  long iterations = 0;
  std::string first_failure;
};

CeresRun runCeres(const std::vector<Epoch>& epochs, const bench::CeresWindowOptions& options,
                  std::optional<long> max_epochs) {
  CeresRun out;
  Result<std::unique_ptr<bench::CeresWindow>> made = bench::CeresWindow::make(options);
  if (!made.ok()) {
    out.first_failure = made.status().message();
    out.failed = static_cast<long>(epochs.size());
    return out;
  }
  bench::CeresWindow& window = **made;
  const std::size_t n = max_epochs ? std::min<std::size_t>(epochs.size(), static_cast<std::size_t>(*max_epochs))
                                   : epochs.size();
  out.estimates.reserve(n);
  out.latency_us.reserve(n);
  RealtimePause pause;
  for (std::size_t i = 0; i < n; ++i) {
    pause.betweenEpochs();
    const bench::CeresEpoch e = window.addEpoch(epochs[i]);
    if (!e.solved) {
      ++out.failed;
      if (out.first_failure.empty()) out.first_failure = e.failure;
      continue;
    }
    out.estimates.push_back({e.time, e.filtered});
    out.latency_us.push_back(e.latency_us);
    out.iterations += e.iterations;
  }
  return out;
}

// fixlag on the pure problem: every robustness policy of `fixlag run` off.
eval::RunOptions pureOptions(eval::RunOptions o) {
  o.lock_in_guard = false;
  o.nlos_aware_initial_fix = false;
  o.start_window_s = 0;
  o.skew_adaptation = false;
  o.restart_after_failed_epochs = 0;
  return o;
}

struct FixlagRun {
  bool ok = false;
  std::string error;
  std::vector<Estimate> estimates;
  std::vector<double> latency_us;
  long failed = 0;
  std::string note;
};

// RunResult::epochs holds every epoch only when asked to (RunOptions::
// keep_outcomes, where the runner has that option).
template <class Options>
Options keepingOutcomes(Options o) {
  if constexpr (requires { o.keep_outcomes = true; }) o.keep_outcomes = true;
  return o;
}

FixlagRun runFixlag(const eval::RunOptions& options, const KernelRegistry& registry) {
  RealtimePause pause;
  const eval::RunResult r =
      eval::run(keepingOutcomes(options), registry, [&pause](long) { pause.betweenEpochs(); });
  FixlagRun out;
  out.ok = r.ok;
  out.error = r.error;
  for (const auto& e : r.epochs) {
    if (!e.solved) continue;
    out.estimates.push_back({e.time, e.filtered});
    out.latency_us.push_back(e.latency_us);
  }
  out.failed = r.epochs_failed;
  std::ostringstream note;
  note << "clock jumps " << r.clock_jumps << ", start-window epochs " << r.start_window_epochs
       << ", lock-in recovery epochs " << r.lock_in_recovery_epochs << ", restarts " << r.restarts;
  out.note = note.str();
  return out;
}

// ---- printing ----------------------------------------------------------------

void printHeader() {
  std::printf("%-7s %4s %-15s %8s %8s %8s %8s | %7s %7s %7s %7s | %7s %7s %7s %7s | %6s\n", "kernel", "lag",
              "solver", "p50_us", "p90_us", "p99_us", "max_us", "2D_med", "2D_mean", "2D_p95", "2D_max", "3D_med",
              "3D_mean", "3D_p95", "3D_max", "epochs");
}

void printRow(const std::string& kernel, double lag, const Outcome& o) {
  const Latency l = medianOf(o.runs);
  const io::ErrorStats h = o.scores.horizontal.value_or(io::ErrorStats{});
  const io::ErrorStats s = o.scores.spatial.value_or(io::ErrorStats{});
  std::printf("%-7s %4g %-15s %8.0f %8.0f %8.0f %8.0f | %7.2f %7.2f %7.2f %7.2f | %7.2f %7.2f %7.2f %7.2f | %6ld\n",
              kernel.c_str(), lag, o.solver.c_str(), l.p50, l.p90, l.p99, l.max, h.median, h.mean, h.p95, h.max,
              s.median, s.mean, s.p95, s.max, o.solved);
}

nlohmann::json toJson(const Outcome& o) {
  const Latency l = medianOf(o.runs);
  nlohmann::json j;
  j["solver"] = o.solver;
  j["epochs_solved"] = o.solved;
  j["epochs_failed"] = o.failed;
  j["latency_us"] = {{"p50", l.p50}, {"p90", l.p90}, {"p99", l.p99}, {"max", l.max}};
  nlohmann::json runs = nlohmann::json::array();
  for (const auto& r : o.runs) runs.push_back({{"p50", r.p50}, {"p90", r.p90}, {"p99", r.p99}, {"max", r.max}});
  j["latency_us"]["runs"] = runs;
  if (o.scores.horizontal) j["error_2d_m"] = io::toJson(*o.scores.horizontal);
  if (o.scores.spatial) j["error_3d_m"] = io::toJson(*o.scores.spatial);
  if (!o.note.empty()) j["note"] = o.note;
  return j;
}

// Largest and median 3D distance between two sets of estimates at the epochs both have.
struct Agreement {
  long common = 0;
  double max_m = 0, median_m = 0;
  double max_at = 0;
};

Agreement agreement(const std::vector<Estimate>& a, const std::vector<Estimate>& b) {
  Agreement g;
  std::vector<double> d;
  std::size_t j = 0;
  for (const auto& e : a) {
    while (j < b.size() && b[j].time < e.time - 1e-9) ++j;
    if (j < b.size() && std::abs(b[j].time - e.time) <= 1e-9) {
      const double dist = (e.position - b[j].position).norm();
      if (dist > g.max_m) {
        g.max_m = dist;
        g.max_at = e.time;
      }
      d.push_back(dist);
    }
  }
  g.common = static_cast<long>(d.size());
  if (!d.empty()) {
    std::sort(d.begin(), d.end());
    g.median_m = io::quantileSorted(d, 0.5);
  }
  return g;
}

}  // namespace

int main(int argc, char** argv) {
  Args args;
  if (!parseArgs(argc, argv, args)) {
    std::fprintf(stderr,
                 "usage: bench_ceres_window [--data FILE] [--truth FILE] [--kernels l2,huber,cauchy] "
                 "[--lags 1,10,60] [--max-epochs N] [--repeats N] [--json FILE] [--iterations N] [--lm] "
                 "[--check-epochs N] [--fifo] [--fixlag-iterations N] [--relinearize-horizon S] [--reweight-threshold X]\n");
    return 2;
  }
  std::string scheduling = "normal (SCHED_OTHER)";
  if (args.fifo) {
    sched_param param{};
    param.sched_priority = 1;
    if (sched_setscheduler(0, SCHED_FIFO, &param) == 0)
      scheduling = "SCHED_FIFO 1 (--fifo)";
    else
      std::fprintf(stderr, "note: --fifo: cannot switch to SCHED_FIFO (%s); running with the normal policy\n",
                   std::strerror(errno));
  }
  for (const auto& k : args.kernels)
    if (!bench::makeCeresLoss(k).ok()) {
      std::fprintf(stderr, "kernel '%s': the Ceres window runs l2, huber and cauchy\n", k.c_str());
      return 2;
    }

  Result<io::LoadedData> data = io::loadFile(args.data);
  if (!data.ok()) {
    std::fprintf(stderr, "%s\n", data.status().message().c_str());
    return 1;
  }
  const std::optional<std::string> truth_path = args.truth ? args.truth : eval::defaultTruthPath(args.data);
  io::Truth truth;
  if (truth_path) {
    Result<io::LoadedTruth> t = io::loadTruth(*truth_path);
    if (!t.ok()) {
      std::fprintf(stderr, "%s\n", t.status().message().c_str());
      return 1;
    }
    truth = std::move(t->truth);
  }
  const std::vector<Epoch>& epochs = data->epochs;
  long ranges = 0;
  for (const auto& e : epochs) ranges += static_cast<long>(e.pseudoranges.size());
  const std::size_t n_used =
      args.max_epochs ? std::min<std::size_t>(epochs.size(), static_cast<std::size_t>(*args.max_epochs)) : epochs.size();
  const double duration = epochs.size() > 1 ? epochs[n_used - 1].time - epochs.front().time : 0;

  DefaultKernelRegistry loaded = makeDefaultKernelRegistry();
  for (const auto& e : loaded.errors) std::fprintf(stderr, "warning: %s\n", e.c_str());

  char date[64];
  const std::time_t now = std::time(nullptr);
  std::strftime(date, sizeof date, "%Y-%m-%d %H:%M UTC", std::gmtime(&now));
  const double load_start = loadAverage();
  std::printf("bench_ceres_window, %s, load average %.2f\n", date, load_start);
  std::printf("data %s (%zu epochs used of %zu, %.1f s, %.1f pseudoranges an epoch), truth %s (%zu points)\n",
              args.data.c_str(), n_used, epochs.size(), duration,
              epochs.empty() ? 0.0 : double(ranges) / double(epochs.size()),
              truth_path ? truth_path->c_str() : "none", truth.size());
  eval::RunOptions defaults;
  defaults.iterations = args.fixlag_iterations.value_or(eval::defaultIterations("gnss-cv"));
  if (args.relinearize_horizon) defaults.relinearize_horizon = *args.relinearize_horizon;
  if (args.reweight_threshold) defaults.reweight_threshold = *args.reweight_threshold;
  std::printf("Ceres %s, SPARSE_NORMAL_CHOLESKY/SUITE_SPARSE, %s, <= %d iterations, 1 thread; repeats %d\n",
              CERES_VERSION_STRING, args.dogleg ? "dogleg" : "Levenberg-Marquardt", args.iterations, args.repeats);
  std::printf("scheduling %s\n", scheduling.c_str());
  std::printf("fixlag: incremental smoother, %d iteration(s) an update, relinearize horizon %g s, reweight "
              "threshold %g;\n"
              "  fixlag-pure: lock-in guard, NLOS-aware initial fix, start window, skew adaptation, restarts off;\n"
              "  fixlag-default: RunOptions' defaults: lock-in guard %s, NLOS-aware initial fix %s, start window "
              "%g s, skew adaptation %s, restart after %d failed epochs\n",
              *defaults.iterations, defaults.relinearize_horizon, defaults.reweight_threshold, defaults.lock_in_guard ? "on" : "off",
              defaults.nlos_aware_initial_fix ? "on" : "off", defaults.start_window_s,
              defaults.skew_adaptation ? "on" : "off", defaults.restart_after_failed_epochs);

  nlohmann::json report;
  report["date"] = date;
  report["data"] = args.data;
  report["truth"] = truth_path ? nlohmann::json(*truth_path) : nlohmann::json(nullptr);
  report["epochs"] = n_used;
  report["pseudoranges_per_epoch"] = epochs.empty() ? 0.0 : double(ranges) / double(epochs.size());
  report["ceres"] = {{"version", CERES_VERSION_STRING},
                     {"strategy", args.dogleg ? "dogleg" : "levenberg-marquardt"},
                     {"max_iterations", args.iterations}};
  report["repeats"] = args.repeats;
  report["scheduling"] = scheduling;
  report["fixlag"] = {{"iterations", *defaults.iterations},
                      {"relinearize_horizon_s", defaults.relinearize_horizon},
                      {"reweight_threshold", defaults.reweight_threshold}};
  report["load_average_start"] = load_start;

  // ---- Correctness: the converged window against fixlag's batch smoother ----
  if (args.check_epochs > 0) {
    const long n = std::min<long>(args.check_epochs, static_cast<long>(epochs.size()));
    std::printf("\nbatch agreement, first %ld epochs: Ceres window (<= 200 iterations, tolerances 1e-14) vs "
                "fixlag's batch smoother (pure problem), filtered positions\n",
                n);
    std::printf("%-7s %8s %8s %14s %14s %10s\n", "kernel", "lag", "epochs", "max_diff_m", "median_diff_m", "at_t");
    nlohmann::json checks = nlohmann::json::array();
    for (const auto& kernel : args.kernels)
      for (double lag : {1e6, 10.0}) {
        bench::CeresWindowOptions co;
        co.kernel = kernel;
        co.lag = lag;
        co.max_iterations = 200;
        co.dogleg = args.dogleg;
        co.function_tolerance = co.gradient_tolerance = co.parameter_tolerance = 1e-14;
        const CeresRun c = runCeres(epochs, co, n);
        eval::RunOptions fo = pureOptions(eval::RunOptions{});
        fo.data_path = args.data;
        fo.truth_path = truth_path;
        fo.problem = "gnss-cv";
        fo.kernel = kernel;
        fo.lag = lag;
        fo.solver = "batch";
        fo.max_epochs = n;
        const FixlagRun f = runFixlag(fo, loaded.registry);
        const Agreement g = agreement(c.estimates, f.estimates);
        std::printf("%-7s %8s %8ld %14.3e %14.3e %10.1f\n", kernel.c_str(), lag > 1e5 ? "all" : "10 s", g.common,
                    g.max_m, g.median_m, g.max_at);
        checks.push_back({{"kernel", kernel},
                          {"lag", lag},
                          {"epochs", g.common},
                          {"max_diff_m", g.max_m},
                          {"median_diff_m", g.median_m}});
      }
    report["batch_agreement"] = checks;
    std::fflush(stdout);
  }

  // ---- Latency and accuracy, side by side ---------------------------------
  std::printf("\nper-epoch latency (us, each statistic the median of %d runs) and filtered error (m)\n", args.repeats);
  printHeader();
  nlohmann::json configs = nlohmann::json::array();
  for (const auto& kernel : args.kernels)
    for (double lag : args.lags) {
      Outcome ceres, pure, deflt;
      ceres.solver = "ceres";
      pure.solver = "fixlag-pure";
      deflt.solver = "fixlag-default";
      bench::CeresWindowOptions co;
      co.kernel = kernel;
      co.lag = lag;
      co.max_iterations = args.iterations;
      co.dogleg = args.dogleg;
      eval::RunOptions fo = defaults;
      fo.data_path = args.data;
      fo.truth_path = truth_path;
      fo.problem = "gnss-cv";
      fo.kernel = kernel;
      fo.lag = lag;
      fo.max_epochs = args.max_epochs;
      long ceres_iterations = 0;
      std::string ceres_failure;
      for (int r = 0; r < args.repeats; ++r) {  // interleaved, so load changes hit all three alike
        const CeresRun c = runCeres(epochs, co, args.max_epochs);
        ceres.runs.push_back(latencyOf(c.latency_us));
        const FixlagRun p = runFixlag(pureOptions(fo), loaded.registry);
        pure.runs.push_back(latencyOf(p.latency_us));
        const FixlagRun d = runFixlag(fo, loaded.registry);
        deflt.runs.push_back(latencyOf(d.latency_us));
        if (r == 0) {
          if (!p.ok || !d.ok) std::fprintf(stderr, "fixlag failed: %s\n", (p.ok ? d : p).error.c_str());
          ceres.estimates = c.estimates;
          ceres.solved = static_cast<long>(c.estimates.size());
          ceres.failed = c.failed;
          ceres_iterations = c.iterations;
          ceres_failure = c.first_failure;
          pure.estimates = p.estimates;
          pure.solved = static_cast<long>(p.estimates.size());
          pure.failed = p.failed;
          pure.note = p.note;
          deflt.estimates = d.estimates;
          deflt.solved = static_cast<long>(d.estimates.size());
          deflt.failed = d.failed;
          deflt.note = d.note;
        }
      }
      std::ostringstream note;
      note << "mean iterations an epoch "
           << (ceres.solved ? double(ceres_iterations) / double(ceres.solved) : 0.0);
      if (!ceres_failure.empty()) note << ", first failure: " << ceres_failure;
      ceres.note = note.str();
      for (Outcome* o : {&ceres, &pure, &deflt}) o->scores = score(o->estimates, truth);
      printRow(kernel, lag, ceres);
      printRow(kernel, lag, pure);
      printRow(kernel, lag, deflt);
      const double c99 = medianOf(ceres.runs).p99;
      const auto ratio = [&](const Outcome& o) {
        const double f = medianOf(o.runs).p99;
        return f > 0 ? c99 / f : 0.0;
      };
      const auto diff = [&](const Outcome& o, bool spatial) {
        const auto& a = spatial ? o.scores.spatial : o.scores.horizontal;
        const auto& b = spatial ? ceres.scores.spatial : ceres.scores.horizontal;
        return a && b ? a->median - b->median : 0.0;
      };
      std::printf("%-7s %4g   p99 ceres/fixlag: pure %.1fx, default %.1fx; median fixlag-ceres (m): pure 2D %+.3f "
                  "3D %+.3f, default 2D %+.3f 3D %+.3f\n",
                  kernel.c_str(), lag, ratio(pure), ratio(deflt), diff(pure, false), diff(pure, true),
                  diff(deflt, false), diff(deflt, true));
      std::printf("%-7s %4g   ceres: %s; fixlag-default: %s\n", kernel.c_str(), lag, ceres.note.c_str(),
                  deflt.note.c_str());
      std::fflush(stdout);
      configs.push_back({{"kernel", kernel},
                         {"lag", lag},
                         {"ceres", toJson(ceres)},
                         {"fixlag_pure", toJson(pure)},
                         {"fixlag_default", toJson(deflt)},
                         {"p99_ratio_ceres_over_fixlag_pure", ratio(pure)},
                         {"p99_ratio_ceres_over_fixlag_default", ratio(deflt)}});
    }
  report["configurations"] = configs;
  report["load_average_end"] = loadAverage();
  std::printf("load average at the end %.2f\n", loadAverage());
  if (args.json) {
    const Status written = io::writeJsonFile(*args.json, report);
    if (!written.ok()) {
      std::fprintf(stderr, "%s\n", written.message().c_str());
      return 1;
    }
  }
  return 0;
}
