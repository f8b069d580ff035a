#include "fixlag/factors/imu_stream.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace fixlag {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

Eigen::Vector3d orDefault(const Eigen::Vector3d& v, const Eigen::Vector3d& fallback, bool use) {
  Eigen::Vector3d out = fallback;
  if (use)
    for (int i = 0; i < 3; ++i)
      if (v[i] > 0 && std::isfinite(v[i])) out[i] = v[i];
  return out;
}
}  // namespace

const char* toString(ImuSampleFault fault) {
  switch (fault) {
    case ImuSampleFault::kNone: return "none";
    case ImuSampleFault::kNonFinite: return "non_finite";
    case ImuSampleFault::kSaturated: return "saturated";
    case ImuSampleFault::kTimeNotIncreasing: return "time_not_increasing";
  }
  return "unknown";
}

ImuSampleStream::ImuSampleStream(const ImuStreamOptions& options)
    : options_(options), period_(options.default_period), newest_sample_(kNaN), first_sample_(kNaN) {}

ImuSampleFault ImuSampleStream::push(const ImuSample& s) {
  if (!std::isfinite(s.time) || !s.specific_force.allFinite() || !s.angular_rate.allFinite())
    return ImuSampleFault::kNonFinite;
  if ((s.specific_force.array().abs() >= options_.saturation_specific_force).any() ||
      (s.angular_rate.array().abs() >= options_.saturation_angular_rate).any())
    return ImuSampleFault::kSaturated;
  if (std::isfinite(newest_sample_) && !(s.time > newest_sample_)) return ImuSampleFault::kTimeNotIncreasing;
  // A knot pinned at an epoch after this sample's time cannot take it: the
  // interval there is integrated already. It is a late sample.
  if (!knots_.empty() && !(s.time > knots_.back().time)) return ImuSampleFault::kTimeNotIncreasing;
  if (std::isfinite(newest_sample_)) {
    const double spacing = s.time - newest_sample_;
    if (have_period_ && spacing > options_.gap_factor * period_) ++gaps_;
    period_ = have_period_ ? std::min(period_, spacing) : spacing;
    have_period_ = true;
  } else {
    first_sample_ = s.time;
  }
  const Eigen::Vector3d fv = options_.noise.accelSampleVariance(period_);
  const Eigen::Vector3d wv = options_.noise.gyroSampleVariance(period_);
  knots_.push_back({s.time, s.specific_force, s.angular_rate, orDefault(s.force_variance, fv, options_.use_sample_variances),
                    orDefault(s.rate_variance, wv, options_.use_sample_variances), true});
  newest_sample_ = s.time;
  return ImuSampleFault::kNone;
}

ImuSampleStream::Knot ImuSampleStream::valueAt(double t) const {
  // First knot at or after t.
  const auto it = std::lower_bound(knots_.begin(), knots_.end(), t,
                                   [](const Knot& k, double v) { return k.time < v; });
  if (it == knots_.begin()) {
    Knot k = knots_.front();
    k.time = t;
    k.measured = false;
    return k;
  }
  if (it == knots_.end()) {
    Knot k = knots_.back();
    k.time = t;
    k.measured = false;
    return k;
  }
  const Knot& b = *it;
  if (b.time == t) return b;
  const Knot& a = *(it - 1);
  const double u = (t - a.time) / (b.time - a.time);
  Knot k{t,
         a.f + u * (b.f - a.f),
         a.w + u * (b.w - a.w),
         a.var_f.cwiseMax(b.var_f),
         a.var_w.cwiseMax(b.var_w),
         false};
  return k;
}

