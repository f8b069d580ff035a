#include "fixlag/io/rinex_obs.hpp"

#include <algorithm>
#include <cmath>
#include <exception>

#include "fixed_fields.hpp"

namespace fixlag::io {

using detail::field;
using detail::headerLabel;
using detail::integer;
using detail::quoted;
using detail::real;
using detail::trim;

const std::vector<std::string>& ObservationHeader::types(char system) const {
  static const std::vector<std::string> kNone;
  auto it = observation_types.find(system);
  if (it == observation_types.end()) it = observation_types.find('*');
  return it == observation_types.end() ? kNone : it->second;
}

int ObservationHeader::typeIndex(char system, const std::string& code) const {
  const auto& t = types(system);
  const auto it = std::find(t.begin(), t.end(), code);
  return it == t.end() ? -1 : static_cast<int>(it - t.begin());
}

namespace {

constexpr int kValueWidth = 16;  // F14.3, LLI, SSI
constexpr int kMaxSatellites = 999;

bool isSystemLetter(char c) { return std::string_view("GRECJSI").find(c) != std::string_view::npos; }

}  // namespace

class RinexObsReader::Parser {
 public:
  explicit Parser(RinexObsReader& r) : r_(r), source_(*r.in_) {}

  // false on a fatal problem (recorded as the error).
  bool readHeader() {
    std::string first;
    if (!nextLine(first)) return fail(0, "", 0, "empty file: not a RINEX observation file");
    if (headerLabel(first) != "RINEX VERSION / TYPE")
      return fail(1, "", 0, "no 'RINEX VERSION / TYPE' header line: not a RINEX file");
    const auto version = real(field(first, 0, 9), std::nullopt);
    if (!version || *version < 2.0 || *version >= 4.0)
      return fail(1, "version", 1, "RINEX version " + quoted(field(first, 0, 9)) + ": versions 2.x and 3.x are read");
    h().version = *version;
    v3_ = *version >= 3.0;
    const char type = first.size() > 20 ? first[20] : ' ';
    if (type != 'O') return fail(1, "file_type", 21, std::string("file type '") + type + "': not an observation file ('O')");
    char system = first.size() > 40 ? first[40] : ' ';
    if (system == ' ') system = 'G';  // RINEX 2: blank is GPS
    if (!isSystemLetter(system) && system != 'M')
      return fail(1, "satellite_system", 41, std::string("satellite system '") + system + "': one of G R E C J S I M expected");
    h().system = system;
    std::string line;
    while (nextLine(line)) {
      const std::string label(headerLabel(line));
      if (label == "END OF HEADER") {
        h().lines = line_;
        if (h().observation_types.empty())
          return fail(line_, "observation_types", 0,
                      v3_ ? "no 'SYS / # / OBS TYPES' header line" : "no '# / TYPES OF OBSERV' header line");
        return true;
      }
      if (!headerLine(line, label, true)) return false;
    }
    return fail(line_, "", 0, "no 'END OF HEADER' line");
  }

