#include "fixlag/eval/run.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <filesystem>
#include <fstream>
#include <unordered_map>
#include <unordered_set>
#include <variant>

#include "fixlag/gnss/single_epoch_fix.hpp"
#include "fixlag/io/data_reader.hpp"
#include "fixlag/io/truth.hpp"
#include "fixlag/kernels/switchable_factor.hpp"
#include "fixlag/eval/fault_injection.hpp"
#include "fixlag/eval/fix_plausibility.hpp"
#include "fixlag/gnss/gnss_imu_problem.hpp"
#include "fixlag/gnss/group_delay.hpp"
#include "fixlag/gnss/problem.hpp"
#include "fixlag/eval/run_output.hpp"
#include "fixlag/eval/scoring.hpp"

namespace fixlag::eval {
namespace {

using Clock = std::chrono::steady_clock;

double microseconds(Clock::duration d) { return std::chrono::duration<double, std::micro>(d).count(); }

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

/// The problem `auto` means for a data file: gnss-imu at the first `imu`
/// line, else gnss-odo when it has odometry, else gnss-cv.
std::string problemForFile(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  bool odometry = false;
  while (std::getline(in, line)) {
    const auto first = line.find_first_not_of(" \t");
    if (first == std::string::npos) continue;
    if (line.compare(first, 4, "imu ") == 0 || line.compare(first, 4, "imu\t") == 0) return "gnss-imu";
    if (line.compare(first, 6, "odom3 ") == 0) odometry = true;
  }
  return odometry ? "gnss-odo" : "gnss-cv";
}

/// Fault-detection scores of measurements handed over one by one in file
/// order. A listed fault belongs to the first measurement of its satellite
/// and system at or after (fault time − 1 ms), and matches it when that
/// measurement lies within 1 ms of the fault; so each measurement's faults
/// are known when it arrives and nothing but the list is kept.
class FaultScorer {
 public:
  explicit FaultScorer(const std::vector<InjectedFault>& faults) {
    for (const auto& f : faults) pending_[{f.satellite_id, f.system}].times.push_back(f.time);
    for (auto& [satellite, list] : pending_) std::sort(list.times.begin(), list.times.end());
  }

  void add(const MeasurementOutcome& m) {
    bool faulty = false;
    const auto it = pending_.find({m.satellite_id, m.system});
    if (it != pending_.end()) {
      Pending& list = it->second;
      // Faults whose window starts at or before m.time and after the previous
      // measurement of this satellite: m is the first one they can match.
      while (list.next < list.times.size() && !(m.time < list.times[list.next] - 1e-3)) {
        if (std::abs(m.time - list.times[list.next]) <= 1e-3) {
          faulty = true;
          ++d_.faults;
        } else {
          ++d_.unmatched;
        }
        ++list.next;
      }
    }
    if (!m.excluded) return;
    if (faulty) ++d_.true_positives;
    else ++d_.false_positives;
  }

  /// The scores; faults after the last measurement of their satellite are unmatched.
  FaultDetection finish() const {
    FaultDetection d = d_;
    for (const auto& [satellite, list] : pending_) d.unmatched += static_cast<long>(list.times.size() - list.next);
    const long flagged = d.true_positives + d.false_positives;
    d.precision = flagged > 0 ? double(d.true_positives) / double(flagged) : 0.0;
    d.recall = d.faults > 0 ? double(d.true_positives) / double(d.faults) : 0.0;
    return d;
  }

 private:
  struct Pending {
    std::vector<double> times;  ///< sorted
    std::size_t next = 0;       ///< the first not yet given a measurement
  };
  std::map<std::pair<int, int>, Pending> pending_;  ///< by (satellite, system)
  FaultDetection d_;
};

/// Where every epoch and measurement goes once final, in file order: the
/// statistics (RunResult's counters and RunStatistics; the EpochCallback), the streamed files,
/// the fault scores and, with RunOptions::keep_outcomes, RunResult::epochs
/// and measurements.
class RunSink {
 public:
  RunSink(RunResult& result, const io::Truth& truth, FaultScorer* faults, RunOutputStream* files,
          InertialScorer* inertial, const EpochCallback& on_epoch)
      : result_(result), truth_(truth), faults_(faults), files_(files), inertial_(inertial), on_epoch_(on_epoch),
        keep_(result.options.keep_outcomes) {}

  /// gnss-imu: the IMU events of one planned epoch (solved or not).
  void imuEvents(const std::vector<std::pair<std::string, int>>& events) {
    if (inertial_) inertial_->addEvents(events);
  }

