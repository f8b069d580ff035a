// Linearizes the dirty factors at θ into their slots' information form (the
// kernel weight taken at the current estimate, as IRLS needs), and evaluates
// a factor's whitened residual at the estimate θ ⊕ δ. Stops at the first
// factor that is not finite (kNonFinite); undoing the ones linearized before
// it is the journal's job.
#include <cmath>
#include <string>
#include <vector>

#include "bayes_tree_smoother.hpp"
#include "fixlag/core/manifold.hpp"

namespace fixlag::bayes_tree {

// Fills the information form (the slot's A and b) of every dirty factor at θ
// (the kernel weight at the current estimate θ ⊕ δ, which is what IRLS needs).
std::optional<Failure> BayesTreeSmoother::linearizeDirty(UpdateStats& stats) {
  // Only new factors and those journalled this iteration (relinearized or
  // re-weighted) can be dirty; collect them from there to avoid walking the
  // whole factor list.
  for (int fi : dirtyFactors()) {
    if (auto failure = linearize(fi)) return failure;
    ++stats.factors_relinearized;
  }
  return std::nullopt;
}

const std::vector<int>& BayesTreeSmoother::dirtyFactors() {
  std::vector<int>& out = dirty_;
  out.clear();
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

std::optional<Failure> BayesTreeSmoother::linearize(int fi) {
  FactorSlot& s = factors_[fi];
  if (s.linear) {
    // ½δᵀHδ − gᵀδ around θ_lin, re-expressed around θ: H stays, g moves.
    const LinearFactor& lf = *s.linear;
    x_ptrs_.clear();
    for (int v : s.vars) x_ptrs_.push_back(vars_[v].theta.data());
    auto d = linear_delta_.reshape(lf.information().rows());
    lf.deltaInto(x_ptrs_, d);
    s.A = lf.information();
    s.b = lf.informationVector();
    s.b.noalias() -= lf.information() * d;
    touchLinearization(s);
    s.weight = 1;
    s.dirty = false;
    return std::nullopt;
  }
  // A factor dirty only for its weight keeps its evaluation at θ.
  if (!s.evaluated_at_theta) {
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
    for (std::size_t i = 0; i < s.vars.size(); ++i)
      s.jacobian.middleCols(s.offsets[i], s.jacobian_blocks[i].cols()) = s.jacobian_blocks[i];
  }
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
  touchLinearization(s);
  s.weight = w;
  s.dirty = false;
  s.evaluated_at_theta = true;
  return std::nullopt;
}

Failure BayesTreeSmoother::nonFinite(int fi, const char* what) const {
  std::vector<Key> keys(factors_[fi].factor->keys());
  std::string names;
  for (Key k : keys) names += (names.empty() ? "" : ", ") + keyToString(k);
  return Failure{UpdateStatus::kNonFinite,
                 std::string("factor on ") + names + ": " + what +
                     " is not finite; the factor was refused and the smoother is unchanged",
                 keys};
}

bool BayesTreeSmoother::anyDelta(const FactorSlot& s) const {
  for (int v : s.vars)
    if (!vars_[v].delta.isZero(0.0)) return true;
  return false;
}

// The factor's whitened residual at the current estimate (in its slot's
// scratch), or null when it is not finite.
const Eigen::VectorXd* BayesTreeSmoother::whitenedAtEstimate(const FactorSlot& s, bool exact) {
  std::size_t n = 0;
  for (int v : s.vars) n += static_cast<std::size_t>(vars_[v].type.ambientDim());
  if (estimate_values_.size() < n) estimate_values_.resize(n);
  est_ptrs_.clear();
  double* out = estimate_values_.data();
  for (int v : s.vars) {
    const Variable& x = vars_[v];
    manifold::retract(x.type, x.theta.data(), (exact ? exactDelta(v) : x.delta).data(), out);
    est_ptrs_.push_back(out);
    out += x.type.ambientDim();
  }
  Eigen::VectorXd& e = s.residual_at_estimate;
  e.setZero();
  return s.factor->whitened(est_ptrs_, e, {}) && e.allFinite() ? &e : nullptr;
}

bool BayesTreeSmoother::stateAtEstimate(int fi, FactorState& state, bool exact) const {
  auto* self = const_cast<BayesTreeSmoother*>(this);  // scratch buffers only
  const FactorSlot& s = factors_[fi];
  const Eigen::VectorXd* at_estimate = self->whitenedAtEstimate(s, exact);
  if (!at_estimate) return false;
  const Eigen::VectorXd& e = *at_estimate;
  state.whitened_norm = e.norm();
  if (e.size() == 1) state.whitened_value = e[0];
  state.weight = s.factor->kernel() ? s.factor->kernel()->weight(kernelArgument(*s.factor->kernel(), e)) : 1.0;
  return true;
}

}  // namespace fixlag::bayes_tree
