// The fixed-lag smoother interface, shared by the incremental (Bayes tree)
// and the batch implementation. One update per epoch: new variables with
// their initial values, new factors; every variable whose time is older than
// (newest time − lag) is then marginalized out into a linear prior.
//
// Real-time contract: update() never throws. A bad request or a degenerate
// system is reported in the returned status and leaves the smoother as it was
// before the call, so the next update works. A request holding a factor
// whose status() is not ok (its construction failed) is refused the same way.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "fixlag/core/factor_graph.hpp"
#include "fixlag/core/key.hpp"
#include "fixlag/core/linear_factor.hpp"
#include "fixlag/core/manifold.hpp"
#include "fixlag/core/values.hpp"
#include "fixlag/common/status.hpp"

namespace fixlag {

/// What to do when a clique is rank deficient (a variable with too few
/// measurements and no prior).
enum class DegeneracyPolicy {
  kError,    ///< refuse the update (status kRankDeficient), state unchanged
  kDamping,  ///< add SmootherOptions::damping to the deficient clique and go on
  kReset,    ///< refuse the update, then restart the window from the newest
             ///< marginal: the newest surviving variables keep their estimate
             ///< and covariance as a prior, everything else is dropped
};

struct SmootherOptions {
  /// Window length in the variables' time unit (s). Variables with
  /// time < newest − lag are marginalized after each update.
  double lag = 10.0;
  /// Fluid relinearization: a variable is relinearized when the largest
  /// component of its update step exceeds this (tangent units).
  double relinearize_threshold = 0.1;
  /// A robust factor is relinearized when its kernel weight at the current
  /// estimate w moved from the weight it was linearized with w₀ by more than
  /// this, measured as |w − w₀|·max(1, ‖e‖) (e: whitened residual at the
  /// estimate), the error a stale weight leaves in the factor's gradient
  /// w·Jᵀe. Smaller re-weights more often (more re-elimination) for a closer
  /// IRLS fixed point (docs/core.md has the measured trade-off).
  double reweight_threshold = 0.1;
  /// Partial back-substitution: stop descending where the solution moved
  /// by less than this (tangent units) from the value the cliques below last
  /// saw, so staleness stays bounded by it however many small moves add up.
  /// The newest state is always exact; older ones may lag by about this
  /// much. 0 = solve the whole window every update.
  double wildfire_threshold = 1e-2;
  /// Gauss-Newton iterations per update (relinearize, re-eliminate, solve).
  int iterations = 1;
  /// Relinearize and re-weight only what is younger than this (time units)
  /// behind the newest variable; older states and their factors keep their
  /// linearization and weights until they leave the window, where
  /// marginalization freezes them anyway. On a chain every relinearization
  /// or re-weighting re-eliminates the path from its clique to the root, so
  /// this bounds the work per update whatever the lag. 0 = the whole window
  /// (work per update then grows with the lag). The default bounds it; up to
  /// a lag of this length nothing changes.
  double relinearize_horizon = 10.0;
  /// Iterations after an update's first relinearize and re-weight only what
  /// is younger than this (time units) behind the newest variable; what is
  /// older and due waits in its queue for the next update's first
  /// iteration. A later iteration then re-eliminates only the top of the
  /// tree, where the epochs that still move are, instead of every path the
  /// first one touched. Static variables wait too (each reaches every epoch).
  /// 0 = later iterations are bounded by relinearize_horizon alone.
  double iteration_horizon = 0.0;
  /// Cap on variables relinearized per update (largest steps first), 0 = none.
  int max_relinearized_variables = 0;
  DegeneracyPolicy degeneracy_policy = DegeneracyPolicy::kError;
  /// Diagonal damping added under DegeneracyPolicy::kDamping (relative to the
  /// clique's largest diagonal entry, with an absolute floor of the same value).
  double damping = 1e-6;
  /// A Cholesky pivot whose square is below rank_tolerance × the variable's
  /// own diagonal in its clique's frontal block is rank deficient: the test
  /// of the Jacobi-equilibrated block, so a well-determined direction of
  /// tiny variance (information 1e19) is not called singular, and one the
  /// block's factors leave free still is.
  double rank_tolerance = 1e-12;
  /// Keep each clique's sum of its own factors' information, so that
  /// re-eliminating a clique whose factors are unchanged (on the path from
  /// a relinearized or re-weighted factor to the root) adds that sum and its
  /// children's messages instead of every factor's blocks. The result is
  /// the same to the bit; off saves one clique-sized matrix per clique.
  bool cache_clique_information = true;

