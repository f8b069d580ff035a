// The fault experiment of Watson and Gross (fault_injection.hpp;
// docs/sweep.md): for one data file with ground truth, every chosen robust
// kernel is run on faulted copies at every fault level and seed, and the
// errors (filtered, scoring.hpp), fault detection and latencies are
// collected into one table per kernel × level.
//
// Runs are independent, so they go to a small pool of worker threads. Each
// worker has its own KernelRegistry, so that no kernel factory (a plug-in's
// included) is ever called from two threads at once, and each run its own
// smoother and output directory `<out>/runs/<kernel>_f<level>_s<seed>/`.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "fixlag/common/status.hpp"
#include "fixlag/eval/run.hpp"
#include "fixlag/io/summary_writer.hpp"
#include "fixlag/kernels/kernel_registry.hpp"

namespace fixlag::eval {

struct SweepOptions {
  /// The settings every run starts from. data_path is the clean data file
  /// (each job runs its faulted copy of it); truth_path unset: the `_GT.txt`
  /// beside an `_Input.txt` data file (runSweep() resolves it once, and a
  /// sweep needs one); max_epochs unset: the whole file. The sweep sets each
  /// job's own kernel, faults_path and output_dir, so those three are not read.
  /// problem may not be spp, and the lag must be > 0.
  RunOptions run;
  std::vector<std::string> kernels = {"l2", "huber", "cauchy", "dcs", "switch", "maxmix", "skew"};
  std::vector<double> fault_levels = {0.0, 0.1, 0.2, 0.3, 0.4, 0.49};
  double sigma_m = 50.0;  ///< of the injected faults (FaultOptions::sigma_m)
  std::vector<std::uint64_t> seeds = {7};
  /// Take the faulted copies from here (named as faultedInputName() /
  /// faultListName()) instead of making them. Level 0 is the clean file.
  std::string faulted_dir;
  int jobs = 2;                  ///< worker threads
  std::string out_dir = "results/sweep";
  /// Level whose tracks are plotted; default the highest.
  std::optional<double> track_level;
  /// Extra kernel plug-ins every worker's registry loads (--plugin); one
  /// that fails to load is an error, as for `fixlag run`.
  std::vector<std::string> plugins;
};


/// One run: a kernel on one faulted copy.
struct SweepJob {
  std::string kernel;
  double level = 0;
  std::uint64_t seed = 0;
  std::string data_path;    ///< the (faulted) data file
  std::string faults_path;  ///< its `_faults.txt`, empty at level 0
  std::string run_dir;      ///< `<out>/runs/<kernel>_f<level>_s<seed>`
};

/// The options of one job's run: `options.run` with the job's data file,
/// kernel, faults list (none at level 0) and output directory.
RunOptions jobRunOptions(const SweepJob& job, const SweepOptions& options);

/// What the sweep keeps of one run.
struct RunSummary {
  bool ok = false;
  std::string error;                 ///< why the run did not complete
  std::string problem;               ///< the problem the runner solved
  std::vector<double> err_3d, err_2d;  ///< filtered error per epoch with truth (truthError()), m
  long epochs_read = 0;
  long epochs_solved = 0;
  long epochs_failed = 0;
  /// Fault detection counts, when a faults list was given.
  std::optional<double> fde_precision, fde_recall;
  long fde_true_positives = -1, fde_false_positives = -1, fde_false_negatives = -1;  ///< -1: unknown
  double latency_p50_ms = 0, latency_p99_ms = 0, latency_max_ms = 0;
  std::string trajectory_csv;        ///< the run's per-epoch estimates
  double wall_s = 0;
};

/// Runs one job with the worker's registry. defaultJobRunner() goes through
/// eval::run(); tests may give another.
using JobRunner = std::function<RunSummary(const SweepJob&, const SweepOptions&, KernelRegistry&)>;
JobRunner defaultJobRunner();

/// One row of the result: a kernel at a fault level, over all seeds. Errors
/// are pooled over the seeds' epochs; fault detection is pooled from the
/// counts when known (else the mean over seeds); latencies: mean of the runs'
/// p50, largest p99.
struct SweepCell {
  std::string kernel;
  double level = 0;
  int runs = 0;
  int runs_failed = 0;              ///< runs that did not complete
  std::optional<io::ErrorStats> err_3d, err_2d;
  std::optional<double> fde_precision, fde_recall;
  long epochs_read = 0, epochs_solved = 0, epochs_failed = 0;
  double latency_p50_ms = 0, latency_p99_ms = 0;
  std::vector<std::string> errors;  ///< of the failed runs
};

struct SweepRunRecord {
  SweepJob job;
  RunSummary summary;
};

struct SweepResult {
  SweepOptions options;             ///< as run (truth path resolved)
  std::string problem;              ///< as the runner resolved `auto`
  std::vector<SweepCell> cells;     ///< kernel-major, in the order of the options
  std::vector<SweepRunRecord> runs;
  double wall_s = 0;
  const SweepCell* cell(const std::string& kernel, double level) const;
};

/// Progress: runs done of total.
using SweepProgress = std::function<void(std::size_t done, std::size_t total)>;

/// Success, or why `options` cannot be swept: an invalid argument naming the
/// option (no kernels, a level outside [0, 1], `--lag must be > 0`, ...), not
/// found for a data file that does not exist.
Status validateSweepOptions(const SweepOptions& options);

/// Makes (or finds) the faulted copies, runs every job, aggregates. Fails,
/// before any run, with validateSweepOptions()'s status; not found for a truth
/// file that does not exist (or none beside the data) and for a faulted copy
/// missing from `faulted_dir`; invalid argument for a plug-in that does not
/// load, an unknown kernel or a nav file without group delays; the writer's
/// status ("cannot make the faulted copy: ...") when a copy cannot be made; an
/// I/O error when an output directory cannot be created. Failed runs are no
/// failure of the sweep: they are reported in their cell.
Result<SweepResult> runSweep(const SweepOptions& options, const SweepProgress& progress = {},
                     const JobRunner& runner = defaultJobRunner());

/// The jobs runSweep() would run (faulted copies not yet made).
std::vector<SweepJob> planSweepJobs(const SweepOptions& options);

/// "0.10": how levels appear in names and tables.
std::string levelText(double level);

}  // namespace fixlag::eval
