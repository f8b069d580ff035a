// The sweep's default JobRunner: one eval::run() per job, reduced to the
// numbers the sweep tables need.
#include <filesystem>

#include "fixlag/eval/run.hpp"
#include "fixlag/eval/run_output.hpp"
#include "fixlag/eval/sweep.hpp"

namespace fixlag::eval {
namespace {

RunSummary summarizeRun(const RunResult& r) {
  RunSummary s;
  s.ok = r.ok;
  s.error = r.error;
  s.problem = r.problem;
  s.epochs_read = r.epochs_read;
  s.epochs_solved = r.epochs_solved;
  s.epochs_failed = r.epochs_failed;
  // Filtered (causal) errors: what a real-time user would have had.
  for (const auto& e : r.epoch_records) {
    if (!e.solved || !e.has_truth) continue;
    s.err_3d.push_back(e.filtered_3d_m);
    s.err_2d.push_back(e.filtered_2d_m);
  }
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
    const RunResult r = run(jobRunOptions(job, o), registry);
    RunSummary s = summarizeRun(r);
    const auto csv = std::filesystem::path(job.run_dir) / "trajectory.csv";
    if (std::filesystem::exists(csv)) s.trajectory_csv = csv.string();
    return s;
  };
}

}  // namespace fixlag::eval