  /// Ok, or the first option out of range with what to give instead
  /// ("SmootherOptions::lag must be > 0 and finite (seconds); got -1"): lag
  /// > 0; iterations >= 1; relinearize_threshold, reweight_threshold,
  /// wildfire_threshold, relinearize_horizon and iteration_horizon >= 0; max_relinearized_variables
  /// >= 0; damping > 0; rank_tolerance in [0, 1); all finite, and a
  /// degeneracy_policy that is one of the enum's values. The factories check it.
  Status validate() const;
};

/// A variable added by an update.
struct NewVariable {
  Key key = 0;
  VariableType type;
  Eigen::VectorXd initial;  ///< ambient numbers
  double time = 0;          ///< when it was observed; ignored for statics
  bool is_static = false;   ///< never marginalized (an inter-system bias, say)
  /// Per-component relinearization thresholds (tangent units); empty = use
  /// SmootherOptions::relinearize_threshold for every component. Set them
  /// from how non-linear the variable's factors are: a pseudorange is linear
  /// in position to δ²/(2·range) ≈ 2.5e-8 m for δ = 1 m, a heading is not.
  Eigen::VectorXd relinearize_threshold;
  /// Per-component partial back-substitution thresholds (tangent units);
  /// empty = SmootherOptions::wildfire_threshold for every component. Set
  /// them from what matters for the variable: old positions of a pseudorange
  /// smoother are good to a fraction of the pseudorange σ (decimetres), while
  /// a heading may need a milliradian.
  /// Ignored when SmootherOptions::wildfire_threshold is 0.
  Eigen::VectorXd wildfire_threshold;
};

/// Everything one epoch brings.
struct UpdateRequest {
  std::vector<NewVariable> variables;
  std::vector<FactorPtr> factors;

  void addVariable(Key key, VariableType type, Eigen::VectorXd initial, double time) {
    variables.push_back({key, type, std::move(initial), time, false, {}, {}});
  }
  void addVector(Key key, Eigen::VectorXd initial, double time) {
    const int n = static_cast<int>(initial.size());
    addVariable(key, VariableType::vector(n), std::move(initial), time);
  }
  void addStatic(Key key, VariableType type, Eigen::VectorXd initial) {
    variables.push_back({key, type, std::move(initial), 0.0, true, {}, {}});
  }
  void addFactor(FactorPtr factor) { factors.push_back(std::move(factor)); }
};

enum class UpdateStatus {
  kOk,
  kInvalidRequest,    ///< duplicate or unknown key, size mismatch, null or invalid factor
  kMarginalizedKey,   ///< a factor names a variable that has left the window
  kNonFinite,         ///< a factor's residual or Jacobian is not finite
  kRankDeficient,     ///< the system is singular at the variables listed
  kInternalError,     ///< an unexpected failure (reported, state unchanged)
};
const char* toString(UpdateStatus status);

using FactorId = std::uint64_t;

/// Where the time of one update went, and how much work it did.
struct UpdateStats {
  double total_us = 0;
  double linearize_us = 0;
  double eliminate_us = 0;
  double backsubstitute_us = 0;
  double marginalize_us = 0;
  int iterations = 0;
  int cliques_reeliminated = 0;
  /// Of those, the cliques whose factors were summed anew (the others took
  /// the sum cached with their old clique; SmootherOptions::cache_clique_information).
  int cliques_summed = 0;
  int factors_relinearized = 0;
  int variables_relinearized = 0;
  int factors_reweighted = 0;
  /// Cliques whose solution back-substitution recomputed, and robust factors
  /// whose weight it re-evaluated (partial back-substitution keeps both to
  /// what moved).
  int cliques_backsubstituted = 0;
  int weights_checked = 0;
  int variables_in_window = 0;
  int factors_in_window = 0;
  int cliques_in_tree = 0;
  int variables_marginalized = 0;
  /// Variable, factor and clique slots allocated so far (freed slots are
  /// reused, so this stays flat once the window is full).
  int slots_allocated = 0;
  bool damped = false;
  bool full_rebuild = false;  ///< the tree was rebuilt whole (rare fallback)
};

/// A factor's state at the current estimate.
struct FactorState {
  double whitened_norm = 0;  ///< |W r|
  double weight = 1;         ///< kernel weight (1 without a kernel)
  /// W r itself for a one-dimensional factor (signed: which side of the
  /// prediction the measurement lies on), NaN for larger factors.
  double whitened_value = std::numeric_limits<double>::quiet_NaN();
};

struct MarginalizedVariable {
  Key key = 0;
  double time = 0;
  Eigen::VectorXd value;  ///< the smoothed estimate as it leaves the window
};

struct MarginalizedFactor {
  FactorId id = 0;
  FactorState state;  ///< at the estimate when it left the window
};

struct UpdateResult {
  UpdateStatus status = UpdateStatus::kOk;
  std::string message;        ///< what went wrong and what to do
  std::vector<Key> involved;  ///< variables the message is about
  std::vector<FactorId> factor_ids;  ///< one per request factor, same order
  UpdateStats stats;

