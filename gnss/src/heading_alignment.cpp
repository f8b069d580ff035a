#include "fixlag/gnss/heading_alignment.hpp"

#include <algorithm>
#include <cmath>

namespace fixlag::gnss {

Status HeadingFitOptions::validate() const {
  if (!(huber_k > 0) || !std::isfinite(huber_k)) return Status::invalidArgument("HeadingFitOptions::huber_k must be positive");
  if (iterations < 0 || iterations > 100) return Status::invalidArgument("HeadingFitOptions::iterations must be in 0..100");
  if (!(correlated_epochs >= 1) || !std::isfinite(correlated_epochs))
    return Status::invalidArgument("HeadingFitOptions::correlated_epochs must be >= 1");
  if (!(min_spread_m > 0) || !std::isfinite(min_spread_m))
    return Status::invalidArgument("HeadingFitOptions::min_spread_m must be positive");
  return Status::success();
}

namespace {

struct WeightedSolve {
  double angle = 0;
  Eigen::Vector2d offset = Eigen::Vector2d::Zero();
  double spread2 = 0;  ///< Σ w |a - ā|²
  double wsum = 0;
};

// Weighted 2-D Procrustes with a free offset: centre both point sets on
// their weighted means, the angle is atan2(Σ w a×b, Σ w a·b).
WeightedSolve solve(const std::vector<Eigen::Vector2d>& a, const std::vector<Eigen::Vector2d>& b,
                    const std::vector<double>& w) {
  WeightedSolve s;
  Eigen::Vector2d ma = Eigen::Vector2d::Zero(), mb = Eigen::Vector2d::Zero();
  for (std::size_t i = 0; i < a.size(); ++i) {
    ma += w[i] * a[i];
    mb += w[i] * b[i];
    s.wsum += w[i];
  }
  if (!(s.wsum > 0)) return s;
  ma /= s.wsum;
  mb /= s.wsum;
  double cross = 0, dot = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const Eigen::Vector2d da = a[i] - ma, db = b[i] - mb;
    cross += w[i] * (da.x() * db.y() - da.y() * db.x());
    dot += w[i] * da.dot(db);
    s.spread2 += w[i] * da.squaredNorm();
  }
  s.angle = std::atan2(cross, dot);
  const double c = std::cos(s.angle), sn = std::sin(s.angle);
  s.offset = mb - Eigen::Vector2d(c * ma.x() - sn * ma.y(), sn * ma.x() + c * ma.y());
  return s;
}

std::vector<double> residuals(const std::vector<Eigen::Vector2d>& a, const std::vector<Eigen::Vector2d>& b,
                              const WeightedSolve& s) {
  const double c = std::cos(s.angle), sn = std::sin(s.angle);
  std::vector<double> r(a.size());
  for (std::size_t i = 0; i < a.size(); ++i)
    r[i] = (Eigen::Vector2d(c * a[i].x() - sn * a[i].y(), sn * a[i].x() + c * a[i].y()) + s.offset - b[i]).norm();
  return r;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  const std::size_t n = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(n), v.end());
  return v[n];
}

}  // namespace

HeadingFit fitHeading(const std::vector<Eigen::Vector2d>& dead_reckoned, const std::vector<Eigen::Vector2d>& gnss,
                      const HeadingFitOptions& options) {
  HeadingFit fit;
  const std::size_t n = dead_reckoned.size();
  if (n < 3 || gnss.size() != n || !options.validate().ok()) return fit;
  for (std::size_t i = 0; i < n; ++i)
    if (!dead_reckoned[i].allFinite() || !gnss[i].allFinite()) return fit;
  std::vector<double> w(n, 1.0);
  WeightedSolve s = solve(dead_reckoned, gnss, w);
  double sigma_r = 0;
  for (int it = 0; it <= options.iterations; ++it) {
    const std::vector<double> r = residuals(dead_reckoned, gnss, s);
    // 2-D residual norms: their median is 1.1774 σ for isotropic Gaussian errors.
    sigma_r = std::max(median(r) / 1.1774, 1e-3);
    if (it == options.iterations) break;
    for (std::size_t i = 0; i < n; ++i) {
      const double k = options.huber_k * sigma_r;
      w[i] = r[i] <= k ? 1.0 : k / r[i];
    }
    s = solve(dead_reckoned, gnss, w);
  }
  if (!(s.wsum > 0) || std::sqrt(s.spread2 / s.wsum) < options.min_spread_m) return fit;
  fit.ok = true;
  fit.angle = s.angle;
  fit.offset = s.offset;
  fit.residual_sigma_m = sigma_r;
  // Least squares: var(angle) = σ² / Σ w|a-ā|² (per axis, the across-track
  // component of each residual turns the angle), the sum counted in
  // independent errors.
  fit.sigma = sigma_r / std::sqrt(s.spread2 / options.correlated_epochs);
  return fit;
}

HeadingFit fitConsistentHeading(const std::vector<Eigen::Vector2d>& dead_reckoned,
                                const std::vector<Eigen::Vector2d>& gnss, double baseline_m, double consistency_rad,
                                const HeadingFitOptions& options) {
  const std::size_t n = dead_reckoned.size();
  if (n < 6 || gnss.size() != n) return {};
  std::size_t start = n - 1;
  while (start > 0 && (dead_reckoned[start - 1] - dead_reckoned[n - 1]).norm() <= baseline_m) --start;
  const std::size_t mid = start + (n - start) / 2;
  const auto range = [&](const std::vector<Eigen::Vector2d>& v, std::size_t a, std::size_t b) {
    return std::vector<Eigen::Vector2d>(v.begin() + static_cast<std::ptrdiff_t>(a), v.begin() + static_cast<std::ptrdiff_t>(b));
  };
  const HeadingFit first = fitHeading(range(dead_reckoned, start, mid), range(gnss, start, mid), options);
  const HeadingFit second = fitHeading(range(dead_reckoned, mid, n), range(gnss, mid, n), options);
  if (!first.ok || !second.ok) return {};
  if (std::abs(std::remainder(first.angle - second.angle, 2 * M_PI)) > consistency_rad) return {};
  return fitHeading(range(dead_reckoned, start, n), range(gnss, start, n), options);
}

}  // namespace fixlag::gnss