  // One header line (also the special records of event epochs). `in_header`:
  // a bad observation-type list is fatal there, an issue in an event.
  bool headerLine(const std::string& line, const std::string& label, bool in_header) {
    ObservationHeader& hd = h();
    if (label == "MARKER NAME") hd.marker_name = std::string(trim(field(line, 0, 60)));
    else if (label == "MARKER NUMBER") hd.marker_number = std::string(trim(field(line, 0, 20)));
    else if (label == "REC # / TYPE / VERS") hd.receiver_type = std::string(trim(field(line, 20, 20)));
    else if (label == "ANT # / TYPE") hd.antenna_type = std::string(trim(field(line, 20, 20)));
    else if (label == "APPROX POSITION XYZ" || label == "ANTENNA: DELTA H/E/N") {
      const bool position = label[0] == 'A' && label[1] == 'P';
      std::array<double, 3> v{};
      for (int j = 0; j < 3; ++j) {
        const auto x = real(field(line, 14 * j, 14));
        if (!x) return note(line_, position ? "approx_position" : "antenna_delta", 14 * j + 1,
                            "not a number " + quoted(field(line, 14 * j, 14)) + "; the header line is ignored");
        v[static_cast<std::size_t>(j)] = *x;
      }
      if (position) {
        hd.approx_position = v;
        hd.has_approx_position = v[0] != 0 || v[1] != 0 || v[2] != 0;
      } else {
        hd.antenna_delta_hen = v;
      }
    } else if (label == "INTERVAL") {
      const auto x = real(field(line, 0, 10));
      if (!x || *x < 0) return note(line_, "interval", 1, "not an interval " + quoted(field(line, 0, 10)) + "; ignored");
      hd.interval = *x;
    } else if (label == "LEAP SECONDS") {
      const auto x = integer(field(line, 0, 6), 0, 100);
      if (!x) return note(line_, "leap_seconds", 1, "not a number of seconds " + quoted(field(line, 0, 6)) + "; ignored");
      hd.leap_seconds = *x;
    } else if (label == "RCV CLOCK OFFS APPL") {
      const auto x = integer(field(line, 0, 6), 0, 1);
      if (!x) return note(line_, "clock_offset_applied", 1, "not 0 or 1 " + quoted(field(line, 0, 6)) + "; ignored");
      hd.receiver_clock_offset_applied = *x;
    } else if (label == "TIME OF FIRST OBS") {
      CivilTime t;
      const auto y = integer(field(line, 0, 6), 1980, 2100), mo = integer(field(line, 6, 6), 1, 12),
                 d = integer(field(line, 12, 6), 1, 31), hr = integer(field(line, 18, 6), 0, 23),
                 mi = integer(field(line, 24, 6), 0, 59);
      const auto s = real(field(line, 30, 13), std::nullopt);
      if (y && mo && d && hr && mi && s) t = {*y, *mo, *d, *hr, *mi, *s};
      if (!y || !mo || !d || !hr || !mi || !s || !isValid(t))
        return note(line_, "time_of_first_obs", 1, "not a date and time " + quoted(field(line, 0, 43)) + "; ignored");
      hd.first_observation = t;
      const std::string ts(trim(field(line, 48, 3)));
      if (!ts.empty() && !parseTimeSystem(ts, hd.time_system)) {
        if (in_header) return fail(line_, "time_system", 49, "unknown time system " + quoted(ts) + " (GPS GLO GAL BDT ... expected)");
        return note(line_, "time_system", 49, "unknown time system " + quoted(ts) + "; ignored");
      } else if (ts.empty() && hd.system != 'M') {
        // RINEX: blank means the file's system time (GLONASS files: GLO).
        if (hd.system == 'R') hd.time_system = TimeSystem::kGlonass;
        else if (hd.system == 'E') hd.time_system = TimeSystem::kGalileo;
        else if (hd.system == 'C') hd.time_system = TimeSystem::kBeidou;
      }
    } else if (label == "# / TYPES OF OBSERV" && !v3_) {
      return typesLine2(line, in_header);
    } else if (label == "SYS / # / OBS TYPES" && v3_) {
      return typesLine3(line, in_header);
    } else if (label == "GLONASS SLOT / FRQ #") {
      for (int j = 0; j < 8; ++j) {
        const std::string_view sat = trim(field(line, 4 + 7 * j, 3));
        if (sat.empty()) break;
        const auto slot = sat.size() == 3 && sat[0] == 'R' ? integer(sat.substr(1), 1, 99) : std::nullopt;
        const auto k = integer(field(line, 8 + 7 * j, 2), -7, 13);
        if (!slot || !k)
          return note(line_, "glonass_frequency", 5 + 7 * j, "not a slot and channel " + quoted(field(line, 4 + 7 * j, 6)) + "; ignored");
        hd.glonass_frequency[*slot] = *k;
      }
    }
    return true;
  }

  bool typesLine2(const std::string& line, bool in_header) {
    auto& list = h().observation_types['*'];
    const std::string_view count_text = trim(field(line, 0, 6));
    if (!count_text.empty()) {
      const auto n = integer(count_text, 1, 99);
      if (!n) return typesProblem(line_, "observation_types", 1, "not a number of types " + quoted(count_text), in_header);
      list.clear();
      types_expected_ = *n;
    }
    for (int j = 0; j < 9 && static_cast<int>(list.size()) < types_expected_; ++j) {
      const std::string code(trim(field(line, 10 + 6 * j, 2)));
      if (code.size() != 2) return typesProblem(line_, "observation_type", 11 + 6 * j, "not an observation code " + quoted(code), in_header);
      list.push_back(code);
    }
    return true;
  }

