// The sweep itself: faulted copies, the job list, the worker pool and the
// aggregation into cells. Reports and plots are in sweep_report.cpp and
// sweep_plots.cpp; the adapter to eval::run() in sweep_runner.cpp.
#include "fixlag/eval/sweep.hpp"
#include "fixlag/gnss/group_delay.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <thread>

#include "fixlag/eval/fault_injection.hpp"
#include "fixlag/plugins/plugin_loader.hpp"

namespace fs = std::filesystem;

namespace fixlag::eval {
namespace {

// A kernel spec (`huber:k=2`) as a directory name.
std::string safeName(const std::string& spec) {
  std::string out = spec;
  for (char& c : out)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '.' && c != '-' && c != '_') c = '_';
  return out;
}

std::string seedText(std::uint64_t seed) { return std::to_string(seed); }

Result<std::string> resolveTruth(const SweepOptions& o) {
  if (const auto& truth = o.run.truth_path) {
    if (!fs::exists(*truth)) return Status::notFound("truth file '" + *truth + "' does not exist");
    return *truth;
  }
  if (const auto beside = defaultTruthPath(o.run.data_path)) return *beside;
  return Status::notFound("no ground truth: give --truth (no _GT.txt beside '" + o.run.data_path + "')");
}

// create_directories without its filesystem_error.
Status makeDirectories(const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) return Status::ioError("cannot create directory '" + dir.string() + "': " + ec.message());
  return Status::success();
}

// Runs fn(job_index, worker_index) for every job on `workers` threads.
template <class Fn>
void runPool(std::size_t count, int workers, Fn&& fn) {
  std::atomic<std::size_t> next{0};
  auto work = [&](int w) {
    for (std::size_t i = next++; i < count; i = next++) fn(i, w);
  };
  std::vector<std::thread> threads;
  for (int w = 1; w < workers; ++w) threads.emplace_back(work, w);
  work(0);
  for (auto& t : threads) t.join();
}

// Runs with switch variables are the slowest: start them first so that the
// pool does not end with one long run on one core.
int costRank(const std::string& kernel) {
  const std::string name = kernel.substr(0, kernel.find(':'));
  if (name == "switch") return 0;
  if (name == "maxmix" || name == "adaptive") return 1;
  return 2;
}

SweepCell aggregate(const std::string& kernel, double level, const std::vector<const SweepRunRecord*>& runs) {
  SweepCell cell;
  cell.kernel = kernel;
  cell.level = level;
  std::vector<double> e3, e2;
  long tp = 0, fp = 0, fn = 0;
  bool counts_known = true;
  double prec_sum = 0, rec_sum = 0;
  int prec_n = 0, rec_n = 0;
  double p50_sum = 0;
  int completed = 0;
  for (const auto* r : runs) {
    ++cell.runs;
    const RunSummary& s = r->summary;
    if (!s.ok) {
      ++cell.runs_failed;
      cell.errors.push_back(s.error);
      continue;
    }
    ++completed;
    e3.insert(e3.end(), s.err_3d.begin(), s.err_3d.end());
    e2.insert(e2.end(), s.err_2d.begin(), s.err_2d.end());
    cell.epochs_read += s.epochs_read;
    cell.epochs_solved += s.epochs_solved;
    cell.epochs_failed += s.epochs_failed;
    if (s.fde_true_positives >= 0 && s.fde_false_positives >= 0 && s.fde_false_negatives >= 0) {
      tp += s.fde_true_positives;
      fp += s.fde_false_positives;
      fn += s.fde_false_negatives;
    } else {
      counts_known = false;
    }
    if (s.fde_precision) prec_sum += *s.fde_precision, ++prec_n;
    if (s.fde_recall) rec_sum += *s.fde_recall, ++rec_n;
    p50_sum += s.latency_p50_ms;
    cell.latency_p99_ms = std::max(cell.latency_p99_ms, s.latency_p99_ms);
  }
  cell.err_3d = io::computeErrorStats(e3);
  cell.err_2d = io::computeErrorStats(e2);
  if (completed > 0) cell.latency_p50_ms = p50_sum / completed;
  if (level > 0.0) {
    if (counts_known && completed > 0) {
      if (tp + fp > 0) cell.fde_precision = double(tp) / double(tp + fp);
      if (tp + fn > 0) cell.fde_recall = double(tp) / double(tp + fn);
    } else {
      if (prec_n) cell.fde_precision = prec_sum / prec_n;
      if (rec_n) cell.fde_recall = rec_sum / rec_n;
    }
  }
  return cell;
}

}  // namespace

