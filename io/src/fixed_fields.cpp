#include "fixed_fields.hpp"

#include <charconv>
#include <cmath>
#include <cstdlib>

namespace fixlag::io::detail {

std::string_view trim(std::string_view s) {
  const auto blank = [](char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; };
  std::size_t a = 0, b = s.size();
  while (a < b && blank(s[a])) ++a;
  while (b > a && blank(s[b - 1])) --b;
  return s.substr(a, b - a);
}

std::string_view field(std::string_view line, int column, int width) {
  if (column < 0 || width <= 0 || static_cast<std::size_t>(column) >= line.size()) return {};
  return line.substr(static_cast<std::size_t>(column), static_cast<std::size_t>(width));
}

std::optional<double> real(std::string_view text, std::optional<double> blank) {
  const std::string_view t = trim(text);
  if (t.empty()) return blank;
  if (t.size() > 40) return std::nullopt;
  char buf[48];
  std::size_t n = 0;
  for (char c : t) {
    if (c == 'D' || c == 'd') c = 'E';
    // strtod would read hex floats, "inf" and "nan": not numbers of these formats.
    if (!((c >= '0' && c <= '9') || c == '.' || c == '+' || c == '-' || c == 'E' || c == 'e')) return std::nullopt;
    buf[n++] = c;
  }
  buf[n] = '\0';
  char* end = nullptr;
  const double v = std::strtod(buf, &end);
  if (end != buf + n || !std::isfinite(v)) return std::nullopt;
  return v;
}

std::optional<int> integer(std::string_view text, int lo, int hi, std::optional<int> blank) {
  std::string_view t = trim(text);
  if (t.empty()) return blank;
  if (t.front() == '+') t.remove_prefix(1);
  long v = 0;
  const auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
  if (ec != std::errc() || ptr != t.data() + t.size() || v < lo || v > hi) return std::nullopt;
  return static_cast<int>(v);
}

std::string quoted(std::string_view text) {
  std::string_view t = trim(text);
  std::string out = "'";
  for (char c : t.substr(0, 40)) out += (c >= 32 && c < 127) ? c : '?';
  if (t.size() > 40) out += "...";
  return out + "'";
}

}  // namespace fixlag::io::detail