  bool typesLine3(const std::string& line, bool in_header) {
    const char system = line.empty() ? ' ' : line[0];
    if (system != ' ') {
      if (!isSystemLetter(system))
        return typesProblem(line_, "satellite_system", 1, std::string("unknown satellite system '") + system + "'", in_header);
      const auto n = integer(field(line, 3, 3), 1, 999);
      if (!n) return typesProblem(line_, "observation_types", 4, "not a number of types " + quoted(field(line, 3, 3)), in_header);
      types_system_ = system;
      types_expected_ = *n;
      h().observation_types[system].clear();
    } else if (types_system_ == ' ') {
      return typesProblem(line_, "satellite_system", 1, "a continuation line without a system line before it", in_header);
    }
    auto& list = h().observation_types[types_system_];
    for (int j = 0; j < 13 && static_cast<int>(list.size()) < types_expected_; ++j) {
      const std::string code(trim(field(line, 7 + 4 * j, 3)));
      if (code.size() != 3) return typesProblem(line_, "observation_type", 8 + 4 * j, "not an observation code " + quoted(code), in_header);
      list.push_back(code);
    }
    return true;
  }

  bool typesProblem(int line, const std::string& f, int column, const std::string& message, bool in_header) {
    if (in_header) return fail(line, f, column, message);
    return note(line, f, column, message + "; the observation types are kept as they were");
  }

  ReadStatus next(ObservationEpoch& out) {
    std::string line;
    while (nextLine(line)) {
      if (trim(line).empty()) continue;
      ObservationEpoch e;
      const EpochOutcome outcome = v3_ ? epoch3(line, e) : epoch2(line, e);
      if (outcome == EpochOutcome::kFatal) return ReadStatus::kError;
      if (outcome == EpochOutcome::kSkipped) {
        ++r_.stats_.skipped_epochs;
        if (r_.options_.strict) return ReadStatus::kError;
        resync();
        continue;
      }
      count(e);
      out = std::move(e);
      return ReadStatus::kOk;
    }
    if (source_.bad()) {
      fail(line_, "", 0, "read error");
      return ReadStatus::kError;
    }
    return ReadStatus::kEndOfInput;
  }

 private:
  enum class EpochOutcome { kOk, kSkipped, kFatal };

  ObservationHeader& h() { return r_.header_; }

  bool fail(int line, const std::string& f, int column, const std::string& message) {
    r_.error_ = Issue{r_.name_, line, f, column, message};
    ++r_.stats_.issues;
    return false;
  }
  // A problem reading can go on from; in strict mode it is the error. Always
  // true in lenient mode (so `return note(...)` means "go on").
  bool note(int line, const std::string& f, int column, const std::string& message) {
    ++r_.stats_.issues;
    Issue issue{r_.name_, line, f, column, message};
    if (r_.options_.strict) {
      r_.error_ = std::move(issue);
      return false;
    }
    if (r_.issues_.size() < r_.options_.max_stored_issues) r_.issues_.push_back(std::move(issue));
    return true;
  }
  // An epoch that cannot be used: reported, dropped.
  EpochOutcome skipEpoch(int line, const std::string& f, int column, const std::string& message) {
    return note(line, f, column, message + "; the epoch is skipped") ? EpochOutcome::kSkipped : EpochOutcome::kFatal;
  }

  bool nextLine(std::string& line) {
    const bool ok = source_.next(line);
    line_ = source_.line();
    r_.stats_.lines = source_.read();
    return ok;
  }
  void unread(std::string line) {
    source_.unread(std::move(line));
    line_ = source_.line();
  }

  // After a skipped epoch: on to the next line that is an epoch line.
  void resync() {
    std::string line;
    while (nextLine(line)) {
      if (v3_ ? (!line.empty() && line[0] == '>') : looksLikeEpoch2(line)) {
        unread(std::move(line));
        return;
      }
    }
  }

