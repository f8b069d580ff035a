// A kernel specification as a user writes it: `cauchy`, `huber:k=2.0`,
// `maxmix:w=0.9,0.1:s=1,10`. The name comes first; each `:`-separated part
// after it is one parameter, `name=value[,value...]`.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "fixlag/common/status.hpp"

namespace fixlag {

/// Parameter values by name. The registry fills in the defaults of every
/// parameter the user left out before it hands these to a kernel's factory.
class KernelParams {
 public:
  void set(const std::string& name, std::vector<double> values) { values_[name] = std::move(values); }
  bool has(const std::string& name) const { return values_.count(name) != 0; }
  /// First value of `name`. The caller knows the parameter exists (the
  /// registry filled in the defaults); one that does not, or has no value,
  /// reads as NaN, which every factory refuses as not a valid number.
  double scalar(const std::string& name) const;
  /// The values of `name`; empty when it is not set.
  const std::vector<double>& list(const std::string& name) const;
  const std::map<std::string, std::vector<double>>& values() const { return values_; }

 private:
  std::map<std::string, std::vector<double>> values_;
};

/// The parsed text of a spec, before it is checked against a kernel.
struct KernelSpec {
  std::string name;
  std::vector<std::pair<std::string, std::vector<double>>> parameters;  ///< in the order written
};

/// Parses the syntax only. Fails (invalid argument, "kernel spec 'TEXT': why")
/// for an empty name, a part without `=`, an empty or non-numeric value, or
/// a parameter given twice.
Result<KernelSpec> parseKernelSpec(std::string_view text);

}  // namespace fixlag
