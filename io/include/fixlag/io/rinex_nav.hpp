// Reader of RINEX navigation files, versions 2.x (GPS 'N' and GLONASS 'G'
// files) and 3.x (single-system and mixed): the broadcast ephemeris records
// of GPS, Galileo, BeiDou and QZSS (Keplerian) and of GLONASS (state
// vectors), as written, with the header's ionosphere and time corrections.
// Never throws; problems come back as Issues naming the file, line and field.
#pragma once

#include <array>
#include <map>
#include <string>
#include <vector>

#include "fixlag/common/status.hpp"
#include "fixlag/io/civil_time.hpp"
#include "fixlag/io/issue.hpp"

namespace fixlag::io {

/// One Keplerian broadcast ephemeris record (GPS IS-GPS-200, Galileo OS SIS
/// ICD, BeiDou ICD, QZSS IS-QZSS; SI units as the file gives them: s, m, rad).
struct KeplerEphemeris {
  char system = 'G';  ///< 'G' GPS, 'E' Galileo, 'C' BeiDou, 'J' QZSS, 'I' NavIC
  int prn = 0;
  int line = 0;  ///< first line of the record in its file (1-based)
  /// Time of clock, in the system's own time scale (GPST, GST, BDT), as written.
  CivilTime toc;
  double af0 = 0, af1 = 0, af2 = 0;  ///< satellite clock: s, s/s, s/s²
  /// Broadcast orbit lines 1-7 in file order, four values each. GPS: IODE,
  /// Crs, Δn, M0, Cuc, e, Cus, √A, toe, Cic, Ω0, Cis, i0, Crc, ω, Ω̇, IDOT,
  /// L2 codes, week, L2 P flag, SV accuracy, SV health, TGD, IODC,
  /// transmission time, fit interval, two spares. Galileo: IODnav in 0, data
  /// sources in 17, BGD E5a/E1 in 22, BGD E5b/E1 in 23. BeiDou: AODE in 0,
  /// SatH1 in 21, TGD1 B1/B3 in 22, TGD2 B2/B3 in 23, AODC in 25. Blank
  /// fields are 0.
  std::array<double, 28> orbit{};

  double iode() const { return orbit[0]; }
  double sqrtA() const { return orbit[7]; }
  double toe() const { return orbit[8]; }    ///< s of the system's week
  double week() const { return orbit[18]; }  ///< GPS week (GPS, QZSS, Galileo as RINEX writes it), BDT week (BeiDou)
  double health() const { return orbit[21]; }  ///< 0: healthy (Galileo: signal health bits)
  double tgd() const { return orbit[22]; }     ///< GPS TGD, Galileo BGD E5a/E1, BeiDou TGD1 (B1I), s
  double tgd2() const { return orbit[23]; }    ///< Galileo BGD E5b/E1, BeiDou TGD2 (B2I), s
  double iodc() const { return orbit[23]; }    ///< GPS, QZSS
  double transmissionTime() const { return orbit[24]; }
  double fitInterval() const { return orbit[25]; }  ///< GPS, QZSS: hours (0: 4 h); BeiDou: AODC
};

/// One GLONASS broadcast ephemeris record (ICD GLONASS 5.1): the satellite's
/// PZ-90 state at tb and the lunisolar accelerations, in m, m/s, m/s² (the
/// file's km converted).
struct GlonassEphemeris {
  int slot = 0;  ///< orbital slot (the RINEX satellite number)
  int line = 0;
  CivilTime toc;  ///< tb in UTC (GLONASS time - 3 h), as RINEX writes it
  double clock_bias = 0;  ///< -TauN as written: t_sat - t_GLO = clock_bias + gamma_n (t - tb), s
  double gamma_n = 0;  ///< relative frequency bias
  double frame_time = 0;  ///< message frame time, s of the UTC day (or week in RINEX 3)
  std::array<double, 3> position{};      ///< m, PZ-90
  std::array<double, 3> velocity{};      ///< m/s
  std::array<double, 3> acceleration{};  ///< m/s², lunisolar
  double health = 0;       ///< 0: healthy (the Bn flag)
  int frequency_number = 0;  ///< k, -7..+6 (FDMA channel)
  double age = 0;          ///< days since the upload (E_n)
};

/// The ionosphere model coefficients a header gives.
struct IonosphereCoefficients {
  std::array<double, 4> alpha{};  ///< Klobuchar: s, s/sc, s/sc², s/sc³
  std::array<double, 4> beta{};   ///< s, s/sc, ...
  bool has_alpha = false, has_beta = false;
};

/// A header time correction ("TIME SYSTEM CORR" or "DELTA-UTC"): a0 + a1·(t - t_ref).
struct TimeCorrection {
  std::string type;  ///< "GPUT", "GAUT", "GAGP", "BDUT", "GLUT", "GLGP", ...
  double a0 = 0, a1 = 0;
  double reference_seconds = 0;
  int reference_week = 0;
};

/// A navigation file, read.
struct NavFile {
  double version = 0;
  /// Keplerian records by system: GPS, Galileo, BeiDou, QZSS (NavIC with QZSS' layout).
  std::vector<KeplerEphemeris> gps, galileo, beidou, qzss;
  std::vector<GlonassEphemeris> glonass;
  long other_records = 0;  ///< records read past (SBAS, NavIC)
  /// Header: ionosphere coefficients by kind ("GPS" for ION ALPHA/BETA and
  /// GPSA/GPSB, "GAL" with ai0-ai2 in alpha, "BDS", "QZS", "IRN").
  std::map<std::string, IonosphereCoefficients> ionosphere;
  std::vector<TimeCorrection> time_corrections;
  int leap_seconds = -1;  ///< GPST - UTC when the header gives it; -1 otherwise
  std::vector<Issue> issues;  ///< records skipped for a bad field

  /// The Keplerian records of a system letter (G, E, C, J); nullptr otherwise.
  const std::vector<KeplerEphemeris>* kepler(char system) const;
};

/// Reads a RINEX 2.x ('N' GPS, 'G' GLONASS) or 3.x navigation file. A record
/// with a bad field (not a number, an impossible date, a group delay beyond
/// what the message can carry) is skipped and reported in `issues`; a
/// record cut short by the end of the file too. A file that cannot be read
/// (I/O error) or is not a RINEX navigation file (parse error) fails with
/// the Issue's text.
Result<NavFile> loadRinexNav(const std::string& path);

}  // namespace fixlag::io