  // The epoch fields of a line (RINEX 2 columns when !v3_). No issue is
  // recorded; `bad` names the first bad field.
  struct EpochFields {
    CivilTime time;
    bool has_time = false;
    int flag = 0, count = 0;
    const char* bad = nullptr;
    int bad_column = 0;
  };
  EpochFields epochFields(const std::string& line) const {
    EpochFields f;
    const int y0 = v3_ ? 2 : 0, yw = v3_ ? 4 : 3, m0 = v3_ ? 7 : 3, step = 3;
    const int sec = v3_ ? 18 : 15, flag_col = v3_ ? 31 : 28, count_col = v3_ ? 32 : 29;
    const auto flag = integer(field(line, flag_col, 1), 0, 6, 0);
    if (!flag) return f.bad = "epoch_flag", f.bad_column = flag_col + 1, f;
    f.flag = *flag;
    const std::string_view date = trim(field(line, y0, sec + 11 - y0));
    if (date.empty() && f.flag >= 2 && f.flag <= 5) {
      f.has_time = false;  // events may leave the epoch blank
    } else {
      const auto y = integer(field(line, y0, yw), 0, 9999);
      const auto mo = integer(field(line, m0, step - (v3_ ? 1 : 0)), 1, 12);
      const auto d = integer(field(line, m0 + step, step - (v3_ ? 1 : 0)), 1, 31);
      const auto hr = integer(field(line, m0 + 2 * step, step - (v3_ ? 1 : 0)), 0, 23);
      const auto mi = integer(field(line, m0 + 3 * step, step - (v3_ ? 1 : 0)), 0, 59);
      const auto s = real(field(line, sec, 11), std::nullopt);
      if (y && mo && d && hr && mi && s) f.time = {v3_ ? *y : fullYear(*y), *mo, *d, *hr, *mi, *s};
      if (!y || !mo || !d || !hr || !mi || !s || !isValid(f.time)) return f.bad = "epoch", f.bad_column = y0 + 1, f;
      f.has_time = true;
    }
    const auto n = integer(field(line, count_col, 3), 0, kMaxSatellites, 0);
    if (!n) return f.bad = "satellite_count", f.bad_column = count_col + 1, f;
    f.count = *n;
    return f;
  }

  bool looksLikeEpoch2(const std::string& line) const {
    if (line.size() < 29 || line[0] != ' ') return false;
    const EpochFields f = epochFields(line);
    if (f.bad || !f.has_time) return false;
    if (f.flag >= 2 && f.flag <= 5) return true;
    // The first satellite of the list must be one.
    const std::string_view sat = field(line, 32, 3);
    return sat.size() == 3 && (sat[0] == ' ' || isSystemLetter(sat[0])) && integer(sat.substr(1), 1, 99);
  }

  bool satelliteId(std::string_view text, char& system, int& prn) const {
    if (text.size() != 3) return false;
    system = text[0] == ' ' ? 'G' : text[0];
    const auto n = integer(text.substr(1), 0, 99);
    if (!isSystemLetter(system) || !n) return false;
    prn = *n;
    return true;
  }

  EpochOutcome epochHead(const std::string& line, ObservationEpoch& e, int& count) {
    e.line = line_;
    const EpochFields f = epochFields(line);
    if (f.bad)
      return skipEpoch(line_, f.bad, f.bad_column,
                       std::string("not ") + (std::string(f.bad) == "epoch" ? "a date and time " : "a valid value ") +
                           quoted(field(line, f.bad_column - 1, std::string(f.bad) == "epoch" ? (v3_ ? 27 : 26) : (f.bad[0] == 's' ? 3 : 1))));
    e.time = f.time;
    e.has_time = f.has_time;
    e.flag = static_cast<EpochFlag>(f.flag);
    count = f.count;
    const int clock_col = v3_ ? 41 : 68, clock_w = v3_ ? 15 : 12;
    const std::string_view clock = trim(field(line, clock_col, clock_w));
    if (!clock.empty() && (f.flag <= 1 || f.flag == 6)) {
      const auto c = real(clock, std::nullopt);
      if (!c || std::abs(*c) > 1.0) {
        if (!note(line_, "clock_offset", clock_col + 1, "not a clock offset " + quoted(clock) + "; the epoch is kept without it"))
          return EpochOutcome::kFatal;
      } else {
        e.clock_offset = *c;
      }
    }
    return EpochOutcome::kOk;
  }

  // Flags 2-5: `count` special records follow.
  EpochOutcome specialRecords(ObservationEpoch& e, int count) {
    for (int k = 0; k < count; ++k) {
      std::string l;
      if (!nextLine(l)) return skipEpoch(e.line, "satellite_count", v3_ ? 33 : 30, "the event's records are cut short by the end of the file");
      if (!headerLine(l, std::string(headerLabel(l)), false)) return EpochOutcome::kFatal;
      e.special_records.push_back(std::move(l));
    }
    return EpochOutcome::kOk;
  }

