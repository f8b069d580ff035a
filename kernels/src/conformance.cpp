#include "fixlag/kernels/conformance.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace fixlag {
namespace {

std::string describe(const char* what, double e, double value) {
  std::ostringstream os;
  os.precision(6);
  os << what << "(" << e << ") = " << value;
  return os.str();
}

// Kernels from plug-ins may throw through the wrapper; a throw is a failure, not a crash.
template <class F>
double call(F&& f, bool& threw) {
  try {
    return f();
  } catch (...) {
    threw = true;
    return std::nan("");
  }
}

Status checkFiniteAt(const RobustKernel& k, double e) {
  bool threw = false;
  const double r = call([&] { return k.rho(e); }, threw);
  const double d = call([&] { return k.derivative(e); }, threw);
  const double w = call([&] { return k.weight(e); }, threw);
  if (threw) {
    std::ostringstream os;
    os.precision(6);
    os << "an exception was thrown evaluating the kernel at e = " << e;
    return Status::numerical(os.str());
  }
  if (!std::isfinite(r)) return Status::numerical(describe("rho", e, r) + " is not finite");
  if (!std::isfinite(d)) return Status::numerical(describe("derivative", e, d) + " is not finite");
  if (!std::isfinite(w)) return Status::numerical(describe("weight", e, w) + " is not finite");
  if (r < -1e-12 * (1.0 + e * e)) return Status::numerical(describe("rho", e, r) + " is negative");
  if (w < 0) return Status::numerical(describe("weight", e, w) + " is negative (IRLS needs rho'(e) e >= 0)");
  return Status::success();
}

}  // namespace

std::vector<double> conformanceResiduals() {
  std::vector<double> out{0.0};
  constexpr int kPerDecade = 10;
  for (int i = -6 * kPerDecade; i <= 6 * kPerDecade; ++i) {
    const double e = std::pow(10.0, static_cast<double>(i) / kPerDecade);
    out.push_back(e);
    out.push_back(-e);
  }
  return out;
}

Status checkKernelFinite(const RobustKernel& kernel) {
  for (double e : conformanceResiduals())
    if (Status finite = checkFiniteAt(kernel, e); !finite) return finite;
  return Status::success();
}

Status checkKernelConformance(const RobustKernel& kernel, const KernelFlags& flags) {
  if (Status finite = checkKernelFinite(kernel); !finite) return finite;
  const auto violation = [](std::string why) { return Status::invalidArgument(std::move(why)); };
  try {
    if (const double r0 = kernel.rho(0.0); std::abs(r0) > 1e-12)
      return violation(describe("rho", 0.0, r0) + ", expected 0");
    if (const double w0 = kernel.weight(0.0); std::abs(w0 - 1.0) > 1e-9)
      return violation(describe("weight", 0.0, w0) + ", expected 1");
    if (kernel.isSigned() == flags.symmetric)
      return violation(kernel.isSigned()
                           ? "the kernel takes the signed residual but is declared symmetric"
                           : "the kernel is declared asymmetric but takes the residual's norm "
                             "(isSigned() is false), so only e >= 0 would ever be used");
    for (double e : conformanceResiduals()) {
      const double r = kernel.rho(e), d = kernel.derivative(e), w = kernel.weight(e);
      if (flags.symmetric) {
        const double rm = kernel.rho(-e);
        if (std::abs(r - rm) > 1e-9 * (1.0 + std::abs(r)))
          return violation(describe("rho", e, r) + " but " + describe("rho", -e, rm) +
                           " (the kernel is declared symmetric)");
      }
      // Finite differences with a step relative to |e|; tolerance covers the
      // truncation error and the round-off of ρ's own magnitude.
      const double h = 1e-6 * std::max(1.0, std::abs(e));
      const double fwd = (kernel.rho(e + h) - r) / h;
      const double bwd = (r - kernel.rho(e - h)) / h;
      const double tol = 1e-4 * (1.0 + std::abs(d)) + 1e-9 * std::abs(r) / h;
      if (d < std::min(fwd, bwd) - tol || d > std::max(fwd, bwd) + tol) {
        std::ostringstream os;
        os.precision(8);
        os << "derivative(" << e << ") = " << d << " disagrees with finite differences of rho ("
           << bwd << " .. " << fwd << ")";
        return violation(os.str());
      }
      if (std::abs(e) >= 1e-3) {
        const double expected = d / e;
        if (std::abs(w - expected) > 1e-8 * (1.0 + std::abs(expected))) {
          std::ostringstream os;
          os.precision(10);
          os << "weight(" << e << ") = " << w << " but derivative(e)/e = " << expected;
          return violation(os.str());
        }
      }
    }
  } catch (...) {
    return Status::numerical("an exception was thrown evaluating the kernel");
  }
  return Status::success();
}

}  // namespace fixlag
