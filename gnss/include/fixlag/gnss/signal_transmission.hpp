// The satellite state at the instant a signal left it. Positions stay in the
// ECEF frame of that instant: the Earth's rotation during the flight is the
// Sagnac term of the pseudorange model (factors/pseudorange_model.hpp),
// applied there and only there; the light-time iteration below uses the
// same sagnacRange, so the two agree.
#pragma once

#include <Eigen/Core>
#include <optional>

#include "fixlag/gnss/satellite_ephemerides.hpp"

namespace fixlag::gnss {

struct Transmission {
  GpsSeconds time = 0;  ///< GPST the signal left the satellite
  SatelliteState state;  ///< at that time
  int iterations = 0;
};

/// From the pseudorange: the signal left at satellite-clock time
/// t_rx - P/c, i.e. at GPST t_rx - P/c - dt_sat(t), solved for t (two
/// rounds suffice: dt_sat changes by < 1e-11 s per µs). `t_rx` is the
/// receiver's time tag: its clock error enters through P and cancels.
std::optional<Transmission> transmissionFromPseudorange(const SatelliteEphemerides& ephemerides, char system,
                                                        int prn, GpsSeconds t_rx, double pseudorange);

/// From geometry: t = t_rx - dt_rx - ρ(t)/c with ρ the Sagnac range from the
/// receiver, iterated to `tolerance` seconds (light time; for a receiver
/// position and clock known to metres and microseconds).
std::optional<Transmission> transmissionFromGeometry(const SatelliteEphemerides& ephemerides, char system, int prn,
                                                     GpsSeconds t_rx, const Eigen::Vector3d& receiver,
                                                     double receiver_clock_s = 0.0, double tolerance = 1e-12,
                                                     int max_iterations = 10);

}  // namespace fixlag::gnss
