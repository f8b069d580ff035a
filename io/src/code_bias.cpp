#include "fixlag/io/code_bias.hpp"

#include <cmath>
#include <exception>
#include <fstream>
#include <optional>

#include "fixed_fields.hpp"

namespace fixlag::io {
namespace {

using detail::field;
using detail::integer;
using detail::quoted;
using detail::real;
using detail::trim;

// Columns of one value of the "***   ****************    *****.***" line.
struct Column {
  int start = 0, width = 0;
};

// The groups of '*' of the column line: id, station name, value, rms.
std::vector<Column> columnsOf(const std::string& l) {
  std::vector<Column> c;
  for (std::size_t i = 0; i < l.size();) {
    if (l[i] != '*') {
      ++i;
      continue;
    }
    std::size_t j = i;
    while (j < l.size() && (l[j] == '*' || l[j] == '.')) ++j;
    c.push_back({static_cast<int>(i), static_cast<int>(j - i)});
    i = j;
  }
  return c;
}

// "(P1-C1)" of a title line, if any.
std::string kindOf(const std::string& l) {
  const auto open = l.find('(');
  const auto close = l.find(')', open == std::string::npos ? 0 : open);
  if (open != std::string::npos && close != std::string::npos && close > open + 1 && close - open <= 8)
    return l.substr(open + 1, close - open - 1);
  for (const char* k : {"P1-C1", "P1-P2", "P2-C2", "C1-P2", "C1-C2"})
    if (l.find(k) != std::string::npos) return k;
  return "";
}

}  // namespace

Result<CodeBiasFile> loadCodeBiases(const std::string& path) {
  try {
    std::ifstream in(path);
    if (!in) return Issue{path, 0, "", 0, "cannot open the file for reading"}.toStatus();
    CodeBiasFile out;
    std::string l;
    int n = 0;
    std::vector<Column> columns;
    const auto note = [&](int line, const std::string& f, int column, const std::string& m) {
      if (out.issues.size() < 1000) out.issues.push_back(Issue{path, line, f, column, m + "; the line is skipped"});
    };
    while (std::getline(in, l)) {
      detail::stripCr(l);
      ++n;
      if (columns.empty()) {
        if (l.find("CODE BIASES") != std::string::npos || (n == 1 && out.kind.empty())) {
          const std::string k = kindOf(l);
          if (!k.empty()) out.kind = k;
        }
        if (l.rfind("***", 0) == 0) {
          columns = columnsOf(l);
          if (columns.size() < 4)
            return Issue{path, n, "columns", 1, "the '***' line has " + std::to_string(columns.size()) +
                                                    " columns; 4 expected (id, station, value, rms)"}
                .toStatus();
          if (out.kind.empty())
            return Issue{path, 1, "kind", 1, "no code pair like '(P1-C1)' in the title: not a CODE DCB file"}.toStatus();
        }
        continue;
      }
      if (trim(l).empty()) continue;
      CodeBias b;
      b.line = n;
      const std::string_view id = field(l, columns[0].start, columns[0].width);
      b.system = id.empty() ? ' ' : id[0];
      if (std::string_view("GRECJ").find(b.system) == std::string_view::npos || b.system == '\0') {
        note(n, "prn", columns[0].start + 1, "not a satellite or system " + quoted(id));
        continue;
      }
      const std::string_view prn = trim(id.substr(1));
      b.station = std::string(trim(field(l, columns[0].start + 1, columns[1].start + columns[1].width - columns[0].start - 1)));
      if (!prn.empty()) {
        const auto p = integer(prn, 1, 99);
        if (!p) {
          note(n, "prn", columns[0].start + 1, "not a satellite " + quoted(id));
          continue;
        }
        b.prn = *p;
      } else if (b.station.empty()) {
        note(n, "station", columns[1].start + 1, "neither a satellite nor a station");
        continue;
      }
      // Values may overflow their asterisks by a character or two: read up to the next column.
      const auto v = real(field(l, columns[1].start + columns[1].width, columns[2].start + columns[2].width - columns[1].start - columns[1].width), std::nullopt);
      const auto r = real(field(l, columns[3].start - 2, columns[3].width + 2), std::nullopt);
      if (!v || std::abs(*v) > 1000.0) {
        note(n, "value", columns[2].start + 1, "not a bias in ns " + quoted(field(l, columns[2].start, columns[2].width)));
        continue;
      }
      if (!r || *r < 0) {
        note(n, "rms", columns[3].start + 1, "not an rms in ns " + quoted(field(l, columns[3].start, columns[3].width)));
        continue;
      }
      b.value_ns = *v;
      b.rms_ns = *r;
      (b.prn > 0 ? out.satellites : out.stations).push_back(std::move(b));
    }
    if (in.bad()) return Issue{path, n, "", 0, "read error"}.toStatus();
    if (n == 0) return Issue{path, 0, "", 0, "empty file: not a DCB file"}.toStatus();
    if (columns.empty())
      return Issue{path, n, "", 0, "no '***' column line before the values: not a CODE DCB file"}.toStatus();
    return out;
  } catch (const std::exception& e) {
    return Status::internal(Issue{path, 0, "", 0, std::string("internal error: ") + e.what()}.toString());
  }
}

}  // namespace fixlag::io
