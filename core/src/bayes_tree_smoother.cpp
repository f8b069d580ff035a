// The incremental smoother's update, step by step (docs/core.md numbering),
// and its read-only views of the window. update() never throws: it refuses a
// bad request or a degenerate system with a status and rolls back, leaving
// the smoother as before the call (DegeneracyPolicy::kReset then restarts
// the window from the newest marginal).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <new>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "bayes_tree_smoother.hpp"
#include "fixlag/core/manifold.hpp"

namespace fixlag::bayes_tree {

namespace {

using Clock = std::chrono::steady_clock;

double microsecondsSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
}

}  // namespace

void BayesTreeSmoother::update(const UpdateRequest& request, UpdateResult& result) noexcept {
  // Emptied with their storage kept; marginalized_variables is sized by
  // marginalize(), so that its estimates keep their storage too.
  result.status = UpdateStatus::kOk;
  result.message.clear();
  result.involved.clear();
  result.factor_ids.clear();
  result.stats = UpdateStats{};
  result.newest.reset();
  result.marginalized_factors.clear();
  const auto t0 = Clock::now();
  bool started = false;  // the journal is ready: from here on a failure is undone
  try {
    ++update_serial_;
    journal_.reset();
    journal_.relin_queue = relin_queue_;
    journal_.reweight_queue = reweight_queue_;
    journal_.next_factor_id = next_factor_id_;
    journal_.newest_time = newest_time_;
    started = true;
    if (auto failure = validate(request)) {
      fail(result, *failure);
    } else if (auto failure2 = run(request, result)) {
      rollbackAll();
      fail(result, *failure2);
      if (failure2->status == UpdateStatus::kRankDeficient &&
          options_.degeneracy_policy == DegeneracyPolicy::kReset) {
        resetFromNewestMarginal();
        result.message += " The window was reset from the newest marginal.";
      }
    } else {
      finishUpdate();
    }
  } catch (const std::exception& e) {
    if (started) rollbackAll();
    failWithException(result, e.what());
  } catch (...) {
    if (started) rollbackAll();
    failWithException(result, nullptr);
  }
  if (!result.ok()) {
    result.factor_ids.clear();
    result.marginalized_variables.clear();
    result.marginalized_factors.clear();
  }
  result.stats.total_us = microsecondsSince(t0);
  result.stats.variables_in_window = vars_.live();
  result.stats.factors_in_window = factors_.live();
  result.stats.cliques_in_tree = cliques_.live();
  result.stats.slots_allocated = vars_.capacity() + factors_.capacity() + cliques_.capacity();
}

// An exception from a factor, a kernel or an allocation: the update was
// undone. Building the message may itself fail for want of memory; the
// status alone is then reported.
void BayesTreeSmoother::failWithException(UpdateResult& result, const char* what) noexcept {
  result.status = UpdateStatus::kInternalError;
  try {
    result.message = std::string("internal error (") + (what ? what : "unknown exception") +
                     "); the update was undone and the smoother is as before it";
    result.involved.clear();
  } catch (...) {
    result.message.clear();
  }
}

void BayesTreeSmoother::fail(UpdateResult& result, const Failure& f) {
  result.status = f.status;
  result.message = f.message;
  result.involved = f.involved;
}

