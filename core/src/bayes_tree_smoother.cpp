// The incremental fixed-lag smoother: an iSAM2-like Bayes tree (see
// docs/core.md for the algorithm; the steps below follow its numbering).
//
// Representation. Every factor keeps its linearization at the variables'
// linearization point θ: whitened, kernel-weighted Jacobian A and right-hand
// side b (so that the factor's linear cost is ½|Aδ − b|²), or, for the linear
// priors left by marginalization, information H and vector g. Each clique
// holds a square-root conditional R δ_F + S δ_S = d over its frontal and
// separator variables, and caches the information form (H, g) it passed up
// to its parent. Re-eliminating a clique needs only the factors assigned to it
// (those whose first-eliminated variable is one of its frontals) and the
// caches of its children, so an update re-eliminates just the top of the
// tree that its new and relinearized factors touch.
#include <algorithm>
#include <iterator>
#include <chrono>
#include <cmath>
#include <deque>
#include <limits>
#include <set>
#include <sstream>
#include <unordered_map>
#include <unordered_set>

#include <Eigen/Cholesky>
#include <Eigen/Dense>

#include "fixlag/core/smoother.hpp"
#include "ordering.hpp"
#include "slot_pool.hpp"

namespace fixlag {

namespace {

constexpr double kUnknownDelta = std::numeric_limits<double>::infinity();

using Clock = std::chrono::steady_clock;

double microsecondsSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
}

struct Variable {
  bool alive = false;
  Key key = 0;
  VariableType type;
  bool is_static = false;
  double time = 0;
  Eigen::VectorXd theta;  // linearization point (ambient)
  Eigen::VectorXd delta;  // current solution of the linear system (tangent)
  Eigen::VectorXd relin_threshold;  // per component
  Eigen::VectorXd wildfire;         // per component
  // The delta the cliques below last saw (back-substitution); +inf: unknown,
  // so the next solve counts as a change.
  Eigen::VectorXd delta_sent;
  std::vector<int> factors;
  int clique = -1;          // the clique where it is frontal
  std::uint64_t order = 0;  // elimination position; only comparisons matter
  // Per-update scratch, valid when the matching stamp equals the current one.
  std::uint64_t mark_stamp = 0;
  std::uint64_t changed_stamp = 0;
  std::uint64_t queued_stamp = 0;
  std::uint64_t seen_stamp = 0;
  bool relin_queued = false;
  int local = -1;

  void reset() {
    factors.clear();
    clique = -1;
    relin_queued = false;
  }
};

struct FactorSlot {
  bool alive = false;
  FactorPtr factor;
  const LinearFactor* linear = nullptr;  // set for marginal priors
  FactorId id = 0;
  std::vector<int> vars;
  std::vector<int> offsets;  // column offset of each variable in A
  int total_dim = 0;
  // Information form over [vars]: H = AᵀA and g = Aᵀb for a nonlinear
  // factor (A = √w W J, b = −√w W r), kept from its linearization so that
  // re-eliminating its clique only adds blocks; a linear one's H and
  // g − H local(θ_lin, θ).
  Eigen::MatrixXd A;
  Eigen::VectorXd b;
  // Scratch of this factor's evaluations, sized once when it is added so
  // that relinearizing and re-weighting it allocate nothing.
  std::vector<Eigen::MatrixXd> jacobian_blocks;
  Eigen::MatrixXd jacobian;
  Eigen::VectorXd residual;
  mutable Eigen::VectorXd residual_at_estimate;
  double weight = 1;
  bool dirty = true;  // linearization out of date
  bool reweight_queued = false;
  int clique = -1;  // clique it is assigned to
  std::uint64_t stamp = 0;

  void reset() {
    factor.reset();
    linear = nullptr;
    vars.clear();
    offsets.clear();
    clique = -1;
    dirty = true;
    reweight_queued = false;
  }
};

struct Clique {
  bool alive = false;
  std::vector<int> frontals;
  std::vector<int> separator;
  std::vector<int> factors;
  std::vector<int> children;
  int parent = -1;
  int frontal_dim = 0;
  int sep_dim = 0;
  Eigen::MatrixXd R;  // upper triangular, frontal × frontal
  Eigen::MatrixXd S;  // frontal × separator
  Eigen::VectorXd d;
  Eigen::MatrixXd cache_H;  // information passed up, on the separator
  Eigen::VectorXd cache_g;
  std::uint64_t stamp = 0;  // detached or created in the current pass

  void reset() {
    frontals.clear();
    separator.clear();
    factors.clear();
    children.clear();
    parent = -1;
  }
};

// A list whose cleared entries keep their storage: the journal records
// matrices of the same few sizes every update, and re-assigning an entry of
// the right size allocates nothing.
template <class T>
class ReusableList {
 public:
  ReusableList() = default;
  ReusableList(const ReusableList&) = default;
  ReusableList& operator=(const ReusableList&) = default;
  // A moved-from vector is empty while n_ would stay: no moves.
  ReusableList(ReusableList&&) = delete;
  ReusableList& operator=(ReusableList&&) = delete;

  T& add() {
    if (n_ == items_.size()) items_.emplace_back();
    return items_[n_++];
  }
  void clear() { n_ = 0; }
  std::size_t size() const { return n_; }
  T* begin() { return items_.data(); }
  T* end() { return items_.data() + n_; }
  const T* begin() const { return items_.data(); }
  const T* end() const { return items_.data() + n_; }
  std::reverse_iterator<T*> rbegin() { return std::reverse_iterator<T*>(end()); }
  std::reverse_iterator<T*> rend() { return std::reverse_iterator<T*>(begin()); }

 private:
  std::vector<T> items_;
  std::size_t n_ = 0;
};

// One entry per change to undo if an update fails.
struct Journal {
  struct ThetaChange {
    int var;
    Eigen::VectorXd theta, delta;
    bool queued;
  };
  struct FactorChange {
    int factor;
    Eigen::MatrixXd A;
    Eigen::VectorXd b;
    double weight;
    bool dirty;
  };
  std::vector<int> added_vars;
  std::vector<int> added_factors;
  ReusableList<ThetaChange> thetas;
  ReusableList<FactorChange> factors;
  std::vector<int> relin_queue;
  std::vector<int> reweight_queue;

  /// Empty, keeping the storage.
  void reset() {
    added_vars.clear();
    added_factors.clear();
    thetas.clear();
    factors.clear();
    relin_queue.clear();
    reweight_queue.clear();
  }
};

class Failure {
 public:
  UpdateStatus status;
  std::string message;
  std::vector<Key> involved;
};

// Sorted-vector set operations on small separators.
void mergeInto(std::vector<int>& into, const std::vector<int>& from) {
  std::vector<int> out;
  out.reserve(into.size() + from.size());
  std::set_union(into.begin(), into.end(), from.begin(), from.end(), std::back_inserter(out));
  into.swap(out);
}

class BayesTreeSmoother final : public Smoother {
 public:
  explicit BayesTreeSmoother(const SmootherOptions& options) : options_(options) {}

  UpdateResult update(const UpdateRequest& request) noexcept override {
    UpdateResult result;
    const auto t0 = Clock::now();
    try {
      journal_.reset();
      journal_.relin_queue = relin_queue_;
      journal_.reweight_queue = reweight_queue_;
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
      }
    } catch (const std::exception& e) {
      safeRollback();
      fail(result, {UpdateStatus::kInternalError, std::string("internal error: ") + e.what(), {}});
    } catch (...) {
      safeRollback();
      fail(result, {UpdateStatus::kInternalError, "internal error (unknown exception)", {}});
    }
    if (!result.ok()) result.factor_ids.clear();
    result.stats.total_us = microsecondsSince(t0);
    result.stats.variables_in_window = vars_.live();
    result.stats.factors_in_window = factors_.live();
    result.stats.cliques_in_tree = cliques_.live();
    result.stats.slots_allocated = vars_.capacity() + factors_.capacity() + cliques_.capacity();
    return result;
  }

