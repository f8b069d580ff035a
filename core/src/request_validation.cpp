// Checks a whole request before the update changes anything: unique new keys,
// valid types and sizes, finite values, thresholds, factors non-null and
// valid (Factor::status()), factor keys known and not marginalized. Reads the window, never modifies it. A request it passes
// can still be refused later, on its numbers (a non-finite factor, a
// singular system) or a factor's exception, and is then rolled back.
#include <algorithm>
#include <cmath>
#include <string>

#include "bayes_tree_smoother.hpp"
#include "fixlag/core/manifold.hpp"
#include "smoother_checks.hpp"

namespace fixlag::bayes_tree {

// Refuses a malformed request before anything changes. Linear scans:
// requests and factors hold a handful of keys.
std::optional<Failure> BayesTreeSmoother::validate(const UpdateRequest& request) const {
  auto isNew = [&](Key k) {
    for (const NewVariable& nv : request.variables)
      if (nv.key == k) return true;
    return false;
  };
  for (std::size_t i = 0; i < request.variables.size(); ++i) {
    const NewVariable& nv = request.variables[i];
    bool repeated = false;
    for (std::size_t j = 0; j < i; ++j) repeated |= request.variables[j].key == nv.key;
    const std::string name = keyToString(nv.key);
    if (find(nv.key) >= 0 || repeated)
      return Failure{UpdateStatus::kInvalidRequest,
                     "variable " + name + " already exists; keys must be unique", {nv.key}};
    if (nv.type.dim <= 0 || (nv.type.kind == ManifoldKind::kSO3 && nv.type.dim != 3))
      return Failure{UpdateStatus::kInvalidRequest, "variable " + name + " has an invalid type",
                     {nv.key}};
    if (nv.initial.size() != nv.type.ambientDim())
      return Failure{UpdateStatus::kInvalidRequest,
                     "variable " + name + ": initial value has " +
                         std::to_string(nv.initial.size()) + " numbers, its type needs " +
                         std::to_string(nv.type.ambientDim()),
                     {nv.key}};
    if (nv.relinearize_threshold.size() != 0 &&
        (nv.relinearize_threshold.size() != nv.type.dim ||
         !(nv.relinearize_threshold.array() > 0).all()))
      return Failure{UpdateStatus::kInvalidRequest,
                     "variable " + name + ": relinearize_threshold needs one positive number per "
                     "tangent component (or none)",
                     {nv.key}};
    if (nv.wildfire_threshold.size() != 0 &&
        (nv.wildfire_threshold.size() != nv.type.dim || !(nv.wildfire_threshold.array() > 0).all()))
      return Failure{UpdateStatus::kInvalidRequest,
                     "variable " + name + ": wildfire_threshold needs one positive number per "
                     "tangent component (or none, for the smoother's default)",
                     {nv.key}};
    if (!manifold::isValid(nv.type, nv.initial.data()) || (!nv.is_static && !std::isfinite(nv.time)))
      return Failure{UpdateStatus::kNonFinite,
                     "variable " + name + ": initial value or time is not finite (or not a unit "
                     "quaternion)",
                     {nv.key}};
  }
  for (std::size_t i = 0; i < request.factors.size(); ++i) {
    const FactorPtr& f = request.factors[i];
    if (!f)
      return Failure{UpdateStatus::kInvalidRequest,
                     "factor " + std::to_string(i) + " of the request is null", {}};
    if (!f->status().ok())
      return Failure{UpdateStatus::kInvalidRequest, invalidFactorMessage(i, *f), f->keys()};
    const auto& keys = f->keys();
    for (std::size_t a = 0; a < keys.size(); ++a) {
      const Key k = keys[a];
      bool twice = false;
      for (std::size_t b = 0; b < a; ++b) twice |= keys[b] == k;
      if (twice)
        return Failure{UpdateStatus::kInvalidRequest,
                       "factor " + std::to_string(i) + " names variable " + keyToString(k) +
                           " twice",
                       {k}};
      if (find(k) >= 0 || isNew(k)) continue;
      if (marginalized_.contains(k))
        return Failure{UpdateStatus::kMarginalizedKey,
                       "factor " + std::to_string(i) + " names variable " + keyToString(k) +
                           ", which has left the window (marginalized); a late measurement "
                           "must arrive within the lag",
                       {k}};
      return Failure{UpdateStatus::kInvalidRequest,
                     "factor " + std::to_string(i) + " names variable " + keyToString(k) +
                         ", which was never added to the window",
                     {k}};
    }
  }
  return std::nullopt;
}

}  // namespace fixlag::bayes_tree
