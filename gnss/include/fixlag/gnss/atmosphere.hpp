// A priori atmospheric delays of a code measurement, in metres: the
// broadcast Klobuchar ionosphere (IS-GPS-200 20.3.3.5.2.5) and the
// Saastamoinen troposphere with a standard atmosphere. Single-frequency
// models; the ionosphere-free combination needs no ionosphere model.
#pragma once

#include <array>

#include "fixlag/common/geodesy.hpp"
#include "fixlag/gnss/gnss_time.hpp"

namespace fixlag::gnss {

/// Elevation and azimuth of `satellite` seen from `receiver` (ECEF), rad.
struct LookAngles {
  double elevation = 0, azimuth = 0;
};
LookAngles lookAngles(const Eigen::Vector3d& receiver, const Eigen::Vector3d& satellite);

/// Klobuchar L1 (1575.42 MHz) group delay, m, for a receiver at `receiver`
/// (geodetic) looking at `look`, at GPST `t`; alpha/beta as broadcast (s,
/// s/semicircle^n). Another frequency f scales it by (1575.42 MHz / f)².
double klobucharDelay(const std::array<double, 4>& alpha, const std::array<double, 4>& beta, const Geodetic& receiver,
                      const LookAngles& look, GpsSeconds t);

/// Saastamoinen slant delay, m, with the standard atmosphere at the
/// receiver's height (1013.25 hPa and 15 °C at sea level, lapse 6.5 K/km)
/// and `relative_humidity`, mapped by Black and Eisner's
/// 1.001 / sqrt(0.002001 + sin² el). 0 below the horizon or outside
/// -100 m .. 10 km height.
double saastamoinenDelay(const Geodetic& receiver, double elevation, double relative_humidity = 0.7);

}  // namespace fixlag::gnss
