// Fixed-column fields of the RINEX, SP3 and DCB formats (private to io):
// columns are 0-based here and reported 1-based in Issues.
#pragma once

#include <istream>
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

/// Lines of a stream, numbered, CR removed, with one line of look-back: a
/// parser that reads one line too far (the start of the next record) puts
/// it back.
class LineSource {
 public:
  explicit LineSource(std::istream& in) : in_(&in) {}
  bool next(std::string& line) {
    if (pending_) {
      line = std::move(*pending_);
      pending_.reset();
      ++line_;
      return true;
    }
    if (!std::getline(*in_, line)) return false;
    stripCr(line);
    ++line_;
    ++read_;
    return true;
  }
  /// Puts the line just read back, to be read again.
  void unread(std::string line) {
    pending_ = std::move(line);
    --line_;
  }
  int line() const { return line_; }   ///< number of the line last read (1-based)
  long read() const { return read_; }  ///< lines taken from the stream
  bool bad() const { return in_->bad(); }

 private:
  std::istream* in_;
  std::optional<std::string> pending_;
  int line_ = 0;
  long read_ = 0;
};

}  // namespace fixlag::io::detail