  void epoch(EpochOutcome&& e) {
    if (const PointRecord* p = truth_.nearest(e.time, 1e-3))
      e.truth = Eigen::Vector3d(p->position[0], p->position[1], p->position[2]);
    EpochRecord r;
    r.time = e.time;
    r.latency_us = e.latency_us;
    r.auto_fit = e.auto_fit;
    r.update_us = e.stats.total_us;
    r.solved = e.solved;
    r.has_truth = e.truth.has_value();
    r.failure = e.solved ? -1 : failureIndex(e.failure);
    r.n_pseudoranges = e.n_pseudoranges;
    r.cliques_reeliminated = e.stats.cliques_reeliminated;
    r.cliques_summed = e.stats.cliques_summed;
    r.cliques_backsubstituted = e.stats.cliques_backsubstituted;
    r.factors_relinearized = e.stats.factors_relinearized;
    r.factors_reweighted = e.stats.factors_reweighted;
    r.variables_relinearized = e.stats.variables_relinearized;
    r.weights_checked = e.stats.weights_checked;
    r.linearize_us = float(e.stats.linearize_us);
    r.eliminate_us = float(e.stats.eliminate_us);
    r.backsubstitute_us = float(e.stats.backsubstitute_us);
    r.marginalize_us = float(e.stats.marginalize_us);
    r.filtered_2d_m = r.filtered_3d_m = r.smoothed_2d_m = r.smoothed_3d_m = std::nan("");
    if (e.solved && e.truth) {
      const TruthError filtered = truthError(e.filtered, *e.truth), smoothed = truthError(e.smoothed, *e.truth);
      r.filtered_2d_m = filtered.horizontal_m;
      r.filtered_3d_m = filtered.spatial_m;
      r.smoothed_2d_m = smoothed.horizontal_m;
      r.smoothed_3d_m = smoothed.spatial_m;
    }
    if (e.solved) result_.updates.add(e.stats);
    if (inertial_) inertial_->add(e.time, e.solved, e.filtered, e.truth, e.inertial);
    RunStatistics& st = result_.statistics;
    st.pseudoranges_read += r.n_pseudoranges;
    if (r.solved) {
      st.latency_us.add(r.latency_us);
      st.update_us.add(r.update_us);
      if (r.auto_fit) st.auto_fit_latency_us.add(r.latency_us);
      else if (result_.auto_fit.attempted > 0 || !result_.auto_fit.mixture.empty()) st.auto_no_fit_latency_us.add(r.latency_us);
    }
    if (r.solved && r.has_truth) {
      ++st.epochs_with_truth;
      st.filtered_2d_m.add(r.filtered_2d_m);
      st.filtered_3d_m.add(r.filtered_3d_m);
      st.smoothed_2d_m.add(r.smoothed_2d_m);
      st.smoothed_3d_m.add(r.smoothed_3d_m);
    }
    if (on_epoch_) on_epoch_(r);
    if (files_) files_->addEpoch(e);
    if (keep_) result_.epochs.push_back(std::move(e));
  }

  void measurement(MeasurementOutcome&& m) {
    ++result_.measurements_used;
    result_.measurements_downweighted += m.excluded;
    if (faults_) faults_->add(m);
    if (files_) files_->addMeasurement(m);
    if (keep_) result_.measurements.push_back(std::move(m));
  }

 private:
  std::int32_t failureIndex(const std::string& reason) {
    auto& texts = result_.failure_texts;
    const auto it = std::find(texts.begin(), texts.end(), reason);
    if (it != texts.end()) return static_cast<std::int32_t>(it - texts.begin());
    texts.push_back(reason);
    return static_cast<std::int32_t>(texts.size() - 1);
  }

  RunResult& result_;
  const io::Truth& truth_;
  FaultScorer* faults_;
  RunOutputStream* files_;
  InertialScorer* inertial_;
  const EpochCallback& on_epoch_;
  bool keep_;
};

/// The smoother-based run. It holds an epoch and its pseudoranges only until
/// they are final: the epoch's state and the pseudoranges' factors left the
/// window (UpdateResult::marginalized_variables / marginalized_factors carry
/// their last estimate and state), or finish() takes them from the window;
/// then it hands them to the sink in file order. A pseudorange's residual
/// and switch weight need the final values of its factor's variables: those
/// are kept from the update that marginalized them until every residual that
/// reads them is computed (in practice within the same update), the static
/// ones (gnss-odo's inter-system biases) as they were when the first factor on
/// them left the window.
class SmootherRun {
 public:
  SmootherRun(RunResult& result, RunSink& sink, gnss::Problem& problem, Smoother& smoother,
              int restart_after_failures, const FixPlausibilityOptions& plausibility)
      : result_(result), sink_(sink), problem_(problem), smoother_(smoother),
        restart_after_failures_(restart_after_failures), plausibility_(plausibility) {}

