#include "fixlag/eval/run.hpp"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <unordered_map>

#include "fixlag/gnss/single_epoch_fix.hpp"
#include "fixlag/io/data_reader.hpp"
#include "fixlag/io/truth.hpp"
#include "fixlag/kernels/switchable_factor.hpp"
#include "fixlag/eval/fault_injection.hpp"
#include "fixlag/gnss/group_delay.hpp"
#include "fixlag/gnss/problem.hpp"
#include "fixlag/eval/run_output.hpp"
#include "fixlag/eval/scoring.hpp"

namespace fixlag::eval {
namespace {

using Clock = std::chrono::steady_clock;

double microseconds(Clock::duration d) { return std::chrono::duration<double, std::micro>(d).count(); }

/// Where a planned measurement's final state will come from.
struct TrackedMeasurement {
  std::size_t outcome = 0;  ///< index into RunResult::measurements
  std::size_t epoch = 0;    ///< index into RunResult::epochs
  std::shared_ptr<const PseudorangeFactor> factor;
  FactorId id = 0;
  Key switch_key = 0;
  FactorState state;  ///< final, once known
  bool done = false;  ///< left the window
};

// A receiver's position, m from the earth's centre: from 1,400 km below the
// surface to beyond the geostationary orbit. Anything else is an estimate
// thrown off by bad data, which no later epoch will bring back.
bool plausiblePosition(const Eigen::Vector3d& p) {
  const double r = p.norm();
  return std::isfinite(r) && r > 5.0e6 && r < 5.0e7;
}

std::string formatTime(double t) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3f", t);
  return buf;
}

bool fileHasOdometry(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    const auto first = line.find_first_not_of(" \t");
    if (first != std::string::npos && line.compare(first, 6, "odom3 ") == 0) return true;
  }
  return false;
}

/// Everything the smoother-based run keeps between epochs.
class SmootherRun {
 public:
  SmootherRun(RunResult& result, gnss::Problem& problem, Smoother& smoother, int restart_after_failures)
      : result_(result), problem_(problem), smoother_(smoother), restart_after_failures_(restart_after_failures) {}

  /// The smoother cannot go on from its state: `restart_after_failures`
  /// epochs in a row failed, or an estimate left the plausible positions.
  bool needsRestart() const { return !restart_reason_.empty(); }
  const std::string& restartReason() const { return restart_reason_; }

  void addEpoch(const Epoch& epoch) {
    EpochOutcome out;
    out.time = epoch.time;
    out.n_pseudoranges = static_cast<int>(epoch.pseudoranges.size());
    const std::size_t epoch_index = result_.epochs.size();

    const auto start = Clock::now();
    const gnss::EpochPlan plan = problem_.plan(epoch);
    if (!plan.status.ok()) {
      problem_.reject(plan, epoch);
      fail(out, plan.status.message());
      return;
    }
    const UpdateResult update = smoother_.update(plan.request);
    out.stats = update.stats;
    if (!update.ok()) {
      out.latency_us = microseconds(Clock::now() - start);
      problem_.reject(plan, epoch);
      fail(out, std::string("smoother: ") + toString(update.status));
      return;
    }
    // Reading back what the next epoch's prediction and the safeguards need
    // is part of the epoch's cost to a real-time user.
    problem_.accept(plan, update, smoother_);
    out.latency_us = microseconds(Clock::now() - start);

    Eigen::VectorXd x = update.newest == plan.state_key ? update.newest_estimate
                                                         : smoother_.estimate(plan.state_key).value_or(Eigen::VectorXd());
    if (x.size() == 0) x = plan.request.variables.front().initial;
    if (!x.allFinite() || !plausiblePosition(problem_.position(x))) {
      fail(out, "implausible estimate (not a position on or near the earth)");
      if (restart_after_failures_ > 0) restart_reason_ = "implausible estimate at t=" + formatTime(epoch.time);
      return;
    }
    consecutive_failures_ = 0;
    out.solved = true;
    out.filtered = problem_.position(x);
    out.smoothed = out.filtered;
    out.clock_filtered_m = problem_.clock(x) + plan.clock_correction_m;
    out.clock_smoothed_m = out.clock_filtered_m;
    out.n_used = static_cast<int>(plan.measurements.size());
    out.clock_jump = plan.clock_jump_detected;
    if (plan.clock_jump_detected) ++result_.clock_jumps;
    out.lock_in_recovery = plan.lock_in_recovery;
    if (plan.lock_in_recovery) ++result_.lock_in_recovery_epochs;
    out.clean_regime = plan.clean_regime;
    if (plan.clean_regime) ++result_.clean_regime_epochs;
    out.start_window = plan.start_window;
    if (plan.start_window) ++result_.start_window_epochs;
    state_of_epoch_[plan.state_key] = {epoch_index, plan.clock_correction_m};

    for (const auto& pm : plan.measurements) {
      TrackedMeasurement t;
      t.outcome = result_.measurements.size();
      t.epoch = epoch_index;
      t.factor = pm.factor;
      t.id = pm.request_index < update.factor_ids.size() ? update.factor_ids[pm.request_index] : 0;
      t.switch_key = pm.switch_key;
      result_.measurements.push_back({epoch.time, pm.satellite_id, pm.system, 0.0, 1.0, false});
      tracked_.push_back(std::move(t));
      by_id_[tracked_.back().id] = tracked_.size() - 1;
    }
    ++result_.epochs_solved;
    result_.epochs.push_back(std::move(out));
    absorbMarginalized(update);
  }