  // The values of one satellite from the line(s) given; missing trailing
  // values are blanks. Bad values are reported and left out.
  bool values(const std::string& l, int first_column, int from, int n, int line, std::vector<ObservationValue>& out) {
    for (int j = 0; j < n; ++j) {
      const int column = first_column + kValueWidth * j;
      const std::string_view text = field(l, column, 14);
      ObservationValue v;
      const auto x = real(text, std::nullopt);
      if (!trim(text).empty()) {
        if (!x) {
          if (!note(line, typeName(from + j), column + 1, "not a number " + quoted(text) + "; the value is left out"))
            return false;
        } else {
          v.value = *x;
          v.present = v3_ || *x != 0.0;
        }
      }
      const char lli = column + 14 < static_cast<int>(l.size()) ? l[static_cast<std::size_t>(column + 14)] : ' ';
      const char ssi = column + 15 < static_cast<int>(l.size()) ? l[static_cast<std::size_t>(column + 15)] : ' ';
      if (lli != ' ') {
        if (lli < '0' || lli > '7') {
          if (!note(line, "lli", column + 15, std::string("loss-of-lock indicator '") + lli + "' is not 0-7; taken as 0"))
            return false;
        } else {
          v.lli = lli - '0';
        }
      }
      if (ssi != ' ') {
        if (ssi < '0' || ssi > '9') {
          if (!note(line, "ssi", column + 16, std::string("signal strength '") + ssi + "' is not 0-9; taken as 0"))
            return false;
        } else {
          v.ssi = ssi - '0';
        }
      }
      out.push_back(v);
    }
    return true;
  }

  std::string typeName(int index) const {
    if (index >= 0 && index < static_cast<int>(current_types_->size())) return (*current_types_)[static_cast<std::size_t>(index)];
    return "value";
  }

  EpochOutcome epoch2(const std::string& line, ObservationEpoch& e) {
    int count = 0;
    if (const auto o = epochHead(line, e, count); o != EpochOutcome::kOk) return o;
    if (e.flag >= EpochFlag::kStartMoving && e.flag <= EpochFlag::kExternalEvent) return specialRecords(e, count);
    // The satellite list: 12 a line from column 33, continued on the next lines.
    std::vector<std::pair<char, int>> sats;
    std::string list_line = line;
    int list_line_number = line_;
    for (int k = 0; k < count; ++k) {
      if (k > 0 && k % 12 == 0) {
        if (!nextLine(list_line) || looksLikeEpoch2(list_line)) {
          if (!list_line.empty() && looksLikeEpoch2(list_line)) unread(std::move(list_line));
          return skipEpoch(e.line, "satellite_count", 30, "the satellite list is cut short");
        }
        list_line_number = line_;
      }
      const int column = 32 + 3 * (k % 12);
      char system = 'G';
      int prn = 0;
      if (!satelliteId(field(list_line, column, 3), system, prn))
        return skipEpoch(list_line_number, "satellite", column + 1, "not a satellite " + quoted(field(list_line, column, 3)));
      sats.emplace_back(system, prn);
    }
    const auto& types = h().types('*');
    current_types_ = &types;
    const int n = static_cast<int>(types.size());
    const int lines_per_sat = std::max(1, (n + 4) / 5);
    for (const auto& [system, prn] : sats) {
      SatelliteObservations s{system, prn, {}};
      s.values.reserve(static_cast<std::size_t>(n));
      for (int k = 0; k < lines_per_sat; ++k) {
        std::string l;
        if (!nextLine(l) || looksLikeEpoch2(l)) {
          if (!l.empty() && looksLikeEpoch2(l)) unread(std::move(l));
          return skipEpoch(e.line, "satellite_count", 30,
                           "the epoch is cut short (" + std::to_string(sats.size()) + " satellites listed, " +
                               std::to_string(e.satellites.size()) + " complete)");
        }
        if (!values(l, 0, 5 * k, std::min(5, n - 5 * k), line_, s.values)) return EpochOutcome::kFatal;
      }
      e.satellites.push_back(std::move(s));
    }
    return EpochOutcome::kOk;
  }

