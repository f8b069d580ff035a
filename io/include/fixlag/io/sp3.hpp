// Reader of SP3 precise orbit and clock files (versions a, b, c and d):
// satellite positions (and velocities when given) and clocks at regular
// epochs, as written, in m and s. Never throws; a bad record is skipped and
// reported with its file, line and field, a file that is not SP3 fails.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "fixlag/common/status.hpp"
#include "fixlag/io/civil_time.hpp"
#include "fixlag/io/issue.hpp"

namespace fixlag::io {

struct Sp3Satellite {
  char system = 'G';  ///< G R E C J S (SP3-a: a blank is G)
  int prn = 0;
  int line = 0;
  std::array<double, 3> position{};  ///< ECEF of the file's frame, m
  bool has_position = false;         ///< false: written as 0 0 0 (bad or absent)
  double clock = 0;                  ///< satellite clock offset, s
  bool has_clock = false;            ///< false: written as 999999.999999 (absent)
  std::array<double, 3> velocity{};  ///< m/s, when the file has V records
  bool has_velocity = false;
  double clock_rate = 0;  ///< s/s
  bool clock_event = false, clock_predicted = false, maneuver = false, orbit_predicted = false;
};

struct Sp3Epoch {
  CivilTime time;  ///< in the file's time system
  int line = 0;
  std::vector<Sp3Satellite> satellites;
};

struct Sp3File {
  char version = 'c';  ///< a, b, c, d
  bool has_velocities = false;  ///< 'V' in the first line
  CivilTime start;
  int declared_epochs = 0;
  std::string coordinate_system, orbit_type, agency;
  double interval = 0;  ///< s, from the "##" line
  std::vector<std::string> satellite_ids;  ///< "G01", ... from the "+" lines
  TimeSystem time_system = TimeSystem::kGps;  ///< "%c" line (SP3-c/d); GPS before
  std::vector<Sp3Epoch> epochs;
  std::vector<Issue> issues;  ///< records skipped for a bad field
};

/// Reads a whole SP3 file. Epochs out of time order and bad records are
/// skipped and reported in `issues`; so is a file that ends before "EOF" or
/// before the epochs its header declares (truncated). A file that cannot be
/// read or has no valid SP3 first line fails.
Result<Sp3File> loadSp3(const std::string& path);

}  // namespace fixlag::io
