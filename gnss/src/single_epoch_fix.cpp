#include "fixlag/gnss/single_epoch_fix.hpp"

#include <Eigen/Cholesky>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <limits>

#include "fixlag/factors/pseudorange_model.hpp"

namespace fixlag::gnss {

std::string toString(SingleEpochFixStatus status) {
  switch (status) {
    case SingleEpochFixStatus::kOk: return "ok";
    case SingleEpochFixStatus::kTooFewMeasurements: return "too few measurements";
    case SingleEpochFixStatus::kNoReference: return "no measurement of the reference constellation";
    case SingleEpochFixStatus::kNonFiniteInput: return "non-finite input";
    case SingleEpochFixStatus::kSingular: return "singular geometry";
    case SingleEpochFixStatus::kNotConverged: return "not converged";
  }
  return "unknown";
}

SingleEpochFixOptions robustSingleEpochFixOptions() {
  SingleEpochFixOptions o;
  o.weighting = SingleEpochFixOptions::Weighting::kCauchy;
  o.reject_outliers = true;
  return o;
}

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr int kUnmodelled = -2;  // slot of a constellation with neither clock nor ISB
constexpr int kReference = -1;

using Weighting = SingleEpochFixOptions::Weighting;

// One pseudorange as the solver uses it: ρ already corrected.
struct Measurement {
  Eigen::Vector3d satellite;  // ECEF at transmission, m
  double pseudorange;         // m
  double variance;            // m²
  int constellation;          // Constellation code
};

// The estimation problem of one epoch: measurements, their ISB slots, the
// active set and the current estimate. Unknowns are [p, b, ISBs of the slots
// with at least one active measurement]; `column` maps slot → unknown index.
class EpochSolver {
 public:
  EpochSolver(std::span<const Measurement> meas, std::vector<int> slot, int n_slots,
              const SingleEpochFixOptions& options)
      : meas_(meas), slot_(std::move(slot)), n_slots_(n_slots), options_(options),
        active_(meas.size()), isb_(Eigen::VectorXd::Zero(n_slots)) {
    for (std::size_t i = 0; i < meas.size(); ++i) active_[i] = slot_[i] != kUnmodelled;
    position_ = options.initial_position.value_or(Eigen::Vector3d::Zero());
    clock_ = options.initial_clock;
  }

  // Recomputes the unknowns from the active set; returns a status other than
  // kOk when the active set cannot determine them.
  SingleEpochFixStatus setUpUnknowns() {
    column_.assign(static_cast<std::size_t>(n_slots_), -1);
    int n_reference = 0;
    std::vector<int> count(static_cast<std::size_t>(n_slots_), 0);
    n_active_ = 0;
    for (std::size_t i = 0; i < meas_.size(); ++i) {
      if (!active_[i]) continue;
      ++n_active_;
      if (slot_[i] == kReference) ++n_reference;
      else ++count[static_cast<std::size_t>(slot_[i])];
    }
    n_unknowns_ = 4;
    for (int s = 0; s < n_slots_; ++s)
      if (count[static_cast<std::size_t>(s)] > 0) column_[static_cast<std::size_t>(s)] = n_unknowns_++;
    if (n_active_ < n_unknowns_) return SingleEpochFixStatus::kTooFewMeasurements;
    if (n_reference == 0) return SingleEpochFixStatus::kNoReference;
    return SingleEpochFixStatus::kOk;
  }

  double isbOf(int slot) const { return slot >= 0 ? isb_[slot] : 0.0; }

  // pred - ρ of measurement i at the current estimate, and its gradient row.
  double residual(std::size_t i, Eigen::Ref<Eigen::RowVectorXd> row) const {
    Eigen::Vector3d g;
    const Measurement& m = meas_[i];
    const double r = sagnacRange(m.satellite, position_, &g) + clock_ + isbOf(slot_[i]) - m.pseudorange;
    row.setZero();
    row.head<3>() = g.transpose();
    row[3] = 1.0;
    if (slot_[i] >= 0) row[column_[static_cast<std::size_t>(slot_[i])]] = 1.0;
    return r;
  }

  double robustWeight(double e, Weighting weighting) const {
    if (kernel_) return kernel_->weight(kernel_->isSigned() ? e : std::abs(e));
    switch (weighting) {
      case Weighting::kNone: return 1.0;
      case Weighting::kHuber: return std::abs(e) <= options_.huber_k ? 1.0 : options_.huber_k / std::abs(e);
      case Weighting::kCauchy: return 1.0 / (1.0 + (e * e) / (options_.cauchy_k * options_.cauchy_k));
    }
    return 1.0;
  }

