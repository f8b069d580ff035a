// The batch fixed-lag smoother: re-solves the whole window with the batch
// solver at every update, then marginalizes the variables older than the lag
// by a dense Schur complement. Slow but simple: the oracle for the
// incremental smoother.
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <limits>
#include <map>
#include <unordered_set>

#include "fixlag/core/smoother.hpp"
#include "key_interval_set.hpp"
#include "smoother_checks.hpp"
#include "sparse_cholesky.hpp"

namespace fixlag {
namespace {

using Clock = std::chrono::steady_clock;
double usSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
}

struct VarInfo {
  VariableType type;
  double time = 0;
  bool is_static = false;
};

// Everything an update may change, so that a failed update can be dropped whole.
struct State {
  Values values;
  std::unordered_map<Key, VarInfo> vars;
  std::map<FactorId, FactorPtr> factors;
  std::vector<std::shared_ptr<const LinearFactor>> priors;
  FactorId next_id = 1;
  double newest_time = -std::numeric_limits<double>::infinity();
};

FactorGraph graphOf(const State& s) {
  FactorGraph g;
  g.reserve(s.factors.size() + s.priors.size());
  for (const auto& [id, f] : s.factors) g.push_back(f);
  for (const auto& p : s.priors) g.push_back(p);
  return g;
}

std::optional<FactorState> evaluateState(const Factor& f, const Values& values) {
  std::vector<const double*> x;
  for (Key k : f.keys()) {
    const Values::Entry* e = values.find(k);
    if (!e) return std::nullopt;
    x.push_back(e->value.data());
  }
  Eigen::VectorXd r(f.residualDim());
  if (!f.whitened(x, r, {}) || !r.allFinite()) return std::nullopt;
  FactorState st;
  st.whitened_norm = r.norm();
  if (r.size() == 1) st.whitened_value = r[0];
  st.weight = f.kernel() ? f.kernel()->weight(kernelArgument(*f.kernel(), r)) : 1.0;
  return st;
}

class BatchSmoother final : public Smoother {
 public:
  explicit BatchSmoother(const SmootherOptions& options) : options_(options) {}

  using Smoother::update;
  // The reference smoother: a fresh result each update (it allocates anyway).
  void update(const UpdateRequest& request, UpdateResult& res) noexcept override {
    const auto t0 = Clock::now();
    res = UpdateResult{};
    try {
      res = updateImpl(request);
    } catch (const std::exception& e) {
      res = UpdateResult{};
      res.status = UpdateStatus::kInternalError;
      res.message = std::string("internal error, state unchanged: ") + e.what();
    } catch (...) {
      res = UpdateResult{};
      res.status = UpdateStatus::kInternalError;
      res.message = "internal error, state unchanged";
    }
    res.stats.total_us = usSince(t0);
  }

  std::optional<Eigen::VectorXd> estimate(Key key) const override {
    const Values::Entry* e = state_.values.find(key);
    if (!e) return std::nullopt;
    return e->value;
  }
  bool contains(Key key) const override { return state_.values.contains(key); }
  std::optional<Eigen::MatrixXd> marginalCovariance(Key key) const override {
    if (!contains(key)) return std::nullopt;
    Eigen::MatrixXd c = batchMarginalCovariance(graphOf(state_), state_.values, key);
    if (c.size() == 0) return std::nullopt;
    return c;
  }
  std::optional<FactorState> factorState(FactorId id) const override {
    auto it = state_.factors.find(id);
    if (it == state_.factors.end()) return std::nullopt;
    return evaluateState(*it->second, state_.values);
  }
  Values estimates() const override { return state_.values; }
  // Every update relinearizes everything: the linearization point is the estimate.
  Values linearizationPoint() const override { return state_.values; }
  FactorGraph windowGraph() const override { return graphOf(state_); }
  std::vector<std::shared_ptr<const LinearFactor>> marginalPriors() const override {
    return state_.priors;
  }
  std::size_t numVariables() const override { return state_.values.size(); }
  std::size_t numFactors() const override { return state_.factors.size() + state_.priors.size(); }
  const SmootherOptions& options() const override { return options_; }

 private:
  static UpdateResult failure(UpdateStatus status, std::string message,
                              std::vector<Key> involved = {}) {
    UpdateResult r;
    r.status = status;
    r.message = std::move(message);
    r.involved = std::move(involved);
    return r;
  }

