#include "fixlag/io/sp3.hpp"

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

constexpr std::size_t kMaxStoredIssues = 1000;
constexpr double kBadClock = 999999.0;  // 999999.999999 µs marks an absent clock

class Sp3Parser {
 public:
  Sp3Parser(const std::string& path, Sp3File& out) : path_(path), out_(out) {}
  const std::optional<Issue>& error() const { return error_; }

  void run() {
    std::ifstream in(path_);
    if (!in) return fail(0, "", 0, "cannot open the file for reading");
    std::string line;
    bool seen_eof = false;
    while (std::getline(in, line)) {
      detail::stripCr(line);
      ++n_;
      if (n_ == 1) {
        if (!firstLine(line)) return;
        continue;
      }
      if (seen_eof) {
        if (!trim(line).empty()) note(n_, "", 0, "text after the 'EOF' line; ignored");
        continue;
      }
      if (line.rfind("EOF", 0) == 0) {
        seen_eof = true;
        continue;
      }
      if (line.rfind("##", 0) == 0) secondLine(line);
      else if (line.rfind("++", 0) == 0 || line.rfind("%f", 0) == 0 || line.rfind("%i", 0) == 0 ||
               line.rfind("/*", 0) == 0 || line.rfind("EP", 0) == 0 || line.rfind("EV", 0) == 0)
        continue;
      else if (line.rfind("+", 0) == 0) satelliteList(line);
      else if (line.rfind("%c", 0) == 0) timeSystem(line);
      else if (line.rfind("*", 0) == 0) epoch(line);
      else if (line.rfind("P", 0) == 0) position(line);
      else if (line.rfind("V", 0) == 0) velocity(line);
      else if (trim(line).empty()) continue;
      else note(n_, "record", 1, "unknown record " + quoted(field(line, 0, 3)) + "; the line is skipped");
    }
    if (in.bad()) return fail(n_, "", 0, "read error");
    if (n_ == 0) return fail(0, "", 0, "empty file: not an SP3 file");
    if (!seen_eof) note(n_, "", 0, "the file ends without an 'EOF' line: truncated?");
    if (out_.declared_epochs > 0 && static_cast<int>(out_.epochs.size()) != out_.declared_epochs)
      note(1, "epochs", 33,
           "the header declares " + std::to_string(out_.declared_epochs) + " epochs, the file has " +
               std::to_string(out_.epochs.size()));
  }

 private:
  void fail(int line, const std::string& f, int column, const std::string& message) {
    error_ = Issue{path_, line, f, column, message};
  }
  void note(int line, const std::string& f, int column, const std::string& message) {
    if (out_.issues.size() < kMaxStoredIssues) out_.issues.push_back(Issue{path_, line, f, column, message});
  }

  static std::optional<CivilTime> time(const std::string& l, int year_col) {
    const auto y = integer(field(l, year_col, 4), 1980, 2100), mo = integer(field(l, year_col + 5, 2), 1, 12),
               d = integer(field(l, year_col + 8, 2), 1, 31), h = integer(field(l, year_col + 11, 2), 0, 23),
               mi = integer(field(l, year_col + 14, 2), 0, 59);
    const auto s = real(field(l, year_col + 17, 11), std::nullopt);
    if (!y || !mo || !d || !h || !mi || !s) return std::nullopt;
    CivilTime t{*y, *mo, *d, *h, *mi, *s};
    if (!isValid(t)) return std::nullopt;
    return t;
  }

  bool firstLine(const std::string& l) {
    if (l.size() < 3 || l[0] != '#' || std::string("abcd").find(l[1]) == std::string::npos)
      return fail(1, "version", 1, "not an SP3 file: the first line starts with '#a', '#b', '#c' or '#d', not " +
                                       quoted(field(l, 0, 2))),
             false;
    out_.version = l[1];
    if (l[2] != 'P' && l[2] != 'V')
      return fail(1, "position_velocity_flag", 3, std::string("'P' or 'V' expected, not '") + l[2] + "'"), false;
    out_.has_velocities = l[2] == 'V';
    const auto t = time(l, 3);
    if (!t) return fail(1, "start", 4, "not a date and time " + quoted(field(l, 3, 28))), false;
    out_.start = *t;
    const auto n = integer(field(l, 32, 7), 0, 10000000, 0);
    if (!n) return fail(1, "epochs", 33, "not a number of epochs " + quoted(field(l, 32, 7))), false;
    out_.declared_epochs = *n;
    out_.coordinate_system = std::string(trim(field(l, 46, 5)));
    out_.orbit_type = std::string(trim(field(l, 52, 3)));
    out_.agency = std::string(trim(field(l, 56, 4)));
    return true;
  }

  void secondLine(const std::string& l) {
    const auto interval = real(field(l, 24, 14), std::nullopt);
    if (!interval || *interval <= 0) return note(n_, "interval", 25, "not an epoch interval " + quoted(field(l, 24, 14)));
    out_.interval = *interval;
  }

  void satelliteList(const std::string& l) {
    for (int j = 0; j < 17; ++j) {
      const std::string_view id = field(l, 9 + 3 * j, 3);
      char system = 'G';
      int prn = 0;
      if (trim(id).empty() || trim(id) == "0" || trim(id) == "00") continue;
      if (!satellite(id, system, prn)) return note(n_, "satellite", 10 + 3 * j, "not a satellite " + quoted(id));
      char buf[8];
      std::snprintf(buf, sizeof buf, "%c%02d", system, prn);
      out_.satellite_ids.emplace_back(buf);
    }
  }

