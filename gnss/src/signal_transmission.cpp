#include "fixlag/gnss/signal_transmission.hpp"

#include <cmath>

#include "fixlag/common/constants.hpp"
#include "fixlag/factors/pseudorange_model.hpp"

namespace fixlag::gnss {

std::optional<Transmission> transmissionFromPseudorange(const SatelliteEphemerides& ephemerides, char system,
                                                        int prn, GpsSeconds t_rx, double pseudorange) {
  if (!std::isfinite(pseudorange) || !std::isfinite(t_rx)) return std::nullopt;
  const GpsSeconds t_clock = t_rx - pseudorange / kSpeedOfLight;
  Transmission out;
  out.time = t_clock;
  for (int i = 0; i < 2; ++i) {
    const auto s = ephemerides.state(system, prn, out.time);
    if (!s) return std::nullopt;
    out.time = t_clock - s->clock;
    out.iterations = i + 1;
  }
  const auto s = ephemerides.state(system, prn, out.time);
  if (!s) return std::nullopt;
  out.state = *s;
  return out;
}

std::optional<Transmission> transmissionFromGeometry(const SatelliteEphemerides& ephemerides, char system, int prn,
                                                     GpsSeconds t_rx, const Eigen::Vector3d& receiver,
                                                     double receiver_clock_s, double tolerance, int max_iterations) {
  const GpsSeconds t_true = t_rx - receiver_clock_s;
  Transmission out;
  out.time = t_true - 0.075;  // a typical flight time to start from
  for (int i = 0; i < max_iterations; ++i) {
    const auto s = ephemerides.state(system, prn, out.time);
    if (!s) return std::nullopt;
    const double range = sagnacRange(s->position, receiver);
    if (!std::isfinite(range)) return std::nullopt;
    const GpsSeconds next = t_true - range / kSpeedOfLight;
    out.iterations = i + 1;
    out.state = *s;
    const bool done = std::abs(next - out.time) < tolerance;
    out.time = next;
    if (done) break;
  }
  const auto s = ephemerides.state(system, prn, out.time);
  if (!s) return std::nullopt;
  out.state = *s;
  return out;
}

}  // namespace fixlag::gnss
