// SmootherOptions::validate() (the factories' check) and the message both
// smoothers give for an invalid request factor.
#include "smoother_checks.hpp"

#include <cmath>
#include <cstdio>

#include "fixlag/core/smoother.hpp"

namespace fixlag {

namespace {
std::string shown(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

Status outOfRange(const char* option, const char* what, double got) {
  return Status::invalidArgument(std::string("SmootherOptions::") + option + " must be " + what +
                                 "; got " + shown(got));
}

bool nonNegativeFinite(double v) { return v >= 0 && std::isfinite(v); }
}  // namespace

Status SmootherOptions::validate() const {
  if (!(lag > 0) || !std::isfinite(lag))
    return outOfRange("lag", "> 0 and finite (the window length, seconds)", lag);
  if (iterations < 1)
    return outOfRange("iterations", ">= 1 (Gauss-Newton iterations per update)", iterations);
  if (!nonNegativeFinite(relinearize_threshold))
    return outOfRange("relinearize_threshold", ">= 0 and finite (tangent units; 0 relinearizes "
                      "every update)", relinearize_threshold);
  if (!nonNegativeFinite(reweight_threshold))
    return outOfRange("reweight_threshold", ">= 0 and finite (a change of kernel weight times the whitened residual)",
                      reweight_threshold);
  if (!nonNegativeFinite(wildfire_threshold))
    return outOfRange("wildfire_threshold", ">= 0 and finite (tangent units; 0 solves the whole "
                      "window)", wildfire_threshold);
  if (!nonNegativeFinite(relinearize_horizon))
    return outOfRange("relinearize_horizon", ">= 0 and finite (seconds; 0 is the whole window)",
                      relinearize_horizon);
  if (!nonNegativeFinite(iteration_horizon))
    return outOfRange("iteration_horizon",
                      ">= 0 and finite (seconds; 0 bounds later iterations by relinearize_horizon alone)",
                      iteration_horizon);
  if (max_relinearized_variables < 0)
    return outOfRange("max_relinearized_variables", ">= 0 (0 is no cap)", max_relinearized_variables);
  if (degeneracy_policy != DegeneracyPolicy::kError && degeneracy_policy != DegeneracyPolicy::kDamping &&
      degeneracy_policy != DegeneracyPolicy::kReset)
    return outOfRange("degeneracy_policy", "kError, kDamping or kReset",
                      static_cast<double>(static_cast<int>(degeneracy_policy)));
  if (!(damping > 0) || !std::isfinite(damping))
    return outOfRange("damping", "> 0 and finite (relative diagonal damping)", damping);
  if (!(rank_tolerance >= 0 && rank_tolerance < 1))
    return outOfRange("rank_tolerance", "in [0, 1) (a squared pivot relative to its variable's own diagonal)",
                      rank_tolerance);
  return Status::success();
}

std::string invalidFactorMessage(std::size_t index, const Factor& factor) {
  return "factor " + std::to_string(index) + " of the request is invalid: " +
         factor.status().message();
}

}  // namespace fixlag