  /// The smoother cannot go on from its state: `restart_after_failures`
  /// epochs in a row failed, or an estimate left the plausible positions.
  bool needsRestart() const { return !restart_reason_.empty(); }

  /// Counts the `auto` fit of the epoch just accepted, if one was due.
  void noteAutoFit(EpochOutcome& out) {
    const gnss::AutoAdaptation* a = problem_.autoAdaptation();
    if (!a) return;
    AutoFitSummary& s = result_.auto_fit;
    s.mixture = a->mixture().toSpecParameters();
    const gnss::AutoFitEvent& ev = a->lastEvent();
    if (ev.unsettled) ++s.unsettled;
    if (!ev.due) return;
    out.auto_fit = true;
    ++s.attempted;
    switch (ev.outcome) {
      case MixtureFitOutcome::kFitted: ++s.fitted; break;
      case MixtureFitOutcome::kTooFew: ++s.too_few; break;
      case MixtureFitOutcome::kNoSpread: ++s.no_spread; break;
      case MixtureFitOutcome::kFailed: ++s.failed; break;
      case MixtureFitOutcome::kNotImproved: ++s.not_improved; break;
    }
    s.fit_us_max = std::max(s.fit_us_max, ev.microseconds);
    s.fit_us_mean += (ev.microseconds - s.fit_us_mean) / static_cast<double>(s.attempted);
  }
  const std::string& restartReason() const { return restart_reason_; }