  /// Epochs and factors still in the window take their final estimate.
  void finish() {
    for (auto& [key, info] : state_of_epoch_)
      if (auto v = smoother_.estimate(key)) setSmoothed(info, *v);
    for (auto& t : tracked_)
      if (!t.done)
        if (auto s = smoother_.factorState(t.id)) t.state = *s;
    for (auto& t : tracked_) {
      MeasurementOutcome& m = result_.measurements[t.outcome];
      m.whitened_residual = residual(t);
      double weight = t.state.weight;
      if (t.switch_key != 0) weight = switchScale(valueOf(t.switch_key).value_or(Eigen::VectorXd::Ones(1))[0]);
      m.weight = weight;
      m.excluded = weight < 0.5;
      if (m.excluded) ++result_.epochs[t.epoch].n_downweighted;
    }
  }

 private:
  struct EpochInfo {
    std::size_t index = 0;
    double clock_correction = 0;
  };

  void fail(EpochOutcome& out, const std::string& reason) {
    const double t = out.time;
    out.failure = reason;
    ++result_.epochs_failed;
    ++result_.failure_reasons[reason];
    result_.epochs.push_back(std::move(out));
    if (restart_after_failures_ > 0 && ++consecutive_failures_ >= restart_after_failures_ && restart_reason_.empty())
      restart_reason_ = std::to_string(consecutive_failures_) + " epochs in a row failed up to t=" + formatTime(t) +
                        " (last: " + reason + ")";
  }

  void setSmoothed(const EpochInfo& info, const Eigen::VectorXd& x) {
    EpochOutcome& e = result_.epochs[info.index];
    e.smoothed = problem_.position(x);
    e.clock_smoothed_m = problem_.clock(x) + info.clock_correction;
  }

  void absorbMarginalized(const UpdateResult& update) {
    for (const auto& mv : update.marginalized_variables) {
      final_values_[mv.key] = mv.value;
      const auto it = state_of_epoch_.find(mv.key);
      if (it != state_of_epoch_.end()) {
        setSmoothed(it->second, mv.value);
        state_of_epoch_.erase(it);
      }
    }
    for (const auto& mf : update.marginalized_factors) {
      const auto it = by_id_.find(mf.id);
      if (it == by_id_.end()) continue;
      TrackedMeasurement& t = tracked_[it->second];
      t.state = mf.state;
      t.done = true;
      // Static variables (gnss-odo ISBs) stay in the window: take them now.
      for (Key k : t.factor->keys())
        if (!final_values_.count(k))
          if (auto v = smoother_.estimate(k)) final_values_[k] = *v;
      by_id_.erase(it);
    }
  }

