#include "fixlag/io/line_parser.hpp"

#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

namespace fixlag::io {
namespace {

constexpr const char* kPseudorangeFields[] = {
    "time", "pseudorange", "variance", "sat_x", "sat_y", "sat_z",
    "satellite_id", "system", "elevation", "cn0"};
constexpr const char* kOdometryFields[] = {
    "time", "vel_x", "vel_y", "vel_z", "rate_x", "rate_y", "rate_z",
    "var_vel_x", "var_vel_y", "var_vel_z", "var_rate_x", "var_rate_y", "var_rate_z"};
constexpr const char* kImuFields[] = {
    "time", "force_x", "force_y", "force_z", "rate_x", "rate_y", "rate_z",
    "var_force_x", "var_force_y", "var_force_z", "var_rate_x", "var_rate_y", "var_rate_z"};
constexpr const char* kPointFields[] = {"time", "x", "y", "z"};

// Splits on blanks (space, tab, CR) without allocating per word.
std::vector<std::string_view> splitWords(std::string_view text) {
  std::vector<std::string_view> words;
  std::size_t i = 0;
  const auto blank = [](char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; };
  while (i < text.size()) {
    while (i < text.size() && blank(text[i])) ++i;
    const std::size_t start = i;
    while (i < text.size() && !blank(text[i])) ++i;
    if (i > start) words.push_back(text.substr(start, i - start));
  }
  return words;
}

std::string formatNumber(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  // Shortest form that still reads back: try fewer digits first.
  for (int digits = 1; digits <= 17; ++digits) {
    char shorter[64];
    std::snprintf(shorter, sizeof shorter, "%.*g", digits, v);
    if (std::strtod(shorter, nullptr) == v) return shorter;
  }
  return buf;
}

// Parses the fields of one line of a known type; the first problem ends it.
class FieldParser {
 public:
  FieldParser(const std::vector<std::string_view>& words, const char* const* names,
              int n_fields, ParsedLine& out, const std::string& file, int line)
      : words_(words), names_(names), n_fields_(n_fields), out_(out), file_(file), line_(line) {}

  bool checkCount() {
    const int have = static_cast<int>(words_.size()) - 1;
    if (have >= n_fields_) return true;
    return fail(have, "missing: the line has " + std::to_string(words_.size()) +
                          " columns, " + out_.type + " needs " +
                          std::to_string(n_fields_ + 1));
  }

  // Field i (0-based after the type word) as a finite number.
  bool number(int i, double& value) {
    const std::string_view w = words_[static_cast<std::size_t>(i) + 1];
    const char* first = w.data();
    const char* last = w.data() + w.size();
    if (first != last && *first == '+') ++first;  // from_chars rejects a leading '+'
    const auto [ptr, ec] = std::from_chars(first, last, value);
    if (ec == std::errc::result_out_of_range) return fail(i, "number out of range '" + std::string(w) + "'");
    if (ec != std::errc() || ptr != last) return fail(i, "not a number '" + std::string(w) + "'");
    if (!std::isfinite(value)) return fail(i, "not a finite number '" + std::string(w) + "'");
    return true;
  }

  bool variance(int i, double& value) {
    if (!number(i, value)) return false;
    if (value < 0) return fail(i, "negative value " + formatNumber(value));
    if (value == 0) return fail(i, "zero value (a variance must be positive)");
    return true;
  }

  // A number inside [lo, hi]; `what` says why the range (for the message).
  bool inRange(int i, double value, double lo, double hi, const char* what) {
    if (value >= lo && value <= hi) return true;
    return fail(i, formatNumber(value) + " is outside " + formatNumber(lo) + " .. " + formatNumber(hi) + " (" + what + ")");
  }

  bool integer(int i, long& value) {
    const std::string_view w = words_[static_cast<std::size_t>(i) + 1];
    const char* first = w.data();
    const char* last = w.data() + w.size();
    if (first != last && *first == '+') ++first;
    const auto [ptr, ec] = std::from_chars(first, last, value);
    if (ec != std::errc() || ptr != last) return fail(i, "not an integer '" + std::string(w) + "'");
    return true;
  }

  bool fail(int i, std::string message) {
    out_.kind = ParsedLine::Kind::kInvalid;
    out_.issue.file = file_;
    out_.issue.line = line_;
    out_.issue.field = i < n_fields_ ? names_[i] : "";
    out_.issue.column = i + 2;  // the type word is column 1
    out_.issue.message = std::move(message);
    return false;
  }

