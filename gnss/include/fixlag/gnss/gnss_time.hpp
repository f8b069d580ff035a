// Time scales of the GNSS front-end. Every time inside it is GPST, as
// seconds since 1980-01-06 00:00 GPST (a double: 0.24 µs resolution in the
// 2020s, 1 mm of satellite motion). Files' civil times are converted on the
// way in: GST = GPST (the ns-level GGTO is neglected), BDT = GPST - 14 s,
// GLONASS time = UTC + 3 h, UTC = GPST - leap seconds.
#pragma once

#include "fixlag/io/civil_time.hpp"

namespace fixlag::gnss {

/// Seconds since 1980-01-06 00:00 GPST.
using GpsSeconds = double;

inline constexpr double kSecondsPerWeek = 604800.0;
/// BDT = GPST - 14 s (BDT started 2006-01-01 00:00 UTC, 14 leap seconds after GPST).
inline constexpr double kBdtMinusGpst = -14.0;

/// GPST - UTC at a UTC time given as seconds since 1980-01-06 00:00 in the
/// UTC scale (the IERS leap-second table, to 2017-01-01: 18 s; later leap
/// seconds, none announced, would need an entry).
int gpsMinusUtc(double utc_seconds);

/// A civil time of the given scale in GPST.
GpsSeconds toGpst(const io::CivilTime& t, io::TimeSystem system);

/// A GPST time in the given scale, as seconds since 1980-01-06 of that scale.
double fromGpst(GpsSeconds t, io::TimeSystem system);

/// GPS week and seconds of week.
int gpsWeek(GpsSeconds t);
double secondsOfWeek(GpsSeconds t);

/// `t` moved by whole weeks to within half a week of `reference`: a time of
/// week (toe, tb) resolved against a nearby full time.
double nearestWeekTime(double seconds_of_week, double reference);

}  // namespace fixlag::gnss