  std::optional<Eigen::VectorXd> valueOf(Key key) const {
    const auto it = final_values_.find(key);
    if (it != final_values_.end()) return it->second;
    return smoother_.estimate(key);
  }

  double residual(const TrackedMeasurement& t) const {
    std::vector<Eigen::VectorXd> values;
    std::vector<const double*> ptrs;
    for (Key k : t.factor->keys()) {
      auto v = valueOf(k);
      if (!v) return std::nan("");
      values.push_back(std::move(*v));
    }
    for (const auto& v : values) ptrs.push_back(v.data());
    Eigen::VectorXd r(1);
    if (!t.factor->whitened(ptrs, r, {})) return std::nan("");
    return r[0];
  }

  RunResult& result_;
  gnss::Problem& problem_;
  Smoother& smoother_;
  int restart_after_failures_ = 0;
  int consecutive_failures_ = 0;
  std::string restart_reason_;  ///< empty until a restart is needed
  std::vector<TrackedMeasurement> tracked_;
  std::unordered_map<FactorId, std::size_t> by_id_;
  std::unordered_map<Key, EpochInfo> state_of_epoch_;  ///< epochs still in the window
  std::unordered_map<Key, Eigen::VectorXd> final_values_;
};

/// The `spp` baseline: each epoch alone with the robust single-epoch fix.
class SppRun {
 public:
  explicit SppRun(RunResult& result) : result_(result) {}

  void addEpoch(const Epoch& epoch) {
    EpochOutcome out;
    out.time = epoch.time;
    out.n_pseudoranges = static_cast<int>(epoch.pseudoranges.size());
    const auto start = Clock::now();
    if (reference_ < 0 && !epoch.pseudoranges.empty()) reference_ = static_cast<int>(epoch.pseudoranges.front().system);
    gnss::SingleEpochFixOptions o = gnss::robustSingleEpochFixOptions();
    o.reference_constellation = reference_;
    if (last_) o.initial_position = *last_;
    const gnss::SingleEpochFix fix = gnss::solveSingleEpochFix(epoch.pseudoranges, o);
    out.latency_us = microseconds(Clock::now() - start);
    if (!fix.ok() || !plausiblePosition(fix.position)) {
      out.failure = fix.ok() ? "single-epoch fix: implausible position (not on or near the earth)"
                             : "single-epoch fix: " + toString(fix.status);
      ++result_.epochs_failed;
      ++result_.failure_reasons[out.failure];
      result_.epochs.push_back(std::move(out));
      last_.reset();  // the next fix starts afresh, not from a bad one
      return;
    }
    last_ = fix.position;
    out.solved = true;
    out.filtered = out.smoothed = fix.position;
    out.clock_filtered_m = out.clock_smoothed_m = fix.clock;
    const std::vector<PseudorangeRecord>& meas = epoch.pseudoranges;
    for (std::size_t i = 0; i < meas.size(); ++i) {
      if (!fix.used[i] && !fix.rejected[i]) continue;
      ++out.n_used;
      const double e = fix.residuals[static_cast<Eigen::Index>(i)] / std::sqrt(meas[i].variance);
      // Cauchy IRLS weight of the fix (0 when rejected as an outlier).
      const double k = o.cauchy_k;
      const double w = fix.rejected[i] ? 0.0 : 1.0 / (1.0 + e * e / (k * k));
      result_.measurements.push_back({epoch.time, epoch.pseudoranges[i].satellite_id, static_cast<int>(meas[i].system),
                                      e, w, w < 0.5});
      if (w < 0.5) ++out.n_downweighted;
    }
    ++result_.epochs_solved;
    result_.epochs.push_back(std::move(out));
  }

 private:
  RunResult& result_;
  int reference_ = -1;
  std::optional<Eigen::Vector3d> last_;
};