  std::optional<Eigen::VectorXd> estimate(Key key) const override {
    const int v = find(key);
    if (v < 0) return std::nullopt;
    return estimateOf(v);
  }

  bool contains(Key key) const override { return find(key) >= 0; }

  std::optional<Eigen::MatrixXd> marginalCovariance(Key key) const override {
    const int v = find(key);
    if (v < 0 || vars_[v].clique < 0) return std::nullopt;
    return covarianceOf(v);
  }

  std::optional<FactorState> factorState(FactorId id) const override {
    auto it = factor_by_id_.find(id);
    if (it == factor_by_id_.end()) return std::nullopt;
    FactorState s;
    if (!stateAtEstimate(it->second, s)) return std::nullopt;
    return s;
  }

  Values estimates() const override {
    Values out;
    for (int v = 0; v < vars_.capacity(); ++v)
      if (vars_[v].alive) out.insert(vars_[v].key, vars_[v].type, estimateOf(v));
    return out;
  }

  Values linearizationPoint() const override {
    Values out;
    for (int v = 0; v < vars_.capacity(); ++v)
      if (vars_[v].alive) out.insert(vars_[v].key, vars_[v].type, vars_[v].theta);
    return out;
  }

  FactorGraph windowGraph() const override {
    FactorGraph g;
    for (int f = 0; f < factors_.capacity(); ++f)
      if (factors_[f].alive) g.push_back(factors_[f].factor);
    return g;
  }

  std::vector<std::shared_ptr<const LinearFactor>> marginalPriors() const override {
    std::vector<std::shared_ptr<const LinearFactor>> out;
    for (int f = 0; f < factors_.capacity(); ++f)
      if (factors_[f].alive && factors_[f].linear)
        out.push_back(std::static_pointer_cast<const LinearFactor>(factors_[f].factor));
    return out;
  }

  std::size_t numVariables() const override { return static_cast<std::size_t>(vars_.live()); }
  std::size_t numFactors() const override { return static_cast<std::size_t>(factors_.live()); }
  const SmootherOptions& options() const override { return options_; }

 private:
  // ---------------------------------------------------------------- lookup
  int find(Key key) const {
    auto it = var_by_key_.find(key);
    return it == var_by_key_.end() ? -1 : it->second;
  }

  Eigen::VectorXd estimateOf(int v) const {
    const Variable& x = vars_[v];
    Eigen::VectorXd out(x.type.ambientDim());
    manifold::retract(x.type, x.theta.data(), x.delta.data(), out.data());
    return out;
  }

  static void fail(UpdateResult& result, const Failure& f) {
    result.status = f.status;
    result.message = f.message;
    result.involved = f.involved;
  }

  // ---------------------------------------------------------- validation
  // Checks everything that could make the update fail before anything
  // changes. Linear scans: requests and factors hold a handful of keys.
  std::optional<Failure> validate(const UpdateRequest& request) const {
    auto isNew = [&](Key k) {
      for (const NewVariable& nv : request.variables)
        if (nv.key == k) return true;
      return false;
    };
    for (std::size_t i = 0; i < request.variables.size(); ++i) {
      const NewVariable& nv = request.variables[i];
      bool repeated = false;
      for (std::size_t j = 0; j < i; ++j) repeated |= request.variables[j].key == nv.key;
      const std::string name = keyToString(nv.key);
      if (find(nv.key) >= 0 || repeated)
        return Failure{UpdateStatus::kInvalidRequest,
                       "variable " + name + " already exists; keys must be unique", {nv.key}};
      if (nv.type.dim <= 0 || (nv.type.kind == ManifoldKind::kSO3 && nv.type.dim != 3))
        return Failure{UpdateStatus::kInvalidRequest, "variable " + name + " has an invalid type",
                       {nv.key}};
      if (nv.initial.size() != nv.type.ambientDim())
        return Failure{UpdateStatus::kInvalidRequest,
                       "variable " + name + ": initial value has " +
                           std::to_string(nv.initial.size()) + " numbers, its type needs " +
                           std::to_string(nv.type.ambientDim()),
                       {nv.key}};
      if (nv.relinearize_threshold.size() != 0 &&
          (nv.relinearize_threshold.size() != nv.type.dim ||
           !(nv.relinearize_threshold.array() > 0).all()))
        return Failure{UpdateStatus::kInvalidRequest,
                       "variable " + name + ": relinearize_threshold needs one positive number per "
                       "tangent component (or none)",
                       {nv.key}};
      if (nv.wildfire_threshold.size() != 0 &&
          (nv.wildfire_threshold.size() != nv.type.dim || !(nv.wildfire_threshold.array() > 0).all()))
        return Failure{UpdateStatus::kInvalidRequest,
                       "variable " + name + ": wildfire_threshold needs one positive number per "
                       "tangent component (or none, for the smoother's default)",
                       {nv.key}};
      if (!manifold::isValid(nv.type, nv.initial.data()) || (!nv.is_static && !std::isfinite(nv.time)))
        return Failure{UpdateStatus::kNonFinite,
                       "variable " + name + ": initial value or time is not finite (or not a unit "
                       "quaternion)",
                       {nv.key}};
    }
    for (std::size_t i = 0; i < request.factors.size(); ++i) {
      const FactorPtr& f = request.factors[i];
      if (!f)
        return Failure{UpdateStatus::kInvalidRequest,
                       "factor " + std::to_string(i) + " of the request is null", {}};
      const auto& keys = f->keys();
      for (std::size_t a = 0; a < keys.size(); ++a) {
        const Key k = keys[a];
        bool twice = false;
        for (std::size_t b = 0; b < a; ++b) twice |= keys[b] == k;
        if (twice)
          return Failure{UpdateStatus::kInvalidRequest,
                         "factor " + std::to_string(i) + " names variable " + keyToString(k) +
                             " twice",
                         {k}};
        if (find(k) >= 0 || isNew(k)) continue;
        if (std::find(recently_marginalized_.begin(), recently_marginalized_.end(), k) !=
            recently_marginalized_.end())
          return Failure{UpdateStatus::kMarginalizedKey,
                         "factor " + std::to_string(i) + " names variable " + keyToString(k) +
                             ", which has left the window (marginalized); a late measurement "
                             "must arrive within the lag",
                         {k}};
        return Failure{UpdateStatus::kInvalidRequest,
                       "factor " + std::to_string(i) + " names variable " + keyToString(k) +
                           ", which is not in the window (never added, or marginalized long ago)",
                       {k}};
      }
    }
    return std::nullopt;
  }

