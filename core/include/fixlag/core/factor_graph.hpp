// A factor graph is a list of factors; values are kept apart (Values).
#pragma once

#include <vector>

#include "fixlag/core/factor.hpp"
#include "fixlag/core/values.hpp"

namespace fixlag {

using FactorGraph = std::vector<FactorPtr>;

/// Total cost Σ ρ(|e_i|) (½|e|² for factors without kernel) at `values`;
/// +inf when a factor cannot be evaluated or a key is missing.
double graphCost(const FactorGraph& graph, const Values& values);

}  // namespace fixlag
