#include "plugin_kernel.hpp"

#include <cmath>
#include <limits>

namespace fixlag::plugins {

PluginKernel::PluginKernel(const fixlag_kernel_descriptor_v1* descriptor, void* state, std::string path)
    : descriptor_(descriptor), state_(state), path_(std::move(path)) {}

PluginKernel::~PluginKernel() {
  try {
    descriptor_->destroy(state_);
  } catch (...) {
    // A destroy that throws leaks its state rather than terminating the process.
  }
}

double PluginKernel::call(Function f, int which, double e) const noexcept {
  double out = std::numeric_limits<double>::quiet_NaN();
  int kind = 0;
  int status = 0;
  try {
    status = f(state_, e, &out);
    if (status != FIXLAG_KERNEL_OK) kind = 1;
    else if (!std::isfinite(out)) kind = 2;
  } catch (...) {
    kind = 3;
  }
  if (kind == 0) return out;
  int expected = 0;
  if (first_failure_.compare_exchange_strong(expected, 8 * which + kind)) failure_status_.store(status);
  return std::numeric_limits<double>::quiet_NaN();
}

double PluginKernel::rho(double e) const noexcept { return call(descriptor_->rho, 0, e); }
double PluginKernel::derivative(double e) const noexcept { return call(descriptor_->derivative, 1, e); }
double PluginKernel::weight(double e) const noexcept { return call(descriptor_->weight, 2, e); }

std::string PluginKernel::failure() const {
  const int f = first_failure_.load();
  if (f == 0) return {};
  static const char* const kFunctions[] = {"rho", "derivative", "weight"};
  const std::string function = kFunctions[(f / 8) % 3];
  switch (f % 8) {
    case 1: return function + " returned error status " + std::to_string(failure_status_.load());
    case 2: return function + " returned a non-finite value";
    default: return function + " threw an exception across the C boundary";
  }
}

}  // namespace fixlag::plugins
