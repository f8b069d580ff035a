#include "fixlag/kernels/kernel_descriptor.hpp"

#include <sstream>

namespace fixlag {

const char* toString(KernelFamily family) {
  switch (family) {
    case KernelFamily::kMEstimator: return "m-estimator";
    case KernelFamily::kSwitchable: return "switchable";
    case KernelFamily::kMixture: return "mixture";
  }
  return "unknown";
}

const KernelParameter* KernelDescriptor::findParameter(const std::string& parameter) const {
  for (const auto& p : parameters)
    if (p.name == parameter) return &p;
  return nullptr;
}

std::string formatValues(const std::vector<double>& values) {
  std::ostringstream os;
  os.precision(12);
  for (std::size_t i = 0; i < values.size(); ++i) os << (i ? "," : "") << values[i];
  return os.str();
}

std::string describeParameters(const KernelDescriptor& descriptor) {
  if (descriptor.parameters.empty()) return "no parameters";
  std::string out;
  for (const auto& p : descriptor.parameters) {
    if (!out.empty()) out += ", ";
    out += p.name + " (default " + formatValues(p.default_value) + ")";
  }
  return out;
}

}  // namespace fixlag
