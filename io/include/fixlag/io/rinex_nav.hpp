// Reader of RINEX navigation files (versions 2.x and 3.x): the GPS broadcast
// ephemeris records, as written. Never throws; problems come back as Issues
// naming the file, line and field.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "fixlag/common/status.hpp"
#include "fixlag/io/issue.hpp"

namespace fixlag::io {

/// One GPS broadcast ephemeris record (IS-GPS-200 quantities, SI units as
/// the file gives them: s, m, rad).
struct GpsEphemeris {
  int prn = 0;
  int line = 0;  ///< first line of the record in its file (1-based)
  /// Time of clock (GPS time, as written; a two-digit year is 1980-2079).
  int year = 0, month = 0, day = 0, hour = 0, minute = 0;
  double second = 0;
  double af0 = 0, af1 = 0, af2 = 0;  ///< satellite clock: s, s/s, s/s²
  /// Broadcast orbit lines 1-7 in file order, four values each (IODE, Crs,
  /// Δn, M0, Cuc, e, Cus, √A, toe, Cic, Ω0, Cis, i0, Crc, ω, Ω̇, IDOT, L2
  /// codes, GPS week, L2 P flag, SV accuracy, SV health, TGD, IODC,
  /// transmission time, fit interval, two spares). Blank fields are 0.
  std::array<double, 28> orbit{};

  double tgd() const { return orbit[22]; }     ///< group delay L1-L2, s
  double health() const { return orbit[21]; }  ///< 0: healthy
  double iodc() const { return orbit[23]; }
};

/// A navigation file, read.
struct NavFile {
  double version = 0;
  std::vector<GpsEphemeris> gps;
  long other_records = 0;  ///< records of other constellations (skipped)
  std::vector<Issue> issues;  ///< records skipped for a bad field
};

/// Reads every GPS record of a RINEX 2.x GPS or 3.x GPS/mixed navigation
/// file. A record with a bad field (not a number, or a TGD beyond the
/// ±5.96e-8 s the message can carry) is skipped and reported in `issues`; a
/// file that cannot be read (I/O error) or is not a RINEX navigation file,
/// or a GLONASS-only one (parse error), fails with the Issue's text.
Result<NavFile> loadRinexNav(const std::string& path);

}  // namespace fixlag::io
