// The runner behind `fixlag run`: streams a data file epoch by epoch through
// a fixed-lag smoother exactly as a real-time user would (or, for `spp`,
// solves each epoch alone), times every update and collects the filtered and
// smoothed trajectory, the final state of every pseudorange, errors against
// ground truth (scoring.hpp) and fault-detection scores. Never throws; never stops on bad
// data: reader issues are reported, epochs that cannot be solved are counted
// with their reason and the run goes on.
//
// Memory: the runner holds an epoch and its pseudoranges only until they are
// final (they left the smoother's window, as Smoother::update() reports in
// marginalized_variables / marginalized_factors, or the run ended), then
// hands them on in file order: to the output files (streamed, with
// RunOptions::output_dir), to the statistics, and to RunResult::epochs /
// measurements only with RunOptions::keep_outcomes. The statistics are
// streamed (RunStatistics): what grows with the drive is only the ground
// truth, which is read whole.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "fixlag/core/smoother.hpp"
#include "fixlag/eval/fix_plausibility.hpp"
#include "fixlag/eval/inertial.hpp"
#include "fixlag/eval/streaming_quantiles.hpp"
#include "fixlag/gnss/rinex_epoch_source.hpp"
#include "fixlag/io/summary_writer.hpp"
#include "fixlag/kernels/kernel_registry.hpp"

namespace fixlag::eval {

struct RunOptions {
  std::string data_path;
  /// Read a receiver's RINEX files instead of data_path (which then only
  /// names the run: the observation file), each epoch modelled as `fixlag
  /// convert` models it (gnss::RinexEpochSource), streamed. `auto` is
  /// gnss-cv (RINEX holds no odometry or IMU), gnss-odo with odometry_path.
  std::optional<gnss::RinexInput> rinex;
  /// With `rinex`: odometry (the odom3 lines of a text-format file; its other
  /// lines are ignored) merged into the RINEX epochs, each record into the
  /// first epoch at or after its time (within 20 ms), on the epochs' time
  /// axis (t = 0 at the first observation epoch, or the model's
  /// time_origin). Makes gnss-odo, and `auto`, usable from RINEX.
  std::optional<std::string> odometry_path;
  std::optional<std::string> truth_path;   ///< point3 ground truth
  /// A static receiver's truth (ECEF, m) at every epoch, instead of truth_path.
  std::optional<std::array<double, 3>> truth_position;
  std::string kernel = "l2";               ///< kernel spec (`huber:k=2`), pseudoranges only
  double lag = 10.0;                       ///< s
  std::string problem = "auto";            ///< auto | gnss-cv | gnss-odo | gnss-imu | spp
  std::string solver = "incremental";      ///< incremental | batch
  std::optional<std::string> faults_path;  ///< `_faults.txt` list, for fault-detection scores
  /// RINEX navigation file: subtract each GPS satellite's broadcast group
  /// delay c·TGD from its pseudoranges, for receiver data that left it out
  /// (gnss::GroupDelayCorrection, group_delay.hpp). Unset: ranges as read.
  std::optional<std::string> nav_path;
  /// Write trajectory.csv and measurements.csv (a row as soon as it is
  /// final, in file order) and, at the end, summary.json (docs/outputs.md).
  std::optional<std::string> output_dir;
  /// Also keep every EpochOutcome in RunResult::epochs and every
  /// MeasurementOutcome in RunResult::measurements, for callers that want
  /// the whole run in memory (tests; a few hundred bytes an epoch plus about
  /// 40 a pseudorange). Off (`fixlag run`, the sweep): memory stays bounded
  /// by the window.
  bool keep_outcomes = false;
  std::optional<long> max_epochs;          ///< stop after this many epochs (tests)
  bool strict_reader = false;              ///< stop at the first bad line instead of skipping it
  /// SmootherOptions::iterations (Gauss-Newton/IRLS per update; an update
  /// stops early once nothing needs relinearizing or re-weighting); unset:
  /// defaultIterations(problem).
  std::optional<int> iterations;
  /// SmootherOptions::relinearize_horizon, s (0: the whole window); only the
  /// incremental solver reads it. The default equals the default lag, so it
  /// changes nothing up to a 10 s lag and bounds the work per epoch of a
  /// longer window near the 10 s one's (what that costs in accuracy:
  /// docs/benchmarks.md, "The relinearization horizon").
  double relinearize_horizon = 10.0;
  /// SmootherOptions::iteration_horizon, s (0: later iterations bounded by
  /// the relinearization horizon alone); incremental solver only.
  double iteration_horizon = 0.0;
  /// SmootherOptions::reweight_threshold (incremental solver only): larger
  /// re-weights robust factors less often, faster and further from the IRLS
  /// fixed point (docs/core.md, "Re-weighting").
  double reweight_threshold = SmootherOptions{}.reweight_threshold;
  bool lock_in_guard = true;               ///< see gnss::LockInGuardOptions (lock_in_guard.hpp)
  /// The guard's fix distance, m, on every problem and kernel (unset: the
  /// defaults of gnss::LockInGuardOptions, which depend on the problem and kernel).
  std::optional<double> guard_fix_distance_m;
  bool nlos_aware_initial_fix = true;      ///< see gnss::ProblemOptions (problem.hpp)
  double start_window_s = 10.0;            ///< gnss::StartWindowOptions::duration_s (start_window.hpp), s
  bool skew_adaptation = true;             ///< see gnss::SkewAdaptationOptions (skew_adaptation.hpp)
  /// Estimate the residual zenith wet delay as a random-walk state
  /// (gnss::ZenithWetDelayOptions, zenith_wet_delay.hpp; its defaults).
  bool wet_delay = false;
  /// After this many failed epochs in a row, or one estimate that is not a
  /// position near the earth, the smoother and problem start afresh from the
  /// next epoch's own fix (a warning and `epochs.restarts` say so); 0: never.
  int restart_after_failed_epochs = 10;
  /// The estimate against the epoch's own fix, once a second: far off by
  /// its covariance (and by more than min_distance_m) is a failed epoch,
  /// `failures_to_restart` of them in a row restart the run (fix_plausibility.hpp).
  FixPlausibilityOptions fix_plausibility;

