#include "fixlag/core/factor_graph.hpp"

#include <cmath>
#include <limits>

namespace fixlag {

double graphCost(const FactorGraph& graph, const Values& values) {
  double cost = 0;
  std::vector<const double*> x;
  for (const auto& f : graph) {
    x.clear();
    for (Key k : f->keys()) {
      const Values::Entry* e = values.find(k);
      if (!e) return std::numeric_limits<double>::infinity();
      x.push_back(e->value.data());
    }
    Eigen::VectorXd r(f->residualDim());
    if (!f->whitened(x, r, {})) return std::numeric_limits<double>::infinity();
    const double n = r.norm();
    cost += f->kernel() ? f->kernel()->rho(kernelArgument(*f->kernel(), r)) : 0.5 * n * n;
  }
  return std::isfinite(cost) ? cost : std::numeric_limits<double>::infinity();
}

}  // namespace fixlag
