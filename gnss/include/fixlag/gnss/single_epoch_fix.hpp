// Single-epoch position fix (SPP): weighted least squares over receiver
// position, clock and one ISB per extra constellation from one epoch's
// pseudoranges, by Gauss-Newton on the model of pseudorange_model.hpp.
// Used for the first epoch of every problem and as the `spp` baseline.
//
// Robust mode (options.weighting / options.reject_outliers):
//  1. plain WLS to convergence (from the earth centre or the given guess);
//  2. if weighting is Huber or Cauchy: IRLS from there, weight w(e) on the
//     normalized residual e = r/σ (Huber: min(1, k/|e|), Cauchy: 1/(1+e²/k²));
//  3. if reject_outliers: the used measurement with the largest standardized
//     residual |r_i| / sqrt(σ_i² - h_iᵀ Σ h_i) (nominal weights) is rejected when
//     it exceeds rejection_threshold and the redundancy allows, then 1-2 are
//     re-run from the current estimate; repeated up to max_rejections times.
// Never throws; problems are reported in the status.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "fixlag/common/records.hpp"
#include "fixlag/core/robust_kernel.hpp"
#include "fixlag/kernels/m_estimators.hpp"

namespace fixlag::gnss {

enum class SingleEpochFixStatus {
  kOk,
  kTooFewMeasurements,  ///< fewer than 4 + number of ISBs usable measurements
  kNoReference,         ///< no measurement of the reference constellation
  kNonFiniteInput,      ///< a non-finite number or a variance <= 0 in the input
  kSingular,            ///< the geometry does not determine the unknowns
  kNotConverged,        ///< iteration limit reached (the estimate is the last iterate)
};

/// "ok", "too few measurements", ...
std::string toString(SingleEpochFixStatus status);

struct SingleEpochFixOptions {
  /// Clock reference constellation (a Constellation code); -1: the constellation of the first measurement.
  int reference_constellation = -1;
  /// Constellations that get an ISB, in this order (the reference is skipped);
  /// empty: every other constellation present, in order of first appearance.
  std::vector<int> isb_constellations;
  /// Starting point; default the earth centre with zero clock and ISBs.
  std::optional<Eigen::Vector3d> initial_position;
  double initial_clock = 0;

  int max_iterations = 30;  ///< per plain Gauss-Newton run
  /// Per IRLS run: re-weighting converges linearly, far slower than Gauss-Newton.
  int max_reweighting_iterations = 1000;
  double step_tolerance = 1e-6;  ///< m: converged when the step's norm is below

  enum class Weighting { kNone, kHuber, kCauchy };
  Weighting weighting = Weighting::kNone;
  double huber_k = kHuberDefaultK;
  double cauchy_k = kCauchyDefaultK;

  bool reject_outliers = false;
  double rejection_threshold = 4.0;  ///< on the standardized residual
  int max_rejections = 10;

  /// Optional last stage: IRLS with this kernel over every usable measurement
  /// (rejected ones included), from the solution of stages 1-3. The kernel
  /// gets e = (predicted − measured)/σ, signed if kernel->isSigned(), so an
  /// NLOS-aware kernel can pull the fix off the delayed ranges.
  RobustKernelPtr refine_kernel;
};

struct SingleEpochFix {
  SingleEpochFixStatus status = SingleEpochFixStatus::kNotConverged;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  ///< ECEF, m
  double clock = 0;                                    ///< receiver clock b, m
  int reference_constellation = -1;
  /// The constellations with an ISB slot, and their ISBs (m; NaN when the
  /// constellation had no usable measurement, see isb_observed).
  std::vector<int> isb_constellations;
  Eigen::VectorXd isb;
  std::vector<bool> isb_observed;
  /// Covariance of [position(3), clock, isb...] from the nominal weights of the
  /// used measurements; rows/columns of unobserved ISBs are zero with NaN on
  /// the diagonal. Empty unless a solution was computed.
  Eigen::MatrixXd covariance;
  /// Per input measurement: pred - ρ at the final estimate (m).
  Eigen::VectorXd residuals;
  std::vector<bool> used;      ///< contributed to the final solution
  std::vector<bool> rejected;  ///< removed as an outlier
  int iterations = 0;          ///< Gauss-Newton/IRLS iterations in total

  bool ok() const { return status == SingleEpochFixStatus::kOk; }
};

/// The recommended robust configuration: Cauchy IRLS followed by rejection of
/// standardized residuals above 4.
SingleEpochFixOptions robustSingleEpochFixOptions();

/// The fix from one epoch's pseudorange records (satellite, pseudorange,
/// variance and system of each are used; the residuals, used and rejected
/// flags of the result follow their order). `clock_correction_m` (m) is
/// subtracted from every pseudorange first: the receiver clock jumps a
/// caller has already found (clock_jump.hpp), 0 for raw ranges.
SingleEpochFix solveSingleEpochFix(std::span<const PseudorangeRecord> pseudoranges,
                                   const SingleEpochFixOptions& options = {}, double clock_correction_m = 0);

}  // namespace fixlag::gnss