ErrorSummary errorsOf(const std::vector<EpochOutcome>& epochs, bool smoothed) {
  std::vector<double> e2, e3;
  for (const auto& e : epochs) {
    if (!e.solved || !e.truth) continue;
    const TruthError error = truthError(smoothed ? e.smoothed : e.filtered, *e.truth);
    e2.push_back(error.horizontal_m);
    e3.push_back(error.spatial_m);
  }
  return {io::computeErrorStats(e2), io::computeErrorStats(e3)};
}

FaultDetection scoreFaults(const std::vector<InjectedFault>& faults, const std::vector<MeasurementOutcome>& meas) {
  // Measurements by (satellite, system), in time order, for a 1 ms time match.
  std::map<std::pair<int, int>, std::vector<std::size_t>> index;
  for (std::size_t i = 0; i < meas.size(); ++i) index[{meas[i].satellite_id, meas[i].system}].push_back(i);
  std::vector<bool> faulty(meas.size(), false);
  FaultDetection d;
  for (const auto& f : faults) {
    const auto it = index.find({f.satellite_id, f.system});
    bool matched = false;
    if (it != index.end()) {
      const auto& list = it->second;
      auto pos = std::lower_bound(list.begin(), list.end(), f.time - 1e-3,
                                  [&](std::size_t i, double t) { return meas[i].time < t; });
      if (pos != list.end() && std::abs(meas[*pos].time - f.time) <= 1e-3) {
        faulty[*pos] = true;
        matched = true;
      }
    }
    if (matched) ++d.faults;
    else ++d.unmatched;
  }
  for (std::size_t i = 0; i < meas.size(); ++i) {
    if (!meas[i].excluded) continue;
    if (faulty[i]) ++d.true_positives;
    else ++d.false_positives;
  }
  const long flagged = d.true_positives + d.false_positives;
  d.precision = flagged > 0 ? double(d.true_positives) / double(flagged) : 0.0;
  d.recall = d.faults > 0 ? double(d.true_positives) / double(d.faults) : 0.0;
  return d;
}

