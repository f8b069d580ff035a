// Max-mixtures (Olson & Agarwal 2013) as a kernel plug-in: per evaluation the
// mixture component with the largest weighted likelihood w_j N(e; 0, σ_j²) is
// selected, and the cost is its negative log, shifted so that ρ(0) = 0:
//
//   ρ(e) = min_j [e²/(2σ_j²) − log(w_j/σ_j)] − min_j [−log(w_j/σ_j)]
//
// (the √(2π) cancels in the shift). On the selected branch ρ'(e) = e/σ_j², so
// the IRLS weight is exactly 1/σ_j² of that component.
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "fixlag/plugins/kernel_plugin.hpp"

namespace {

class MaxMixtureKernel final : public fixlag::plugin::KernelPlugin {
 public:
  static fixlag::plugin::PluginInfo info() {
    fixlag::plugin::PluginInfo i;
    i.description = "max-mixture: -log max_j w_j N(e; 0, s_j^2), shifted so rho(0) = 0";
    i.parameters = {{"w", {0.9, 0.1}, "component weights (inlier first)", true},
                    {"s", {1.0, 10.0}, "component standard deviations (sigma units), one per weight", true}};
    i.family = FIXLAG_KERNEL_FAMILY_MIXTURE;
    i.flags = FIXLAG_KERNEL_FLAG_SYMMETRIC;
    i.licence = "MIT";
    return i;
  }

  explicit MaxMixtureKernel(const fixlag::plugin::Parameters& p) {
    const auto& w = p.list("w");
    const auto& s = p.list("s");
    if (w.empty() || w.size() != s.size())
      throw std::invalid_argument("maxmix: w and s need the same number of values (" + std::to_string(w.size()) +
                                  " weights, " + std::to_string(s.size()) + " scales)");
    double offset = std::numeric_limits<double>::infinity();
    for (std::size_t j = 0; j < w.size(); ++j) {
      if (!(w[j] > 0) || !std::isfinite(w[j])) throw std::invalid_argument("maxmix: weights must be positive");
      if (!(s[j] > 0) || !std::isfinite(s[j])) throw std::invalid_argument("maxmix: scales must be positive");
      components_.push_back({1.0 / (s[j] * s[j]), -std::log(w[j] / s[j])});
      offset = std::min(offset, components_.back().constant);
    }
    offset_ = offset;
  }

  double rho(double e) const override {
    const Component& c = select(e);
    return 0.5 * e * e * c.information + c.constant - offset_;
  }
  double derivative(double e) const override { return e * select(e).information; }
  double weight(double e) const override { return select(e).information; }

 private:
  struct Component {
    double information;  // 1/σ²
    double constant;     // −log(w/σ)
  };
  // First component of least cost: rho, derivative and weight always agree on the branch.
  const Component& select(double e) const {
    const Component* best = &components_.front();
    double best_cost = std::numeric_limits<double>::infinity();
    for (const auto& c : components_) {
      const double cost = 0.5 * e * e * c.information + c.constant;
      if (cost < best_cost) {
        best_cost = cost;
        best = &c;
      }
    }
    return *best;
  }

  std::vector<Component> components_;
  double offset_ = 0;
};

}  // namespace

FIXLAG_KERNEL_PLUGIN(MaxMixtureKernel, "maxmix")
