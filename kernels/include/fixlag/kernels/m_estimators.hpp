// The M-estimators fixlag ships. Each acts on e = |W r| and is scaled so that
// ρ(e) ≈ e²/2 near 0 (weight(0) = 1), which makes a kernel's parameter read
// in units of the residual's σ. Formulas (Zhang 1997; Agarwal et al. 2013 for
// DCS):
//
//   l2             e²/2                                         w = 1
//   huber  k       e²/2 (|e| ≤ k), k(|e| − k/2)                  w = min(1, k/|e|)
//   cauchy k       (k²/2) log(1 + e²/k²)                         w = 1/(1 + e²/k²)
//   dcs    Φ       e²/2 (e² ≤ Φ), 3Φ/2 − 2Φ²/(Φ + e²)            w = s², s = min(1, 2Φ/(Φ + e²))
//   tukey  c       (c²/6)(1 − (1 − e²/c²)³) (|e| ≤ c), c²/6      w = (1 − e²/c²)² inside, 0 outside
//   geman-mcclure c  (c²/2) e²/(c² + e²)                         w = c⁴/(c² + e²)²
//   welsch c       (c²/2)(1 − exp(−e²/c²))                       w = exp(−e²/c²)
//
// The DCS ρ is the integral of e·s²(e): it is the cost whose IRLS weight is
// exactly the DCS scaling s².
//
// Constructors take valid parameters: each parameter must be positive and
// finite (a precondition, asserted in debug builds; nothing throws). A value
// that comes from a user goes through KernelRegistry::create("huber:k=..."),
// whose factories check it and say what to change.
#pragma once

#include "fixlag/core/robust_kernel.hpp"

namespace fixlag {

/// The default parameters, in σ units: the registry's defaults and every
/// place that uses a kernel "at its default" take them from here. Huber's k
/// and Tukey's c give 95 % efficiency at the Gaussian, Cauchy's k and
/// Welsch's c the same (Zhang 1997).
inline constexpr double kHuberDefaultK = 1.345;
inline constexpr double kCauchyDefaultK = 2.3849;
inline constexpr double kDcsDefaultPhi = 1.0;
inline constexpr double kTukeyDefaultC = 4.6851;
inline constexpr double kGemanMcClureDefaultC = 1.0;
inline constexpr double kWelschDefaultC = 2.9846;

class HuberKernel final : public RobustKernel {
 public:
  explicit HuberKernel(double k = kHuberDefaultK);
  double rho(double e) const override;
  double derivative(double e) const override;
  double weight(double e) const override;
  std::string name() const override { return "huber"; }
  double k() const { return k_; }

 private:
  double k_;
};

class CauchyKernel final : public RobustKernel {
 public:
  explicit CauchyKernel(double k = kCauchyDefaultK);
  double rho(double e) const override;
  double derivative(double e) const override;
  double weight(double e) const override;
  std::string name() const override { return "cauchy"; }

 private:
  double k_;
};

/// Dynamic covariance scaling.
class DcsKernel final : public RobustKernel {
 public:
  explicit DcsKernel(double phi = kDcsDefaultPhi);
  double rho(double e) const override;
  double derivative(double e) const override;
  double weight(double e) const override;
  std::string name() const override { return "dcs"; }
  /// The DCS scaling s = min(1, 2Φ/(Φ + e²)); weight(e) = s².
  double scaling(double e) const;

 private:
  double phi_;
};

/// Tukey's biweight.
class TukeyKernel final : public RobustKernel {
 public:
  explicit TukeyKernel(double c = kTukeyDefaultC);
  double rho(double e) const override;
  double derivative(double e) const override;
  double weight(double e) const override;
  std::string name() const override { return "tukey"; }

 private:
  double c_;
};

class GemanMcClureKernel final : public RobustKernel {
 public:
  explicit GemanMcClureKernel(double c = kGemanMcClureDefaultC);
  double rho(double e) const override;
  double derivative(double e) const override;
  double weight(double e) const override;
  std::string name() const override { return "geman-mcclure"; }

 private:
  double c_;
};

class WelschKernel final : public RobustKernel {
 public:
  explicit WelschKernel(double c = kWelschDefaultC);
  double rho(double e) const override;
  double derivative(double e) const override;
  double weight(double e) const override;
  std::string name() const override { return "welsch"; }

 private:
  double c_;
};

}  // namespace fixlag
