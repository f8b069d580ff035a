#include "fixlag/io/rinex_nav.hpp"

#include <cctype>
#include <cmath>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <optional>

namespace fixlag::io {
namespace {

// Where the values of a record's lines start, per version: RINEX 2 puts the
// first broadcast-orbit value at column 4, RINEX 3 at column 5 (1-based).
struct Layout {
  int first_value;  ///< 0-based column of the epoch line's first clock value
  int orbit_value;  ///< 0-based column of an orbit line's first value
};
constexpr Layout kRinex2{22, 3};
constexpr Layout kRinex3{23, 4};
constexpr int kWidth = 19;
constexpr double kMaxTgd = 128.0 / 2147483648.0;  // s: 2^7 steps of 2^-31 s

const char* const kOrbitNames[28] = {
    "IODE", "Crs",  "delta_n", "M0",     "Cuc",          "e",         "Cus",        "sqrt_A",
    "toe",  "Cic",  "OMEGA0",  "Cis",    "i0",           "Crc",       "omega",      "OMEGA_DOT",
    "IDOT", "L2_codes", "gps_week", "L2_P_flag", "sv_accuracy", "sv_health", "TGD", "IODC",
    "transmission_time", "fit_interval", "spare1", "spare2"};

std::string trim(const std::string& s) {
  std::size_t a = 0, b = s.size();
  while (a < b && std::isspace(static_cast<unsigned char>(s[a]))) ++a;
  while (b > a && std::isspace(static_cast<unsigned char>(s[b - 1]))) --b;
  return s.substr(a, b - a);
}

std::string field(const std::string& line, int column, int width) {
  if (column >= static_cast<int>(line.size())) return "";
  return line.substr(static_cast<std::size_t>(column), static_cast<std::size_t>(width));
}

// A Fortran-style number ("0.2270D-04", "-.5E+01"); blank is 0, as RINEX
// writes unknown or spare values.
std::optional<double> number(const std::string& text) {
  std::string s = trim(text);
  if (s.empty()) return 0.0;
  for (char& c : s)
    if (c == 'D' || c == 'd') c = 'E';
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end != s.c_str() + s.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

std::optional<int> integer(const std::string& text) {
  const std::string s = trim(text);
  if (s.empty()) return std::nullopt;
  char* end = nullptr;
  const long v = std::strtol(s.c_str(), &end, 10);
  if (end != s.c_str() + s.size() || v < -100000 || v > 100000) return std::nullopt;
  return static_cast<int>(v);
}

// Lines a RINEX 3 record takes, by its system letter (0: unknown).
int recordLines(char system) {
  switch (system) {
    case 'G': case 'E': case 'J': case 'C': case 'I': return 8;
    case 'R': case 'S': return 4;
    default: return 0;
  }
}

class NavParser {
 public:
  NavParser(const std::string& path, NavFile& out) : path_(path), out_(out) {}

  /// The first problem that makes the file unusable; none after a successful run().
  const std::optional<Issue>& error() const { return error_; }

  void run() {
    std::ifstream in(path_);
    if (!in) return fail(0, "", 0, "cannot open the file for reading");
    std::string line;
    while (std::getline(in, line)) {
      if (!line.empty() && line.back() == '\r') line.pop_back();
      lines_.push_back(line);
    }
    if (lines_.empty()) return fail(0, "", 0, "empty file: not a RINEX navigation file");
    if (!readHeader()) return;
    const bool v3 = out_.version >= 3.0;
    std::size_t i = header_lines_;
    while (i < lines_.size()) {
      if (trim(lines_[i]).empty()) {
        ++i;
        continue;
      }
      i = v3 ? readRecord3(i) : readRecord2(i);
    }
  }

 private:
  void fail(int line, const std::string& field_name, int column, const std::string& message) {
    error_ = Issue{path_, line, field_name, column, message};
  }
  void skip(int line, const std::string& field_name, int column, const std::string& message) {
    out_.issues.push_back(Issue{path_, line, field_name, column, message + "; the record is skipped"});
  }

  bool readHeader() {
    const std::string& first = lines_[0];
    if (first.find("RINEX VERSION / TYPE") == std::string::npos)
      return fail(1, "", 0, "no 'RINEX VERSION / TYPE' header line: not a RINEX file"), false;
    const auto version = number(field(first, 0, 9));
    if (!version || *version < 2.0 || *version >= 4.0)
      return fail(1, "version", 1, "RINEX version '" + trim(field(first, 0, 9)) + "': versions 2.x and 3.x are read"), false;
    out_.version = *version;
    const char type = field(first, 20, 1).empty() ? ' ' : first[20];
    if (type != 'N')
      return fail(1, "file_type", 21,
                  std::string("file type '") + type + "': not a GPS navigation file (a GLONASS one is 'G' in RINEX 2)"),
             false;
    if (*version >= 3.0) {
      const char system = field(first, 40, 1).empty() ? ' ' : first[40];
      if (system != 'G' && system != 'M')
        return fail(1, "satellite_system", 41,
                    std::string("satellite system '") + system + "': no GPS records (G or M expected)"),
               false;
    }
    for (std::size_t i = 0; i < lines_.size(); ++i) {
      if (lines_[i].find("END OF HEADER") != std::string::npos) {
        header_lines_ = i + 1;
        return true;
      }
    }
    return fail(static_cast<int>(lines_.size()), "", 0, "no 'END OF HEADER' line"), false;
  }

  // Reads the values of lines [i+1, i+7] into e.orbit; false after reporting.
  bool readOrbit(std::size_t i, int orbit_value, GpsEphemeris& e) {
    if (i + 8 > lines_.size())
      return skip(static_cast<int>(i + 1), "", 0, "the record is cut short (8 lines expected)"), false;
    for (int k = 0; k < 7; ++k) {
      const std::string& l = lines_[i + 1 + static_cast<std::size_t>(k)];
      for (int j = 0; j < 4; ++j) {
        const int idx = 4 * k + j;
        const int column = orbit_value + kWidth * j;
        const auto v = number(field(l, column, kWidth));
        if (!v) {
          skip(static_cast<int>(i + 2 + static_cast<std::size_t>(k)), kOrbitNames[idx], column + 1,
               "not a number '" + trim(field(l, column, kWidth)) + "'");
          return false;
        }
        e.orbit[static_cast<std::size_t>(idx)] = *v;
      }
    }
    // The message carries TGD in 8 bits of 2^-31 s: anything beyond is a
    // corrupted field, and it would move every range of the satellite.
    if (std::abs(e.tgd()) > kMaxTgd) {
      const int column = orbit_value + kWidth * 2;
      skip(static_cast<int>(i + 7), "TGD", column + 1,
           "group delay " + trim(field(lines_[i + 6], column, kWidth)) +
               " s is beyond the +-5.96e-8 s the GPS message can carry");
      return false;
    }
    return true;
  }

  bool readClock(const std::string& l, int first_value, int line, GpsEphemeris& e) {
    double* dst[3] = {&e.af0, &e.af1, &e.af2};
    const char* names[3] = {"af0", "af1", "af2"};
    for (int j = 0; j < 3; ++j) {
      const int column = first_value + kWidth * j;
      const auto v = number(field(l, column, kWidth));
      if (!v) return skip(line, names[j], column + 1, "not a number '" + trim(field(l, column, kWidth)) + "'"), false;
      *dst[j] = *v;
    }
    return true;
  }

  // Where the epoch line's fields are (0-based column, width).
  struct EpochColumns {
    int prn, prn_width, year, year_width, month, day, hour, minute, second, second_width;
    Layout values;
  };
  static constexpr EpochColumns kEpoch2{0, 2, 3, 2, 6, 9, 12, 15, 17, 5, kRinex2};
  static constexpr EpochColumns kEpoch3{1, 2, 4, 4, 9, 12, 15, 18, 21, 2, kRinex3};

  // The GPS record starting at line i; returns the line after it.
  std::size_t readGps(std::size_t i, const EpochColumns& c) {
    const std::string& l = lines_[i];
    const int line = static_cast<int>(i + 1);
    const auto prn = integer(field(l, c.prn, c.prn_width));
    if (!prn || *prn < 1 || *prn > 99) {
      skip(line, "prn", c.prn + 1, "not a satellite number '" + trim(field(l, c.prn, c.prn_width)) + "'");
      return i + 8;
    }
    const auto year = integer(field(l, c.year, c.year_width)), month = integer(field(l, c.month, 2)),
               day = integer(field(l, c.day, 2)), hour = integer(field(l, c.hour, 2)),
               minute = integer(field(l, c.minute, 2));
    const auto second = number(field(l, c.second, c.second_width));
    if (!year || !month || !day || !hour || !minute || !second || *month < 1 || *month > 12 || *day < 1 ||
        *day > 31) {
      skip(line, "toc", c.year + 1, "not a date and time '" + trim(field(l, c.year, c.values.first_value - c.year)) + "'");
      return i + 8;
    }
    GpsEphemeris e;
    e.line = line;
    e.prn = *prn;
    e.year = c.year_width == 2 ? (*year < 80 ? 2000 + *year : 1900 + *year) : *year;
    e.month = *month, e.day = *day, e.hour = *hour, e.minute = *minute, e.second = *second;
    if (readClock(l, c.values.first_value, line, e) && readOrbit(i, c.values.orbit_value, e)) out_.gps.push_back(e);
    return i + 8;
  }

  std::size_t readRecord2(std::size_t i) { return readGps(i, kEpoch2); }

  std::size_t readRecord3(std::size_t i) {
    const std::string& l = lines_[i];
    const char system = l.empty() ? ' ' : l[0];
    const int n = recordLines(system);
    if (n == 0) {
      skip(static_cast<int>(i + 1), "satellite_system", 1, std::string("unknown satellite system '") + system + "'");
      // On to the next line that starts a record.
      std::size_t j = i + 1;
      while (j < lines_.size() && (lines_[j].empty() || lines_[j][0] == ' ')) ++j;
      return j;
    }
    if (system != 'G') {
      ++out_.other_records;
      return i + static_cast<std::size_t>(n);
    }
    return readGps(i, kEpoch3);
  }

  const std::string& path_;
  NavFile& out_;
  std::optional<Issue> error_;
  std::vector<std::string> lines_;
  std::size_t header_lines_ = 0;
};

}  // namespace

Result<NavFile> loadRinexNav(const std::string& path) {
  try {
    NavFile out;
    NavParser parser(path, out);
    parser.run();
    if (parser.error()) return parser.error()->toStatus();
    return out;
  } catch (const std::exception& e) {  // allocation failure and the like
    return Status::internal(Issue{path, 0, "", 0, std::string("internal error: ") + e.what()}.toString());
  }
}

}  // namespace fixlag::io