  UpdateResult updateImpl(const UpdateRequest& request) {
    // --- Validate the request against the current window -------------------
    std::unordered_set<Key> new_keys;
    for (const auto& v : request.variables) {
      if (state_.values.contains(v.key) || !new_keys.insert(v.key).second)
        return failure(UpdateStatus::kInvalidRequest,
                       "duplicate variable " + keyToString(v.key), {v.key});
      if (marginalized_.contains(v.key))
        return failure(UpdateStatus::kInvalidRequest,
                       "variable " + keyToString(v.key) + " was marginalized; keys cannot be reused",
                       {v.key});
      const bool type_ok = v.type.kind == ManifoldKind::kSO3 ? v.type.dim == 3 : v.type.dim > 0;
      if (!type_ok || v.initial.size() != v.type.ambientDim())
        return failure(UpdateStatus::kInvalidRequest,
                       "variable " + keyToString(v.key) + ": initial value size does not match its type",
                       {v.key});
      if (!v.initial.allFinite())
        return failure(UpdateStatus::kNonFinite,
                       "variable " + keyToString(v.key) + " has a non-finite initial value", {v.key});
      if (!manifold::isValid(v.type, v.initial.data()))
        return failure(UpdateStatus::kInvalidRequest,
                       "variable " + keyToString(v.key) + ": initial value is not on its manifold",
                       {v.key});
      if (!v.is_static && !std::isfinite(v.time))
        return failure(UpdateStatus::kInvalidRequest,
                       "variable " + keyToString(v.key) + " has a non-finite time", {v.key});
    }
    for (std::size_t i = 0; i < request.factors.size(); ++i) {
      const FactorPtr& f = request.factors[i];
      if (!f) return failure(UpdateStatus::kInvalidRequest, "null factor in the request");
      if (!f->status().ok())
        return failure(UpdateStatus::kInvalidRequest, invalidFactorMessage(i, *f), f->keys());
      for (Key k : f->keys()) {
        if (state_.values.contains(k) || new_keys.count(k)) continue;
        if (marginalized_.contains(k))
          return failure(UpdateStatus::kMarginalizedKey,
                         "a factor names " + keyToString(k) +
                             ", which has already been marginalized (older than the lag)",
                         {k});
        return failure(UpdateStatus::kInvalidRequest,
                       "a factor names the unknown variable " + keyToString(k), {k});
      }
    }

    // --- Candidate state ---------------------------------------------------
    State cand = state_;
    for (const auto& v : request.variables) {
      cand.values.insert(v.key, v.type, v.initial);
      cand.vars[v.key] = VarInfo{v.type, v.is_static ? 0.0 : v.time, v.is_static};
    }
    // Each new factor must be finite at the initial values.
    for (const auto& f : request.factors) {
      std::vector<const double*> x;
      std::vector<Eigen::MatrixXd> J;
      for (Key k : f->keys()) {
        const Values::Entry* e = cand.values.find(k);
        x.push_back(e->value.data());
        J.emplace_back(Eigen::MatrixXd::Zero(f->residualDim(), e->type.dim));
      }
      Eigen::VectorXd r(f->residualDim());
      bool ok = f->whitened(x, r, J) && r.allFinite();
      for (const auto& Ji : J) ok = ok && Ji.allFinite();
      if (!ok)
        return failure(UpdateStatus::kNonFinite,
                       "a factor on " + keyToString(f->keys().front()) +
                           " has a non-finite residual or Jacobian (or could not be evaluated)",
                       f->keys());
    }
    UpdateResult res;
    for (const auto& f : request.factors) {
      const FactorId id = cand.next_id++;
      cand.factors.emplace(id, f);
      res.factor_ids.push_back(id);
    }

    // --- Solve the whole window ---------------------------------------------
    const auto t_solve = Clock::now();
    BatchSolverOptions bo;
    bo.method = BatchSolverOptions::Method::kGaussNewton;
    // Practical tolerances, as a batch fixed-lag user would set them: at
    // ECEF magnitudes a step of 1e-10 m is never reached.
    bo.max_iterations = 20;
    bo.step_tolerance = 1e-7;
    bo.relative_cost_tolerance = 1e-12;
    const double damping =
        options_.degeneracy_policy == DegeneracyPolicy::kDamping ? options_.damping : 0.0;
    const FactorGraph graph = graphOf(cand);
    const detail::BatchDetail d =
        detail::solveBatchDetailed(graph, cand.values, bo, options_.rank_tolerance, damping);
    res.stats.eliminate_us = usSince(t_solve);
    using F = detail::BatchDetail::Failure;
    switch (d.failure) {
      case F::kNone:
      case F::kNotConverged:  // the best estimate so far is still usable
        break;
      case F::kRankDeficient: {
        UpdateResult r = failure(UpdateStatus::kRankDeficient,
                                 d.summary.message + "; the update was refused, state unchanged",
                                 d.involved);
        if (options_.degeneracy_policy == DegeneracyPolicy::kReset) reset(r);
        return r;
      }
      case F::kNonFinite:
        return failure(UpdateStatus::kNonFinite, d.summary.message + "; state unchanged", d.involved);
      case F::kInvalidFactor:  // refused above already; kept for completeness
        return failure(UpdateStatus::kInvalidRequest, d.summary.message + "; state unchanged",
                       d.involved);
      case F::kMissingKey:
      case F::kInternal:
        return failure(UpdateStatus::kInternalError, d.summary.message + "; state unchanged",
                       d.involved);
    }
    res.stats.iterations = d.summary.iterations;
    res.stats.damped = d.damped;
    res.stats.full_rebuild = true;
    res.stats.cliques_reeliminated = static_cast<int>(cand.values.size());
    res.stats.variables_relinearized = static_cast<int>(cand.values.size());
    res.stats.factors_relinearized = static_cast<int>(graph.size());

    // --- Newest variable of the request ---------------------------------------
    for (const auto& v : request.variables) {
      if (v.is_static) continue;
      if (!res.newest || v.time > cand.vars[*res.newest].time) res.newest = v.key;
      cand.newest_time = std::max(cand.newest_time, v.time);
    }

    // --- Marginalize what fell out of the window ---------------------------------
    const auto t_marg = Clock::now();
    std::vector<Key> old;
    for (const auto& [k, info] : cand.vars)
      if (!info.is_static && info.time < cand.newest_time - options_.lag) old.push_back(k);
    std::sort(old.begin(), old.end());
    if (!old.empty() && !marginalize(cand, old, res))
      return failure(UpdateStatus::kInternalError, kMarginalizationFailed, old);
    res.stats.marginalize_us = usSince(t_marg);
    res.stats.variables_marginalized = static_cast<int>(old.size());

    if (res.newest) {
      res.newest_estimate = cand.values.at(*res.newest);
      res.newest_covariance = detail::marginalCovarianceOrThrow(graphOf(cand), cand.values, *res.newest);
    }
    res.stats.variables_in_window = static_cast<int>(cand.values.size());
    res.stats.factors_in_window = static_cast<int>(cand.factors.size() + cand.priors.size());
    res.stats.cliques_in_tree = static_cast<int>(cand.values.size());
    if (d.failure == F::kNotConverged) res.message = d.summary.message;

    // --- Commit ------------------------------------------------------------
    state_ = std::move(cand);
    for (Key k : old) marginalized_.insert(k);
    return res;
  }