  // ------------------------------------------------------------ the update
  std::optional<Failure> run(const UpdateRequest& request, UpdateResult& result) {
    ++pass_;
    // 1. Add the new variables, their initial values and the new factors.
    double newest_time = -std::numeric_limits<double>::infinity();
    int newest_var = -1;
    for (const NewVariable& nv : request.variables) {
      const int v = vars_.acquire();
      Variable& x = vars_[v];
      x.key = nv.key;
      x.type = nv.type;
      x.is_static = nv.is_static;
      x.time = nv.is_static ? std::numeric_limits<double>::infinity() : nv.time;
      x.theta = nv.initial;
      x.delta = Eigen::VectorXd::Zero(nv.type.dim);
      x.relin_threshold = nv.relinearize_threshold.size() == nv.type.dim
                              ? nv.relinearize_threshold
                              : Eigen::VectorXd::Constant(nv.type.dim, options_.relinearize_threshold);
      x.wildfire = nv.wildfire_threshold.size() == nv.type.dim
                       ? nv.wildfire_threshold
                       : Eigen::VectorXd::Constant(nv.type.dim, options_.wildfire_threshold);
      x.delta_sent = Eigen::VectorXd::Constant(nv.type.dim, kUnknownDelta);
      x.clique = -1;
      x.order = 0;
      x.mark_stamp = pass_;
      var_by_key_[nv.key] = v;
      if (!nv.is_static) {
        by_time_.insert({x.time, v});
        if (nv.time > newest_time) {
          newest_time = nv.time;
          newest_var = v;
        }
      }
      journal_.added_vars.push_back(v);
    }
    update_newest_time_ = std::max(newest_time_, newest_time);
    result.factor_ids.reserve(request.factors.size());
    for (const FactorPtr& f : request.factors) {
      const int fi = addFactor(f);
      journal_.added_factors.push_back(fi);
      result.factor_ids.push_back(factors_[fi].id);
    }

    for (int it = 0; it < std::max(1, options_.iterations); ++it) {
      // 2. Mark: relinearize variables whose step exceeded the threshold, and
      // robust factors whose weight moved.
      const bool more = applyRelinearization(result.stats) | applyReweighting(result.stats);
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
      // 3-4. Detach the affected top of the tree and re-eliminate it.
      const auto t_elim = Clock::now();
      if (auto failure = reeliminate(result.stats)) {
        if (it == 0) return failure;
        rollbackIteration();
        break;
      }
      result.stats.eliminate_us += microsecondsSince(t_elim);
      // 5. Back-substitute, wildfire-limited.
      const auto t_bs = Clock::now();
      backSubstitute(result.stats);
      result.stats.backsubstitute_us += microsecondsSince(t_bs);
      ++result.stats.iterations;
      ++pass_;
      journal_.thetas.clear();
      journal_.factors.clear();
    }

    if (newest_var >= 0) {
      result.newest = vars_[newest_var].key;
      result.newest_estimate = estimateOf(newest_var);
      result.newest_covariance = covarianceOf(newest_var);
    }
    if (std::isfinite(newest_time)) newest_time_ = std::max(newest_time_, newest_time);
    // Marginalization cannot fail in a way that needs rollback: the new state
    // is committed from here on.
    const auto t_marg = Clock::now();
    marginalize(result);
    result.stats.marginalize_us = microsecondsSince(t_marg);
    return std::nullopt;
  }

  int addFactor(const FactorPtr& f) {
    const int fi = factors_.acquire();
    FactorSlot& s = factors_[fi];
    s.factor = f;
    s.linear = f->isLinear() ? dynamic_cast<const LinearFactor*>(f.get()) : nullptr;
    s.id = next_factor_id_++;
    s.dirty = true;
    s.clique = -1;
    s.weight = 1;
    s.total_dim = 0;
    for (Key k : f->keys()) {
      const int v = find(k);
      s.vars.push_back(v);
      s.offsets.push_back(s.total_dim);
      s.total_dim += vars_[v].type.dim;
      vars_[v].factors.push_back(fi);
      vars_[v].mark_stamp = pass_;
    }
    const int m = f->residualDim();
    s.residual.resize(m);
    s.residual_at_estimate.resize(m);
    if (!s.linear) {
      s.jacobian.resize(m, s.total_dim);
      s.jacobian_blocks.resize(s.vars.size());
      for (std::size_t i = 0; i < s.vars.size(); ++i) s.jacobian_blocks[i].resize(m, vars_[s.vars[i]].type.dim);
    }
    factor_by_id_[s.id] = fi;
    unassigned_.push_back(fi);
    return fi;
  }

  void removeFactor(int fi) {
    FactorSlot& s = factors_[fi];
    for (int v : s.vars) {
      auto& list = vars_[v].factors;
      auto it = std::find(list.begin(), list.end(), fi);
      if (it != list.end()) {
        *it = list.back();
        list.pop_back();
      }
    }
    factor_by_id_.erase(s.id);
    factors_.release(fi);
  }

  void markFactorVariables(int fi) {
    for (int v : factors_[fi].vars) vars_[v].mark_stamp = pass_;
  }

  void journalFactor(int fi) {
    const FactorSlot& s = factors_[fi];
    Journal::FactorChange& c = journal_.factors.add();
    c.factor = fi;
    c.A = s.A;
    c.b = s.b;
    c.weight = s.weight;
    c.dirty = s.dirty;
  }

  bool applyRelinearization(UpdateStats& stats) {
    if (relin_queue_.empty()) return false;
    std::vector<int> queue;
    queue.swap(relin_queue_);
    // How far past its threshold a variable moved (> 1: relinearize).
    auto magnitude = [&](int v) { return exceedance(vars_[v]); };
    std::vector<int> take;
    for (int v : queue) {
      if (!vars_[v].alive || !vars_[v].relin_queued) continue;
      vars_[v].relin_queued = false;
      if (magnitude(v) > 1.0) take.push_back(v);
    }
    if (options_.max_relinearized_variables > 0 &&
        static_cast<int>(take.size()) > options_.max_relinearized_variables) {
      std::nth_element(take.begin(), take.begin() + options_.max_relinearized_variables, take.end(),
                       [&](int a, int b) { return magnitude(a) > magnitude(b); });
      for (std::size_t i = options_.max_relinearized_variables; i < take.size(); ++i) {
        vars_[take[i]].relin_queued = true;  // wait for a later update
        relin_queue_.push_back(take[i]);
      }
      take.resize(options_.max_relinearized_variables);
    }
    for (int v : take) {
      Variable& x = vars_[v];
      Journal::ThetaChange& c = journal_.thetas.add();
      c.var = v;
      c.theta = x.theta;
      c.delta = x.delta;
      c.queued = false;
      moved_.resize(x.type.ambientDim());
      manifold::retract(x.type, x.theta.data(), x.delta.data(), moved_.data());
      x.theta = moved_;
      x.delta.setZero();
      x.delta_sent.setConstant(kUnknownDelta);  // a new tangent space
      x.mark_stamp = pass_;
      for (int fi : x.factors) {
        if (!factors_[fi].dirty) {
          journalFactor(fi);
          factors_[fi].dirty = true;
        }
        markFactorVariables(fi);
      }
      ++stats.variables_relinearized;
    }
    return !take.empty();
  }

  static double exceedance(const Variable& x) {
    return (x.delta.cwiseAbs().array() / x.relin_threshold.array()).maxCoeff();
  }

  bool applyReweighting(UpdateStats& stats) {
    if (reweight_queue_.empty()) return false;
    std::vector<int> queue;
    queue.swap(reweight_queue_);
    bool any = false;
    for (int fi : queue) {
      if (!factors_[fi].alive || !factors_[fi].reweight_queued) continue;
      factors_[fi].reweight_queued = false;
      if (!factors_[fi].dirty) {
        journalFactor(fi);
        factors_[fi].dirty = true;
      }
      markFactorVariables(fi);
      ++stats.factors_reweighted;
      any = true;
    }
    return any;
  }

  // Fills A and b of every dirty factor at θ (the kernel weight at the
  // current estimate θ ⊕ δ, which is what IRLS needs).
  std::optional<Failure> linearizeDirty(UpdateStats& stats) {
    // Only factors touching marked variables can be dirty; collect them
    // from the marked variables to avoid walking the whole factor list.
    for (int fi : dirtyFactors()) {
      if (auto failure = linearize(fi)) return failure;
      ++stats.factors_relinearized;
    }
    return std::nullopt;
  }

  std::vector<int> dirtyFactors() {
    std::vector<int> out;
    ++scratch_stamp_;
    auto consider = [&](int fi) {
      FactorSlot& s = factors_[fi];
      if (s.dirty && s.stamp != scratch_stamp_) {
        s.stamp = scratch_stamp_;
        out.push_back(fi);
      }
    };
    for (int fi : unassigned_) consider(fi);
    for (const auto& t : journal_.factors) consider(t.factor);
    return out;
  }

