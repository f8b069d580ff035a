// The sweep's default JobRunner: one eval::run() per job, reduced to the
// numbers the sweep tables need.
#include <filesystem>

#include "fixlag/eval/run.hpp"
#include "fixlag/eval/run_output.hpp"
#include "fixlag/eval/sweep.hpp"

namespace fixlag::eval {
namespace {

/// `err_2d`, `err_3d`: the filtered errors of the run's solved epochs with
/// truth, pooled over a sweep cell's runs.
RunSummary summarizeRun(const RunResult& r, std::vector<double> err_2d, std::vector<double> err_3d) {
  RunSummary s;
  s.ok = r.ok;
  s.error = r.error;
  s.problem = r.problem;
  s.epochs_read = r.epochs_read;
  s.epochs_solved = r.epochs_solved;
  s.epochs_failed = r.epochs_failed;
  s.err_2d = std::move(err_2d);
  s.err_3d = std::move(err_3d);
  if (r.fault_detection) {
    const FaultDetection& f = *r.fault_detection;
    s.fde_true_positives = f.true_positives;
    s.fde_false_positives = f.false_positives;
    s.fde_false_negatives = f.faults - f.true_positives;
    if (f.true_positives + f.false_positives > 0) s.fde_precision = f.precision;
    if (f.faults > 0) s.fde_recall = f.recall;
  }
  if (const auto lat = latencyStats(r)) {
    s.latency_p50_ms = lat->p50 / 1000.0;
    s.latency_p99_ms = lat->p99 / 1000.0;
    s.latency_max_ms = lat->max / 1000.0;
  }
  return s;
}

}  // namespace

RunOptions jobRunOptions(const SweepJob& job, const SweepOptions& options) {
  RunOptions ro = options.run;
  ro.data_path = job.data_path;
  ro.kernel = job.kernel;
  if (job.faults_path.empty()) ro.faults_path.reset();
  else ro.faults_path = job.faults_path;
  ro.output_dir = job.run_dir;
  return ro;
}

JobRunner defaultJobRunner() {
  return [](const SweepJob& job, const SweepOptions& o, KernelRegistry& registry) {
    // Filtered (causal) errors: what a real-time user would have had.
    std::vector<double> e2, e3;
    const RunResult r = run(jobRunOptions(job, o), registry, {}, [&](const EpochRecord& e) {
      if (!e.solved || !e.has_truth) return;
      e2.push_back(e.filtered_2d_m);
      e3.push_back(e.filtered_3d_m);
    });
    RunSummary s = summarizeRun(r, std::move(e2), std::move(e3));
    const auto csv = std::filesystem::path(job.run_dir) / "trajectory.csv";
    if (std::filesystem::exists(csv)) s.trajectory_csv = csv.string();
    return s;
  };
}

}  // namespace fixlag::eval
