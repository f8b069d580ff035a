// The robust kernel of an error mixture (error_mixture.hpp): the negative
// log-density of the mixture, taken about its mode m next to 0 and scaled so
// that the kernel is e²/2 near 0 (weight(0) = 1, like every other kernel):
//
//   ρ(e) = c·(log p(m) − log p(m + e)),   c = 1 / (−(log p)''(m)).
//
// A late outlier component with a non-zero mean can make log p rise again
// on its side (a second mode); IRLS needs ρ'(e)·e ≥ 0, so ρ is replaced by
// its running maximum outward from 0 there (flat, zero weight, until ρ
// climbs past the value it had at the local maximum). Signed: e < 0 is a
// range longer than predicted.
#pragma once

#include <utility>
#include <vector>

#include "fixlag/core/robust_kernel.hpp"
#include "fixlag/common/status.hpp"
#include "fixlag/kernels/error_mixture.hpp"
#include "fixlag/kernels/kernel_params.hpp"

namespace fixlag {

class MixtureKernel final : public RobustKernel {
 public:
  /// Precondition: mixture.validate() ok (asserted in debug builds).
  explicit MixtureKernel(ErrorMixture mixture);
  double rho(double e) const override;
  double derivative(double e) const override;
  double weight(double e) const override;
  std::string name() const override { return "auto"; }
  bool isSigned() const override { return true; }

  const ErrorMixture& mixture() const { return mixture_; }
  double mode() const { return mode_; }  ///< m
  double scale() const { return scale_; }  ///< c

 private:
  double rawRho(double e) const;
  /// The plateau [a, b] (a < b, in e) holding `e`, if any: its level.
  const std::pair<double, double>* plateauOf(double e, double* level) const;

  ErrorMixture mixture_;
  double mode_ = 0, scale_ = 1, log_p_mode_ = 0;
  std::vector<std::pair<double, double>> plateaus_;  ///< on e < 0, in e, ordered outward
  std::vector<double> levels_;
};

/// The `auto` kernel's defaults (the registry's): inlier, late NLOS with an
/// exponential delay, gross.
inline const std::vector<double> kAutoDefaultWeights{0.7, 0.2, 0.1};
inline const std::vector<double> kAutoDefaultSigmas{1.0, 2.0, 30.0};
inline const std::vector<double> kAutoDefaultMeans{0.0, 0.0, 0.0};
inline const std::vector<double> kAutoDefaultDelays{0.0, 1.0, 0.0};
inline const std::vector<double> kAutoDefaultDofs{0.0, 0.0, 0.0};
inline constexpr double kAutoDefaultEvery = 10;
inline constexpr double kAutoDefaultMinResiduals = 40;
inline constexpr double kAutoDefaultMaxLeverage = 0;
inline constexpr double kAutoDefaultSettle = 0;
inline constexpr double kAutoDefaultPrior = 0;
inline constexpr double kAutoDefaultPriorFade = 0;
inline constexpr double kAutoDefaultMaxWeightRatio = 0;
inline constexpr double kAutoDefaultMinInlierSigma = 0.3;

/// The mixture of an `auto` kernel's parameters (w, s, mu, defaults filled
/// in): fails (invalid argument) when the lists differ in length or the
/// mixture is invalid (ErrorMixture::validate()).
Result<ErrorMixture> autoKernelMixture(const KernelParams& params);
/// The mixture of the defaults above.
ErrorMixture autoDefaultMixture();

}  // namespace fixlag