  std::optional<Failure> linearize(int fi) {
    FactorSlot& s = factors_[fi];
    if (s.linear) {
      // ½δᵀHδ − gᵀδ around θ_lin, re-expressed around θ: H stays, g moves.
      const LinearFactor& lf = *s.linear;
      x_ptrs_.clear();
      for (int v : s.vars) x_ptrs_.push_back(vars_[v].theta.data());
      s.A = lf.information();
      s.b = lf.informationVector() - lf.information() * lf.delta(x_ptrs_);
      s.weight = 1;
      s.dirty = false;
      return std::nullopt;
    }
    x_ptrs_.clear();
    for (std::size_t i = 0; i < s.vars.size(); ++i) {
      x_ptrs_.push_back(vars_[s.vars[i]].theta.data());
      s.jacobian_blocks[i].setZero();
    }
    s.residual.setZero();
    if (!s.factor->whitened(x_ptrs_, s.residual, s.jacobian_blocks) || !s.residual.allFinite())
      return nonFinite(fi, "residual");
    for (const auto& J : s.jacobian_blocks)
      if (!J.allFinite()) return nonFinite(fi, "Jacobian");
    double w = 1;
    if (const RobustKernel* kernel = s.factor->kernel()) {
      double e = kernelArgument(*kernel, s.residual);
      if (!kernel->hasConstantWeight() && anyDelta(s)) {
        const Eigen::VectorXd* at_estimate = whitenedAtEstimate(s);
        if (!at_estimate) return nonFinite(fi, "residual");
        e = kernelArgument(*kernel, *at_estimate);
      }
      w = kernel->weight(e);
      if (!std::isfinite(w) || w < 0) return nonFinite(fi, "kernel weight");
    }
    for (std::size_t i = 0; i < s.vars.size(); ++i)
      s.jacobian.middleCols(s.offsets[i], s.jacobian_blocks[i].cols()) = s.jacobian_blocks[i];
    s.A.resize(s.total_dim, s.total_dim);
    s.b.resize(s.total_dim);
    if (s.jacobian.rows() == 1) {
      // One row (a pseudorange): an outer product, without the general
      // matrix product's set-up and workspace.
      const auto j = s.jacobian.row(0);
      s.A.noalias() = w * (j.transpose() * j);  // w·(j_i·j_k): exactly symmetric
      s.b.noalias() = (-w * s.residual[0]) * j.transpose();
    } else {
      s.A.noalias() = w * (s.jacobian.transpose() * s.jacobian);
      s.b.noalias() = -w * (s.jacobian.transpose() * s.residual);
    }
    s.weight = w;
    s.dirty = false;
    return std::nullopt;
  }

  Failure nonFinite(int fi, const char* what) const {
    std::vector<Key> keys(factors_[fi].factor->keys());
    std::string names;
    for (Key k : keys) names += (names.empty() ? "" : ", ") + keyToString(k);
    return Failure{UpdateStatus::kNonFinite,
                   std::string("factor on ") + names + ": " + what +
                       " is not finite; the factor was refused and the smoother is unchanged",
                   keys};
  }

  // The time of a factor's newest non-static variable (-inf for statics only).
  double newestTime(const FactorSlot& s) const {
    double t = -std::numeric_limits<double>::infinity();
    for (int v : s.vars)
      if (!vars_[v].is_static) t = std::max(t, vars_[v].time);
    return t;
  }

  bool anyDelta(const FactorSlot& s) const {
    for (int v : s.vars)
      if (!vars_[v].delta.isZero(0.0)) return true;
    return false;
  }

  // The factor's whitened residual at the current estimate (in its slot's
  // scratch), or null when it is not finite.
  const Eigen::VectorXd* whitenedAtEstimate(const FactorSlot& s) {
    std::size_t n = 0;
    for (int v : s.vars) n += static_cast<std::size_t>(vars_[v].type.ambientDim());
    if (estimate_values_.size() < n) estimate_values_.resize(n);
    est_ptrs_.clear();
    double* out = estimate_values_.data();
    for (int v : s.vars) {
      const Variable& x = vars_[v];
      manifold::retract(x.type, x.theta.data(), x.delta.data(), out);
      est_ptrs_.push_back(out);
      out += x.type.ambientDim();
    }
    Eigen::VectorXd& e = s.residual_at_estimate;
    e.setZero();
    return s.factor->whitened(est_ptrs_, e, {}) && e.allFinite() ? &e : nullptr;
  }

  bool stateAtEstimate(int fi, FactorState& state) const {
    auto* self = const_cast<BayesTreeSmoother*>(this);  // scratch buffers only
    const FactorSlot& s = factors_[fi];
    const Eigen::VectorXd* at_estimate = self->whitenedAtEstimate(s);
    if (!at_estimate) return false;
    const Eigen::VectorXd& e = *at_estimate;
    state.whitened_norm = e.norm();
    if (e.size() == 1) state.whitened_value = e[0];
    state.weight = s.factor->kernel() ? s.factor->kernel()->weight(kernelArgument(*s.factor->kernel(), e)) : 1.0;
    return true;
  }

  // --------------------------------------------------------- elimination
  struct Staged {
    std::vector<int> detached;  // old cliques replaced
    std::vector<int> created;   // new cliques, children before parents
    std::vector<int> orphans;
    std::vector<int> vars;      // the re-eliminated variables (T)
    std::vector<int> roots;
  };

  std::optional<Failure> reeliminate(UpdateStats& stats) {
    Staged st;
    collectDetached(st);
    if (st.vars.empty()) return std::nullopt;
    if (auto failure = eliminate(st, stats)) {
      for (int c : st.created) cliques_.release(c);
      return failure;
    }
    commit(st);
    stats.cliques_reeliminated += static_cast<int>(st.created.size());
    return std::nullopt;
  }

  // The marked variables' cliques and every clique on their paths to the
  // root, plus the new variables (no clique yet).
  void collectDetached(Staged& st) {
    ++scratch_stamp_;
    auto addVar = [&](int v) {
      if (vars_[v].queued_stamp == scratch_stamp_) return;
      vars_[v].queued_stamp = scratch_stamp_;
      st.vars.push_back(v);
    };
    auto detachPath = [&](int c) {
      while (c >= 0 && cliques_[c].stamp != pass_) {
        cliques_[c].stamp = pass_;
        st.detached.push_back(c);
        for (int v : cliques_[c].frontals) addVar(v);
        c = cliques_[c].parent;
      }
    };
    for (int v : markedVariables()) {
      if (vars_[v].clique < 0)
        addVar(v);
      else
        detachPath(vars_[v].clique);
    }
    for (int c : st.detached)
      for (int child : cliques_[c].children)
        if (cliques_[child].stamp != pass_) st.orphans.push_back(child);
  }

  // Marked variables are found through what marks them: new variables, the
  // variables of dirty factors (new, relinearized, reweighted).
  std::vector<int> markedVariables() {
    std::vector<int> out;
    ++scratch_stamp_;
    auto take = [&](int v) {
      if (vars_[v].mark_stamp == pass_ && vars_[v].seen_stamp != scratch_stamp_) {
        vars_[v].seen_stamp = scratch_stamp_;
        out.push_back(v);
      }
    };
    for (int v : journal_.added_vars)
      if (vars_[v].alive) take(v);
    for (int fi : unassigned_)
      for (int v : factors_[fi].vars) take(v);
    for (const auto& t : journal_.thetas) take(t.var);
    for (const auto& t : journal_.factors)
      for (int v : factors_[t.factor].vars) take(v);
    for (int v : extra_marked_) take(v);
    return out;
  }