  // Replaces the variables `m` (and every factor touching them) by one linear
  // factor on the remaining variables those factors touch: the Schur
  // complement of the dense Hessian at the current estimate. False (with `s`
  // and `res` unchanged) when one of those factors cannot be linearized.
  static bool marginalize(State& s, const std::vector<Key>& m, UpdateResult& res) {
    const std::unordered_set<Key> mset(m.begin(), m.end());
    auto touches = [&](const Factor& f) {
      return std::any_of(f.keys().begin(), f.keys().end(), [&](Key k) { return mset.count(k); });
    };
    FactorGraph local;
    std::vector<FactorId> gone_ids;
    for (const auto& [id, f] : s.factors)
      if (touches(*f)) {
        local.push_back(f);
        gone_ids.push_back(id);
      }
    std::vector<std::shared_ptr<const LinearFactor>> kept_priors;
    for (const auto& p : s.priors) {
      if (touches(*p))
        local.push_back(p);
      else
        kept_priors.push_back(p);
    }
    // Separator: the other variables of those factors.
    std::vector<Key> sep;
    for (const auto& f : local)
      for (Key k : f->keys())
        if (!mset.count(k)) sep.push_back(k);
    std::sort(sep.begin(), sep.end());
    sep.erase(std::unique(sep.begin(), sep.end()), sep.end());

    // Layout: marginalized variables first, then the separator.
    detail::VariableIndex index;
    auto add = [&](Key k) {
      const VariableType& t = s.values.type(k);
      index.position[k] = static_cast<int>(index.keys.size());
      index.keys.push_back(k);
      index.types.push_back(t);
      index.offsets.push_back(index.dim);
      index.dim += t.dim;
    };
    for (Key k : m) add(k);
    int dm = index.dim;
    for (Key k : sep) add(k);
    const int ds = index.dim - dm;

    if (ds > 0 && !local.empty()) {
      detail::NormalEquations ne;
      if (detail::linearize(local, s.values, index, ne, nullptr) != detail::LinearizeStatus::kOk)
        return false;
      const Eigen::SparseMatrix<double> Hfull = ne.H.selfadjointView<Eigen::Upper>();
      const Eigen::MatrixXd H = Eigen::MatrixXd(Hfull);
      const Eigen::MatrixXd Hmm = H.topLeftCorner(dm, dm);
      const Eigen::MatrixXd Hsm = H.bottomLeftCorner(ds, dm);
      // Pseudo-inverse of Hmm: a damped (rank-deficient) variable may leave it singular.
      Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(Hmm);
      const Eigen::VectorXd lam = es.eigenvalues();
      const double tol = 1e-12 * std::max(lam.cwiseAbs().maxCoeff(), 1e-300);
      Eigen::VectorXd inv = Eigen::VectorXd::Zero(dm);
      for (int i = 0; i < dm; ++i)
        if (lam[i] > tol) inv[i] = 1.0 / lam[i];
      const Eigen::MatrixXd HmmInv = es.eigenvectors() * inv.asDiagonal() * es.eigenvectors().transpose();
      Eigen::MatrixXd Hs = H.bottomRightCorner(ds, ds) - Hsm * HmmInv * Hsm.transpose();
      Hs = 0.5 * (Hs + Hs.transpose());
      const Eigen::VectorXd gs = ne.g.tail(ds) - Hsm * HmmInv * ne.g.head(dm);
      std::vector<VariableType> types;
      std::vector<Eigen::VectorXd> lin;
      for (Key k : sep) {
        types.push_back(s.values.type(k));
        lin.push_back(s.values.at(k));
      }
      kept_priors.push_back(std::make_shared<LinearFactor>(sep, types, lin, Hs, gs));
    }

    for (FactorId id : gone_ids) {
      MarginalizedFactor mf;
      mf.id = id;
      if (auto st = evaluateState(*s.factors.at(id), s.values)) mf.state = *st;
      res.marginalized_factors.push_back(mf);
      s.factors.erase(id);
    }
    s.priors = std::move(kept_priors);
    for (Key k : m) {
      MarginalizedVariable mv;
      mv.key = k;
      mv.time = s.vars.at(k).time;
      mv.value = s.values.at(k);
      res.marginalized_variables.push_back(std::move(mv));
      s.values.erase(k);
      s.vars.erase(k);
    }
    return true;
  }

