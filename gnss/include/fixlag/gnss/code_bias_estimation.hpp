// Satellite P1-C1 code biases estimated from a dual-frequency receiver's own
// observations, for receivers that track C/A on L1 and P(Y) on L2 (C1/P2)
// when no CODE P1-C1 file of the day is at hand.
//
// The geometry-free code C1 − P2 holds −(γ−1) I (I the L1 slant delay),
// the satellite's C1−P1 and P1−P2 biases and a receiver constant; orbits,
// clocks, troposphere and the receiver position cancel. P1−P2 is taken from
// the broadcast TGD (IS-GPS-200: P2 − P1 = c (γ−1) TGD), the code is
// levelled on the geometry-free carrier over each continuous arc (the
// carrier's precision, one constant per arc), and I is a thin-shell
// ionosphere: a vertical delay piecewise linear in time with a north and an
// east gradient, mapped to the slant. What is left per satellite is its
// C1 − P1 (plus the error of its TGD), separated from the ionosphere by the
// change of the mapping along each arc; the mean over the satellites is
// common to the receiver's GPS ranges and is set to zero (it goes into the
// receiver clock). Not a real-time method: it needs the arcs whole (a pass
// over the file before the ranges are modelled).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "fixlag/common/status.hpp"
#include "fixlag/gnss/satellite_ephemerides.hpp"
#include "fixlag/io/code_bias.hpp"
#include "fixlag/io/rinex_obs.hpp"

namespace fixlag::gnss {

struct CodeBiasEstimationOptions {
  double elevation_mask_deg = 10;     ///< lower ranges carry the most multipath and mapping error
  double shell_height_m = 350e3;      ///< thin-shell ionosphere height
  double vtec_node_spacing_s = 7200;  ///< the vertical delay is linear between nodes this far apart
  int min_arc_ranges = 20;            ///< shorter arcs are not used (their levelling is poor)
  double arc_gap_s = 300;             ///< a satellite absent for longer starts a new arc
  double slip_jump_m = 5;             ///< a jump of code minus carrier (geometry-free) this large starts a new arc
  /// C/A codes (RINEX 2 and 3) and the L2 P-codes used, first present wins.
  std::vector<std::string> ca_codes = {"C1C", "C1"};
  std::vector<std::string> p2_codes = {"C2W", "P2"};

  /// Says which value is out of range.
  Status validate() const;
};

/// What the estimation used and how well its model fits.
struct CodeBiasEstimate {
  io::CodeBiasFile biases;  ///< kind "P1-C1": one entry per GPS satellite with a usable arc, ns
  long ranges = 0;          ///< geometry-free ranges in the fit
  int arcs = 0;
  double fit_rms_m = 0;     ///< RMS of the levelled geometry-free code about the model
};

class P1C1BiasEstimator {
 public:
  /// `orbits`: satellite positions (elevations, pierce points); `group_delays`:
  /// the broadcast records whose TGD gives P1−P2 (may be the same object).
  /// `receiver`: an approximate ECEF position (kilometres of error are
  /// harmless). None is owned.
  P1C1BiasEstimator(const SatelliteEphemerides& orbits, const SatelliteEphemerides& group_delays,
                    const io::ObservationHeader& header, const Eigen::Vector3d& receiver,
                    CodeBiasEstimationOptions options = {});

  /// Takes the epoch's GPS satellites that have a C/A code, an L2 P-code and
  /// both carriers (other epochs and satellites are passed over).
  void add(const io::ObservationEpoch& epoch);

  /// Solves the model. Fails (naming what is missing) with fewer than two
  /// satellites' usable arcs or when the ionosphere and the biases cannot be
  /// told apart.
  Result<CodeBiasEstimate> estimate() const;

 private:
  struct Range {
    double t, code, carrier, mapping, north, east;
    int prn;
  };
  const SatelliteEphemerides& orbits_;
  const SatelliteEphemerides& group_delays_;
  const io::ObservationHeader& header_;
  Eigen::Vector3d receiver_;
  CodeBiasEstimationOptions options_;
  std::vector<Range> ranges_;
};

}  // namespace fixlag::gnss