  /// The newest variable of the update (largest time among the request's
  /// non-static variables) with its estimate and marginal covariance.
  std::optional<Key> newest;
  Eigen::VectorXd newest_estimate;
  Eigen::MatrixXd newest_covariance;

  std::vector<MarginalizedVariable> marginalized_variables;
  std::vector<MarginalizedFactor> marginalized_factors;

  bool ok() const { return status == UpdateStatus::kOk; }
};

class Smoother {
 public:
  virtual ~Smoother() = default;

  /// Adds one epoch and re-solves. Never throws.
  UpdateResult update(const UpdateRequest& request) noexcept {
    UpdateResult result;
    update(request, result);
    return result;
  }
  /// The same, into `result`, which is overwritten. Its vectors and
  /// matrices keep their storage from one call to the next, so that a warm
  /// update of the incremental smoother allocates nothing: the form for a
  /// real-time loop that keeps one UpdateResult. Never throws.
  virtual void update(const UpdateRequest& request, UpdateResult& result) noexcept = 0;

  /// Current estimate (ambient numbers) of a variable in the window.
  virtual std::optional<Eigen::VectorXd> estimate(Key key) const = 0;
  virtual bool contains(Key key) const = 0;
  /// Marginal covariance of a variable in the window (tangent space). The
  /// newest variable's comes with every UpdateResult; this is for the others.
  virtual std::optional<Eigen::MatrixXd> marginalCovariance(Key key) const = 0;
  /// The state of a factor still in the window.
  virtual std::optional<FactorState> factorState(FactorId id) const = 0;

  /// All estimates in the window (copies: not for the real-time path).
  virtual Values estimates() const = 0;
  /// The linearization points of the window's variables.
  virtual Values linearizationPoint() const = 0;
  /// The factors in the window, marginal priors included (what a batch solve
  /// of the window would use).
  virtual FactorGraph windowGraph() const = 0;
  /// The linear factors left by marginalization, for inspection.
  virtual std::vector<std::shared_ptr<const LinearFactor>> marginalPriors() const = 0;

  virtual std::size_t numVariables() const = 0;
  virtual std::size_t numFactors() const = 0;
  virtual const SmootherOptions& options() const = 0;
};

/// The incremental Bayes-tree smoother (iSAM2-like), or why `options` cannot
/// make one (SmootherOptions::validate(): kInvalidArgument, what to change).
Result<std::unique_ptr<Smoother>> makeIncrementalSmoother(const SmootherOptions& options = {});
/// Re-solves the whole window each update with the batch solver: slow, the
/// oracle the incremental smoother is tested against. Fails as
/// makeIncrementalSmoother() does.
Result<std::unique_ptr<Smoother>> makeBatchSmoother(const SmootherOptions& options = {});

}  // namespace fixlag