  void addEpoch(const Epoch& epoch) {
    EpochOutcome out;
    out.time = epoch.time;
    out.n_pseudoranges = static_cast<int>(epoch.pseudoranges.size());

    const auto start = Clock::now();
    const gnss::EpochPlan plan = problem_.plan(epoch);
    sink_.imuEvents(plan.imu_events);
    if (!plan.status.ok()) {
      problem_.reject(plan, epoch);
      fail(std::move(out), plan.status.message());
      emitFinal();
      return;
    }
    // One result reused from epoch to epoch: its vectors keep their storage.
    smoother_.update(plan.request, update_);
    const UpdateResult& update = update_;
    out.stats = update.stats;
    if (!update.ok()) {
      out.latency_us = microseconds(Clock::now() - start);
      problem_.reject(plan, epoch);
      fail(std::move(out), std::string("smoother: ") + toString(update.status));
      emitFinal();
      return;
    }
    // Reading back what the next epoch's prediction and the safeguards need
    // is part of the epoch's cost to a real-time user.
    problem_.accept(plan, update, smoother_);
    out.latency_us = microseconds(Clock::now() - start);
    noteAutoFit(out);
    for (const NewVariable& v : plan.request.variables)
      if (v.is_static) static_keys_.insert(v.key);

    // Into storage kept from epoch to epoch (same size: no allocation).
    Eigen::VectorXd& x = newest_state_;
    if (update.newest == plan.state_key)
      x = update.newest_estimate;
    else
      x = smoother_.estimate(plan.state_key).value_or(plan.request.variables.front().initial);
    if (x.size() == 0) x = plan.request.variables.front().initial;
    if (!x.allFinite() || !plausiblePosition(problem_.position(x))) {
      fail(std::move(out), "implausible estimate (not a position on or near the earth)");
      if (restart_after_failures_ > 0) restart_reason_ = "implausible estimate at t=" + formatTime(epoch.time);
      // What left the window in this update is final all the same.
      absorbMarginalized(update);
      return;
    }
    std::optional<Eigen::Matrix3d> position_covariance;
    if (update.newest == plan.state_key && update.newest_covariance.rows() >= 3)
      position_covariance = update.newest_covariance.topLeftCorner<3, 3>();
    const FixPlausibilityCheck::Outcome check =
        plausibility_.check(epoch.time, epoch.pseudoranges, problem_.position(x), position_covariance);
    if (check.verdict != FixPlausibilityCheck::Verdict::kNotChecked) out.latency_us = microseconds(Clock::now() - start);
    if (check.verdict == FixPlausibilityCheck::Verdict::kImplausible) {
      fail(std::move(out), "estimate far from the single-epoch fix (chi-square test of its covariance)");
      if (restart_after_failures_ > 0 && plausibility_.restartDue() && restart_reason_.empty()) {
        char buf[96];
        std::snprintf(buf, sizeof buf, " (%.0f m, chi2 %.3g)", check.distance_m, check.chi_square);
        restart_reason_ = "estimate far from the single-epoch fix at t=" + formatTime(epoch.time) + buf;
      }
      absorbMarginalized(update);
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
    if (std::optional<gnss::InertialEstimate> in = problem_.inertial(plan, x, smoother_)) {
      InertialOutcome& io = out.inertial.emplace();
      io.velocity = in->velocity;
      io.attitude = in->attitude;
      io.roll_pitch_yaw = gnss::rollPitchYaw(in->attitude, out.filtered);
      io.accel_bias = in->accel_bias;
      io.gyro_bias = in->gyro_bias;
      io.heading_known = in->heading_known;
      io.imu_only = plan.imu_only;
      io.zero_velocity = plan.zero_velocity;
      if (update.newest == plan.state_key && update.newest_covariance.rows() >= 3)
        io.position_covariance = update.newest_covariance.topLeftCorner<3, 3>();
    }

    const std::size_t epoch_seq = epoch_base_ + epochs_.size();
    PendingEpoch& pending = epochs_.emplace_back();
    pending.out = std::move(out);
    pending.in_window = true;
    pending.clock_correction = plan.clock_correction_m;
    pending.measurements_pending = static_cast<int>(plan.measurements.size());
    state_of_epoch_[plan.state_key] = epoch_seq;

    for (const auto& pm : plan.measurements) {
      PendingMeasurement& t = measurements_.emplace_back();
      t.out = {epoch.time, pm.satellite_id, pm.system, 0.0, 1.0, false};
      t.epoch = epoch_seq;
      t.factor = pm.factor;
      t.id = pm.request_index < update.factor_ids.size() ? update.factor_ids[pm.request_index] : 0;
      t.switch_key = pm.switch_key;
      by_id_[t.id] = measurement_base_ + measurements_.size() - 1;
    }
    ++result_.epochs_solved;
    absorbMarginalized(update);
  }

  /// Epochs and factors still in the window take their current estimate,
  /// and everything is handed on.
  void finish() {
    for (const auto& [key, seq] : state_of_epoch_)
      if (auto v = smoother_.estimate(key)) setSmoothed(epochAt(seq), *v);
    state_of_epoch_.clear();
    for (auto& e : epochs_) e.in_window = false;
    for (auto& t : measurements_)
      if (!t.factor_done)
        if (auto s = smoother_.factorState(t.id)) t.state = *s;
    for (auto& t : measurements_)
      if (!t.final) settle(t);
    by_id_.clear();
    waiting_.clear();
    emitFinal();
  }

 private:
  struct PendingEpoch {
    EpochOutcome out;
    bool in_window = false;  ///< its state is still in the smoother
    double clock_correction = 0;
    int measurements_pending = 0;  ///< its pseudoranges not yet final
    bool final() const { return !in_window && measurements_pending == 0; }
  };
  struct PendingMeasurement {
    MeasurementOutcome out;
    std::size_t epoch = 0;  ///< sequence number of its epoch
    FactorPtr factor;
    FactorId id = 0;
    Key switch_key = 0;
    FactorState state;        ///< final, once factor_done
    bool factor_done = false;  ///< the factor left the window
    bool final = false;        ///< out holds its final residual and weight
  };
  /// A variable's value for the residuals: as it left the window, or (for a
  /// variable still in it) the estimate when a factor on it left.
  struct StoredValue {
    Eigen::VectorXd value;
    bool marginalized = false;
  };

  void fail(EpochOutcome&& out, const std::string& reason) {
    const double t = out.time;
    out.failure = reason;
    ++result_.epochs_failed;
    ++result_.failure_reasons[reason];
    epochs_.emplace_back().out = std::move(out);  // final at once
    if (restart_after_failures_ > 0 && ++consecutive_failures_ >= restart_after_failures_ && restart_reason_.empty())
      restart_reason_ = std::to_string(consecutive_failures_) + " epochs in a row failed up to t=" + formatTime(t) +
                        " (last: " + reason + ")";
  }

  PendingEpoch& epochAt(std::size_t seq) { return epochs_[seq - epoch_base_]; }
  PendingMeasurement& measurementAt(std::size_t seq) { return measurements_[seq - measurement_base_]; }

  void setSmoothed(PendingEpoch& e, const Eigen::VectorXd& x) {
    e.out.smoothed = problem_.position(x);
    e.out.clock_smoothed_m = problem_.clock(x) + e.clock_correction;
  }

  void absorbMarginalized(const UpdateResult& update) {
    for (const auto& mv : update.marginalized_variables) {
      values_[mv.key] = {mv.value, true};
      const auto it = state_of_epoch_.find(mv.key);
      if (it != state_of_epoch_.end()) {
        PendingEpoch& e = epochAt(it->second);
        setSmoothed(e, mv.value);
        e.in_window = false;
        state_of_epoch_.erase(it);
      }
    }
    for (const auto& mf : update.marginalized_factors) {
      const auto it = by_id_.find(mf.id);
      if (it == by_id_.end()) continue;
      const std::size_t seq = it->second;
      PendingMeasurement& t = measurementAt(seq);
      t.state = mf.state;
      t.factor_done = true;
      for (Key k : t.factor->keys())
        if (!values_.count(k))
          if (auto v = smoother_.estimate(k)) values_[k] = {std::move(*v), false};
      by_id_.erase(it);
      waiting_.push_back(seq);
    }
    result_.retained.values = std::max(result_.retained.values, values_.size());
    // A residual is computed once every variable it reads is final.
    std::erase_if(waiting_, [&](std::size_t seq) {
      PendingMeasurement& t = measurementAt(seq);
      if (!valuesFinal(t)) return false;
      settle(t);
      return true;
    });
    // Values no residual still to compute reads are dropped; a static
    // variable's stays, later factors on it read the same one.
    std::erase_if(values_, [&](const auto& entry) {
      if (!entry.second.marginalized) return false;
      for (std::size_t seq : waiting_) {
        const PendingMeasurement& t = measurementAt(seq);
        const auto& keys = t.factor->keys();
        if (t.switch_key == entry.first || std::find(keys.begin(), keys.end(), entry.first) != keys.end())
          return false;
      }
      return true;
    });
    emitFinal();
  }

  bool isFinal(Key k) const {
    if (static_keys_.count(k)) return true;
    const auto it = values_.find(k);
    return it != values_.end() && it->second.marginalized;
  }
  bool valuesFinal(const PendingMeasurement& t) const {
    for (Key k : t.factor->keys())
      if (!isFinal(k)) return false;
    return t.switch_key == 0 || isFinal(t.switch_key);
  }

  /// The measurement's final residual and weight, counted into its epoch.
  void settle(PendingMeasurement& t) {
    MeasurementOutcome& m = t.out;
    m.whitened_residual = residual(t);
    double weight = t.state.weight;
    if (t.switch_key != 0) weight = switchScale(valueOf(t.switch_key).value_or(Eigen::VectorXd::Ones(1))[0]);
    m.weight = weight;
    m.excluded = weight < 0.5;
    PendingEpoch& e = epochAt(t.epoch);
    if (m.excluded) ++e.out.n_downweighted;
    --e.measurements_pending;
    t.final = true;
  }

  /// Hands on what is final at the front of each queue, keeping file order.
  void emitFinal() {
    RetainedPeak& peak = result_.retained;
    peak.epochs = std::max(peak.epochs, epochs_.size());
    peak.measurements = std::max(peak.measurements, measurements_.size());
    while (!measurements_.empty() && measurements_.front().final) {
      sink_.measurement(std::move(measurements_.front().out));
      measurements_.pop_front();
      ++measurement_base_;
    }
    while (!epochs_.empty() && epochs_.front().final()) {
      sink_.epoch(std::move(epochs_.front().out));
      epochs_.pop_front();
      ++epoch_base_;
    }
  }

  std::optional<Eigen::VectorXd> valueOf(Key key) const {
    const auto it = values_.find(key);
    if (it != values_.end()) return it->second.value;
    return smoother_.estimate(key);
  }

  double residual(const PendingMeasurement& t) const {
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
  RunSink& sink_;
  gnss::Problem& problem_;
  Smoother& smoother_;
  int restart_after_failures_ = 0;
  FixPlausibilityCheck plausibility_;
  UpdateResult update_;
  Eigen::VectorXd newest_state_;  // the epoch's state estimate, reused
  int consecutive_failures_ = 0;
  std::string restart_reason_;  ///< empty until a restart is needed
  std::deque<PendingEpoch> epochs_;                ///< not yet handed on, file order
  std::size_t epoch_base_ = 0;                     ///< sequence number of epochs_.front()
  std::deque<PendingMeasurement> measurements_;    ///< not yet handed on, file order
  std::size_t measurement_base_ = 0;
  std::unordered_map<Key, std::size_t> state_of_epoch_;  ///< state key -> epoch, while in the window
  std::unordered_map<FactorId, std::size_t> by_id_;      ///< factor in the window -> measurement
  std::vector<std::size_t> waiting_;  ///< factor left the window, a variable it reads not yet final
  std::unordered_map<Key, StoredValue> values_;
  std::unordered_set<Key> static_keys_;
};

/// The `spp` baseline: each epoch alone with the robust single-epoch fix.
class SppRun {
 public:
  SppRun(RunResult& result, RunSink& sink) : result_(result), sink_(sink) {}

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
      sink_.epoch(std::move(out));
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
      sink_.measurement({epoch.time, epoch.pseudoranges[i].satellite_id, static_cast<int>(meas[i].system), e, w,
                         w < 0.5});
      if (w < 0.5) ++out.n_downweighted;
    }
    ++result_.epochs_solved;
    sink_.epoch(std::move(out));
  }

