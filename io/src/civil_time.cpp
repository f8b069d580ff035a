#include "fixlag/io/civil_time.hpp"

#include <cstdio>

namespace fixlag::io {

const char* timeSystemName(TimeSystem system) {
  switch (system) {
    case TimeSystem::kGps: return "GPS";
    case TimeSystem::kGlonass: return "GLO";
    case TimeSystem::kGalileo: return "GAL";
    case TimeSystem::kBeidou: return "BDT";
    case TimeSystem::kQzss: return "QZS";
    case TimeSystem::kIrnss: return "IRN";
    case TimeSystem::kUtc: return "UTC";
    case TimeSystem::kTai: return "TAI";
  }
  return "?";
}

bool parseTimeSystem(const std::string& text, TimeSystem& out) {
  static const struct {
    const char* name;
    TimeSystem system;
  } kNames[] = {{"GPS", TimeSystem::kGps}, {"GLO", TimeSystem::kGlonass}, {"GAL", TimeSystem::kGalileo},
                {"BDT", TimeSystem::kBeidou}, {"BDS", TimeSystem::kBeidou}, {"QZS", TimeSystem::kQzss},
                {"IRN", TimeSystem::kIrnss}, {"UTC", TimeSystem::kUtc}, {"TAI", TimeSystem::kTai}};
  for (const auto& n : kNames)
    if (text == n.name) {
      out = n.system;
      return true;
    }
  return false;
}

std::string CivilTime::toString() const {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%04d-%02d-%02d %02d:%02d:%010.7f", year, month, day, hour, minute, second);
  return buf;
}

long daysSinceGpsEpoch(int year, int month, int day) {
  // Days from civil (proleptic Gregorian), relative to 1970-01-01.
  const int y = year - (month <= 2 ? 1 : 0);
  const long era = (y >= 0 ? y : y - 399) / 400;
  const long yoe = y - era * 400;
  const long doy = (153L * (month + (month > 2 ? -3 : 9)) + 2) / 5 + day - 1;
  const long doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
  const long unix_days = era * 146097 + doe - 719468;
  return unix_days - 3657;  // 1980-01-06 is day 3657 after 1970-01-01
}

double secondsSinceGpsEpoch(const CivilTime& t) {
  return static_cast<double>(daysSinceGpsEpoch(t.year, t.month, t.day)) * 86400.0 + t.hour * 3600.0 +
         t.minute * 60.0 + t.second;
}

bool isValid(const CivilTime& t) {
  static const int kDays[] = {31, 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31};
  if (t.year < 1980 || t.year > 2100 || t.month < 1 || t.month > 12 || t.day < 1) return false;
  const bool leap = (t.year % 4 == 0 && t.year % 100 != 0) || t.year % 400 == 0;
  const int days = kDays[t.month - 1] + (t.month == 2 && leap ? 1 : 0);
  return t.day <= days && t.hour >= 0 && t.hour < 24 && t.minute >= 0 && t.minute < 60 && t.second >= 0 &&
         t.second < 61;
}

}  // namespace fixlag::io
