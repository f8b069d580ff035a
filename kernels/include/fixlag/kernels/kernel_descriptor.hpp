// What a kernel is, as a user and a problem builder see it: its name, what it
// does, its parameters with their defaults, its family and its shape flags.
// The descriptor is the same for a built-in kernel and a loaded plug-in.
#pragma once

#include <string>
#include <vector>

namespace fixlag {

/// How a kernel enters the problem.
enum class KernelFamily {
  kMEstimator,  ///< a RobustKernel acting on the whitened residual norm
  kSwitchable,  ///< a factor wrapper with one switch variable per factor
  kMixture,     ///< a RobustKernel choosing a mixture component per linearization
};
const char* toString(KernelFamily family);

/// Shape of ρ (for the kernel's default parameters).
struct KernelFlags {
  bool redescending = false;  ///< ρ'(e) → 0 as |e| → ∞ (gross outliers lose all pull)
  bool convex = false;        ///< ρ convex: IRLS finds the global minimum of a linear problem
  bool symmetric = true;      ///< ρ(−e) = ρ(e)
};

/// One parameter: a number or a list of numbers (`maxmix:w=0.9,0.1`).
struct KernelParameter {
  std::string name;
  std::vector<double> default_value;  ///< one entry for a scalar parameter
  std::string meaning;
  bool is_list = false;  ///< takes any number (≥ 1) of values, not exactly default_value.size()
};

struct KernelDescriptor {
  std::string name;
  std::string description;  ///< one line
  std::vector<KernelParameter> parameters;
  KernelFamily family = KernelFamily::kMEstimator;
  KernelFlags flags;
  std::string version = "1.0";
  std::string licence = "MIT";
  std::string origin = "built-in";  ///< "built-in", or the plug-in's file path

  /// True when a problem builder must add a 1-D switch variable per factor
  /// (initial value γ, the factor's epoch time) and wrap the factor in a
  /// SwitchableFactor plus a SwitchPriorFactor (see switchable_factor.hpp).
  bool needsSwitchVariable() const { return family == KernelFamily::kSwitchable; }
  const KernelParameter* findParameter(const std::string& parameter) const;
};

/// "0.9,0.1" for a parameter's default value list.
std::string formatValues(const std::vector<double>& values);
/// "k (default 1.345)" or "w (default 0.9,0.1), s (default 1,10)"; "no parameters" when none.
std::string describeParameters(const KernelDescriptor& descriptor);

}  // namespace fixlag
