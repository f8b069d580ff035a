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

/// BeiDou's broadcast Klobuchar-form model (BDS-SIS-ICD-B1I 3.0, 5.2.4.7)
/// with the BDSA/BDSB coefficients: B1I (1561.098 MHz) group delay, m. It
/// differs from GPS's: the pierce point is found on a sphere of radius
/// 6378 km at 375 km height (not the Earth-centred-angle approximation),
/// the polynomials take the pierce point's geographic latitude |φ_M|/π
/// (no geomagnetic latitude, no clipping at ±0.416 semicircles), the
/// period is held to [72 000, 172 800] s, the day term is the full cosine
/// A2·cos(2π(t − 50400)/A4) for |t − 50400| < A4/4, the local time is
/// BDT's second of day plus the pierce point's longitude, and the slant
/// factor is 1/sqrt(1 − (R/(R + h) · cos el)²). `t`: GPST (BDT = GPST − 14 s).
double beidouKlobucharDelay(const std::array<double, 4>& alpha, const std::array<double, 4>& beta,
                            const Geodetic& receiver, const LookAngles& look, GpsSeconds t);

/// Saastamoinen slant delay, m, with the standard atmosphere at the
/// receiver's height (1013.25 hPa and 15 °C at sea level, lapse 6.5 K/km)
/// and `relative_humidity`, mapped by Black and Eisner's
/// 1.001 / sqrt(0.002001 + sin² el). 0 below the horizon or outside
/// -100 m .. 10 km height.
double saastamoinenDelay(const Geodetic& receiver, double elevation, double relative_humidity = 0.7);

}  // namespace fixlag::gnss
