#include "fixlag/gnss/standstill_vote.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <map>

#include "fixlag/common/geodesy.hpp"
#include "fixlag/factors/pseudorange_model.hpp"

namespace fixlag::gnss {

Status StandstillVoteOptions::validate() const {
  const std::pair<const char*, double> positive[] = {{"sample_interval_s", sample_interval_s},
                                                     {"min_duration_s", min_duration_s},
                                                     {"vote_after_s", vote_after_s},
                                                     {"search_radius_m", search_radius_m},
                                                     {"search_step_m", search_step_m},
                                                     {"height_radius_m", height_radius_m},
                                                     {"height_step_m", height_step_m},
                                                     {"kernel_width", kernel_width},
                                                     {"inlier_m", inlier_m},
                                                     {"prior_sigma_horizontal_m", prior_sigma_horizontal_m},
                                                     {"prior_sigma_vertical_m", prior_sigma_vertical_m}};
  for (const auto& [name, v] : positive)
    if (!(v > 0) || !std::isfinite(v))
      return Status::invalidArgument(std::string("StandstillVoteOptions::") + name + " must be positive and finite");
  if (search_radius_m / search_step_m > 50 || height_radius_m / height_step_m > 50)
    return Status::invalidArgument("StandstillVoteOptions: at most 50 grid steps per half-width (raise the step)");
  if (min_redundancy < 0) return Status::invalidArgument("StandstillVoteOptions::min_redundancy must be >= 0");
  return Status::success();
}

StandstillVote::StandstillVote(const StandstillVoteOptions& options) : options_(options) {}

void StandstillVote::reset() {
  lines_.clear();
  systems_.clear();
  epochs_ = 0;
  first_time_ = last_taken_ = last_seen_ = 0;
}

double StandstillVote::duration() const { return epochs_ == 0 ? 0.0 : last_seen_ - first_time_; }

void StandstillVote::add(double time, std::span<const PseudorangeRecord> ranges) {
  if (!std::isfinite(time)) return;
  if (epochs_ > 0) {
    last_seen_ = std::max(last_seen_, time);
    if (time - last_taken_ < options_.sample_interval_s - 1e-9) return;
  }
  bool any = false;
  for (const PseudorangeRecord& r : ranges) {
    const Eigen::Vector3d s(r.satellite[0], r.satellite[1], r.satellite[2]);
    if (!s.allFinite() || !std::isfinite(r.pseudorange) || !(r.variance > 0) || !std::isfinite(r.variance)) continue;
    const int code = static_cast<int>(r.system);
    auto it = std::find(systems_.begin(), systems_.end(), code);
    if (it == systems_.end()) {
      systems_.push_back(code);
      it = systems_.end() - 1;
    }
    lines_.push_back({s, r.pseudorange, std::sqrt(r.variance), epochs_, static_cast<int>(it - systems_.begin()),
                      r.satellite_id + 1000 * code});
    any = true;
  }
  if (!any) return;
  if (epochs_ == 0) first_time_ = time;
  last_taken_ = last_seen_ = time;
  ++epochs_;
}

namespace {

/// One-sided Geman-McClure: e = (measured − predicted)/σ; early (e < 0)
/// quadratic, late redescending with width c.
double lossOf(double e, double c) {
  if (e <= 0) return 0.5 * e * e;
  return 0.5 * e * e / (1 + e * e / (c * c));
}
double weightOf(double e, double c) {
  if (e <= 0) return 1.0;
  const double q = 1 + e * e / (c * c);
  return 1.0 / (q * q);
}

double median(std::vector<double>& v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

}  // namespace

double StandstillVote::cost(const Eigen::Vector3d& position, std::vector<std::pair<int, double>>* satellite_means) const {
  const int n = static_cast<int>(lines_.size());
  const int slots = static_cast<int>(systems_.size());
  if (n == 0) return std::numeric_limits<double>::infinity();
  std::vector<double> z(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) z[i] = lines_[i].pseudorange - sagnacRange(lines_[i].satellite, position);
  // Start: per epoch the median of the reference lines (of all lines where
  // the reference is missing), per ISB the median of its lines' offsets.
  std::vector<double> clock(static_cast<std::size_t>(epochs_), 0.0), isb(static_cast<std::size_t>(slots), 0.0);
  {
    std::vector<std::vector<double>> ref(static_cast<std::size_t>(epochs_)), any(static_cast<std::size_t>(epochs_));
    for (int i = 0; i < n; ++i) {
      any[lines_[i].epoch].push_back(z[i]);
      if (lines_[i].system_slot == 0) ref[lines_[i].epoch].push_back(z[i]);
    }
    for (int k = 0; k < epochs_; ++k) clock[k] = !ref[k].empty() ? median(ref[k]) : median(any[k]);
    for (int s = 1; s < slots; ++s) {
      std::vector<double> d;
      for (int i = 0; i < n; ++i)
        if (lines_[i].system_slot == s) d.push_back(z[i] - clock[lines_[i].epoch]);
      isb[s] = median(d);
    }
  }
  const double c = options_.kernel_width;
  std::vector<double> num(clock.size()), den(clock.size()), inum(isb.size()), iden(isb.size());
  for (int iteration = 0; iteration < 10; ++iteration) {
    std::fill(num.begin(), num.end(), 0.0);
    std::fill(den.begin(), den.end(), 0.0);
    for (int i = 0; i < n; ++i) {
      const Line& l = lines_[i];
      const double e = (z[i] - clock[l.epoch] - isb[l.system_slot]) / l.sigma;
      const double w = weightOf(e, c) / (l.sigma * l.sigma);
      num[l.epoch] += w * (z[i] - isb[l.system_slot]);
      den[l.epoch] += w;
    }
    double change = 0;
    for (int k = 0; k < epochs_; ++k)
      if (den[k] > 0) {
        change = std::max(change, std::abs(num[k] / den[k] - clock[k]));
        clock[k] = num[k] / den[k];
      }
    std::fill(inum.begin(), inum.end(), 0.0);
    std::fill(iden.begin(), iden.end(), 0.0);
    for (int i = 0; i < n; ++i) {
      const Line& l = lines_[i];
      if (l.system_slot == 0) continue;
      const double e = (z[i] - clock[l.epoch] - isb[l.system_slot]) / l.sigma;
      const double w = weightOf(e, c) / (l.sigma * l.sigma);
      inum[l.system_slot] += w * (z[i] - clock[l.epoch]);
      iden[l.system_slot] += w;
    }
    for (int s = 1; s < slots; ++s)
      if (iden[s] > 0) {
        change = std::max(change, std::abs(inum[s] / iden[s] - isb[s]));
        isb[s] = inum[s] / iden[s];
      }
    if (change < 1e-2) break;  // m
  }
  double total = 0;
  std::map<int, std::pair<double, int>> sums;
  for (int i = 0; i < n; ++i) {
    const Line& l = lines_[i];
    const double r = z[i] - clock[l.epoch] - isb[l.system_slot];
    total += lossOf(r / l.sigma, c);
    if (satellite_means) {
      auto& [sum, count] = sums[l.satellite_key];
      sum += r;
      ++count;
    }
  }
  if (satellite_means) {
    satellite_means->clear();
    for (const auto& [key, sc] : sums) satellite_means->emplace_back(key, sc.first / sc.second);
  }
  return total;
}

StandstillVoteResult StandstillVote::solve(const Eigen::Vector3d& guess) const {
  StandstillVoteResult out;
  out.epochs = epochs_;
  out.unknowns = 3 + static_cast<int>(systems_.size());
  if (epochs_ == 0 || !guess.allFinite()) {
    out.reason = "no epochs";
    return out;
  }
  const Eigen::Matrix3d enu_to_ecef = ecefToEnuRotation(guess).transpose();
  // Coarse grid, then three finer grids of a third of the step around the best.
  Eigen::Vector3d best_offset = Eigen::Vector3d::Zero();
  double best = std::numeric_limits<double>::infinity();
  double h = options_.search_step_m, v = options_.height_step_m;
  int nh = static_cast<int>(std::round(options_.search_radius_m / h));
  int nv = static_cast<int>(std::round(options_.height_radius_m / v));
  for (int level = 0; level < 4; ++level) {
    const Eigen::Vector3d centre = best_offset;
    for (int i = -nh; i <= nh; ++i)
      for (int j = -nh; j <= nh; ++j)
        for (int k = -nv; k <= nv; ++k) {
          const Eigen::Vector3d d = centre + Eigen::Vector3d(i * h, j * h, k * v);
          const double c = cost(guess + enu_to_ecef * d);
          if (c < best) {
            best = c;
            best_offset = d;
          }
        }
    h /= 3;
    v /= 3;
    nh = nv = 2;
  }
  out.position = guess + enu_to_ecef * best_offset;
  std::vector<std::pair<int, double>> means;
  out.cost = cost(out.position, &means);
  out.satellites = static_cast<int>(means.size());
  for (const auto& [key, m] : means)
    if (std::abs(m) <= options_.inlier_m) ++out.inliers;
  if (epochs_ < 2 || out.inliers < out.unknowns + options_.min_redundancy) {
    out.reason = "too few inliers (" + std::to_string(out.inliers) + " of " + std::to_string(out.satellites) +
                 " satellites, " + std::to_string(out.unknowns) + " unknowns)";
    return out;
  }
  out.accepted = true;
  return out;
}

}  // namespace fixlag::gnss