  static constexpr const char* kMarginalizationFailed =
      "internal error, state unchanged: marginalization: a factor cannot be linearized";

  // DegeneracyPolicy::kReset: keep only the newest variables (and the
  // statics) with the marginal of the current window on them as a prior.
  void reset(UpdateResult& r) {
    State s = state_;
    std::vector<Key> drop;
    for (const auto& [k, info] : s.vars)
      if (!info.is_static && info.time < s.newest_time) drop.push_back(k);
    std::sort(drop.begin(), drop.end());
    if (drop.empty()) return;
    if (!marginalize(s, drop, r)) {
      r = failure(UpdateStatus::kInternalError, kMarginalizationFailed, drop);
      return;
    }
    state_ = std::move(s);
    for (Key k : drop) marginalized_.insert(k);
    r.message += "; the window was reset to its newest variables";
  }

  SmootherOptions options_;
  State state_;
  detail::KeyIntervalSet marginalized_;  // every key that left the window
};

}  // namespace

// Shared by both smoothers; defined here since nothing else in core did.
const char* toString(UpdateStatus status) {
  switch (status) {
    case UpdateStatus::kOk: return "ok";
    case UpdateStatus::kInvalidRequest: return "invalid request";
    case UpdateStatus::kMarginalizedKey: return "marginalized key";
    case UpdateStatus::kNonFinite: return "non-finite";
    case UpdateStatus::kRankDeficient: return "rank deficient";
    case UpdateStatus::kInternalError: return "internal error";
  }
  return "unknown status";
}

Result<std::unique_ptr<Smoother>> makeBatchSmoother(const SmootherOptions& options) {
  if (Status valid = options.validate(); !valid.ok()) return valid;
  return std::unique_ptr<Smoother>(std::make_unique<BatchSmoother>(options));
}

}  // namespace fixlag
