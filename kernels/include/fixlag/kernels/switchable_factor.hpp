// Switchable constraints (Sünderhauf & Protzel 2012): each robust factor gets
// its own switch variable s, a 1-D vector variable; the factor's whitened
// residual e is scaled by ψ(s) = clamp(s, 0, 1) and a Gaussian prior
// (γ − s)/σ_Ξ keeps s near γ unless the data disagree. The optimizer thereby
// turns gross outliers off (s → 0) at the price of the prior.
//
// Problem builders: when a kernel's descriptor needsSwitchVariable(), add a
// switch variable (initial value γ) with the factor's epoch time, so it is
// marginalized with the epoch, build the factor without a kernel, and add
// SwitchableFactor(inner, s) and SwitchPriorFactor(s, γ, σ_Ξ) instead of it
// (addSwitchableFactor() does all three for an UpdateRequest).
#pragma once

#include "fixlag/core/factor.hpp"
#include "fixlag/core/smoother.hpp"

namespace fixlag {

struct SwitchParameters {
  double gamma = 1.0;  ///< prior mean of the switch, and its initial value
  double sigma = 1.0;  ///< σ_Ξ, the switch prior's standard deviation
};

/// ψ(s) = clamp(s, 0, 1).
double switchScale(double s);
/// dψ/ds: 1 on [0, 1] (both ends included, so that a switch starting at
/// γ = 1 can move), 0 outside.
double switchScaleDerivative(double s);

/// Keys: the inner factor's keys followed by the switch key. Residual
/// ψ(s)·(W r_inner) with unit noise; analytic Jacobians, including the
/// column ψ'(s)·(W r_inner) for s.
class SwitchableFactor final : public Factor {
 public:
  /// A null or invalid inner factor, an inner factor with a robust kernel
  /// (the switch is the robustness) or a switch key that is already one of
  /// the inner keys make the factor invalid (status()).
  SwitchableFactor(FactorPtr inner, Key switch_key);

  bool evaluate(std::span<const double* const> x, Eigen::Ref<Eigen::VectorXd> residual,
                std::span<Eigen::MatrixXd> jacobians) const override;

  const Factor& inner() const { return *inner_; }
  Key switchKey() const { return keys().back(); }

 private:
  FactorPtr inner_;
};

/// The switch prior: residual s − γ, σ = σ_Ξ (a σ_Ξ that is not positive and
/// finite makes it invalid).
class SwitchPriorFactor final : public Factor {
 public:
  SwitchPriorFactor(Key switch_key, const SwitchParameters& parameters = {});
  bool evaluate(std::span<const double* const> x, Eigen::Ref<Eigen::VectorXd> residual,
                std::span<Eigen::MatrixXd> jacobians) const override;

 private:
  double gamma_;
};

/// Adds a switch variable (initial γ, at `time`), the switchable wrapper of
/// `inner` and the switch prior to `request`.
void addSwitchableFactor(UpdateRequest& request, FactorPtr inner, Key switch_key, double time,
                         const SwitchParameters& parameters = {});

}  // namespace fixlag
