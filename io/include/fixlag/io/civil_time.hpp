// A calendar date and time as RINEX, SP3 and DCB files write it, and the
// time scale it is in. Conversions between scales live in the gnss module.
#pragma once

#include <string>

namespace fixlag::io {

/// The time scale of a file's epochs (RINEX 3 "TIME OF FIRST OBS" / SP3 "%c").
enum class TimeSystem {
  kGps,      ///< GPST
  kGlonass,  ///< GLONASS time: UTC(SU) + 3 h
  kGalileo,  ///< GST (GPST to within nanoseconds)
  kBeidou,   ///< BDT: GPST - 14 s
  kQzss,     ///< QZSST (= GPST)
  kIrnss,    ///< IRNSS time (= GPST)
  kUtc,
  kTai,
};

/// "GPS", "GLO", ... as the formats spell them.
const char* timeSystemName(TimeSystem system);

/// Parses a three-letter time system ("GPS", "GLO", "GAL", "BDT", "QZS",
/// "IRN", "UTC", "TAI"); false when unknown.
bool parseTimeSystem(const std::string& text, TimeSystem& out);

struct CivilTime {
  int year = 0, month = 0, day = 0, hour = 0, minute = 0;
  double second = 0;

  /// "2016-06-06 11:10:41.7000000"
  std::string toString() const;
};

/// A two-digit RINEX 2 / SP3 year: 80-99 is 1980-1999, 00-79 is 2000-2079.
inline int fullYear(int two_digit) { return two_digit >= 100 ? two_digit : (two_digit < 80 ? 2000 + two_digit : 1900 + two_digit); }

/// Days since 1980-01-06 (the GPS epoch) of a Gregorian date.
long daysSinceGpsEpoch(int year, int month, int day);

/// Seconds of the civil time since 1980-01-06 00:00 in the same time scale
/// (no leap seconds are inserted: the scales used are continuous or treated
/// piecewise by the caller).
double secondsSinceGpsEpoch(const CivilTime& t);

/// True when the date exists and the time of day is in range (second < 61
/// for a leap second).
bool isValid(const CivilTime& t);

}  // namespace fixlag::io