  // Gauss-Newton (weights 1/σ², times the robust weight when `weighting` is
  // not kNone, re-evaluated every iteration: IRLS) until the step is small.
  SingleEpochFixStatus iterate(Weighting weighting, int* iterations) {
    Eigen::MatrixXd A(n_active_, n_unknowns_);
    Eigen::VectorXd y(n_active_);
    Eigen::RowVectorXd row(n_unknowns_);
    const int max_it =
        weighting == Weighting::kNone ? options_.max_iterations : options_.max_reweighting_iterations;
    for (int it = 0; it < max_it; ++it) {
      ++*iterations;
      int k = 0;
      for (std::size_t i = 0; i < meas_.size(); ++i) {
        if (!active_[i]) continue;
        const double r = residual(i, row);
        if (!std::isfinite(r)) return SingleEpochFixStatus::kSingular;
        const double sigma = std::sqrt(meas_[i].variance);
        const double sw = std::sqrt(robustWeight(r / sigma, weighting)) / sigma;
        A.row(k) = sw * row;
        y[k] = sw * r;
        ++k;
      }
      Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(A);
      if (qr.rank() < n_unknowns_) return SingleEpochFixStatus::kSingular;
      const Eigen::VectorXd dx = qr.solve(-y);
      if (!dx.allFinite()) return SingleEpochFixStatus::kSingular;
      position_ += dx.head<3>();
      clock_ += dx[3];
      for (int s = 0; s < n_slots_; ++s) {
        const int c = column_[static_cast<std::size_t>(s)];
        if (c >= 0) isb_[s] += dx[c];
      }
      if (dx.norm() < options_.step_tolerance) return SingleEpochFixStatus::kOk;
    }
    return SingleEpochFixStatus::kNotConverged;
  }

  // (HᵀWH)⁻¹ with the nominal weights; empty when singular.
  Eigen::MatrixXd compactCovariance() const {
    Eigen::MatrixXd N = Eigen::MatrixXd::Zero(n_unknowns_, n_unknowns_);
    Eigen::RowVectorXd row(n_unknowns_);
    for (std::size_t i = 0; i < meas_.size(); ++i) {
      if (!active_[i]) continue;
      residual(i, row);
      N.noalias() += row.transpose() * row / meas_[i].variance;
    }
    Eigen::LDLT<Eigen::MatrixXd> ldlt(N);
    if (ldlt.info() != Eigen::Success) return {};
    Eigen::MatrixXd cov = ldlt.solve(Eigen::MatrixXd::Identity(n_unknowns_, n_unknowns_));
    if (!cov.allFinite()) return {};
    return cov;
  }

  // The active measurement with the largest standardized residual, if it is
  // above the threshold and removing it keeps the unknowns determined.
  std::optional<std::size_t> worstOutlier() const {
    if (n_active_ - 1 < n_unknowns_) return std::nullopt;
    const Eigen::MatrixXd cov = compactCovariance();
    if (cov.size() == 0) return std::nullopt;
    Eigen::RowVectorXd row(n_unknowns_);
    double worst = options_.rejection_threshold;
    std::optional<std::size_t> which;
    for (std::size_t i = 0; i < meas_.size(); ++i) {
      if (!active_[i]) continue;
      const double r = residual(i, row);
      const double var_r = meas_[i].variance - (row * cov * row.transpose())(0, 0);
      if (!(var_r > 1e-9 * meas_[i].variance)) continue;  // no redundancy: cannot be tested
      const double w = std::abs(r) / std::sqrt(var_r);
      if (w > worst) {
        worst = w;
        which = i;
      }
    }
    return which;
  }

  void fill(SingleEpochFix& out) const {
    out.position = position_;
    out.clock = clock_;
    const int n_full = 4 + n_slots_;
    out.covariance = Eigen::MatrixXd::Zero(n_full, n_full);
    for (int s = 0; s < n_slots_; ++s) {
      const bool observed = column_[static_cast<std::size_t>(s)] >= 0;
      out.isb_observed[static_cast<std::size_t>(s)] = observed;
      out.isb[s] = observed ? isb_[s] : kNaN;
    }
    const Eigen::MatrixXd cov = compactCovariance();
    // full index of compact unknown j
    std::vector<int> full(static_cast<std::size_t>(n_unknowns_));
    for (int j = 0; j < 4; ++j) full[static_cast<std::size_t>(j)] = j;
    for (int s = 0; s < n_slots_; ++s) {
      const int c = column_[static_cast<std::size_t>(s)];
      if (c >= 0) full[static_cast<std::size_t>(c)] = 4 + s;
      else out.covariance(4 + s, 4 + s) = kNaN;
    }
    if (cov.size() == 0) {
      out.covariance.resize(0, 0);
    } else {
      for (int a = 0; a < n_unknowns_; ++a)
        for (int b = 0; b < n_unknowns_; ++b)
          out.covariance(full[static_cast<std::size_t>(a)], full[static_cast<std::size_t>(b)]) = cov(a, b);
    }
    for (std::size_t i = 0; i < meas_.size(); ++i) {
      const Measurement& m = meas_[i];
      const bool modelled = slot_[i] != kUnmodelled &&
                            (slot_[i] < 0 || column_[static_cast<std::size_t>(slot_[i])] >= 0);
      out.residuals[static_cast<Eigen::Index>(i)] =
          modelled ? predictPseudorange(m.satellite, position_, clock_, isbOf(slot_[i])) - m.pseudorange
                   : kNaN;
      out.used[i] = active_[i];
    }
  }

