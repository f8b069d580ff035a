// Barron's general and adaptive robust loss ("A General and Adaptive Robust
// Loss Function", CVPR 2019) as a kernel plug-in, scaled by c² so that
// ρ(e) ≈ e²/2 near 0 like every fixlag kernel. With x = e/c, b = |α − 2|:
//
//   ρ(e) = c² (b/α) ((x²/b + 1)^(α/2) − 1)       w(e) = (x²/b + 1)^(α/2 − 1)
//
// α = 2 is l2, α = 1 pseudo-Huber (Charbonnier), α = 0 Cauchy-like
// c² log(x²/2 + 1), α = −2 Geman-McClure-like, α = −∞ Welsch-like
// c² (1 − exp(−x²/2)). The limits are taken exactly; the general case uses
// expm1/log1p to stay accurate near α = 0 and small e.
#include <cmath>
#include <limits>
#include <stdexcept>

#include "fixlag/plugins/kernel_plugin.hpp"

namespace {

class AdaptiveKernel final : public fixlag::plugin::KernelPlugin {
 public:
  static fixlag::plugin::PluginInfo info() {
    fixlag::plugin::PluginInfo i;
    i.description = "Barron's general adaptive kernel: alpha = 2 l2, 1 pseudo-Huber, 0 Cauchy, -inf Welsch";
    i.parameters = {{"alpha", {1.0}, "shape: 2 quadratic, 1 pseudo-Huber, 0 Cauchy, < 0 redescending, -inf Welsch", false},
                    {"c", {1.0}, "scale (sigma units): the width of the quadratic bowl", false}};
    i.family = FIXLAG_KERNEL_FAMILY_M_ESTIMATOR;
    i.flags = FIXLAG_KERNEL_FLAG_SYMMETRIC | FIXLAG_KERNEL_FLAG_CONVEX;  // at the default alpha = 1
    return i;
  }

  explicit AdaptiveKernel(const fixlag::plugin::Parameters& p) : alpha_(p.scalar("alpha")), c_(p.scalar("c")) {
    if (!(c_ > 0) || !std::isfinite(c_)) throw std::invalid_argument("adaptive: c must be a positive finite number");
    if (std::isnan(alpha_) || alpha_ == std::numeric_limits<double>::infinity())
      throw std::invalid_argument("adaptive: alpha must be a number below +inf (-inf is allowed)");
    if (std::isinf(alpha_)) shape_ = Shape::kWelsch;
    else if (std::abs(alpha_ - 2.0) < 1e-9) shape_ = Shape::kQuadratic;
    else if (std::abs(alpha_) < 1e-9) shape_ = Shape::kLog;
  }

  double rho(double e) const override {
    const double x2 = (e / c_) * (e / c_);
    const double c2 = c_ * c_;
    switch (shape_) {
      case Shape::kQuadratic: return 0.5 * e * e;
      case Shape::kLog: return c2 * std::log1p(0.5 * x2);
      case Shape::kWelsch: return -c2 * std::expm1(-0.5 * x2);
      case Shape::kGeneral: break;
    }
    const double b = std::abs(alpha_ - 2.0);
    return c2 * (b / alpha_) * std::expm1(0.5 * alpha_ * std::log1p(x2 / b));
  }
  double derivative(double e) const override { return e * weight(e); }
  double weight(double e) const override {
    const double x2 = (e / c_) * (e / c_);
    switch (shape_) {
      case Shape::kQuadratic: return 1.0;
      case Shape::kLog: return 1.0 / (1.0 + 0.5 * x2);
      case Shape::kWelsch: return std::exp(-0.5 * x2);
      case Shape::kGeneral: break;
    }
    const double b = std::abs(alpha_ - 2.0);
    return std::exp((0.5 * alpha_ - 1.0) * std::log1p(x2 / b));
  }

 private:
  enum class Shape { kGeneral, kQuadratic, kLog, kWelsch };
  double alpha_;
  double c_;
  Shape shape_ = Shape::kGeneral;
};

}  // namespace

FIXLAG_KERNEL_PLUGIN(AdaptiveKernel, "adaptive")