std::optional<Failure> BayesTreeSmoother::run(const UpdateRequest& request, UpdateResult& result) {
  ++pass_;
  // 2. Add the new variables, their initial values and the new factors.
  // Each slot is journalled as soon as it is acquired (the lists have room),
  // so that an exception half way through is undone too.
  journal_.added_vars.reserve(request.variables.size());
  journal_.added_factors.reserve(request.factors.size());
  double newest_time = -std::numeric_limits<double>::infinity();
  int newest_var = -1;
  for (const NewVariable& nv : request.variables) {
    const int v = vars_.acquire(variableShape(nv.type));
    journal_.added_vars.push_back(v);
    Variable& x = vars_[v];
    reserveList(x.factors);
    x.key = nv.key;
    x.type = nv.type;
    x.is_static = nv.is_static;
    x.journal_stamp = update_serial_;  // released on undo: nothing to record
    x.time = nv.is_static ? std::numeric_limits<double>::infinity() : nv.time;
    x.theta = nv.initial;
    x.delta.setZero(nv.type.dim);
    // (Not as `c ? vector : Constant(...)`: the conditional would make a
    // temporary vector, an allocation per variable.)
    if (nv.relinearize_threshold.size() == nv.type.dim)
      x.relin_threshold = nv.relinearize_threshold;
    else
      x.relin_threshold.setConstant(nv.type.dim, options_.relinearize_threshold);
    if (nv.wildfire_threshold.size() == nv.type.dim)
      x.wildfire = nv.wildfire_threshold;
    else
      x.wildfire.setConstant(nv.type.dim, options_.wildfire_threshold);
    x.delta_sent.setConstant(nv.type.dim, kUnknownDelta);
    x.clique = -1;
    x.order = 0;
    x.mark_stamp = pass_;
    var_by_key_.assign(nv.key, v);
    if (!nv.is_static) {
      by_time_.insert({x.time, v});
      if (nv.time > newest_time) {
        newest_time = nv.time;
        newest_var = v;
      }
    }
  }
  update_newest_time_ = std::max(newest_time_, newest_time);
  result.factor_ids.reserve(request.factors.size());
  for (const FactorPtr& f : request.factors) {
    const int fi = addFactor(f);
    result.factor_ids.push_back(factors_[fi].id);
  }

  for (int it = 0; it < std::max(1, options_.iterations); ++it) {
    // 3. Mark: relinearize variables whose step exceeded the threshold, and
    // robust factors whose weight moved.
    // Later iterations only where the epochs still move (iteration_horizon).
    const double young_after = it > 0 && options_.iteration_horizon > 0
                                   ? update_newest_time_ - options_.iteration_horizon
                                   : -std::numeric_limits<double>::infinity();
    const bool more = applyRelinearization(result.stats, young_after) | applyReweighting(result.stats, young_after);
    if (it > 0 && !more) break;
    // A later iteration that fails is undone alone: the update keeps
    // what the earlier iterations reached.
    const auto t_lin = Clock::now();
    if (auto failure = linearizeDirty(result.stats)) {
      if (it == 0) return failure;
      rollbackIteration();
      break;
    }
    result.stats.linearize_us += microsecondsSince(t_lin);
    // 4-5. Detach the affected top of the tree and re-eliminate it.
    const auto t_elim = Clock::now();
    if (auto failure = reeliminate(result.stats)) {
      if (it == 0) return failure;
      rollbackIteration();
      break;
    }
    result.stats.eliminate_us += microsecondsSince(t_elim);
    // 6. Back-substitute, wildfire-limited.
    const auto t_bs = Clock::now();
    backSubstitute(result.stats);
    result.stats.backsubstitute_us += microsecondsSince(t_bs);
    ++result.stats.iterations;
    ++pass_;
    journal_.clearIteration();
  }

  if (newest_var >= 0) {
    result.newest = vars_[newest_var].key;
    estimateInto(newest_var, result.newest_estimate);
    covarianceInto(newest_var, result.newest_covariance);
  }
  if (std::isfinite(newest_time)) newest_time_ = std::max(newest_time_, newest_time);
  // 8. Marginalization prepares everything that can fail first; then it
  // changes the window in steps that cannot.
  const auto t_marg = Clock::now();
  if (auto failure = marginalize(result)) return failure;
  result.stats.marginalize_us = microsecondsSince(t_marg);
  return std::nullopt;
}

// DegeneracyPolicy::kReset: keep the newest epoch's variables (and the
// statics) with their current marginal as a prior; drop the rest. Runs after
// the refused update was undone; if it fails itself (an exception), the
// window is left empty rather than half rebuilt.
void BayesTreeSmoother::resetFromNewestMarginal() noexcept {
  try {
    rebuildFromNewestMarginal();
  } catch (...) {
    clearAll();
  }
  journal_.reset();
  ++pass_;
}