ImuIntegrationReport ImuSampleStream::integrate(double t0, double t1, ImuPreintegration& pim) {
  ImuIntegrationReport report;
  if (knots_.empty() || !(t1 > t0)) return report;
  if (t1 > knots_.back().time) {
    // Pin the held value at t1: the next interval starts from it.
    Knot k = knots_.back();
    k.time = t1;
    k.measured = false;
    knots_.push_back(k);
  }
  std::vector<Knot> pts;
  pts.push_back(valueAt(t0));
  for (const Knot& k : knots_) {
    if (k.time <= t0) continue;
    if (k.time >= t1) break;
    pts.push_back(k);
    report.samples += k.measured;
  }
  pts.push_back(valueAt(t1));
  if (pts.back().measured) ++report.samples;
  const double gap = options_.gap_factor * period_;
  for (std::size_t i = 0; i + 1 < pts.size(); ++i) {
    const Knot& a = pts[i];
    const Knot& b = pts[i + 1];
    const double h = b.time - a.time;
    if (!(h > 0)) continue;
    // The measured samples that bracket the piece: none after it means a
    // hold beyond the newest sample, none before it a hold before the first.
    double prev = -std::numeric_limits<double>::infinity(), next = std::numeric_limits<double>::infinity();
    for (const Knot& k : knots_) {
      if (!k.measured) continue;
      if (k.time <= a.time) prev = k.time;
      if (k.time >= b.time) {
        next = k.time;
        break;
      }
    }
    const bool held = !std::isfinite(prev) || !std::isfinite(next);
    const double span = held ? (std::isfinite(prev) ? b.time - prev : next - a.time) : next - prev;
    const bool in_gap = span > gap;
    if (held) report.held_s += h;
    if (in_gap) report.gap_s += h;
    // A piece longer than the sample period (a hold, a gap) is cut into
    // pieces of at most one period along the same straight line: a single
    // long piece would leave the covariance of [δv, δp] singular (one noise
    // input drives both) and integrate a turn too coarsely.
    const int m = std::max(1, static_cast<int>(std::ceil(h / period_ - 1e-9)));
    const double hs = h / m;
    Eigen::Vector3d var_f = a.var_f.cwiseMax(b.var_f) * (period_ / hs);
    Eigen::Vector3d var_w = a.var_w.cwiseMax(b.var_w) * (period_ / hs);
    if (in_gap) {
      // The unmeasured motion is one unknown over the whole gap, not white
      // noise per piece: span/hs pieces of this variance add up to a Δv of
      // σ·span.
      const double k = span / hs;
      var_f.array() += k * options_.gap_accel_sigma * options_.gap_accel_sigma;
      var_w.array() += k * options_.gap_rate_sigma * options_.gap_rate_sigma;
    }
    for (int j = 0; j < m; ++j) {
      const double u0 = double(j) / m, u1 = double(j + 1) / m, um = 0.5 * (u0 + u1);
      const Eigen::Vector3d f = a.f + um * (b.f - a.f), w = a.w + um * (b.w - a.w);
      if (pim.integrate(f, w, hs, var_f, var_w)) ++report.pieces;
    }
  }
  return report;
}

void ImuSampleStream::discardBefore(double t) {
  while (knots_.size() > 1 && knots_[1].time <= t) knots_.pop_front();
}

ImuWindowStats ImuSampleStream::windowStats(double t0, double t1) const {
  ImuWindowStats s;
  for (const Knot& k : knots_)
    if (k.measured && k.time >= t0 && k.time <= t1) {
      ++s.samples;
      s.mean_force += k.f;
      s.mean_rate += k.w;
    }
  if (s.samples == 0) return s;
  s.mean_force /= s.samples;
  s.mean_rate /= s.samples;
  for (const Knot& k : knots_)
    if (k.measured && k.time >= t0 && k.time <= t1) {
      s.force_scatter += ((k.f - s.mean_force).array().square() / k.var_f.array()).sum();
      s.rate_scatter += ((k.w - s.mean_rate).array().square() / k.var_w.array()).sum();
    }
  s.force_scatter /= s.samples;
  s.rate_scatter /= s.samples;
  return s;
}

}  // namespace fixlag