Status validateSweepOptions(const SweepOptions& o) {
  auto bad = [](std::string why) { return Status::invalidArgument(std::move(why)); };
  const std::string& data = o.run.data_path;
  if (data.empty()) return bad("no data file given");
  if (!fs::exists(data)) return Status::notFound("data file '" + data + "' does not exist");
  if (fs::is_directory(data)) return bad("data file '" + data + "' is a directory");
  if (o.kernels.empty()) return bad("no kernels given");
  if (o.fault_levels.empty()) return bad("no fault levels given");
  if (o.seeds.empty()) return bad("no seeds given");
  for (double f : o.fault_levels)
    if (!(f >= 0.0 && f <= 1.0)) return bad("fault level " + std::to_string(f) + " is not in [0, 1]");
  if (!(o.sigma_m > 0.0) || !std::isfinite(o.sigma_m)) return bad("--sigma must be > 0");
  if (o.jobs < 1) return bad("--jobs must be at least 1");
  if (!(o.run.lag > 0.0)) return bad("--lag must be > 0");
  if (o.run.problem == "spp") return bad("the sweep runs smoothers: --problem auto, gnss-cv, gnss-odo or gnss-imu");
  if (o.run.max_epochs && *o.run.max_epochs < 1) return bad("max_epochs must be at least 1 (unset: the whole file)");
  // Levels must be distinct in their printed form, or two cells would share a name.
  std::vector<std::string> names;
  for (double f : o.fault_levels) names.push_back(levelText(f));
  std::sort(names.begin(), names.end());
  if (std::adjacent_find(names.begin(), names.end()) != names.end())
    return bad("fault levels must differ in their first two decimals");
  auto kernels = o.kernels;
  std::sort(kernels.begin(), kernels.end());
  if (std::adjacent_find(kernels.begin(), kernels.end()) != kernels.end()) return bad("a kernel is listed twice");
  return Status::success();
}

std::string levelText(double level) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f", level);
  return buf;
}

const SweepCell* SweepResult::cell(const std::string& kernel, double level) const {
  for (const auto& c : cells)
    if (c.kernel == kernel && levelText(c.level) == levelText(level)) return &c;
  return nullptr;
}

std::vector<SweepJob> planSweepJobs(const SweepOptions& o) {
  const std::string stem = dataStem(o.run.data_path);
  const fs::path data_dir = o.faulted_dir.empty() ? fs::path(o.out_dir) / "data" : fs::path(o.faulted_dir);
  std::vector<SweepJob> jobs;
  for (const auto& kernel : o.kernels)
    for (double level : o.fault_levels)
      for (std::uint64_t seed : o.seeds) {
        SweepJob job;
        job.kernel = kernel;
        job.level = level;
        job.seed = seed;
        if (level == 0.0) {
          job.data_path = o.run.data_path;
        } else {
          job.data_path = (data_dir / faultedInputName(stem, level, seed)).string();
          job.faults_path = (data_dir / faultListName(stem, level, seed)).string();
        }
        job.run_dir = (fs::path(o.out_dir) / "runs" /
                       (safeName(kernel) + "_f" + levelText(level) + "_s" + seedText(seed)))
                          .string();
        jobs.push_back(std::move(job));
      }
  return jobs;
}