  EpochOutcome epoch3(const std::string& line, ObservationEpoch& e) {
    if (line[0] != '>') {
      e.line = line_;
      return skipEpoch(line_, "epoch", 1, "an epoch line starts with '>', not " + quoted(field(line, 0, 20)));
    }
    int count = 0;
    if (const auto o = epochHead(line, e, count); o != EpochOutcome::kOk) return o;
    if (e.flag >= EpochFlag::kStartMoving && e.flag <= EpochFlag::kExternalEvent) return specialRecords(e, count);
    for (int k = 0; k < count; ++k) {
      std::string l;
      if (!nextLine(l) || (!l.empty() && l[0] == '>')) {
        if (!l.empty() && l[0] == '>') unread(std::move(l));
        return skipEpoch(e.line, "satellite_count", 33,
                         "the epoch is cut short (" + std::to_string(count) + " satellites announced, " +
                             std::to_string(k) + " found)");
      }
      char system = 'G';
      int prn = 0;
      if (!satelliteId(field(l, 0, 3), system, prn)) {
        if (!note(line_, "satellite", 1, "not a satellite " + quoted(field(l, 0, 3)) + "; its line is skipped"))
          return EpochOutcome::kFatal;
        continue;
      }
      const auto& types = h().types(system);
      if (types.empty()) {
        if (!note(line_, "satellite", 1, std::string("no observation types for system '") + system + "'; its line is skipped"))
          return EpochOutcome::kFatal;
        continue;
      }
      current_types_ = &types;
      SatelliteObservations s{system, prn, {}};
      s.values.reserve(types.size());
      if (!values(l, 3, 0, static_cast<int>(types.size()), line_, s.values)) return EpochOutcome::kFatal;
      e.satellites.push_back(std::move(s));
    }
    return EpochOutcome::kOk;
  }

  void count(const ObservationEpoch& e) {
    ObservationStats& s = r_.stats_;
    ++s.epochs;
    switch (e.flag) {
      case EpochFlag::kPowerFailure: ++s.power_failures; [[fallthrough]];
      case EpochFlag::kOk:
        ++s.observation_epochs;
        s.satellites += static_cast<long>(e.satellites.size());
        break;
      case EpochFlag::kCycleSlip: s.cycle_slip_records += static_cast<long>(e.satellites.size()); break;
      default: ++s.events;
    }
  }

  RinexObsReader& r_;
  detail::LineSource source_;
  bool v3_ = false;
  int line_ = 0;
  int types_expected_ = 0;
  char types_system_ = ' ';
  const std::vector<std::string>* current_types_ = nullptr;
};

RinexObsReader::RinexObsReader(const std::string& path, ReaderOptions options)
    : owned_(std::make_unique<std::ifstream>(path)), in_(owned_.get()), name_(path), options_(options) {
  if (!*owned_) {
    error_ = Issue{name_, 0, "", 0, "cannot open the file for reading"};
    return;
  }
  start();
}

RinexObsReader::RinexObsReader(std::istream& in, std::string name, ReaderOptions options)
    : in_(&in), name_(std::move(name)), options_(options) {
  start();
}

RinexObsReader::~RinexObsReader() = default;

void RinexObsReader::start() noexcept {
  try {
    parser_ = std::make_unique<Parser>(*this);
    if (!parser_->readHeader() && !error_) error_ = Issue{name_, 0, "", 0, "unreadable header"};
  } catch (const std::exception& e) {
    error_ = Issue{name_, 0, "", 0, std::string("internal error: ") + e.what()};
  }
}

ReadStatus RinexObsReader::next(ObservationEpoch& out) noexcept {
  if (error_) return ReadStatus::kError;
  try {
    return parser_->next(out);
  } catch (const std::exception& e) {  // allocation failure and the like
    error_ = Issue{name_, 0, "", 0, std::string("internal error: ") + e.what()};
    return ReadStatus::kError;
  }
}

Result<ObservationFile> loadRinexObs(const std::string& path, ReaderOptions options) {
  RinexObsReader reader(path, options);
  if (!reader.ok()) return reader.status();
  ObservationFile file;
  ObservationEpoch e;
  ReadStatus s;
  while ((s = reader.next(e)) == ReadStatus::kOk) file.epochs.push_back(std::move(e));
  if (s == ReadStatus::kError) return reader.status();
  file.header = reader.header();
  file.stats = reader.stats();
  file.issues = reader.issues();
  return file;
}

}  // namespace fixlag::io