  std::optional<Failure> eliminate(Staged& st, UpdateStats& stats) {
    const int m = static_cast<int>(st.vars.size());
    for (int i = 0; i < m; ++i) vars_[st.vars[i]].local = i;

    // Factors to eliminate: those assigned to detached cliques, plus new ones.
    gathered_.clear();
    for (int c : st.detached)
      for (int fi : cliques_[c].factors) gathered_.push_back(fi);
    for (int fi : unassigned_) gathered_.push_back(fi);

    // Scratch containers are members so that their memory is reused.
    auto& structures = structures_;
    resizeNested(structures, gathered_.size() + st.orphans.size());
    std::size_t row = 0;
    for (int fi : gathered_) {
      for (int v : factors_[fi].vars) structures[row].push_back(vars_[v].local);
      ++row;
    }
    for (int o : st.orphans) {
      for (int v : cliques_[o].separator) structures[row].push_back(vars_[v].local);
      ++row;
    }

    // Constrained ordering: by time, statics just before the newest epoch.
    std::vector<double> times;
    double newest = -std::numeric_limits<double>::infinity();
    for (int v : st.vars)
      if (!vars_[v].is_static) newest = std::max(newest, vars_[v].time);
    for (int v : st.vars)
      if (!vars_[v].is_static) times.push_back(vars_[v].time);
    std::sort(times.begin(), times.end());
    times.erase(std::unique(times.begin(), times.end()), times.end());
    // Group 2·rank for an epoch, statics one below the newest epoch's group.
    (void)newest;
    std::vector<int> groups(m);
    const int ntimes = static_cast<int>(times.size());
    for (int i = 0; i < m; ++i) {
      const Variable& x = vars_[st.vars[i]];
      if (x.is_static) {
        groups[i] = 2 * (ntimes - 1) - 1;
      } else {
        const auto rank = std::lower_bound(times.begin(), times.end(), x.time) - times.begin();
        groups[i] = 2 * static_cast<int>(rank);
      }
    }
    const std::vector<int> order = detail::constrainedOrdering(m, structures, groups);
    std::vector<int> position(m);
    for (int k = 0; k < m; ++k) position[order[k]] = k;

    // Symbolic elimination: separators and elimination-tree parents.
    auto& adjacency = adjacency_;
    resizeNested(adjacency, m);
    for (const auto& s : structures)
      for (int a : s)
        for (int b : s)
          if (position[b] > position[a]) adjacency[a].push_back(position[b]);
    auto& sep = separators_;  // by position, holds positions
    resizeNested(sep, m);
    for (int k = 0; k < m; ++k) {
      auto& adj = adjacency[order[k]];
      std::sort(adj.begin(), adj.end());
      adj.erase(std::unique(adj.begin(), adj.end()), adj.end());
      mergeInto(sep[k], adj);
      if (!sep[k].empty()) {
        const int p = sep[k].front();
        std::vector<int> rest(sep[k].begin() + 1, sep[k].end());
        mergeInto(sep[p], rest);
      }
    }

    // Cliques, from the root down: a variable joins its parent's clique when
    // it has the same time and its separator is the parent plus the parent's
    // separator (a supernode), so that every clique holds one epoch.
    std::vector<int> clique_of(m, -1);
    std::vector<int> first_of_clique;  // position of the earliest frontal
    for (int k = m - 1; k >= 0; --k) {
      const int v = st.vars[order[k]];
      int c = -1;
      if (!sep[k].empty()) {
        const int p = sep[k].front();
        const int pc = clique_of[p];
        const Variable& pv = vars_[st.vars[order[p]]];
        const bool same_time = pv.is_static == vars_[v].is_static && pv.time == vars_[v].time;
        if (same_time && cliques_[pc].frontals.front() == st.vars[order[p]] &&
            sep[k].size() == sep[p].size() + 1 &&
            std::equal(sep[p].begin(), sep[p].end(), sep[k].begin() + 1))
          c = pc;
      }
      if (c < 0) {
        c = cliques_.acquire();
        Clique& q = cliques_[c];
        q.stamp = pass_;
        st.created.push_back(c);
        q.separator.clear();
        for (int s : sep[k]) q.separator.push_back(st.vars[order[s]]);
        q.parent = sep[k].empty() ? -1 : clique_of[sep[k].front()];
      }
      cliques_[c].frontals.insert(cliques_[c].frontals.begin(), v);
      clique_of[k] = c;
    }
    // Created in root-first order; eliminate children first.
    std::reverse(st.created.begin(), st.created.end());

    // Elimination positions: after everything that exists (orphans come first).
    pending_order_.resize(m);
    for (int k = 0; k < m; ++k) pending_order_[order[k]] = order_counter_ + 1 + k;

    // Assign factors to the clique of their first-eliminated variable.
    for (int c : st.created) cliques_[c].factors.clear();
    for (int fi : gathered_) {
      int best = -1;
      std::uint64_t best_order = std::numeric_limits<std::uint64_t>::max();
      for (int v : factors_[fi].vars) {
        const std::uint64_t o = pending_order_[vars_[v].local];
        if (o < best_order) {
          best_order = o;
          best = vars_[v].local;
        }
      }
      cliques_[clique_of[position[best]]].factors.push_back(fi);
    }
    // Children of each new clique: new cliques and orphans.
    for (int c : st.created) cliques_[c].children.clear();
    for (int c : st.created)
      if (cliques_[c].parent >= 0) cliques_[cliques_[c].parent].children.push_back(c);
    orphan_parent_.assign(st.orphans.size(), -1);
    for (std::size_t i = 0; i < st.orphans.size(); ++i) {
      int best = -1;
      for (int v : cliques_[st.orphans[i]].separator) {
        const int k = position[vars_[v].local];
        if (best < 0 || k < best) best = k;
      }
      const int pc = clique_of[best];
      orphan_parent_[i] = pc;
      cliques_[pc].children.push_back(st.orphans[i]);
    }
    for (int c : st.created)
      if (cliques_[c].parent < 0) st.roots.push_back(c);

    // Numeric elimination, children before parents.
    for (int c : st.created)
      if (auto failure = eliminateClique(c, stats)) return failure;
    return std::nullopt;
  }

  // Dense partial Cholesky of one clique: gather its factors and its
  // children's caches into H, g over [frontals, separator]; factor the frontal
  // block; pass the Schur complement up.
  std::optional<Failure> eliminateClique(int c, UpdateStats& stats) {
    Clique& q = cliques_[c];
    int n = 0;
    for (int v : q.frontals) {
      vars_[v].local = n;
      n += vars_[v].type.dim;
    }
    q.frontal_dim = n;
    for (int v : q.separator) {
      vars_[v].local = n;
      n += vars_[v].type.dim;
    }
    q.sep_dim = n - q.frontal_dim;
    H_.setZero(n, n);
    g_.setZero(n);
    for (int fi : q.factors) {
      const FactorSlot& s = factors_[fi];
      for (std::size_t i = 0; i < s.vars.size(); ++i) {
        const int oi = vars_[s.vars[i]].local, di = vars_[s.vars[i]].type.dim;
        g_.segment(oi, di) += s.b.segment(s.offsets[i], di);
        for (std::size_t j = 0; j < s.vars.size(); ++j) {
          const int oj = vars_[s.vars[j]].local, dj = vars_[s.vars[j]].type.dim;
          H_.block(oi, oj, di, dj) += s.A.block(s.offsets[i], s.offsets[j], di, dj);
        }
      }
    }
    for (int child : q.children) {
      const Clique& k = cliques_[child];
      int oi_child = 0;
      for (int vi : k.separator) {
        const int di = vars_[vi].type.dim, oi = vars_[vi].local;
        g_.segment(oi, di) += k.cache_g.segment(oi_child, di);
        int oj_child = 0;
        for (int vj : k.separator) {
          const int dj = vars_[vj].type.dim;
          H_.block(oi, vars_[vj].local, di, dj) += k.cache_H.block(oi_child, oj_child, di, dj);
          oj_child += dj;
        }
        oi_child += di;
      }
    }

    const int nf = q.frontal_dim, ns = q.sep_dim;
    const double max_diag = std::max(H_.diagonal().head(nf).cwiseAbs().maxCoeff(), 1e-300);
    Hff_ = H_.topLeftCorner(nf, nf);
    bool ok = factorPD(q.R, max_diag);
    if (!ok) {
      if (options_.degeneracy_policy != DegeneracyPolicy::kDamping || !H_.allFinite())
        return rankDeficient(q);
      const double lambda = options_.damping * std::max(1.0, max_diag);
      Hff_.diagonal().array() += lambda;
      H_.topLeftCorner(nf, nf) = Hff_;
      ok = factorPD(q.R, max_diag);
      if (!ok) return rankDeficient(q);
      stats.damped = true;
    }
    const auto L = q.R.transpose().triangularView<Eigen::Lower>();
    q.d = g_.head(nf);
    L.solveInPlace(q.d);
    if (ns == 0) {  // a root: nothing to pass up (and no empty-matrix algebra)
      q.S.resize(nf, 0);
      q.cache_H.resize(0, 0);
      q.cache_g.resize(0);
      return std::nullopt;
    }
    q.S = H_.topRightCorner(nf, ns);
    L.solveInPlace(q.S);
    q.cache_H = H_.bottomRightCorner(ns, ns);
    q.cache_H.noalias() -= q.S.transpose() * q.S;
    q.cache_g = g_.tail(ns);
    q.cache_g.noalias() -= q.S.transpose() * q.d;
    return std::nullopt;
  }