 private:
  RunResult& result_;
  RunSink& sink_;
  int reference_ = -1;
  std::optional<Eigen::Vector3d> last_;
};


// The run's epochs: the text format, or RINEX files modelled on the fly.
class EpochInput {
 public:
  static Result<EpochInput> open(const RunOptions& opt) {
    EpochInput in;
    if (opt.rinex) {
      gnss::RinexInput rinex = *opt.rinex;
      rinex.strict = opt.strict_reader;
      Result<std::unique_ptr<gnss::RinexEpochSource>> source = gnss::RinexEpochSource::open(rinex);
      if (!source.ok()) return source.status();
      in.rinex_ = std::move(*source);
      if (opt.odometry_path) {
        io::ReaderOptions odometry_options;
        odometry_options.strict = opt.strict_reader;
        in.odometry_ = std::make_unique<io::DataReader>(*opt.odometry_path, odometry_options);
        if (!in.odometry_->ok()) return Status::parseError(in.odometry_->error()->toString());
      }
      return in;
    }
    if (opt.odometry_path)
      return Status::invalidArgument("odometry from a separate file goes with RINEX input (--obs); a text file "
                                     "carries its own odom3 lines");
    io::ReaderOptions reader_options;
    reader_options.strict = opt.strict_reader;
    in.text_ = std::make_unique<io::DataReader>(opt.data_path, reader_options);
    if (!in.text_->ok()) return Status::parseError(in.text_->error()->toString());
    return in;
  }
  io::ReadStatus next(Epoch& e) {
    if (text_) return text_->nextEpoch(e);
    const io::ReadStatus status = rinex_->next(e);
    if (status == io::ReadStatus::kOk && odometry_) mergeOdometry(e);
    return status;
  }
  bool ok() const { return text_ ? text_->ok() : rinex_->status().ok(); }
  std::string error() const { return text_ ? text_->error()->toString() : rinex_->status().message(); }
  const std::vector<io::Issue>& issues() const { return text_ ? text_->issues() : rinex_->issues(); }
  long issueCount() const { return text_ ? text_->stats().issues : rinex_->issueCount(); }
  const gnss::RinexEpochSource* rinex() const { return rinex_.get(); }
  /// Odometry records merged into RINEX epochs.
  long odometryMerged() const { return odometry_merged_; }