  void deactivate(std::size_t i) { active_[i] = false; }
  /// Re-activates every usable measurement and weights with `kernel` from now on.
  void useKernel(RobustKernelPtr kernel) {
    kernel_ = std::move(kernel);
    for (std::size_t i = 0; i < meas_.size(); ++i) active_[i] = slot_[i] != kUnmodelled;
  }

 private:
  std::span<const Measurement> meas_;
  std::vector<int> slot_;
  int n_slots_;
  const SingleEpochFixOptions& options_;
  std::vector<bool> active_;
  RobustKernelPtr kernel_;  // replaces `weighting` once set (useKernel)
  std::vector<int> column_;
  int n_active_ = 0;
  int n_unknowns_ = 4;
  Eigen::Vector3d position_;
  double clock_ = 0;
  Eigen::VectorXd isb_;
};

bool finiteInput(std::span<const Measurement> meas, const SingleEpochFixOptions& options) {
  for (const Measurement& m : meas)
    if (!m.satellite.allFinite() || !std::isfinite(m.pseudorange) || !std::isfinite(m.variance) ||
        !(m.variance > 0))
      return false;
  if (options.initial_position && !options.initial_position->allFinite()) return false;
  return std::isfinite(options.initial_clock);
}

}  // namespace

SingleEpochFix solveSingleEpochFix(std::span<const PseudorangeRecord> pseudoranges,
                                   const SingleEpochFixOptions& options, double clock_correction_m) {
  std::vector<Measurement> corrected;
  corrected.reserve(pseudoranges.size());
  for (const PseudorangeRecord& m : pseudoranges)
    corrected.push_back({Eigen::Vector3d(m.satellite[0], m.satellite[1], m.satellite[2]),
                         m.pseudorange - clock_correction_m, m.variance, static_cast<int>(m.system)});
  const std::span<const Measurement> measurements(corrected);
  SingleEpochFix out;
  const std::size_t n = measurements.size();
  out.residuals = Eigen::VectorXd::Constant(static_cast<Eigen::Index>(n), kNaN);
  out.used.assign(n, false);
  out.rejected.assign(n, false);
  if (!finiteInput(measurements, options)) {
    out.status = SingleEpochFixStatus::kNonFiniteInput;
    return out;
  }
  if (n == 0) {
    out.status = SingleEpochFixStatus::kTooFewMeasurements;
    return out;
  }

  const int reference =
      options.reference_constellation >= 0 ? options.reference_constellation : measurements[0].constellation;
  out.reference_constellation = reference;
  auto add_isb = [&](int c) {
    if (c != reference && std::find(out.isb_constellations.begin(), out.isb_constellations.end(), c) ==
                              out.isb_constellations.end())
      out.isb_constellations.push_back(c);
  };
  if (!options.isb_constellations.empty()) {
    for (int c : options.isb_constellations) add_isb(c);
  } else {
    for (const Measurement& m : measurements) add_isb(m.constellation);
  }
  const int n_slots = static_cast<int>(out.isb_constellations.size());
  out.isb = Eigen::VectorXd::Constant(n_slots, kNaN);
  out.isb_observed.assign(static_cast<std::size_t>(n_slots), false);

  std::vector<int> slot(n, kUnmodelled);
  for (std::size_t i = 0; i < n; ++i) {
    const int c = measurements[i].constellation;
    if (c == reference) {
      slot[i] = kReference;
      continue;
    }
    const auto it = std::find(out.isb_constellations.begin(), out.isb_constellations.end(), c);
    if (it != out.isb_constellations.end()) slot[i] = static_cast<int>(it - out.isb_constellations.begin());
  }

  EpochSolver solver(measurements, std::move(slot), n_slots, options);
  int rejections = 0;
  for (;;) {
    SingleEpochFixStatus status = solver.setUpUnknowns();
    if (status != SingleEpochFixStatus::kOk) {
      out.status = status;
      return out;
    }
    status = solver.iterate(Weighting::kNone, &out.iterations);
    if (status == SingleEpochFixStatus::kOk && options.weighting != Weighting::kNone)
      status = solver.iterate(options.weighting, &out.iterations);
    if (status == SingleEpochFixStatus::kSingular) {
      out.status = status;
      return out;
    }
    out.status = status;
    if (!options.reject_outliers || rejections >= options.max_rejections) break;
    const std::optional<std::size_t> worst = solver.worstOutlier();
    if (!worst) break;
    solver.deactivate(*worst);
    out.rejected[*worst] = true;
    ++rejections;
  }
  if (options.refine_kernel && out.status == SingleEpochFixStatus::kOk) {
    solver.useKernel(options.refine_kernel);
    if (solver.setUpUnknowns() == SingleEpochFixStatus::kOk) {
      const SingleEpochFixStatus status = solver.iterate(Weighting::kHuber, &out.iterations);  // weights from the kernel
      if (status == SingleEpochFixStatus::kSingular) {
        out.status = status;
        return out;
      }
      out.status = status;
      std::fill(out.rejected.begin(), out.rejected.end(), false);
    }
  }
  solver.fill(out);
  return out;
}

}  // namespace fixlag::gnss
