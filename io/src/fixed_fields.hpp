// Fixed-column fields of the RINEX, SP3 and DCB formats (private to io):
// columns are 0-based here and reported 1-based in Issues.
#pragma once

#include <optional>
#include <string>
#include <string_view>

namespace fixlag::io::detail {

/// The text without leading and trailing blanks.
std::string_view trim(std::string_view s);

/// Columns [column, column + width) of the line; shorter or empty past its end.
std::string_view field(std::string_view line, int column, int width);

/// A Fortran-style real ("0.2270D-04", "-.5E+01", "12.", "1.5d3"): finite,
/// nothing else in the field. Blank gives `blank` (RINEX writes unknown and
/// spare values as blanks); nullopt when not a number.
std::optional<double> real(std::string_view text, std::optional<double> blank = 0.0);

/// An integer in [lo, hi]; blank gives `blank`.
std::optional<int> integer(std::string_view text, int lo, int hi, std::optional<int> blank = std::nullopt);

/// "'text'" of a field, trimmed, for messages; at most 40 characters.
std::string quoted(std::string_view text);

/// Removes a trailing CR (files written on Windows).
inline void stripCr(std::string& line) {
  if (!line.empty() && line.back() == '\r') line.pop_back();
}

/// The header label of a RINEX header line (columns 61-80, trimmed).
inline std::string_view headerLabel(std::string_view line) { return trim(field(line, 60, 20)); }

}  // namespace fixlag::io::detail