 private:
  const std::vector<std::string_view>& words_;
  const char* const* names_;
  int n_fields_;
  ParsedLine& out_;
  const std::string& file_;
  int line_;
};

template <std::size_t N>
bool numbers(FieldParser& p, int first, std::array<double, N>& out) {
  for (std::size_t k = 0; k < N; ++k)
    if (!p.number(first + static_cast<int>(k), out[k])) return false;
  return true;
}

template <std::size_t N>
bool variances(FieldParser& p, int first, std::array<double, N>& out) {
  for (std::size_t k = 0; k < N; ++k)
    if (!p.variance(first + static_cast<int>(k), out[k])) return false;
  return true;
}

void parsePseudorange(const std::vector<std::string_view>& w, ParsedLine& out,
                      const std::string& file, int line) {
  FieldParser p(w, kPseudorangeFields, 10, out, file, line);
  PseudorangeRecord r;
  r.line = line;
  long id = 0;
  long system = 0;
  if (!p.checkCount() || !p.number(0, r.time) || !p.number(1, r.pseudorange) ||
      !p.variance(2, r.variance) || !numbers(p, 3, r.satellite) || !p.integer(6, id) ||
      !p.integer(7, system))
    return;
  // Plausibility, so that one absurd value cannot throw the estimate off
  // the planet: a GNSS pseudorange is 1.9e7-4.2e7 m plus at most a few
  // receiver-clock milliseconds; every navigation satellite orbits at a
  // radius of 2.5e7-4.3e7 m; a range's σ is millimetres to kilometres.
  if (!p.inRange(1, r.pseudorange, 1.0e6, 1.0e8, "not a GNSS pseudorange, m") ||
      !p.inRange(2, r.variance, 1.0e-6, 1.0e8, "a pseudorange variance, m^2"))
    return;
  const double radius = std::hypot(r.satellite[0], r.satellite[1], r.satellite[2]);
  if (!(radius >= 1.0e7 && radius <= 1.0e8)) {
    p.fail(3, "satellite at " + formatNumber(radius) + " m from the earth's centre (an orbit is 1e7 .. 1e8 m)");
    return;
  }
  if (!isValidConstellationCode(system)) {
    p.fail(7, "unknown constellation code " + std::to_string(system) +
                  " (valid: 1, 2, 4, 8, 16, 32)");
    return;
  }
  if (!p.number(8, r.elevation_deg) || !p.number(9, r.cn0_dbhz)) return;
  r.satellite_id = static_cast<int>(id);
  r.system = static_cast<Constellation>(system);
  out.kind = ParsedLine::Kind::kRecord;
  out.record = r;
}

template <typename R>
void parseSixPlusSix(const std::vector<std::string_view>& w, const char* const* names,
                     ParsedLine& out, const std::string& file, int line,
                     std::array<double, 3> R::*first, std::array<double, 3> R::*second, double first_limit,
                     double second_limit, const char* first_what, const char* second_what) {
  FieldParser p(w, names, 13, out, file, line);
  R r;
  r.line = line;
  if (!p.checkCount() || !p.number(0, r.time) || !numbers(p, 1, r.*first) ||
      !numbers(p, 4, r.*second) || !variances(p, 7, r.variances))
    return;
  for (int k = 0; k < 3; ++k)
    if (!p.inRange(1 + k, (r.*first)[k], -first_limit, first_limit, first_what) ||
        !p.inRange(4 + k, (r.*second)[k], -second_limit, second_limit, second_what))
      return;
  for (int k = 0; k < 6; ++k)
    if (!p.inRange(7 + k, r.variances[k], 1e-16, 1e12, "a variance of this record")) return;
  out.kind = ParsedLine::Kind::kRecord;
  out.record = r;
}

void parsePoint(const std::vector<std::string_view>& w, ParsedLine& out,
                const std::string& file, int line) {
  FieldParser p(w, kPointFields, 4, out, file, line);
  PointRecord r;
  r.line = line;
  if (!p.checkCount() || !p.number(0, r.time) || !numbers(p, 1, r.position)) return;
  out.kind = ParsedLine::Kind::kRecord;
  out.record = r;
}

}  // namespace

double recordTime(const Record& record) {
  return std::visit([](const auto& r) { return r.time; }, record);
}

bool isValidConstellationCode(long code) {
  return code == 1 || code == 2 || code == 4 || code == 8 || code == 16 || code == 32;
}

const char* constellationName(Constellation system) {
  switch (system) {
    case Constellation::kGps: return "GPS";
    case Constellation::kSbas: return "SBAS";
    case Constellation::kGlonass: return "GLONASS";
    case Constellation::kGalileo: return "Galileo";
    case Constellation::kQzss: return "QZSS";
    case Constellation::kBeidou: return "BeiDou";
  }
  return "unknown";
}

ParsedLine parseLine(std::string_view text, const std::string& file, int line_number) {
  ParsedLine out;
  const std::vector<std::string_view> words = splitWords(text);
  if (words.empty() || words.front().front() == '#') return out;  // kEmpty
  out.type = std::string(words.front());
  if (out.type == "pseudorange3") {
    parsePseudorange(words, out, file, line_number);
  } else if (out.type == "odom3") {
    parseSixPlusSix<OdometryRecord>(words, kOdometryFields, out, file, line_number, &OdometryRecord::velocity,
                                    &OdometryRecord::turn_rate, 1e3, 1e2, "a vehicle speed, m/s",
                                    "a vehicle turn rate, rad/s");
  } else if (out.type == "imu") {
    parseSixPlusSix<ImuRecord>(words, kImuFields, out, file, line_number, &ImuRecord::specific_force,
                               &ImuRecord::angular_rate, 1e4, 1e3, "a specific force, m/s^2",
                               "an angular rate, rad/s");
  } else if (out.type == "point3") {
    parsePoint(words, out, file, line_number);
  } else {
    out.kind = ParsedLine::Kind::kUnknown;
  }
  return out;
}

}  // namespace fixlag::io