void BayesTreeSmoother::rebuildFromNewestMarginal() {
  if (by_time_.empty()) return;
  const double newest = by_time_.newest().first;
  std::vector<int> keep;
  for (int v = 0; v < vars_.capacity(); ++v)
    if (vars_[v].alive && (vars_[v].is_static || vars_[v].time == newest)) keep.push_back(v);
  std::vector<std::shared_ptr<LinearFactor>> priors;
  for (int v : keep) {
    const Variable& x = vars_[v];
    if (x.clique < 0) continue;
    const Eigen::MatrixXd cov = covarianceOf(v);
    const Eigen::MatrixXd info = cov.inverse();
    if (!info.allFinite()) continue;
    priors.push_back(std::make_shared<LinearFactor>(
        std::vector<Key>{x.key}, std::vector<VariableType>{x.type},
        std::vector<Eigen::VectorXd>{estimateOf(v)}, 0.5 * (info + info.transpose()),
        Eigen::VectorXd::Zero(x.type.dim)));
  }
  std::vector<NewVariable> survivors;
  for (int v : keep) {
    const Variable& x = vars_[v];
    survivors.push_back({x.key, x.type, estimateOf(v), x.time, x.is_static, x.relin_threshold, x.wildfire});
  }
  // The dropped variables have left the window, as if marginalized.
  marginalized_.reserve(static_cast<std::size_t>(vars_.live()));
  for (int v = 0; v < vars_.capacity(); ++v)
    if (vars_[v].alive && std::find(keep.begin(), keep.end(), v) == keep.end()) marginalized_.insert(vars_[v].key);
  clearAll();
  journal_.reset();
  ++pass_;
  for (const NewVariable& nv : survivors) {
    const int v = vars_.acquire(variableShape(nv.type));
    Variable& x = vars_[v];
    x.key = nv.key;
    x.type = nv.type;
    x.is_static = nv.is_static;
    x.time = nv.time;
    x.theta = nv.initial;
    x.delta.setZero(nv.type.dim);
    x.relin_threshold = nv.relinearize_threshold;
    x.wildfire = nv.wildfire_threshold;
    x.delta_sent = Eigen::VectorXd::Constant(nv.type.dim, kUnknownDelta);
    x.mark_stamp = pass_;
    var_by_key_.assign(nv.key, v);
    if (!nv.is_static) by_time_.insert({x.time, v});
    extra_marked_.push_back(v);
  }
  for (const auto& p : priors) addFactor(p);
  UpdateStats ignored;
  if (auto failure = linearizeDirty(ignored)) return;
  if (!reeliminate(ignored)) backSubstitute(ignored);
  unassigned_.clear();
  finishUpdate();
}

std::optional<Eigen::VectorXd> BayesTreeSmoother::estimate(Key key) const {
  const int v = find(key);
  if (v < 0) return std::nullopt;
  return exactEstimateOf(v);
}

bool BayesTreeSmoother::contains(Key key) const { return find(key) >= 0; }

std::optional<Eigen::MatrixXd> BayesTreeSmoother::marginalCovariance(Key key) const {
  const int v = find(key);
  if (v < 0 || vars_[v].clique < 0) return std::nullopt;
  return covarianceOf(v);
}

std::optional<FactorState> BayesTreeSmoother::factorState(FactorId id) const {
  const int fi = factor_by_id_.find(id);
  if (fi < 0) return std::nullopt;
  FactorState s;
  if (!stateAtEstimate(fi, s, true)) return std::nullopt;
  return s;
}

Values BayesTreeSmoother::estimates() const {
  Values out;
  for (int v = 0; v < vars_.capacity(); ++v)
    if (vars_[v].alive) out.insert(vars_[v].key, vars_[v].type, exactEstimateOf(v));
  return out;
}

Values BayesTreeSmoother::linearizationPoint() const {
  Values out;
  for (int v = 0; v < vars_.capacity(); ++v)
    if (vars_[v].alive) out.insert(vars_[v].key, vars_[v].type, vars_[v].theta);
  return out;
}

FactorGraph BayesTreeSmoother::windowGraph() const {
  FactorGraph g;
  for (int f = 0; f < factors_.capacity(); ++f)
    if (factors_[f].alive) g.push_back(factors_[f].factor);
  return g;
}

std::vector<std::shared_ptr<const LinearFactor>> BayesTreeSmoother::marginalPriors() const {
  std::vector<std::shared_ptr<const LinearFactor>> out;
  for (int f = 0; f < factors_.capacity(); ++f)
    if (factors_[f].alive && factors_[f].linear)
      out.push_back(std::static_pointer_cast<const LinearFactor>(factors_[f].factor));
  return out;
}

std::size_t BayesTreeSmoother::numVariables() const { return static_cast<std::size_t>(vars_.live()); }

std::size_t BayesTreeSmoother::numFactors() const { return static_cast<std::size_t>(factors_.live()); }

const SmootherOptions& BayesTreeSmoother::options() const { return options_; }

}  // namespace fixlag::bayes_tree

namespace fixlag {

Result<std::unique_ptr<Smoother>> makeIncrementalSmoother(const SmootherOptions& options) {
  if (Status valid = options.validate(); !valid.ok()) return valid;
  return std::unique_ptr<Smoother>(std::make_unique<bayes_tree::BayesTreeSmoother>(options));
}

}  // namespace fixlag