 private:
  // Each odometry record into the first epoch at or after its time (records
  // of epochs passed over, without a modelled range, go into the next one).
  void mergeOdometry(Epoch& e) {
    constexpr double kTolerance = 0.02;  // s: the text files' float time tags against RINEX's
    while (true) {
      if (!pending_) {
        io::Record r;
        io::ReadStatus s;
        do s = odometry_->next(r);
        while (s == io::ReadStatus::kOk && !std::holds_alternative<OdometryRecord>(r));
        if (s != io::ReadStatus::kOk) return;
        pending_ = std::get<OdometryRecord>(r);
      }
      if (pending_->time > e.time + kTolerance) return;
      e.odometry.push_back(*pending_);
      ++odometry_merged_;
      pending_.reset();
    }
  }

  std::unique_ptr<io::DataReader> text_;
  std::unique_ptr<gnss::RinexEpochSource> rinex_;
  std::unique_ptr<io::DataReader> odometry_;
  std::optional<OdometryRecord> pending_;
  long odometry_merged_ = 0;
};

void runImpl(RunResult& result, const KernelRegistry& registry, const ProgressCallback& progress,
             const EpochCallback& on_epoch) {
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
  if (result.problem != "gnss-cv" && result.problem != "gnss-odo" && result.problem != "gnss-imu" &&
      result.problem != "spp") {
    result.error = "unknown problem '" + opt.problem + "' (auto, gnss-cv, gnss-odo, gnss-imu or spp)";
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
  if (!(opt.iteration_horizon >= 0) || !std::isfinite(opt.iteration_horizon)) {
    result.error = "the iteration horizon must be a finite number of seconds >= 0 (0: the relinearization horizon)";
    return;
  }
  if (opt.iterations && *opt.iterations < 1) {
    result.error = "the iterations an update must be at least 1 (or unset: the problem's default)";
    return;
  }
  if (!(opt.reweight_threshold >= 0) || !std::isfinite(opt.reweight_threshold)) {
    result.error = "the re-weighting threshold must be a finite number >= 0 (0: re-weight every robust factor "
                   "every update)";
    return;
  }
  if (const Status valid = opt.fix_plausibility.validate(); !valid.ok()) {
    result.error = "fix plausibility check: " + valid.message();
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
  Result<EpochInput> opened = EpochInput::open(opt);
  if (!opened.ok()) {
    result.error = opened.status().message();
    return;
  }
  EpochInput& reader = *opened;
  if (const gnss::RinexEpochSource* rinex = reader.rinex())
    for (const auto& w : rinex->fileWarnings()) result.warnings.push_back("navigation/orbit file: " + w);

  io::Truth truth;
  const std::optional<std::string> truth_path =
      opt.truth_path ? opt.truth_path : (opt.rinex ? std::nullopt : defaultTruthPath(opt.data_path));
  if (opt.truth_position) {
    PointRecord p;
    p.position = *opt.truth_position;
    truth = io::Truth::stationary(p);
    result.truth_used = "static position";
  } else if (truth_path && isDirectory(*truth_path)) {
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
  smoother_options.iterations = opt.iterations.value_or(defaultIterations(result.problem));
  smoother_options.relinearize_horizon = opt.relinearize_horizon;
  smoother_options.iteration_horizon = opt.iteration_horizon;
  smoother_options.reweight_threshold = opt.reweight_threshold;
  gnss::ProblemOptions problem_options{*kernel};
  problem_options.lock_in.enabled = opt.lock_in_guard;
  if (opt.guard_fix_distance_m)
    problem_options.lock_in.fix_distance_m = problem_options.lock_in.cv_fix_distance_m = *opt.guard_fix_distance_m;
  problem_options.nlos_aware_initial_fix = opt.nlos_aware_initial_fix;
  problem_options.start_window.duration_s = opt.start_window_s;
  problem_options.skew_adaptation.enabled = opt.skew_adaptation;
  problem_options.wet_delay.enabled = opt.wet_delay;
  const bool inertial = result.problem == "gnss-imu";
  if (inertial) {
    Result<ImuNoise> noise = imuNoisePreset(opt.imu_grade);
    if (!noise.ok()) {
      result.error = "--imu-grade: " + noise.status().message();
      return;
    }
    problem_options.imu.stream.noise = *noise;
    problem_options.imu.stream.use_sample_variances = opt.imu_sample_variances;
    problem_options.imu.lever_arm = Eigen::Vector3d(opt.lever_arm[0], opt.lever_arm[1], opt.lever_arm[2]);
    problem_options.imu.correlated_errors.enabled = opt.correlated_error_inflation;
    problem_options.imu.cn0_screen.enabled = opt.cn0_screen;
    problem_options.imu.standstill_vote.enabled = opt.standstill_vote;
    problem_options.imu.heading_init = opt.heading_from_trajectory ? gnss::HeadingInit::kTrajectory : gnss::HeadingInit::kVelocity;
  }
  // Checked once here, so that start() (and every restart) gets a smoother.
  if (const Status valid = smoother_options.validate(); !valid.ok()) {
    result.error = "smoother options: " + valid.message();
    return;
  }
  if (result.problem != "spp")
    if (const auto made = gnss::makeProblem(result.problem, problem_options); !made.ok()) {
      result.error = "problem options: " + made.status().message();
      return;
    }

  std::optional<RunOutputStream> files;
  if (opt.output_dir) {
    Result<RunOutputStream> opened = RunOutputStream::open(*opt.output_dir, inertial);
    if (!opened.ok()) {
      result.error = opened.status().message();
      return;
    }
    files.emplace(std::move(opened).value());
  }
  std::optional<FaultScorer> fault_scorer;
  if (faults_ok) fault_scorer.emplace(faults);
  faults = {};  // the scorer keeps what it needs
  std::optional<InertialScorer> inertial_scorer;
  if (inertial) {
    std::vector<StateTruth> states;
    if (opt.truth_state_path) {
      Result<std::vector<StateTruth>> loaded = loadStateTruth(*opt.truth_state_path);
      if (loaded.ok()) states = std::move(loaded).value();
      else result.warnings.push_back("truth state not used: " + loaded.status().message());
    }
    inertial_scorer.emplace(std::move(states));
  } else if (opt.truth_state_path) {
    result.warnings.push_back("truth state not used: only problem gnss-imu estimates an attitude");
  }
  RunSink sink(result, truth, fault_scorer ? &*fault_scorer : nullptr, files ? &*files : nullptr,
               inertial_scorer ? &*inertial_scorer : nullptr, on_epoch);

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
    problem = gnss::makeProblem(result.problem, problem_options).value();  // checked above, before the first start()
    smoother_run.emplace(result, sink, *problem, *smoother, opt.restart_after_failed_epochs, opt.fix_plausibility);
  };
  if (result.problem == "spp") spp_run.emplace(result, sink);
  else start();

  Epoch epoch;
  GnssGapFiller gap_filler;
  const auto runEpoch = [&](const Epoch& e) {
    smoother_run->addEpoch(e);
    if (smoother_run->needsRestart()) {
      result.warnings.push_back("restarted the smoother: " + smoother_run->restartReason());
      ++result.restarts;
      smoother_run->finish();  // what was in the window keeps its last estimate
      start();
    }
  };
  while (!opt.max_epochs || result.epochs_read < *opt.max_epochs) {
    const io::ReadStatus status = reader.next(epoch);
    if (status != io::ReadStatus::kOk) break;
    ++result.epochs_read;
    if (group_delay) group_delay->apply(epoch);
    if (spp_run) {
      spp_run->addEpoch(epoch);
    } else if (inertial && opt.imu_gap_epochs) {
      // Through a GNSS gap the epochs come from the IMU alone, at the GNSS rate.
      std::vector<Epoch> parts = gap_filler.split(std::move(epoch));
      for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
        inertial_scorer->countGapEpoch();
        runEpoch(parts[i]);
      }
      runEpoch(parts.back());
      epoch = Epoch{};
    } else {
      runEpoch(epoch);
    }
    if (progress) progress(result.epochs_read);
  }
  if (smoother_run) smoother_run->finish();

  const RunStatistics& st = result.statistics;
  result.filtered_errors = {errorStats(st.filtered_2d_m), errorStats(st.filtered_3d_m)};
  result.smoothed_errors = {errorStats(st.smoothed_2d_m), errorStats(st.smoothed_3d_m)};
  if (result.auto_fit.attempted > 0) {
    auto p50 = [](const StreamingQuantiles& q) { return q.empty() ? 0.0 : q.quantile(0.5); };
    result.auto_fit.latency_us_p50_fit = p50(st.auto_fit_latency_us);
    result.auto_fit.latency_us_p50_no_fit = p50(st.auto_no_fit_latency_us);
  }
  if (fault_scorer) result.fault_detection = fault_scorer->finish();
  if (inertial_scorer) result.inertial = inertial_scorer->json(opt.imu_grade, opt.truth_state_path.value_or(""));
  if (group_delay)
    result.group_delay = GroupDelaySummary{*opt.nav_path, static_cast<int>(group_delay->tgd().size()),
                                           group_delay->corrected(), group_delay->uncorrected(),
                                           group_delay->varying()};

  if (reader.rinex()) result.rinex_conversion = reader.rinex()->stats();
  if (opt.odometry_path && reader.odometryMerged() == 0)
    result.warnings.push_back(*opt.odometry_path + ": no odom3 record at or before an epoch's time (t = 0 at the "
                              "first observation epoch): gnss-odo ran on its motion model alone");
  for (const auto& issue : reader.issues()) result.reader_issues.push_back(issue.toString());
  result.reader_issue_count = reader.issueCount();
  if (!reader.ok()) result.warnings.push_back("reading stopped: " + reader.error());
  // --strict: a bad line is an error of the run (exit 1); the epochs solved
  // before it are still written.
  result.ok = opt.strict_reader ? reader.ok() : true;
  if (!result.ok) result.error = "bad input (--strict): " + reader.error();
  if (result.ok && result.epochs_read == 0 && reader.ok() && (!opt.max_epochs || *opt.max_epochs > 0)) {
    // Not one pseudorange3 line: a wrong file (a _GT.txt, odometry only) is
    // far likelier than a drive with no GNSS at all, and empty outputs with
    // exit status 0 would hide it.
    result.ok = false;
    result.error = opt.data_path + (opt.rinex ? ": no epoch with a modelled range" : ": no pseudorange3 line");
    if (result.reader_issue_count > 0)
      result.error += " (" + std::to_string(result.reader_issue_count) + " lines skipped as bad)";
    result.error += opt.rinex ? ": nothing to solve; do the navigation or SP3 files cover the observations' time "
                                "and satellites (fixlag convert reports what it left out)?"
                              : ": nothing to solve; is it a data file in the format of data/README.md?";
  }

  if (files)
    if (const Status written = files->finish(result); !written.ok()) {
      result.ok = false;
      result.error = written.message();
    }
}

}  // namespace

std::string resolveProblem(const RunOptions& options) {
  if (options.problem != "auto") return options.problem;
  if (options.rinex) return options.odometry_path ? "gnss-odo" : "gnss-cv";
  return problemForFile(options.data_path);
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

int defaultIterations(const std::string& problem) { return problem == "gnss-cv" ? 5 : 1; }

RunResult run(const RunOptions& options, const KernelRegistry& registry, const ProgressCallback& progress,
              const EpochCallback& on_epoch) noexcept {
  RunResult result;
  try {
    result.options = options;
    runImpl(result, registry, progress, on_epoch);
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