  void timeSystem(const std::string& l) {
    if (seen_time_system_) return;  // the second %c line is unused
    seen_time_system_ = true;
    const std::string ts(trim(field(l, 9, 3)));
    if (ts.empty() || ts == "ccc") return;
    if (!parseTimeSystem(ts, out_.time_system)) note(n_, "time_system", 10, "unknown time system " + quoted(ts) + "; GPS assumed");
  }

  static bool satellite(std::string_view id, char& system, int& prn) {
    if (id.size() != 3) return false;
    system = id[0] == ' ' ? 'G' : id[0];
    if (std::string_view("GRECJSIL").find(system) == std::string_view::npos) return false;
    const auto n = integer(id.substr(1), 1, 99);
    if (!n) return false;
    prn = *n;
    return true;
  }

  void epoch(const std::string& l) {
    const auto t = time(l, 3);
    current_ = nullptr;
    if (!t) return note(n_, "epoch", 4, "not a date and time " + quoted(field(l, 3, 28)) + "; the epoch is skipped");
    const double s = secondsSinceGpsEpoch(*t);
    if (!out_.epochs.empty() && s <= last_epoch_)
      return note(n_, "epoch", 4, "time " + t->toString() + " is not after the previous epoch; the epoch is skipped");
    last_epoch_ = s;
    out_.epochs.push_back(Sp3Epoch{*t, n_, {}});
    current_ = &out_.epochs.back();
  }

  void position(const std::string& l) {
    if (!current_) return note(n_, "epoch", 1, "a position record without a valid epoch before it; skipped");
    Sp3Satellite s;
    s.line = n_;
    if (!satellite(field(l, 1, 3), s.system, s.prn))
      return note(n_, "satellite", 2, "not a satellite " + quoted(field(l, 1, 3)) + "; the record is skipped");
    static const char* kNames[4] = {"x", "y", "z", "clock"};
    double v[4];
    for (int j = 0; j < 4; ++j) {
      const auto x = real(field(l, 4 + 14 * j, 14), j == 3 ? std::optional<double>(kBadClock + 0.999999) : std::nullopt);
      if (!x) return note(n_, kNames[j], 5 + 14 * j, "not a number " + quoted(field(l, 4 + 14 * j, 14)) + "; the record is skipped");
      v[j] = *x;
    }
    s.has_position = !(v[0] == 0 && v[1] == 0 && v[2] == 0);
    const double r = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    if (s.has_position && (r < 6.4e3 || r > 5e4))  // km: from the ground to beyond GEO
      return note(n_, "x", 5, "position " + std::to_string(r) + " km from the centre is not a satellite's; the record is skipped");
    for (int j = 0; j < 3; ++j) s.position[static_cast<std::size_t>(j)] = v[j] * 1e3;
    s.has_clock = std::abs(v[3]) < kBadClock;
    s.clock = s.has_clock ? v[3] * 1e-6 : 0.0;
    s.clock_event = l.size() > 74 && l[74] == 'E';
    s.clock_predicted = l.size() > 75 && l[75] == 'P';
    s.maneuver = l.size() > 78 && l[78] == 'M';
    s.orbit_predicted = l.size() > 79 && l[79] == 'P';
    current_->satellites.push_back(s);
  }

  void velocity(const std::string& l) {
    if (!current_) return note(n_, "epoch", 1, "a velocity record without a valid epoch before it; skipped");
    char system = 'G';
    int prn = 0;
    if (!satellite(field(l, 1, 3), system, prn))
      return note(n_, "satellite", 2, "not a satellite " + quoted(field(l, 1, 3)) + "; the record is skipped");
    Sp3Satellite* s = nullptr;
    for (auto& x : current_->satellites)
      if (x.system == system && x.prn == prn) s = &x;
    if (!s) return note(n_, "satellite", 2, "a velocity without the satellite's position record; skipped");
    static const char* kNames[4] = {"vx", "vy", "vz", "clock_rate"};
    double v[4];
    for (int j = 0; j < 4; ++j) {
      const auto x = real(field(l, 4 + 14 * j, 14), j == 3 ? std::optional<double>(kBadClock + 0.999999) : std::nullopt);
      if (!x) return note(n_, kNames[j], 5 + 14 * j, "not a number " + quoted(field(l, 4 + 14 * j, 14)) + "; the record is skipped");
      v[j] = *x;
    }
    for (int j = 0; j < 3; ++j) s->velocity[static_cast<std::size_t>(j)] = v[j] * 0.1;  // dm/s
    s->has_velocity = true;
    s->clock_rate = std::abs(v[3]) < kBadClock ? v[3] * 1e-10 : 0.0;  // 1e-4 µs/s
  }

  const std::string& path_;
  Sp3File& out_;
  std::optional<Issue> error_;
  int n_ = 0;
  Sp3Epoch* current_ = nullptr;
  double last_epoch_ = 0;
  bool seen_time_system_ = false;
};

}  // namespace

Result<Sp3File> loadSp3(const std::string& path) {
  try {
    Sp3File out;
    Sp3Parser parser(path, out);
    parser.run();
    if (parser.error()) return parser.error()->toStatus();
    return out;
  } catch (const std::exception& e) {
    return Status::internal(Issue{path, 0, "", 0, std::string("internal error: ") + e.what()}.toString());
  }
}

}  // namespace fixlag::io