Result<SweepResult> runSweep(const SweepOptions& options, const SweepProgress& progress, const JobRunner& runner) {
  const auto start = std::chrono::steady_clock::now();
  if (Status valid = validateSweepOptions(options); !valid) return valid;
  Result<std::string> truth = resolveTruth(options);
  if (!truth) return truth.status();
  SweepResult result;
  result.options = options;
  result.options.run.truth_path = std::move(truth).value();
  const SweepOptions& o = result.options;

  // One registry per worker, made here on one thread; every kernel is
  // checked once up front so that a typo fails before hours of runs.
  const int workers = std::max(1, std::min<int>(o.jobs, static_cast<int>(o.kernels.size() * o.fault_levels.size() *
                                                                          o.seeds.size())));
  std::vector<KernelRegistry> registries;
  for (int w = 0; w < workers; ++w) {
    DefaultKernelRegistry loaded = makeDefaultKernelRegistry(o.plugins);
    if (w == 0) {
      // An explicit plug-in that does not load is an error (a missing default one is not).
      for (const auto& p : o.plugins)
        for (const auto& e : loaded.errors)
          if (e.find("'" + p + "'") != std::string::npos) return Status::invalidArgument(e);
      for (const auto& kernel : o.kernels) {
        const Result<KernelInstance> k = loaded.registry.create(kernel);
        if (!k.ok()) {
          std::string why = "kernel '" + kernel + "': " + k.status().message();
          for (const auto& e : loaded.errors) why += "\n  (" + e + ")";
          return Status::invalidArgument(why);
        }
      }
    }
    registries.push_back(std::move(loaded.registry));
  }

  if (o.run.nav_path) {  // also checked once up front
    std::string why;
    if (!gnss::GroupDelayCorrection::fromNavFile(*o.run.nav_path, why))
      return Status::invalidArgument("group delays (--nav): " + why);
  }

  std::vector<SweepJob> jobs = planSweepJobs(o);
  if (Status made = makeDirectories(fs::path(o.out_dir) / "runs"); !made) return made;

  // Faulted copies: made once per level and seed, or checked to exist.
  if (o.faulted_dir.empty())
    if (Status made = makeDirectories(fs::path(o.out_dir) / "data"); !made) return made;
  for (double level : o.fault_levels)
    for (std::uint64_t seed : o.seeds) {
      if (level == 0.0) continue;
      const auto it = std::find_if(jobs.begin(), jobs.end(), [&](const SweepJob& j) {
        return j.level == level && j.seed == seed;
      });
      if (!o.faulted_dir.empty()) {
        if (!fs::exists(it->data_path)) return Status::notFound("no faulted copy '" + it->data_path + "'");
        if (!fs::exists(it->faults_path)) it->faults_path.clear();  // still runs, without fault detection scores
        for (auto& j : jobs)
          if (j.level == level && j.seed == seed) j.faults_path = it->faults_path;
        continue;
      }
      const auto made = writeFaultedFile(o.run.data_path, it->data_path, it->faults_path, {level, o.sigma_m, seed});
      if (!made) return made.status().withContext("cannot make the faulted copy");
    }

  std::vector<std::size_t> order(jobs.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return costRank(jobs[a].kernel) < costRank(jobs[b].kernel); });

  result.runs.resize(jobs.size());
  std::mutex progress_mutex;
  std::size_t done = 0;
  if (progress) progress(0, jobs.size());
  runPool(jobs.size(), workers, [&](std::size_t i, int w) {
    const SweepJob& job = jobs[order[i]];
    SweepRunRecord& record = result.runs[order[i]];
    record.job = job;
    const auto t0 = std::chrono::steady_clock::now();
    if (Status made = makeDirectories(job.run_dir); !made) {
      record.summary = RunSummary{};
      record.summary.error = made.message();
    } else {
      // Last-resort guard, not an error path: a runner reports failure in its
      // RunSummary, but an exception escaping it (a plug-in kernel's, a
      // caller's runner, bad_alloc) must not end the other workers' runs or
      // the process; it becomes this run's failure.
      try {
        record.summary = runner(job, o, registries[static_cast<std::size_t>(w)]);
      } catch (const std::exception& e) {
        record.summary = RunSummary{};
        record.summary.error = e.what();
      }
    }
    record.summary.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::lock_guard<std::mutex> lock(progress_mutex);
    ++done;
    if (progress) progress(done, jobs.size());
  });

  for (const auto& r : result.runs)
    if (r.summary.ok && !r.summary.problem.empty()) {
      result.problem = r.summary.problem;
      break;
    }
  if (result.problem.empty()) result.problem = o.run.problem;

  for (const auto& kernel : o.kernels)
    for (double level : o.fault_levels) {
      std::vector<const SweepRunRecord*> runs;
      for (const auto& r : result.runs)
        if (r.job.kernel == kernel && r.job.level == level) runs.push_back(&r);
      result.cells.push_back(aggregate(kernel, level, runs));
    }
  result.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace fixlag::eval