  // R = chol(Hff_)ᵀ (upper); false when a pivot is not positive enough.
  // The frontal sizes of the GNSS problems (one epoch: 1 to 9) go through
  // fixed-size Eigen types, which unroll; others through dynamic ones.
  bool factorPD(Eigen::MatrixXd& R, double max_diag) const {
    bool ok = false;
    switch (Hff_.rows()) {
      case 1: ok = choleskyUpper<1>(R); break;
      case 2: ok = choleskyUpper<2>(R); break;
      case 3: ok = choleskyUpper<3>(R); break;
      case 4: ok = choleskyUpper<4>(R); break;
      case 5: ok = choleskyUpper<5>(R); break;
      case 6: ok = choleskyUpper<6>(R); break;
      case 7: ok = choleskyUpper<7>(R); break;
      case 8: ok = choleskyUpper<8>(R); break;
      case 9: ok = choleskyUpper<9>(R); break;
      default: ok = choleskyUpper<Eigen::Dynamic>(R); break;
    }
    if (!ok) return false;
    for (int i = 0; i < R.rows(); ++i) {
      const double p = R(i, i);
      if (!std::isfinite(p) || p * p <= options_.rank_tolerance * max_diag) return false;
    }
    return true;
  }

  template <int N>
  bool choleskyUpper(Eigen::MatrixXd& R) const {
    using M = Eigen::Matrix<double, N, N>;
    const M A = Hff_;
    const Eigen::LLT<M> llt(A);
    if (llt.info() != Eigen::Success) return false;
    R = llt.matrixU();
    return true;
  }

  Failure rankDeficient(const Clique& q) {
    // Name the variables whose own information block is singular; if each
    // alone is fine, the clique's frontals together are the culprit.
    std::vector<Key> keys;
    for (int v : q.frontals) {
      const int o = vars_[v].local, d = vars_[v].type.dim;
      Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(Hff_.block(o, o, d, d));
      const double top = std::max(es.eigenvalues().cwiseAbs().maxCoeff(), 1e-300);
      if (!(es.eigenvalues().minCoeff() > options_.rank_tolerance * top) ||
          !Hff_.block(o, o, d, d).allFinite())
        keys.push_back(vars_[v].key);
    }
    if (keys.empty())
      for (int v : q.frontals) keys.push_back(vars_[v].key);
    std::string names;
    for (Key k : keys) names += (names.empty() ? "" : ", ") + keyToString(k);
    return Failure{UpdateStatus::kRankDeficient,
                   "the system is singular at " + names +
                       ": too few measurements and no prior constrain it. Add a prior or more "
                       "measurements, or choose DegeneracyPolicy::kDamping; the smoother is "
                       "unchanged",
                   keys};
  }

  void commit(Staged& st) {
    for (int c : st.detached) cliques_.release(c);
    for (std::size_t i = 0; i < st.orphans.size(); ++i)
      cliques_[st.orphans[i]].parent = orphan_parent_[i];
    for (std::size_t i = 0; i < st.vars.size(); ++i) vars_[st.vars[i]].order = pending_order_[i];
    for (int c : st.created) {
      for (int v : cliques_[c].frontals) vars_[v].clique = c;
      for (int fi : cliques_[c].factors) factors_[fi].clique = c;
    }
    order_counter_ += st.vars.size() + 1;
    // Roots: drop the detached ones, add the new ones.
    roots_.erase(std::remove_if(roots_.begin(), roots_.end(),
                                [&](int c) { return !cliques_[c].alive || cliques_[c].parent >= 0; }),
                 roots_.end());
    for (int r : st.roots) roots_.push_back(r);
    unassigned_.clear();
    extra_marked_.clear();
  }

  // ---------------------------------------------------- back-substitution
  void backSubstitute(UpdateStats& stats) {
    const std::uint64_t stamp = ++scratch_stamp_;
    const double wildfire = options_.wildfire_threshold;
    std::vector<int> stack(roots_.begin(), roots_.end());
    ++scratch_stamp_;
    const std::uint64_t checked = scratch_stamp_;
    while (!stack.empty()) {
      const int c = stack.back();
      stack.pop_back();
      Clique& q = cliques_[c];
      bool recompute = q.stamp == pass_;
      if (!recompute)
        for (int v : q.separator)
          if (vars_[v].changed_stamp == stamp) {
            recompute = true;
            break;
          }
      if (!recompute) continue;
      ++stats.cliques_backsubstituted;
      // A slice of one buffer: clique sizes alternate, and resizing a vector
      // to each would allocate once a clique.
      if (rhs_.size() < q.frontal_dim) rhs_.resize(std::max<Eigen::Index>(q.frontal_dim, 2 * rhs_.size()));
      auto rhs = rhs_.head(q.frontal_dim);
      rhs = q.d;
      int o = 0;
      for (int v : q.separator) {
        const int dv = vars_[v].type.dim;
        rhs.noalias() -= q.S.middleCols(o, dv) * vars_[v].delta;
        o += dv;
      }
      solveUpper(q.R, rhs);
      o = 0;
      for (int v : q.frontals) {
        Variable& x = vars_[v];
        const int dv = x.type.dim;
        x.delta = rhs.segment(o, dv);
        o += dv;
        // wildfire_threshold <= 0 solves the whole window every update. The
        // test is written so that an unknown (infinite) delta_sent counts.
        const bool changed =
            wildfire <= 0 || !((x.delta - x.delta_sent).cwiseAbs().array() <= x.wildfire.array()).all();
        if (changed) {
          x.changed_stamp = stamp;
          x.delta_sent = x.delta;
        }
        if (changed || q.stamp == pass_) afterDeltaChange(v, checked, stats);
      }
      for (int child : q.children) stack.push_back(child);
    }
  }

