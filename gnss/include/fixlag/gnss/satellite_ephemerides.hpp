// Where satellites are and what their clocks read: the broadcast
// ephemerides of one or more navigation files (the record chosen per
// satellite and time by health, age and issue of data) and precise SP3
// orbits and clocks (interpolated). Both answer state(system, prn, t).
#pragma once

#include <map>
#include <optional>
#include <utility>
#include <vector>

#include "fixlag/common/status.hpp"
#include "fixlag/gnss/broadcast_orbit.hpp"
#include "fixlag/io/rinex_nav.hpp"
#include "fixlag/io/sp3.hpp"

namespace fixlag::gnss {

/// A source of satellite states at GPST times.
class SatelliteEphemerides {
 public:
  virtual ~SatelliteEphemerides() = default;
  /// The state of satellite (system letter, prn) at GPST `t`; nullopt when
  /// the source has nothing valid for it then.
  virtual std::optional<SatelliteState> state(char system, int prn, GpsSeconds t) const = 0;
};

/// How a broadcast record is chosen for a satellite at a time.
struct EphemerisSelection {
  /// Largest |t - toe| (GLONASS: |t - tb|) a record is used for, s. The
  /// defaults follow the update rates: GPS/QZSS every 2 h (4 h fit), Galileo
  /// 10 min to 3 h, BeiDou hourly (6 h kept for sparse merged files),
  /// GLONASS every 30 min.
  double max_age_gps = 7200, max_age_galileo = 10800, max_age_beidou = 21600, max_age_glonass = 1800,
         max_age_qzss = 7200;
  bool healthy_only = true;  ///< skip records whose health field is not 0
  /// Use only records already broadcast at t (transmission time <= t), as a
  /// real-time receiver would; off: the nearest toe either side (RTKLIB's choice).
  bool transmitted_only = false;
  /// Galileo: prefer F/NAV (E5a) records over I/NAV (E1/E5b) ones.
  bool galileo_fnav = false;

  /// Every age > 0; says which is not.
  Status validate() const;
};

class BroadcastEphemerides : public SatelliteEphemerides {
 public:
  explicit BroadcastEphemerides(EphemerisSelection selection = {});
  /// Adds the records of a navigation file (several files may be added).
  void add(const io::NavFile& nav);

  /// The chosen record for a Keplerian satellite at t; nullptr if none.
  /// `iode` >= 0: only a record with that issue of data.
  const io::KeplerEphemeris* selectKepler(char system, int prn, GpsSeconds t, int iode = -1) const;
  const io::GlonassEphemeris* selectGlonass(int slot, GpsSeconds t) const;

  std::optional<SatelliteState> state(char system, int prn, GpsSeconds t) const override;

  /// GLONASS frequency number k of a slot from its records; nullopt if none.
  std::optional<int> glonassFrequency(int slot) const;
  /// Ionosphere coefficients of the files ("GPS", "GAL", "BDS"); nullptr if none.
  const io::IonosphereCoefficients* ionosphere(const std::string& kind) const;
  std::size_t size() const;

 private:
  struct Kepler {
    io::KeplerEphemeris record;
    GpsSeconds toe = 0, transmitted = 0;
  };
  struct Glonass {
    io::GlonassEphemeris record;
    GpsSeconds tb = 0;
    int leap_seconds = -1;  ///< of its file; -1: the table
  };
  double maxAge(char system) const;

  EphemerisSelection selection_;
  std::map<std::pair<char, int>, std::vector<Kepler>> kepler_;
  std::map<int, std::vector<Glonass>> glonass_;
  std::map<std::string, io::IonosphereCoefficients> ionosphere_;
};

/// Options of SP3 interpolation.
struct PreciseInterpolation {
  int points = 10;  ///< samples of the Lagrange polynomial for positions (degree points - 1), even
  /// Largest distance from t to the nearest sample used, in sample intervals,
  /// beyond which (file edges, gaps) there is no state.
  double max_gap_intervals = 1.5;
  Status validate() const;
};

class PreciseEphemerides : public SatelliteEphemerides {
 public:
  explicit PreciseEphemerides(const io::Sp3File& file, PreciseInterpolation options = {});
  /// Position by Lagrange interpolation of samples brought into the frame of
  /// t (Earth rotation between sample and t), clock linearly between the two
  /// samples around t, plus the relativistic correction -2 r·v / c² (SP3
  /// clocks leave it out); nullopt outside the file or across a gap.
  std::optional<SatelliteState> state(char system, int prn, GpsSeconds t) const override;

 private:
  struct Sample {
    GpsSeconds t;
    Eigen::Vector3d position;
    double clock;
    bool has_clock;
  };
  PreciseInterpolation options_;
  double interval_ = 900;
  std::map<std::pair<char, int>, std::vector<Sample>> samples_;
};

}  // namespace fixlag::gnss
