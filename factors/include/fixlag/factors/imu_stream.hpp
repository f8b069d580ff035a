// The IMU samples of a drive as one continuous signal, cut into the
// intervals between epochs for preintegration (ImuPreintegration).
//
// The samples are instantaneous (an `imu` line gives the specific force and
// angular rate at its time stamp), so the signal between two samples is the
// straight line through them, and each piece [a, b] between consecutive
// knots is integrated with the mean of its two end values (second order in
// the sample period; holding each sample for its period instead lags the
// attitude by half a sample). An epoch time that falls between two samples
// is a knot too, so an interval ends exactly at its epoch and the next one
// starts there: the sample period that straddles the epoch is split, and the
// two intervals together integrate the same signal as one would.
//
// Real time: an epoch's samples end at or before its time (the reader gives
// the samples in (t_{k-1}, t_k]). When the newest sample is older than the
// epoch, the signal is held at that sample's value up to the epoch, and that
// held value is pinned as a knot at the epoch, so the next interval starts
// from exactly where this one ended. The simulator's samples fall on the
// epochs, where nothing is held.
//
// Noise: a sample's variances (per-sample, white noise sampled at the
// nominal period T) become density² = var·T; a piece of length h adds
// density²·h to the integrated noise, i.e. ImuPreintegration gets var·T/h.
// A piece that spans a gap (knots more than gap_factor·T apart, or a hold
// longer than that) adds an unknown acceleration and rate of gap_*_sigma
// over the gap on top (Δv σ = gap_accel_sigma × the gap's length), since
// the motion in between was not measured. Pieces longer than T are cut into
// pieces of at most T along the same line.
//
// Faults (push() refuses the sample and says why): a non-finite value, a
// value at or beyond the saturation limits, a time not after the previous
// sample.
#pragma once

#include <Eigen/Core>
#include <deque>

#include "fixlag/factors/imu_noise.hpp"
#include "fixlag/factors/imu_preintegration.hpp"

namespace fixlag {

struct ImuSample {
  double time = 0;                                        ///< s
  Eigen::Vector3d specific_force = Eigen::Vector3d::Zero();  ///< m/s², body
  Eigen::Vector3d angular_rate = Eigen::Vector3d::Zero();    ///< rad/s, body
  /// Per-sample variances; a component that is not positive and finite
  /// falls back to ImuStreamOptions::noise at the nominal period.
  Eigen::Vector3d force_variance = Eigen::Vector3d::Zero();
  Eigen::Vector3d rate_variance = Eigen::Vector3d::Zero();
};

enum class ImuSampleFault {
  kNone,
  kNonFinite,          ///< a value or time that is not a finite number
  kSaturated,          ///< a component at or beyond the saturation limit
  kTimeNotIncreasing,  ///< not after the previous sample (time going back, or a duplicate)
};
const char* toString(ImuSampleFault fault);

struct ImuStreamOptions {
  ImuNoise noise;                            ///< for samples without variances
  bool use_sample_variances = true;          ///< false: always ImuStreamOptions::noise
  double saturation_specific_force = 156.9;  ///< m/s² per axis (16 g)
  double saturation_angular_rate = 34.9;     ///< rad/s per axis (2000 °/s)
  double gap_factor = 3.0;                   ///< a spacing beyond gap_factor × nominal period is a gap
  double gap_accel_sigma = 2.0;              ///< m/s², unmeasured acceleration inside a gap
  double gap_rate_sigma = 0.2;               ///< rad/s, unmeasured turn rate inside a gap
  /// Sample period until two samples have given one, s.
  double default_period = 0.01;
};

/// What one integrate() call did.
struct ImuIntegrationReport {
  int pieces = 0;
  int samples = 0;          ///< measured samples inside [t0, t1]
  double held_s = 0;        ///< time the signal was held beyond the newest sample (or before the first)
  double gap_s = 0;         ///< time inside gaps (see the header comment)
  bool ok() const { return pieces > 0; }
};

/// Statistics of the measured samples in a time window (zero-velocity detection).
struct ImuWindowStats {
  int samples = 0;
  Eigen::Vector3d mean_force = Eigen::Vector3d::Zero();
  Eigen::Vector3d mean_rate = Eigen::Vector3d::Zero();
  /// Mean over the samples of |f - mean_f|² / σ_f² summed over the axes (and
  /// the same for the rate): about 3 for a sensor at rest, more when moving.
  double force_scatter = 0, rate_scatter = 0;
};

class ImuSampleStream {
 public:
  explicit ImuSampleStream(const ImuStreamOptions& options = {});

  /// Appends a sample; a faulty one is not appended and the fault returned.
  ImuSampleFault push(const ImuSample& sample);

  /// Integrates the signal over [t0, t1] (t1 > t0) into `pim`; pins a knot
  /// at t1 when t1 is after the newest sample (see the header comment).
  /// Without any sample, nothing is integrated (report.pieces = 0).
  ImuIntegrationReport integrate(double t0, double t1, ImuPreintegration& pim);

  /// Drops the knots no interval starting at or after `t` needs.
  void discardBefore(double t);

  ImuWindowStats windowStats(double t0, double t1) const;

  bool empty() const { return knots_.empty(); }
  /// Time of the newest measured sample (NaN before any).
  double newestSampleTime() const { return newest_sample_; }
  double firstSampleTime() const { return first_sample_; }
  /// The sample spacing: the smallest seen so far (default_period before two samples).
  double nominalPeriod() const { return period_; }
  /// Spacings larger than gap_factor × nominal period seen by push().
  long gaps() const { return gaps_; }
  const ImuStreamOptions& options() const { return options_; }

 private:
  struct Knot {
    double time;
    Eigen::Vector3d f, w, var_f, var_w;  ///< variances: per sample at the nominal period
    bool measured;
  };
  Knot valueAt(double t) const;
  ImuStreamOptions options_;
  std::deque<Knot> knots_;
  double period_;
  bool have_period_ = false;
  double newest_sample_, first_sample_;
  long gaps_ = 0;
};

}  // namespace fixlag