  // R x = rhs in place; the frontal sizes of one epoch (1 to 9) through
  // fixed-size types, which unroll (the dynamic solve costs several times more).
  template <int N>
  static void solveUpperFixed(const Eigen::MatrixXd& R, double* x) {
    const Eigen::Map<const Eigen::Matrix<double, N, N>> Rm(R.data());
    Eigen::Map<Eigen::Matrix<double, N, 1>> xm(x);
    Rm.template triangularView<Eigen::Upper>().solveInPlace(xm);
  }
  template <class Vector>
  static void solveUpper(const Eigen::MatrixXd& R, Vector&& x) {
    switch (R.rows()) {
      case 1: x[0] /= R(0, 0); break;
      case 2: solveUpperFixed<2>(R, x.data()); break;
      case 3: solveUpperFixed<3>(R, x.data()); break;
      case 4: solveUpperFixed<4>(R, x.data()); break;
      case 5: solveUpperFixed<5>(R, x.data()); break;
      case 6: solveUpperFixed<6>(R, x.data()); break;
      case 7: solveUpperFixed<7>(R, x.data()); break;
      case 8: solveUpperFixed<8>(R, x.data()); break;
      case 9: solveUpperFixed<9>(R, x.data()); break;
      default: R.triangularView<Eigen::Upper>().solveInPlace(x); break;
    }
  }

  // Queue the variable for relinearization and its robust factors for
  // re-weighting when they moved far enough.
  void afterDeltaChange(int v, std::uint64_t checked, UpdateStats& stats) {
    Variable& x = vars_[v];
    const double horizon = options_.relinearize_horizon > 0 ? update_newest_time_ - options_.relinearize_horizon
                                                            : -std::numeric_limits<double>::infinity();
    if (!x.is_static && x.time < horizon) return;  // frozen until it leaves the window
    if (!x.relin_queued && exceedance(x) > 1.0) {
      x.relin_queued = true;
      relin_queue_.push_back(v);
    }
    for (int fi : x.factors) {
      FactorSlot& s = factors_[fi];
      if (s.linear || !s.factor->kernel() || s.factor->kernel()->hasConstantWeight() || s.reweight_queued ||
          s.stamp == checked)
        continue;
      s.stamp = checked;
      if (newestTime(s) < horizon) continue;
      ++stats.weights_checked;
      // The residual at the estimate to first order from the factor's last
      // linearization: a trigger only (a re-weighted factor is relinearized
      // exactly), and the relinearization thresholds bound what it leaves
      // out; evaluating the factor itself here cost as much as the rest of
      // the update.
      Eigen::VectorXd& e = s.residual_at_estimate;
      if (s.residual.size() == 1) {  // a pseudorange: dot products, not the general product's set-up
        double r = s.residual[0];
        for (std::size_t i = 0; i < s.vars.size(); ++i) r += s.jacobian_blocks[i].row(0).dot(vars_[s.vars[i]].delta);
        e.resize(1);
        e[0] = r;
      } else {
        e = s.residual;
        for (std::size_t i = 0; i < s.vars.size(); ++i) e.noalias() += s.jacobian_blocks[i] * vars_[s.vars[i]].delta;
      }
      const double w = s.factor->kernel()->weight(kernelArgument(*s.factor->kernel(), e));
      if (std::isfinite(w) && std::abs(w - s.weight) > options_.reweight_threshold) {
        s.reweight_queued = true;
        reweight_queue_.push_back(fi);
      }
    }
  }

  // ------------------------------------------------------- covariances
  // Marginal covariance of a variable: from the root clique down the path,
  // Σ_F = R⁻¹R⁻ᵀ + (R⁻¹S) Σ_S (R⁻¹S)ᵀ. The newest variable sits in a root,
  // so its covariance costs one small triangular inverse.
  Eigen::MatrixXd covarianceOf(int v) const {
    std::vector<int> path;
    for (int c = vars_[v].clique; c >= 0; c = cliques_[c].parent) path.push_back(c);
    // Joint covariance of the current clique's [frontals, separator].
    std::vector<int> joint_vars;
    Eigen::MatrixXd joint;
    for (auto it = path.rbegin(); it != path.rend(); ++it) {
      const Clique& q = cliques_[*it];
      const int nf = q.frontal_dim, ns = q.sep_dim;
      const Eigen::MatrixXd Rinv =
          q.R.triangularView<Eigen::Upper>().solve(Eigen::MatrixXd::Identity(nf, nf));
      Eigen::MatrixXd Sigma_S(ns, ns);
      if (ns > 0) {
        // Pick the separator's block out of the parent's joint covariance.
        std::vector<std::pair<int, int>> where;  // offset in joint, dim
        for (int sv : q.separator) {
          int o = 0;
          for (int jv : joint_vars) {
            if (jv == sv) break;
            o += vars_[jv].type.dim;
          }
          where.push_back({o, vars_[sv].type.dim});
        }
        int oi = 0;
        for (auto [ai, di] : where) {
          int oj = 0;
          for (auto [aj, dj] : where) {
            Sigma_S.block(oi, oj, di, dj) = joint.block(ai, aj, di, dj);
            oj += dj;
          }
          oi += di;
        }
      }
      Eigen::MatrixXd next(nf + ns, nf + ns);
      if (ns > 0) {
        const Eigen::MatrixXd K = Rinv * q.S;  // δ_F = R⁻¹d − K δ_S
        next.topLeftCorner(nf, nf) = Rinv * Rinv.transpose() + K * Sigma_S * K.transpose();
        next.topRightCorner(nf, ns) = -K * Sigma_S;
        next.bottomLeftCorner(ns, nf) = next.topRightCorner(nf, ns).transpose();
        next.bottomRightCorner(ns, ns) = Sigma_S;
      } else {
        next = Rinv * Rinv.transpose();
      }
      joint.swap(next);
      joint_vars.assign(q.frontals.begin(), q.frontals.end());
      joint_vars.insert(joint_vars.end(), q.separator.begin(), q.separator.end());
    }
    int o = 0;
    for (int jv : joint_vars) {
      if (jv == v) break;
      o += vars_[jv].type.dim;
    }
    const int d = vars_[v].type.dim;
    return joint.block(o, o, d, d);
  }

  // ---------------------------------------------------- marginalization
  void marginalize(UpdateResult& result) {
    if (!std::isfinite(newest_time_)) return;
    const double cutoff = newest_time_ - options_.lag;
    std::vector<int> old;
    for (auto it = by_time_.begin(); it != by_time_.end() && it->first < cutoff; ++it)
      old.push_back(it->second);
    if (old.empty()) return;
    if (!marginalizable(old)) {
      rebuildWholeTree();
      result.stats.full_rebuild = true;
      if (!marginalizable(old)) return;  // keep them; try again next update
    }
    ++scratch_stamp_;
    const std::uint64_t gone = scratch_stamp_;
    std::vector<int> old_cliques;
    for (int v : old) {
      const int c = vars_[v].clique;
      if (cliques_[c].stamp != gone) {
        cliques_[c].stamp = gone;
        old_cliques.push_back(c);
      }
    }
    // The tops of the marginalized region leave their caches behind as
    // linear factors on their separators, assigned to the parent clique: the
    // parent's elimination is unchanged, so nothing is re-eliminated.
    for (int c : old_cliques) {
      Clique& q = cliques_[c];
      if (q.parent >= 0 && cliques_[q.parent].stamp != gone) {
        std::vector<Key> keys;
        std::vector<VariableType> types;
        std::vector<Eigen::VectorXd> lin;
        for (int v : q.separator) {
          keys.push_back(vars_[v].key);
          types.push_back(vars_[v].type);
          lin.push_back(vars_[v].theta);
        }
        auto prior = std::make_shared<LinearFactor>(keys, types, lin, q.cache_H, q.cache_g);
        const int fi = factors_.acquire();
        FactorSlot& s = factors_[fi];
        s.factor = prior;
        s.linear = prior.get();
        s.id = next_factor_id_++;
        s.total_dim = 0;
        for (int v : q.separator) {
          s.vars.push_back(v);
          s.offsets.push_back(s.total_dim);
          s.total_dim += vars_[v].type.dim;
          vars_[v].factors.push_back(fi);
        }
        s.A = q.cache_H;
        s.b = q.cache_g;
        s.dirty = false;
        s.clique = q.parent;
        factor_by_id_[s.id] = fi;
        Clique& parent = cliques_[q.parent];
        parent.factors.push_back(fi);
        parent.children.erase(std::find(parent.children.begin(), parent.children.end(), c));
      } else if (q.parent < 0) {
        roots_.erase(std::remove(roots_.begin(), roots_.end(), c), roots_.end());
      }
    }
    for (int c : old_cliques) {
      for (int fi : cliques_[c].factors) {
        const FactorSlot& s = factors_[fi];
        if (!s.linear) {
          MarginalizedFactor mf;
          mf.id = s.id;
          stateAtEstimate(fi, mf.state);
          result.marginalized_factors.push_back(mf);
        }
        removeFactor(fi);
      }
    }
    for (int v : old) {
      Variable& x = vars_[v];
      result.marginalized_variables.push_back({x.key, x.time, estimateOf(v)});
      by_time_.erase({x.time, v});
      var_by_key_.erase(x.key);
      recently_marginalized_.push_back(x.key);
      if (recently_marginalized_.size() > kRememberMarginalized) recently_marginalized_.pop_front();
      vars_.release(v);
    }
    for (int c : old_cliques) cliques_.release(c);
    result.stats.variables_marginalized = static_cast<int>(old.size());
  }

