// The sweep's default JobRunner: one eval::run() per job, reduced to the
// numbers the sweep tables need.
#include <filesystem>

#include "fixlag/common/geodesy.hpp"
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
  // Filtered (causal) errors, as PROBLEM.md defines them: ENU at the truth point.
  for (const auto& e : r.epochs) {
    if (!e.solved || !e.truth) continue;
    const Eigen::Vector3d enu = ecefToEnu(e.filtered, *e.truth);
    s.err_3d.push_back(enu.norm());
    s.err_2d.push_back(enu.head<2>().norm());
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

JobRunner pipelineJobRunner() {
  return [](const SweepJob& job, const SweepOptions& o, KernelRegistry& registry) {
    RunOptions ro;
    ro.data_path = job.data_path;
    ro.truth_path = o.truth_path;
    ro.kernel = job.kernel;
    ro.lag = o.lag_s;
    ro.problem = o.problem;
    ro.solver = o.solver;
    ro.lock_in_guard = o.lock_in_guard;
    ro.nlos_aware_initial_fix = o.nlos_aware_initial_fix;
    ro.start_window_s = o.start_window_s;
    ro.relinearize_horizon = o.relinearize_horizon;
    if (!o.nav_path.empty()) ro.nav_path = o.nav_path;
    ro.skew_adaptation = o.skew_adaptation;
    if (!job.faults_path.empty()) ro.faults_path = job.faults_path;
    ro.output_dir = job.run_dir;
    if (o.max_epochs > 0) ro.max_epochs = o.max_epochs;
    const RunResult r = run(ro, registry);
    RunSummary s = summarizeRun(r);
    const auto csv = std::filesystem::path(job.run_dir) / "trajectory.csv";
    if (std::filesystem::exists(csv)) s.trajectory_csv = csv.string();
    return s;
  };
}

}  // namespace fixlag::eval
