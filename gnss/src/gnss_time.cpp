#include "fixlag/gnss/gnss_time.hpp"

#include <cmath>

namespace fixlag::gnss {
namespace {

// UTC dates a leap second took effect (the first second of the day), and
// GPST - UTC from then on.
struct LeapSecond {
  int year, month, day, gps_minus_utc;
};
constexpr LeapSecond kLeapSeconds[] = {
    {1981, 7, 1, 1},  {1982, 7, 1, 2},  {1983, 7, 1, 3},  {1985, 7, 1, 4},  {1988, 1, 1, 5},  {1990, 1, 1, 6},
    {1991, 1, 1, 7},  {1992, 7, 1, 8},  {1993, 7, 1, 9},  {1994, 7, 1, 10}, {1996, 1, 1, 11}, {1997, 7, 1, 12},
    {1999, 1, 1, 13}, {2006, 1, 1, 14}, {2009, 1, 1, 15}, {2012, 7, 1, 16}, {2015, 7, 1, 17}, {2017, 1, 1, 18},
};

}  // namespace

int gpsMinusUtc(double utc_seconds) {
  int leap = 0;
  for (const auto& l : kLeapSeconds)
    if (utc_seconds >= static_cast<double>(io::daysSinceGpsEpoch(l.year, l.month, l.day)) * 86400.0) leap = l.gps_minus_utc;
  return leap;
}

GpsSeconds toGpst(const io::CivilTime& t, io::TimeSystem system) {
  const double s = io::secondsSinceGpsEpoch(t);
  switch (system) {
    case io::TimeSystem::kGps:
    case io::TimeSystem::kGalileo:
    case io::TimeSystem::kQzss:
    case io::TimeSystem::kIrnss: return s;
    case io::TimeSystem::kBeidou: return s - kBdtMinusGpst;
    case io::TimeSystem::kTai: return s - 19.0;
    case io::TimeSystem::kUtc: return s + gpsMinusUtc(s);
    case io::TimeSystem::kGlonass: {
      const double utc = s - 3 * 3600.0;
      return utc + gpsMinusUtc(utc);
    }
  }
  return s;
}

double fromGpst(GpsSeconds t, io::TimeSystem system) {
  switch (system) {
    case io::TimeSystem::kGps:
    case io::TimeSystem::kGalileo:
    case io::TimeSystem::kQzss:
    case io::TimeSystem::kIrnss: return t;
    case io::TimeSystem::kBeidou: return t + kBdtMinusGpst;
    case io::TimeSystem::kTai: return t + 19.0;
    case io::TimeSystem::kUtc:
    case io::TimeSystem::kGlonass: {
      // The leap count at UTC ~ t - leap: one refinement settles it (off by
      // one only within the leap second itself).
      double utc = t - gpsMinusUtc(t);
      utc = t - gpsMinusUtc(utc);
      return system == io::TimeSystem::kUtc ? utc : utc + 3 * 3600.0;
    }
  }
  return t;
}

int gpsWeek(GpsSeconds t) { return static_cast<int>(std::floor(t / kSecondsPerWeek)); }

double secondsOfWeek(GpsSeconds t) { return t - gpsWeek(t) * kSecondsPerWeek; }

double nearestWeekTime(double seconds_of_week, double reference) {
  const double week_start = std::floor(reference / kSecondsPerWeek) * kSecondsPerWeek;
  double t = week_start + seconds_of_week;
  if (t - reference > kSecondsPerWeek / 2) t -= kSecondsPerWeek;
  if (reference - t > kSecondsPerWeek / 2) t += kSecondsPerWeek;
  return t;
}

}  // namespace fixlag::gnss
