#include "fixlag/gnss/atmosphere.hpp"

#include <algorithm>
#include <cmath>

#include "fixlag/common/constants.hpp"

namespace fixlag::gnss {

LookAngles lookAngles(const Eigen::Vector3d& receiver, const Eigen::Vector3d& satellite) {
  const Eigen::Vector3d enu = ecefToEnu(satellite, receiver);
  const double horizontal = std::hypot(enu.x(), enu.y());
  LookAngles a;
  a.elevation = std::atan2(enu.z(), horizontal);
  a.azimuth = std::atan2(enu.x(), enu.y());
  if (a.azimuth < 0) a.azimuth += 2 * M_PI;
  return a;
}

double klobucharDelay(const std::array<double, 4>& alpha, const std::array<double, 4>& beta, const Geodetic& receiver,
                      const LookAngles& look, GpsSeconds t) {
  if (look.elevation <= 0) return 0.0;
  // Angles in semicircles, as the interface document states the model.
  const double el = look.elevation / M_PI;
  const double psi = 0.0137 / (el + 0.11) - 0.022;  // Earth-centred angle to the pierce point
  const double lat = std::clamp(receiver.lat_rad / M_PI + psi * std::cos(look.azimuth), -0.416, 0.416);
  const double lon = receiver.lon_rad / M_PI + psi * std::sin(look.azimuth) / std::cos(lat * M_PI);
  const double geomagnetic_lat = lat + 0.064 * std::cos((lon - 1.617) * M_PI);
  double local_time = 43200.0 * lon + secondsOfWeek(t);
  local_time = std::fmod(local_time, 86400.0);
  if (local_time < 0) local_time += 86400.0;
  const double slant = 1.0 + 16.0 * std::pow(0.53 - el, 3);
  double amplitude = 0, period = 0, power = 1;
  for (int n = 0; n < 4; ++n) {
    amplitude += alpha[static_cast<std::size_t>(n)] * power;
    period += beta[static_cast<std::size_t>(n)] * power;
    power *= geomagnetic_lat;
  }
  amplitude = std::max(amplitude, 0.0);
  period = std::max(period, 72000.0);
  const double x = 2.0 * M_PI * (local_time - 50400.0) / period;
  const double delay = std::abs(x) < 1.57 ? slant * (5e-9 + amplitude * (1.0 - x * x / 2.0 + x * x * x * x / 24.0))
                                          : slant * 5e-9;
  return kSpeedOfLight * delay;
}

double beidouKlobucharDelay(const std::array<double, 4>& alpha, const std::array<double, 4>& beta,
                            const Geodetic& receiver, const LookAngles& look, GpsSeconds t) {
  if (look.elevation <= 0) return 0.0;
  constexpr double kRadius = 6378e3, kHeight = 375e3;  // the ICD's sphere and layer height
  const double ratio = kRadius / (kRadius + kHeight) * std::cos(look.elevation);
  const double psi = M_PI / 2 - look.elevation - std::asin(ratio);  // Earth-centred angle to the pierce point
  const double lat = std::asin(std::sin(receiver.lat_rad) * std::cos(psi) +
                               std::cos(receiver.lat_rad) * std::sin(psi) * std::cos(look.azimuth));
  const double lon = receiver.lon_rad + std::asin(std::sin(psi) * std::sin(look.azimuth) / std::cos(lat));
  const double bdt_of_day = std::fmod(secondsOfWeek(t + kBdtMinusGpst), 86400.0);
  double local_time = std::fmod(bdt_of_day + lon * 43200.0 / M_PI, 86400.0);
  if (local_time < 0) local_time += 86400.0;
  const double x = std::abs(lat) / M_PI;
  double amplitude = 0, period = 0, power = 1;
  for (int n = 0; n < 4; ++n) {
    amplitude += alpha[static_cast<std::size_t>(n)] * power;
    period += beta[static_cast<std::size_t>(n)] * power;
    power *= x;
  }
  amplitude = std::max(amplitude, 0.0);
  period = std::clamp(period, 72000.0, 172800.0);
  double vertical = 5e-9;
  if (std::abs(local_time - 50400.0) < period / 4) vertical += amplitude * std::cos(2 * M_PI * (local_time - 50400.0) / period);
  return kSpeedOfLight * vertical / std::sqrt(1.0 - ratio * ratio);
}

double saastamoinenDelay(const Geodetic& receiver, double elevation, double relative_humidity) {
  const double h = receiver.height_m;
  if (elevation <= 0 || h < -100.0 || h > 1e4) return 0.0;
  const double hh = std::max(h, 0.0);
  const double pressure = 1013.25 * std::pow(1.0 - 2.2557e-5 * hh, 5.2568);  // hPa
  const double temperature = 15.0 - 6.5e-3 * hh + 273.16;                     // K
  const double vapour = 6.108 * relative_humidity * std::exp((17.15 * temperature - 4684.0) / (temperature - 38.45));
  const double hydrostatic =
      0.0022768 * pressure / (1.0 - 0.00266 * std::cos(2.0 * receiver.lat_rad) - 0.00028 * hh / 1e3);
  const double wet = 0.002277 * (1255.0 / temperature + 0.05) * vapour;
  // Black and Eisner's mapping: 1/sin(el) at high elevations, finite at the
  // horizon (1/cos z overstates the delay below ~10° by metres).
  const double s = std::sin(elevation);
  const double mapping = 1.001 / std::sqrt(0.002001 + s * s);
  return (hydrostatic + wet) * mapping;
}

}  // namespace fixlag::gnss
