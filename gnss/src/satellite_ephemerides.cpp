#include "fixlag/gnss/satellite_ephemerides.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "fixlag/common/constants.hpp"

namespace fixlag::gnss {

Status EphemerisSelection::validate() const {
  const std::pair<const char*, double> ages[] = {{"max_age_gps", max_age_gps},
                                                 {"max_age_galileo", max_age_galileo},
                                                 {"max_age_beidou", max_age_beidou},
                                                 {"max_age_glonass", max_age_glonass},
                                                 {"max_age_qzss", max_age_qzss}};
  for (const auto& [name, v] : ages)
    if (!(v > 0) || !std::isfinite(v))
      return Status::invalidArgument(std::string(name) + " must be a positive number of seconds; got " + std::to_string(v));
  return Status::success();
}

Status PreciseInterpolation::validate() const {
  if (points < 2 || points > 20 || points % 2 != 0)
    return Status::invalidArgument("points must be even and in 2..20; got " + std::to_string(points));
  if (!(max_gap_intervals > 0))
    return Status::invalidArgument("max_gap_intervals must be > 0; got " + std::to_string(max_gap_intervals));
  return Status::success();
}

BroadcastEphemerides::BroadcastEphemerides(EphemerisSelection selection) : selection_(selection) {}

void BroadcastEphemerides::add(const io::NavFile& nav) {
  for (const auto* list : {&nav.gps, &nav.galileo, &nav.beidou, &nav.qzss})
    for (const auto& e : *list) {
      Kepler k{e, keplerToe(e), 0};
      // Transmission time: seconds of the system's week near toe.
      const double toe_sys = e.system == 'C' ? k.toe + kBdtMinusGpst : k.toe;
      const double tx_sys = nearestWeekTime(e.transmissionTime(), toe_sys);
      k.transmitted = e.system == 'C' ? tx_sys - kBdtMinusGpst : tx_sys;
      kepler_[{e.system, e.prn}].push_back(k);
    }
  for (const auto& g : nav.glonass) glonass_[g.slot].push_back(Glonass{g, glonassTb(g, nav.leap_seconds), nav.leap_seconds});
  for (const auto& [kind, c] : nav.ionosphere) ionosphere_[kind] = c;
}

std::size_t BroadcastEphemerides::size() const {
  std::size_t n = 0;
  for (const auto& [k, v] : kepler_) n += v.size();
  for (const auto& [k, v] : glonass_) n += v.size();
  return n;
}

double BroadcastEphemerides::maxAge(char system) const {
  switch (system) {
    case 'E': return selection_.max_age_galileo;
    case 'C': return selection_.max_age_beidou;
    case 'R': return selection_.max_age_glonass;
    case 'J': return selection_.max_age_qzss;
    default: return selection_.max_age_gps;
  }
}

namespace {

// Galileo data sources (RINEX 3, orbit line 5): bit 0 I/NAV E1-B, bit 1
// F/NAV E5a-I, bit 2 I/NAV E5b-I.
bool isFnav(const io::KeplerEphemeris& e) { return (static_cast<long>(e.orbit[17]) & 2) != 0; }

}  // namespace

const io::KeplerEphemeris* BroadcastEphemerides::selectKepler(char system, int prn, GpsSeconds t, int iode) const {
  const auto it = kepler_.find({system, prn});
  if (it == kepler_.end()) return nullptr;
  const double max_age = maxAge(system);
  const Kepler* best = nullptr;
  double best_score = std::numeric_limits<double>::infinity();
  for (const Kepler& k : it->second) {
    if (selection_.healthy_only && k.record.health() != 0) continue;
    if (iode >= 0 && static_cast<int>(k.record.iode()) != iode) continue;
    if (selection_.transmitted_only && k.transmitted > t) continue;
    const double age = std::abs(t - k.toe);
    if (age > max_age) continue;
    // Galileo: a record of the other message kind ranks after every record of the preferred one.
    double score = age;
    if (system == 'E' && isFnav(k.record) != selection_.galileo_fnav) score += 1e9;
    // Equal toe: the later transmission (an update of the same data) wins.
    if (score < best_score || (score == best_score && best && k.transmitted > best->transmitted)) {
      best = &k;
      best_score = score;
    }
  }
  return best ? &best->record : nullptr;
}

const io::GlonassEphemeris* BroadcastEphemerides::selectGlonass(int slot, GpsSeconds t) const {
  const auto it = glonass_.find(slot);
  if (it == glonass_.end()) return nullptr;
  const Glonass* best = nullptr;
  double best_age = std::numeric_limits<double>::infinity();
  for (const Glonass& g : it->second) {
    if (selection_.healthy_only && g.record.health != 0) continue;
    if (selection_.transmitted_only && g.tb - 900.0 > t) continue;  // tb is the middle of the 30-min interval
    const double age = std::abs(t - g.tb);
    if (age <= selection_.max_age_glonass && age < best_age) {
      best = &g;
      best_age = age;
    }
  }
  return best ? &best->record : nullptr;
}

std::optional<SatelliteState> BroadcastEphemerides::state(char system, int prn, GpsSeconds t) const {
  if (system == 'R') {
    const io::GlonassEphemeris* g = selectGlonass(prn, t);
    if (!g) return std::nullopt;
    const auto& list = glonass_.at(prn);
    const auto x = std::find_if(list.begin(), list.end(), [&](const Glonass& c) { return &c.record == g; });
    return glonassState(*g, t, 60.0, x->leap_seconds);
  }
  const io::KeplerEphemeris* k = selectKepler(system, prn, t);
  if (!k) return std::nullopt;
  SatelliteState s = keplerState(*k, t);
  // Galileo: the clock of an I/NAV record refers to E5b-E1, of an F/NAV one
  // to E5a-E1; an E1 user applies the matching BGD.
  if (system == 'E') s.group_delay = isFnav(*k) ? k->orbit[22] : k->orbit[23];
  return s;
}

std::optional<int> BroadcastEphemerides::glonassFrequency(int slot) const {
  const auto it = glonass_.find(slot);
  if (it == glonass_.end() || it->second.empty()) return std::nullopt;
  return it->second.back().record.frequency_number;
}

const io::IonosphereCoefficients* BroadcastEphemerides::ionosphere(const std::string& kind) const {
  const auto it = ionosphere_.find(kind);
  return it == ionosphere_.end() ? nullptr : &it->second;
}

PreciseEphemerides::PreciseEphemerides(const io::Sp3File& file, PreciseInterpolation options) : options_(options) {
  if (file.interval > 0) interval_ = file.interval;
  for (const auto& e : file.epochs) {
    const GpsSeconds t = toGpst(e.time, file.time_system);
    for (const auto& s : e.satellites) {
      if (!s.has_position) continue;
      samples_[{s.system, s.prn}].push_back(
          Sample{t, Eigen::Vector3d(s.position[0], s.position[1], s.position[2]), s.clock, s.has_clock});
    }
  }
}

std::optional<SatelliteState> PreciseEphemerides::state(char system, int prn, GpsSeconds t) const {
  const auto it = samples_.find({system, prn});
  if (it == samples_.end()) return std::nullopt;
  const auto& v = it->second;
  const auto n = static_cast<long>(v.size());
  if (n < options_.points) return std::nullopt;
  const auto upper = std::lower_bound(v.begin(), v.end(), t, [](const Sample& s, double x) { return s.t < x; });
  const long after = upper - v.begin();  // first sample at or after t
  if (t < v.front().t || after == n) return std::nullopt;  // outside the file: no extrapolation
  const double gap = options_.max_gap_intervals * interval_;
  // The window of `points` samples centred on t, moved inside the file.
  long first = std::clamp(after - options_.points / 2, 0L, n - options_.points);
  const long last = first + options_.points - 1;
  for (long i = first; i < last; ++i)
    if (v[static_cast<std::size_t>(i + 1)].t - v[static_cast<std::size_t>(i)].t > gap) return std::nullopt;
  // Lagrange interpolation of position and its derivative, each sample
  // rotated into the frame of t.
  const auto interpolate = [&](double at, Eigen::Vector3d& pos) {
    pos.setZero();
    for (long i = first; i <= last; ++i) {
      const Sample& si = v[static_cast<std::size_t>(i)];
      double w = 1;
      for (long j = first; j <= last; ++j)
        if (j != i) w *= (at - v[static_cast<std::size_t>(j)].t) / (si.t - v[static_cast<std::size_t>(j)].t);
      const double a = kEarthRotationRate * (si.t - at);
      const double c = std::cos(a), s = std::sin(a);
      pos += w * Eigen::Vector3d(c * si.position.x() - s * si.position.y(), s * si.position.x() + c * si.position.y(),
                                 si.position.z());
    }
  };
  SatelliteState out;
  interpolate(t, out.position);
  Eigen::Vector3d plus, minus;
  interpolate(t + 0.5, plus);
  interpolate(t - 0.5, minus);
  out.velocity = plus - minus;
  // Clock: linear between the samples around t.
  const long i1 = std::clamp(after, 1L, n - 1), i0 = i1 - 1;
  const Sample& a = v[static_cast<std::size_t>(i0)];
  const Sample& b = v[static_cast<std::size_t>(i1)];
  if (!a.has_clock || !b.has_clock || b.t - a.t > gap) return std::nullopt;
  out.clock_drift = (b.clock - a.clock) / (b.t - a.t);
  out.clock = a.clock + out.clock_drift * (t - a.t);
  out.clock -= 2.0 * out.position.dot(out.velocity) / (kSpeedOfLight * kSpeedOfLight);
  return out;
}

}  // namespace fixlag::gnss
