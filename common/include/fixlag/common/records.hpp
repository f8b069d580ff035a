// Typed records of the line-oriented GNSS text format (see data/README.md):
// what the reader yields and what the GNSS layer builds factors from.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

namespace fixlag {

/// GNSS constellation codes as the text format writes them (column 9).
enum class Constellation : int {
  kGps = 1,
  kSbas = 2,
  kGlonass = 4,
  kGalileo = 8,
  kQzss = 16,
  kBeidou = 32,
};

/// One `pseudorange3` line.
struct PseudorangeRecord {
  double time = 0;                 ///< s
  double pseudorange = 0;          ///< m
  double variance = 0;             ///< m²
  std::array<double, 3> satellite{};  ///< ECEF at transmission, m
  int satellite_id = 0;
  Constellation system = Constellation::kGps;
  double elevation_deg = 0;
  double cn0_dbhz = 0;
  int line = 0;  ///< line number in its file (1-based)
};

/// One `odom3` line: body velocity and turn rate with their variances.
struct OdometryRecord {
  double time = 0;
  std::array<double, 3> velocity{};       ///< m/s, body frame
  std::array<double, 3> turn_rate{};      ///< rad/s, body frame
  std::array<double, 6> variances{};      ///< vx vy vz wx wy wz
  int line = 0;
};

/// One `imu` line: specific force and angular rate in the body frame.
struct ImuRecord {
  double time = 0;
  std::array<double, 3> specific_force{};  ///< m/s²
  std::array<double, 3> angular_rate{};    ///< rad/s
  std::array<double, 6> variances{};
  int line = 0;
};

/// One `point3` line (ground truth): ECEF position.
struct PointRecord {
  double time = 0;
  std::array<double, 3> position{};
  int line = 0;
};

/// All pseudoranges with one timestamp, plus the odometry and IMU records
/// that arrived since the previous epoch (time in (t_prev, t]).
struct Epoch {
  double time = 0;
  std::vector<PseudorangeRecord> pseudoranges;
  std::vector<OdometryRecord> odometry;
  std::vector<ImuRecord> imu;
};

}  // namespace fixlag
