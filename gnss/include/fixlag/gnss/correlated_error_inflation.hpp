// Time-correlated pseudorange errors (multipath, weak NLOS): a per-satellite
// test of the innovations' persistence and the variance inflation it implies.
//
// The reported variance of a pseudorange describes its white noise. An
// error that persists for seconds (a multipath episode) is not averaged
// down when the epochs are linked as tightly as an IMU links them: the
// filter then counts the same error many times and its covariance is
// optimistic. Per satellite, the innovations (measured minus predicted
// pseudorange, the epoch's median removed as the common clock error,
// whitened by the reported σ) are averaged with an exponential window of
// time constant τ. Under white noise this average has a known variance v
// (1 at the first epoch, then (1−α)²v + α² with α = Δ/τ), so z² = mean²/v
// is χ²₁. Where z² exceeds the test's threshold the variance is multiplied
// by z²: a bias of b σ held for the window's effective length of ~1/v
// epochs then counts about as one measurement of variance σ² + b²σ²/v per
// epoch would, which is what averaging over 1/v epochs of that bias yields.
#pragma once

#include <unordered_map>
#include <vector>

#include "fixlag/common/status.hpp"

namespace fixlag::gnss {

struct CorrelatedErrorOptions {
  bool enabled = true;
  double time_constant_s = 1.0;  ///< τ of the exponential average, s (> 0)
  double threshold = 6.635;      ///< on z² (χ²₁ 99 %): inflate only beyond it (> 0)
  double max_gap_s = 1.0;        ///< a satellite unseen for longer starts afresh (> 0)
  int min_lines = 4;             ///< fewer predicted lines in an epoch: no test (>= 2)

  /// Ok, or the first figure out of range.
  Status validate() const;
};

class CorrelatedErrorInflation {
 public:
  explicit CorrelatedErrorInflation(CorrelatedErrorOptions options = {}) : options_(options) {}

  /// One epoch: per line its satellite, innovation (m; NaN where there is no
  /// prediction) and reported variance (m²). Returns the factor (>= 1) to
  /// multiply each line's variance by. Lines without a prediction get 1 and
  /// leave their satellite's average as it was.
  const std::vector<double>& update(double time, const std::vector<int>& satellites,
                                    const std::vector<double>& innovations_m,
                                    const std::vector<double>& variances_m2);

  /// Lines whose variance was inflated so far.
  long inflatedLines() const { return inflated_; }

 private:
  struct Track {
    double mean = 0;      // exponential average of whitened, de-meaned innovations
    double variance = 1;  // its variance under white unit noise
    double last_time = 0;
    double age = 0;  // s since the track (re)started
  };
  CorrelatedErrorOptions options_;
  std::unordered_map<int, Track> tracks_;
  std::vector<double> factors_, scratch_, z2_;
  long inflated_ = 0;
};

}  // namespace fixlag::gnss