void runImpl(RunResult& result, const KernelRegistry& registry, const ProgressCallback& progress) {
  const RunOptions& opt = result.options;
  const Result<KernelInstance> kernel = registry.create(opt.kernel);
  if (!kernel.ok()) {
    result.error = "kernel '" + opt.kernel + "': " + kernel.status().message();
    return;
  }
  result.kernel = kernel->name();
  result.problem = resolveProblem(opt);
  // spp weighs by its own robust fix, whatever --kernel says: report that.
  if (result.problem == "spp") result.kernel = "cauchy";
  if (result.problem != "gnss-cv" && result.problem != "gnss-odo" && result.problem != "spp") {
    result.error = "unknown problem '" + opt.problem + "' (auto, gnss-cv, gnss-odo or spp)";
    return;
  }
  if (opt.solver != "incremental" && opt.solver != "batch") {
    result.error = "unknown solver '" + opt.solver + "' (incremental or batch)";
    return;
  }
  if (!(opt.lag >= 0) || !std::isfinite(opt.lag)) {
    result.error = "the lag must be a finite number of seconds >= 0";
    return;
  }
  if (!(opt.relinearize_horizon >= 0) || !std::isfinite(opt.relinearize_horizon)) {
    result.error = "the gnss::relinearization horizon must be a finite number of seconds >= 0 (0: the whole window)";
    return;
  }
  if (opt.guard_fix_distance_m && !(*opt.guard_fix_distance_m > 0 && std::isfinite(*opt.guard_fix_distance_m))) {
    result.error = "the lock-in guard's fix distance must be a finite number of metres > 0";
    return;
  }
  // A directory opens as a stream on Linux and fails only at the first read,
  // which the readers would report as an internal error (after zero epochs).
  const auto isDirectory = [](const std::string& path) {
    std::error_code ec;
    return std::filesystem::is_directory(path, ec);
  };
  if (isDirectory(opt.data_path)) {
    result.error = opt.data_path + ": is a directory, not a data file";
    return;
  }
  io::ReaderOptions reader_options;
  reader_options.strict = opt.strict_reader;
  io::DataReader reader(opt.data_path, reader_options);
  if (!reader.ok()) {
    result.error = reader.error()->toString();
    return;
  }

  io::Truth truth;
  const std::optional<std::string> truth_path = opt.truth_path ? opt.truth_path : defaultTruthPath(opt.data_path);
  if (truth_path && isDirectory(*truth_path)) {
    result.warnings.push_back("ground truth not used: " + *truth_path + ": is a directory, not a truth file");
  } else if (truth_path) {
    Result<io::LoadedTruth> t = io::loadTruth(*truth_path);
    if (t.ok()) {
      truth = std::move(t->truth);
      result.truth_used = *truth_path;
    } else {
      result.warnings.push_back("ground truth not used: " + t.status().message());
    }
  }
  std::vector<InjectedFault> faults;
  bool faults_ok = false;
  if (opt.faults_path && isDirectory(*opt.faults_path)) {
    result.warnings.push_back("faults file not used: " + *opt.faults_path + ": is a directory, not a faults list");
  } else if (opt.faults_path) {
    Result<std::vector<InjectedFault>> f = readFaultList(*opt.faults_path);
    faults_ok = f.ok();
    if (f.ok()) faults = std::move(f).value();
    else result.warnings.push_back("faults file not used: " + f.status().message());
  }

  std::optional<gnss::GroupDelayCorrection> group_delay;
  if (opt.nav_path) {
    std::string why;
    std::vector<std::string> skipped;
    group_delay = gnss::GroupDelayCorrection::fromNavFile(*opt.nav_path, why, &skipped);
    if (!group_delay) {
      result.error = "group delays (--nav): " + why;
      return;
    }
    for (const auto& s : skipped) result.warnings.push_back("navigation record skipped: " + s);
    if (!group_delay->varying().empty())
      result.warnings.push_back("TGD changes within " + *opt.nav_path + " for " +
                                std::to_string(group_delay->varying().size()) +
                                " satellite(s); each gets the value most of its records carry");
  }

  SmootherOptions smoother_options;
  smoother_options.lag = opt.lag;
  smoother_options.iterations = opt.iterations;
  smoother_options.relinearize_horizon = opt.relinearize_horizon;
  gnss::ProblemOptions problem_options{*kernel};
  problem_options.lock_in.enabled = opt.lock_in_guard;
  if (opt.guard_fix_distance_m)
    problem_options.lock_in.fix_distance_m = problem_options.lock_in.cv_fix_distance_m = *opt.guard_fix_distance_m;
  problem_options.nlos_aware_initial_fix = opt.nlos_aware_initial_fix;
  problem_options.start_window.duration_s = opt.start_window_s;
  problem_options.skew_adaptation.enabled = opt.skew_adaptation;
  // Checked once here, so that start() (and every restart) gets a smoother.
  if (const Status valid = smoother_options.validate(); !valid.ok()) {
    result.error = "smoother options: " + valid.message();
    return;
  }
  std::unique_ptr<Smoother> smoother;
  std::unique_ptr<gnss::Problem> problem;
  std::optional<SmootherRun> smoother_run;
  std::optional<SppRun> spp_run;
  // A fresh smoother and problem: the next epoch starts from its own fix.
  const auto start = [&] {
    smoother_run.reset();
    smoother = (opt.solver == "batch" ? makeBatchSmoother(smoother_options)
                                      : makeIncrementalSmoother(smoother_options))
                   .value();
    problem = gnss::makeProblem(result.problem, problem_options).value();  // checked below, before the first start()
    smoother_run.emplace(result, *problem, *smoother, opt.restart_after_failed_epochs);
  };
  if (result.problem != "spp")
    if (const auto made = gnss::makeProblem(result.problem, problem_options); !made.ok()) {
      result.error = "problem options: " + made.status().message();
      return;
    }
  if (result.problem == "spp") spp_run.emplace(result);
  else start();

  Epoch epoch;
  while (!opt.max_epochs || result.epochs_read < *opt.max_epochs) {
    const io::ReadStatus status = reader.nextEpoch(epoch);
    if (status != io::ReadStatus::kOk) break;
    ++result.epochs_read;
    if (group_delay) group_delay->apply(epoch);
    if (spp_run) {
      spp_run->addEpoch(epoch);
    } else {
      smoother_run->addEpoch(epoch);
      if (smoother_run->needsRestart()) {
        result.warnings.push_back("restarted the smoother: " + smoother_run->restartReason());
        ++result.restarts;
        smoother_run->finish();  // what was in the window keeps its last estimate
        start();
      }
    }
    if (progress) progress(result.epochs_read);
  }
  if (smoother_run) smoother_run->finish();

  for (auto& e : result.epochs)
    if (const PointRecord* p = truth.nearest(e.time, 1e-3))
      e.truth = Eigen::Vector3d(p->position[0], p->position[1], p->position[2]);
  result.filtered_errors = errorsOf(result.epochs, false);
  result.smoothed_errors = errorsOf(result.epochs, true);
  if (faults_ok) result.fault_detection = scoreFaults(faults, result.measurements);
  if (group_delay)
    result.group_delay = GroupDelaySummary{*opt.nav_path, static_cast<int>(group_delay->tgd().size()),
                                           group_delay->corrected(), group_delay->uncorrected(),
                                           group_delay->varying()};

  for (const auto& issue : reader.issues()) result.reader_issues.push_back(issue.toString());
  result.reader_issue_count = reader.stats().issues;
  if (!reader.ok()) result.warnings.push_back("reading stopped: " + reader.error()->toString());
  // --strict: a bad line is an error of the run (exit 1); the epochs solved
  // before it are still written.
  result.ok = opt.strict_reader ? reader.ok() : true;
  if (!result.ok) result.error = "bad input (--strict): " + reader.error()->toString();
  if (result.ok && result.epochs_read == 0 && reader.ok() && (!opt.max_epochs || *opt.max_epochs > 0)) {
    // Not one pseudorange3 line: a wrong file (a _GT.txt, odometry only) is
    // far likelier than a drive with no GNSS at all, and empty outputs with
    // exit status 0 would hide it.
    result.ok = false;
    result.error = opt.data_path + ": no pseudorange3 line";
    if (result.reader_issue_count > 0)
      result.error += " (" + std::to_string(result.reader_issue_count) + " lines skipped as bad)";
    result.error += ": nothing to solve; is it a data file in the format of data/README.md?";
  }

  if (opt.output_dir) {
    std::string why;
    if (!writeRunOutputs(result, *opt.output_dir, &why)) {
      result.ok = false;
      result.error = why;
    }
  }
}

}  // namespace

std::string resolveProblem(const RunOptions& options) {
  if (options.problem != "auto") return options.problem;
  return fileHasOdometry(options.data_path) ? "gnss-odo" : "gnss-cv";
}

std::optional<std::string> defaultTruthPath(const std::string& data_path) {
  namespace fs = std::filesystem;
  const fs::path p(data_path);
  std::string stem = p.stem().string();
  const std::string suffix = "_Input";
  if (stem.size() <= suffix.size() || stem.compare(stem.size() - suffix.size(), suffix.size(), suffix) != 0)
    return std::nullopt;
  stem.erase(stem.size() - suffix.size());
  const fs::path truth = p.parent_path() / (stem + "_GT" + p.extension().string());
  std::error_code ec;
  if (fs::is_regular_file(truth, ec)) return truth.string();
  return std::nullopt;
}

RunResult run(const RunOptions& options, const KernelRegistry& registry, const ProgressCallback& progress) noexcept {
  RunResult result;
  try {
    result.options = options;
    runImpl(result, registry, progress);
  } catch (const std::exception& e) {
    result.ok = false;
    result.error = std::string("internal error: ") + e.what();
  } catch (...) {
    result.ok = false;
    result.error = "internal error";
  }
  return result;
}

}  // namespace fixlag::eval
