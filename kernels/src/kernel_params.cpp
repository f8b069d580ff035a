#include "fixlag/kernels/kernel_params.hpp"

#include <cerrno>
#include <cstdlib>
#include <initializer_list>
#include <limits>

namespace fixlag {
namespace {

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

// Builds messages piecewise (GCC 12 warns falsely about "literal" + std::string).
std::string cat(std::initializer_list<std::string_view> parts) {
  std::string out;
  for (std::string_view p : parts) out.append(p);
  return out;
}

std::vector<std::string_view> split(std::string_view s, char sep) {
  std::vector<std::string_view> parts;
  std::size_t start = 0;
  for (std::size_t i = 0; i <= s.size(); ++i) {
    if (i == s.size() || s[i] == sep) {
      parts.push_back(s.substr(start, i - start));
      start = i + 1;
    }
  }
  return parts;
}

// strtod, not from_chars: it also reads "inf" and "-inf" (adaptive's α = −∞).
std::optional<double> parseNumber(std::string_view text) {
  const std::string s(trim(text));
  if (s.empty()) return std::nullopt;
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(s.c_str(), &end);
  if (end != s.c_str() + s.size() || errno == ERANGE) return std::nullopt;
  return v;
}

}  // namespace

double KernelParams::scalar(const std::string& name) const {
  const auto& v = list(name);
  return v.empty() ? std::numeric_limits<double>::quiet_NaN() : v.front();
}

const std::vector<double>& KernelParams::list(const std::string& name) const {
  static const std::vector<double> kNone;
  const auto it = values_.find(name);
  return it == values_.end() ? kNone : it->second;
}

Result<KernelSpec> parseKernelSpec(std::string_view text) {
  auto fail = [&](const std::string& why) -> Result<KernelSpec> {
    return Status::invalidArgument(cat({"kernel spec '", text, "': ", why}));
  };
  const auto parts = split(text, ':');
  KernelSpec spec;
  spec.name = std::string(trim(parts.front()));
  if (spec.name.empty()) return fail("no kernel name (expected e.g. 'huber' or 'huber:k=2')");
  for (std::size_t i = 1; i < parts.size(); ++i) {
    const std::string_view part = trim(parts[i]);
    const std::size_t eq = part.find('=');
    if (eq == std::string_view::npos)
      return fail(cat({"'", part, "' is not of the form name=value"}));
    const std::string name(trim(part.substr(0, eq)));
    if (name.empty()) return fail(cat({"'", part, "' has no parameter name"}));
    std::vector<double> values;
    for (std::string_view v : split(part.substr(eq + 1), ',')) {
      const auto number = parseNumber(v);
      if (!number)
        return fail(cat({"parameter '", name, "': '", trim(v), "' is not a number"}));
      values.push_back(*number);
    }
    for (const auto& [seen, unused] : spec.parameters)
      if (seen == name) return fail(cat({"parameter '", name, "' given twice"}));
    spec.parameters.emplace_back(name, std::move(values));
  }
  return spec;
}

}  // namespace fixlag
