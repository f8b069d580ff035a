#include "fixlag/kernels/skewed_kernel.hpp"

#include <cassert>
#include <utility>

#include "fixlag/kernels/floored_kernel.hpp"
#include "fixlag/kernels/m_estimators.hpp"

namespace fixlag {

SkewedKernel::SkewedKernel(RobustKernelPtr early, RobustKernelPtr late, std::string name)
    : early_(std::move(early)), late_(std::move(late)), name_(std::move(name)) {
  assert(early_ && late_ && "SkewedKernel needs a kernel for each sign");
}

double SkewedKernel::rho(double e) const { return e >= 0 ? early_->rho(e) : late_->rho(-e); }
double SkewedKernel::derivative(double e) const { return e >= 0 ? early_->derivative(e) : -late_->derivative(-e); }
double SkewedKernel::weight(double e) const { return e >= 0 ? early_->weight(e) : late_->weight(-e); }

RobustKernelPtr makeSkewKernel(double early, double late, double floor) {
  RobustKernelPtr sides = std::make_shared<const SkewedKernel>(std::make_shared<const DcsKernel>(early),
                                                               std::make_shared<const CauchyKernel>(late), "skew");
  if (floor == 0) return sides;
  return std::make_shared<const FlooredKernel>(sides, floor, "skew");
}

}  // namespace fixlag
