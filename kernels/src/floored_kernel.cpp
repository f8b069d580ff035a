#include "fixlag/kernels/floored_kernel.hpp"

#include <cassert>
#include <cmath>
#include <utility>

namespace fixlag {

FlooredKernel::FlooredKernel(RobustKernelPtr inner, double epsilon, std::string name)
    : inner_(std::move(inner)), epsilon_(epsilon), name_(std::move(name)) {
  assert(inner_ && "FlooredKernel needs an inner kernel");
  assert(epsilon >= 0 && std::isfinite(epsilon) && "FlooredKernel: epsilon must be a finite number >= 0");
}

// The Huber term is symmetric; it is written for a signed e so that the sum
// stays a function of the signed residual when the inner kernel is signed.
double FlooredKernel::rho(double e) const {
  return (inner_->rho(e) + epsilon_ * floor_.rho(std::abs(e))) / (1.0 + epsilon_);
}
double FlooredKernel::derivative(double e) const {
  const double d = e < 0 ? -floor_.derivative(-e) : floor_.derivative(e);
  return (inner_->derivative(e) + epsilon_ * d) / (1.0 + epsilon_);
}
double FlooredKernel::weight(double e) const {
  return (inner_->weight(e) + epsilon_ * floor_.weight(std::abs(e))) / (1.0 + epsilon_);
}

}  // namespace fixlag
