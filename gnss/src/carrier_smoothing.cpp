#include "fixlag/gnss/carrier_smoothing.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace fixlag::gnss {

Status CarrierSmoothingOptions::validate() const {
  if (!(window_s >= 0) || !std::isfinite(window_s))
    return Status::invalidArgument("carrier smoothing window must be >= 0 s (0: off); got " + std::to_string(window_s));
  if (!(max_gap_s > 0) || !std::isfinite(max_gap_s))
    return Status::invalidArgument("carrier smoothing max_gap_s must be > 0; got " + std::to_string(max_gap_s));
  if (!(slip_threshold_m > 0) || !std::isfinite(slip_threshold_m))
    return Status::invalidArgument("carrier smoothing slip_threshold_m must be > 0; got " +
                                   std::to_string(slip_threshold_m));
  return Status::success();
}

Result<double> parseSmoothingWindow(const std::string& text) {
  const std::string help = "carrier smoothing window: give seconds with their unit, e.g. 600s or 10min (0: off); got '" +
                           text + "'";
  std::size_t used = 0;
  double value = 0;
  try {
    value = std::stod(text, &used);
  } catch (const std::exception&) {
    return Status::invalidArgument(help);
  }
  const std::string unit = text.substr(used);
  double scale = 0;
  if (unit == "s") scale = 1;
  else if (unit == "min") scale = 60;
  else if (unit.empty() && value == 0) scale = 1;
  if (scale == 0 || !std::isfinite(value) || value < 0 || text.find_first_of("xXpP") != std::string::npos)
    return Status::invalidArgument(help);
  return value * scale;
}

double CarrierSmoother::smooth(char system, int prn, double t, double code_m, std::optional<double> carrier_m,
                               bool lost_lock) {
  const auto key = std::make_pair(system, prn);
  if (!options_.enabled() || !carrier_m || !std::isfinite(*carrier_m) || !std::isfinite(code_m)) {
    arcs_.erase(key);
    return code_m;
  }
  auto it = arcs_.find(key);
  if (it != arcs_.end()) {
    Arc& arc = it->second;
    // The arc's mean code minus carrier is S − Φ of the previous epoch.
    const bool slip = lost_lock || !(t - arc.t <= options_.max_gap_s) || t < arc.t ||
                      std::abs((code_m - *carrier_m) - (arc.smoothed - arc.carrier)) > options_.slip_threshold_m;
    if (!slip) {
      const double steps = options_.window_s / std::max(t - arc.t, 1e-3);  // the window in this step's Δt
      ++arc.n;
      const double n = std::max(1.0, std::min(static_cast<double>(arc.n), steps));
      arc.smoothed = code_m / n + (n - 1.0) / n * (arc.smoothed + *carrier_m - arc.carrier);
      arc.carrier = *carrier_m;
      arc.t = t;
      ++smoothed_;
      return arc.smoothed;
    }
    ++restarts_;
  }
  arcs_[key] = Arc{t, code_m, *carrier_m, 1};
  return code_m;
}

}  // namespace fixlag::gnss