  // The variables can leave by dropping whole leaf subtrees: every clique
  // holding one holds only such variables, and so do all cliques below it.
  bool marginalizable(const std::vector<int>& old) {
    ++scratch_stamp_;
    const std::uint64_t s = scratch_stamp_;
    for (int v : old) vars_[v].queued_stamp = s;
    for (int v : old) {
      const int c = vars_[v].clique;
      if (c < 0) return false;
      for (int f : cliques_[c].frontals)
        if (vars_[f].queued_stamp != s) return false;
      for (int child : cliques_[c].children)
        for (int f : cliques_[child].frontals)
          if (vars_[f].queued_stamp != s) return false;
    }
    return true;
  }

  // Rare fallback: re-eliminate the whole window with the time-constrained
  // ordering (used when a late factor left an old variable above newer ones).
  void rebuildWholeTree() {
    ++pass_;
    for (int v = 0; v < vars_.capacity(); ++v)
      if (vars_[v].alive) vars_[v].mark_stamp = pass_;
    extra_marked_.clear();
    for (int v = 0; v < vars_.capacity(); ++v)
      if (vars_[v].alive) extra_marked_.push_back(v);
    UpdateStats ignored;
    Journal saved = journal_;
    journal_.reset();
    if (!reeliminate(ignored)) backSubstitute(ignored);
    journal_ = saved;
    extra_marked_.clear();
    ++pass_;
  }

  // --------------------------------------------------------- rollback
  void rollbackIteration() {
    for (auto it = journal_.factors.rbegin(); it != journal_.factors.rend(); ++it) {
      FactorSlot& s = factors_[it->factor];
      s.A = it->A;
      s.b = it->b;
      s.weight = it->weight;
      s.dirty = it->dirty;
    }
    for (auto it = journal_.thetas.rbegin(); it != journal_.thetas.rend(); ++it) {
      vars_[it->var].theta = it->theta;
      vars_[it->var].delta = it->delta;
      vars_[it->var].delta_sent.setConstant(kUnknownDelta);
    }
    journal_.factors.clear();
    journal_.thetas.clear();
  }

  void rollbackAll() {
    rollbackIteration();
    for (int fi : journal_.added_factors)
      if (factors_[fi].alive) removeFactor(fi);
    for (int v : journal_.added_vars) {
      if (!vars_[v].alive) continue;
      by_time_.erase({vars_[v].time, v});
      var_by_key_.erase(vars_[v].key);
      vars_.release(v);
    }
    unassigned_.clear();
    extra_marked_.clear();
    relin_queue_ = journal_.relin_queue;
    reweight_queue_ = journal_.reweight_queue;
    for (int v : relin_queue_)
      if (vars_[v].alive) vars_[v].relin_queued = true;
    for (int fi : reweight_queue_)
      if (factors_[fi].alive) factors_[fi].reweight_queued = true;
    ++pass_;
  }

  void safeRollback() noexcept {
    try {
      rollbackAll();
    } catch (...) {
    }
  }

  // DegeneracyPolicy::kReset: keep the newest epoch's variables (and the
  // statics) with their current marginal as a prior; drop the rest.
  void resetFromNewestMarginal() {
    if (by_time_.empty()) return;
    const double newest = by_time_.rbegin()->first;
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
    clearAll();
    ++pass_;
    for (const NewVariable& nv : survivors) {
      const int v = vars_.acquire();
      Variable& x = vars_[v];
      x.key = nv.key;
      x.type = nv.type;
      x.is_static = nv.is_static;
      x.time = nv.time;
      x.theta = nv.initial;
      x.delta = Eigen::VectorXd::Zero(nv.type.dim);
      x.relin_threshold = nv.relinearize_threshold;
      x.wildfire = nv.wildfire_threshold;
      x.delta_sent = Eigen::VectorXd::Constant(nv.type.dim, kUnknownDelta);
      x.mark_stamp = pass_;
      var_by_key_[nv.key] = v;
      if (!nv.is_static) by_time_.insert({x.time, v});
      extra_marked_.push_back(v);
    }
    for (const auto& p : priors) addFactor(p);
    journal_.reset();
    UpdateStats ignored;
    if (auto failure = linearizeDirty(ignored)) return;
    if (!reeliminate(ignored)) backSubstitute(ignored);
    unassigned_.clear();
    ++pass_;
  }

  void clearAll() {
    vars_.clear();
    factors_.clear();
    cliques_.clear();
    var_by_key_.clear();
    factor_by_id_.clear();
    by_time_.clear();
    roots_.clear();
    unassigned_.clear();
    extra_marked_.clear();
    relin_queue_.clear();
    reweight_queue_.clear();
  }

  static constexpr std::size_t kRememberMarginalized = 4096;

  SmootherOptions options_;
  detail::SlotPool<Variable> vars_;
  detail::SlotPool<FactorSlot> factors_;
  detail::SlotPool<Clique> cliques_;
  std::unordered_map<Key, int> var_by_key_;
  std::unordered_map<FactorId, int> factor_by_id_;
  std::set<std::pair<double, int>> by_time_;
  std::deque<Key> recently_marginalized_;
  std::vector<int> roots_;
  std::vector<int> unassigned_;  // factors added this update, not yet in a clique
  std::vector<int> extra_marked_;
  std::vector<int> relin_queue_;
  std::vector<int> reweight_queue_;
  std::vector<int> gathered_;
  std::vector<int> orphan_parent_;
  std::vector<std::uint64_t> pending_order_;
  Journal journal_;
  FactorId next_factor_id_ = 1;
  std::uint64_t pass_ = 1;
  std::uint64_t scratch_stamp_ = 1;
  std::uint64_t order_counter_ = 0;
  double newest_time_ = -std::numeric_limits<double>::infinity();
  double update_newest_time_ = -std::numeric_limits<double>::infinity();  // including this update's

  // Scratch buffers reused by every update (no allocation once warm).
  std::vector<const double*> x_ptrs_, est_ptrs_;
  Eigen::VectorXd moved_;  // applyRelinearization: the retracted value
  std::vector<double> estimate_values_;  // ambient values, one factor's variables after another
  Eigen::VectorXd rhs_, g_;
  Eigen::MatrixXd H_, Hff_;
  std::vector<std::vector<int>> structures_, adjacency_, separators_;

  static void resizeNested(std::vector<std::vector<int>>& v, std::size_t n) {
    v.resize(n);  // exact size: callers iterate the whole vector
    for (std::size_t i = 0; i < n; ++i) v[i].clear();
  }
};

}  // namespace

std::unique_ptr<Smoother> makeIncrementalSmoother(const SmootherOptions& options) {
  return std::make_unique<BayesTreeSmoother>(options);
}

}  // namespace fixlag