  // gnss-imu (docs/imu.md).
  std::string imu_grade = "consumer";      ///< consumer | tactical | navigation (factors/imu_noise.hpp)
  /// Use the per-sample variances of the `imu` lines; false: the grade's figures.
  bool imu_sample_variances = true;
  /// Make the epochs of a GNSS gap from the IMU alone at the GNSS rate (GnssGapFiller).
  bool imu_gap_epochs = true;
  /// Inflate the variance of pseudoranges whose innovations persist (gnss::CorrelatedErrorInflation).
  bool correlated_error_inflation = true;
  /// gnss-imu: raise the variance of pseudoranges weaker than a direct
  /// signal at their elevation (gnss::Cn0Screen).
  bool cn0_screen = true;
  /// Initial heading after a standstill from trajectory matching
  /// (gnss::HeadingInit::kTrajectory); false: from the GNSS velocity.
  bool heading_from_trajectory = false;
  /// gnss-imu: the first standstill votes on one position from all its
  /// pseudoranges (gnss/standstill_vote.hpp); a refused vote leaves the
  /// heading to trajectory matching.
  bool standstill_vote = true;
  /// The antenna in the body frame (x forward, y left, z up), m; zero: at the IMU.
  std::array<double, 3> lever_arm{0.0, 0.0, 0.0};
  /// The simulator's full-state truth (`_truth.txt`): attitude errors in summary.json.
  std::optional<std::string> truth_state_path;
};

/// The iterations an update gets when RunOptions::iterations is unset: 5
/// under gnss-cv, 1 under the other problems. gnss-cv's constant-velocity
/// model carries little of an epoch, so one IRLS pass from the prediction
/// leaves the newest ranges' robust weights unconverged and costs more than
/// 2 % of the median error on deep-urban drives; gnss-odo and gnss-imu gain
/// nothing from more (docs/ceres_baseline.md has the measurements).
int defaultIterations(const std::string& problem);

/// One epoch of the run, whole (RunResult::epochs, with RunOptions::keep_outcomes;
/// a trajectory.csv row).
struct EpochOutcome {
  double time = 0;
  bool solved = false;
  std::string failure;  ///< why not, when !solved
  Eigen::Vector3d filtered = Eigen::Vector3d::Zero();  ///< ECEF, right after the epoch's update
  Eigen::Vector3d smoothed = Eigen::Vector3d::Zero();  ///< as it left the window (or at the end)
  double clock_filtered_m = 0;  ///< receiver clock incl. removed ms jumps
  double clock_smoothed_m = 0;
  int n_pseudoranges = 0;  ///< in the file
  int n_used = 0;          ///< put into the graph
  int n_downweighted = 0;  ///< final weight < 0.5
  bool clock_jump = false;
  bool lock_in_recovery = false;  ///< the lock-in guard's convex kernel was used for this epoch
  bool clean_regime = false;      ///< skew's clean-regime parameters were used for this epoch
  bool start_window = false;      ///< the start window's skew kernel was used for this epoch
  bool auto_fit = false;          ///< the `auto` kernel's mixture was refitted after this epoch's update
  double latency_us = 0;   ///< building the request + Smoother::update()
  UpdateStats stats;
  std::optional<Eigen::Vector3d> truth;
  std::optional<InertialOutcome> inertial;  ///< gnss-imu only
};

/// What the run's statistics take of one epoch, handed to run()'s
/// EpochCallback once the epoch is final (file order), whatever
/// RunOptions::keep_outcomes says; the runner itself does not keep it.
struct EpochRecord {
  double time = 0;
  double latency_us = 0;  ///< EpochOutcome::latency_us
  double update_us = 0;   ///< UpdateStats::total_us of the epoch's update (0 without one)
  /// truthError() of the filtered and the smoothed position, horizontal and
  /// 3D, m; NaN unless solved && has_truth.
  double filtered_2d_m = 0, filtered_3d_m = 0, smoothed_2d_m = 0, smoothed_3d_m = 0;
  /// Index into RunResult::failure_texts, -1 when solved.
  std::int32_t failure = -1;
  std::int32_t n_pseudoranges = 0;  ///< in the file
  /// The update's work (UpdateStats), 0 without an update.
  std::int32_t cliques_reeliminated = 0, cliques_backsubstituted = 0, factors_relinearized = 0;
  std::int32_t cliques_summed = 0;  ///< of cliques_reeliminated, those that summed their factors anew
  std::int32_t factors_reweighted = 0, variables_relinearized = 0, weights_checked = 0;
  /// UpdateStats' stage times, µs.
  float linearize_us = 0, eliminate_us = 0, backsubstitute_us = 0, marginalize_us = 0;
  bool solved = false;
  bool has_truth = false;  ///< a truth point within 1 ms
  bool auto_fit = false;   ///< EpochOutcome::auto_fit
};

/// The final state of one pseudorange.
struct MeasurementOutcome {
  double time = 0;
  int satellite_id = 0;
  int system = 0;
  double whitened_residual = 0;  ///< (pred − ρ)/σ at the final (smoothed) estimate
  /// Kernel weight, switch value ψ(s) or mixture weight at the final estimate.
  double weight = 1;
  bool excluded = false;  ///< weight < 0.5
};

/// Over the solved epochs with truth (scoring.hpp); unset without any.
struct ErrorSummary {
  std::optional<io::ErrorStats> horizontal;  ///< TruthError::horizontal_m
  std::optional<io::ErrorStats> spatial;     ///< TruthError::spatial_m, the 3D error
};

struct FaultDetection {
  long faults = 0;          ///< listed faults that matched a measurement of the run
  long unmatched = 0;       ///< listed faults with no such measurement
  long true_positives = 0;
  long false_positives = 0;
  double precision = 0;     ///< TP / (TP + FP), 0 when nothing was flagged
  double recall = 0;        ///< TP / faults
};

/// What RunOptions::nav_path did.
struct GroupDelaySummary {
  std::string file;
  int satellites = 0;        ///< GPS satellites with a TGD in the file
  long corrected = 0;        ///< pseudoranges corrected
  long uncorrected_gps = 0;  ///< GPS pseudoranges of satellites the file does not list
  std::vector<int> varying;  ///< PRNs whose TGD changes within the file
};

/// Mean and maximum of UpdateStats counters over the solved epochs
/// (summed in epoch order), for summary.json `updates`.
struct UpdateWork {
  struct MeanMax {
    double sum = 0, max = 0;
  };
  long epochs = 0;  ///< solved epochs summed
  MeanMax cliques_reeliminated, cliques_backsubstituted, weights_checked, factors_relinearized,
      variables_in_window;
  void add(const UpdateStats& s);
};

/// The most the runner held at once while waiting for final states: what
/// stays bounded by the window however long the drive (a test checks it).
struct RetainedPeak {
  std::size_t epochs = 0;        ///< epochs not yet handed on
  std::size_t measurements = 0;  ///< pseudoranges not yet handed on
  std::size_t values = 0;        ///< variable values kept for residuals still to compute
};

/// The `auto` kernel's online fits over a run (all zero without `auto`).
struct AutoFitSummary {
  long attempted = 0, fitted = 0, too_few = 0, no_spread = 0, failed = 0, not_improved = 0;
  long unsettled = 0;  ///< fits due but not attempted: the residuals had not settled (`settle`)
  double fit_us_mean = 0, fit_us_max = 0;  ///< the fit alone (residuals read, ML fit, kernel made)
  /// Median latency (EpochOutcome::latency_us) of epochs with a fit and of
  /// the solved epochs without one: what a fit adds to its epoch.
  double latency_us_p50_fit = 0, latency_us_p50_no_fit = 0;
  std::string mixture;  ///< the last good mixture, in the `auto` kernel's spec form
};

/// The run's order statistics, in memory that does not grow with the drive
/// (streaming_quantiles.hpp: exact for the first 4096 values, within 0.1 %
/// after).
struct RunStatistics {
  StreamingQuantiles latency_us;  ///< EpochRecord::latency_us of the solved epochs
  StreamingQuantiles update_us;   ///< EpochRecord::update_us of the solved epochs
  /// truthError() of the solved epochs with truth, m.
  StreamingQuantiles filtered_2d_m, filtered_3d_m, smoothed_2d_m, smoothed_3d_m;
  long epochs_with_truth = 0;  ///< solved, with a truth point
  long pseudoranges_read = 0;  ///< EpochRecord::n_pseudoranges summed
  /// latency_us split by EpochRecord::auto_fit (filled with the `auto` kernel only).
  StreamingQuantiles auto_fit_latency_us, auto_no_fit_latency_us;
};

struct RunResult {
  bool ok = false;     ///< false: nothing could be run (`error` says why)
  std::string error;
  RunOptions options;
  std::string problem;  ///< the resolved problem name
  std::string kernel;   ///< the kernel's name
  long epochs_read = 0;
  long epochs_solved = 0;
  long epochs_failed = 0;
  std::map<std::string, long> failure_reasons;
  long clock_jumps = 0;
  long lock_in_recovery_epochs = 0;
  long clean_regime_epochs = 0;
  long start_window_epochs = 0;
  long restarts = 0;  ///< see RunOptions::restart_after_failed_epochs
  AutoFitSummary auto_fit;
  std::vector<std::string> reader_issues;  ///< "file:line: ..." (at most what the reader kept)
  long reader_issue_count = 0;
  std::string truth_used;                  ///< path, empty without truth
  std::vector<std::string> warnings;       ///< truth or faults file problems
  RunStatistics statistics;
  /// The distinct failure reasons, in order of first appearance (EpochRecord::failure).
  std::vector<std::string> failure_texts;
  UpdateWork updates;
  long measurements_used = 0;          ///< pseudoranges put into the graph
  long measurements_downweighted = 0;  ///< of those, final weight < 0.5
  RetainedPeak retained;
  /// Every epoch read and every pseudorange put into the graph, in file
  /// order: only with RunOptions::keep_outcomes, else empty.
  std::vector<EpochOutcome> epochs;
  std::vector<MeasurementOutcome> measurements;
  ErrorSummary filtered_errors, smoothed_errors;
  std::optional<FaultDetection> fault_detection;
  std::optional<GroupDelaySummary> group_delay;  ///< with RunOptions::nav_path
  /// With RunOptions::rinex: what the modelling of the observations left out.
  std::optional<gnss::ConversionStats> rinex_conversion;
  /// gnss-imu: summary.json `imu` (InertialScorer::json()), null otherwise.
  nlohmann::json inertial;
};

/// Called after every epoch with the number of epochs done.
using ProgressCallback = std::function<void(long epochs_done)>;
/// Called with each epoch's record once it is final, in file order: for
/// callers that want per-epoch figures (the latency benchmark's minutes, the
/// sweep's pooled errors) without the runner keeping them.
using EpochCallback = std::function<void(const EpochRecord&)>;

/// `auto`: gnss-imu when the data file has `imu` lines, else gnss-odo when
/// it has odometry, else gnss-cv.
std::string resolveProblem(const RunOptions& options);

/// `X_Input.txt` → `X_GT.txt` beside it, if that file exists.
std::optional<std::string> defaultTruthPath(const std::string& data_path);

RunResult run(const RunOptions& options, const KernelRegistry& registry, const ProgressCallback& progress = {},
              const EpochCallback& on_epoch = {}) noexcept;

}  // namespace fixlag::eval
