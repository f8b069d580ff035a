// Satellite group delays (TGD) from a broadcast navigation file, for
// pseudoranges whose satellite clock correction left them out.
//
// A single-frequency GPS L1 C/A user corrects the satellite clock by
// af0 + af1·dt + af2·dt² − TGD (IS-GPS-200, 20.3.3.3.3.2). Receivers that
// hand out "corrected" ranges do not all apply the −TGD term; such ranges are
// c·TGD too long per satellite, a per-satellite constant that every
// estimator turns into a position bias. Applying the correction twice is as
// wrong as leaving it out: use it only on data that lacks it (not on
// RTKLIB-processed files). Which data lacks it, and how that was found:
// docs/group_delays.md.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "fixlag/common/records.hpp"
#include "fixlag/io/rinex_nav.hpp"

namespace fixlag::gnss {

class GroupDelayCorrection {
 public:
  /// From the GPS records of a RINEX navigation file; nullopt and `error`
  /// (naming the file, line and field) when it cannot be read or has no
  /// GPS record. Records skipped for a bad field are in `issues`.
  static std::optional<GroupDelayCorrection> fromNavFile(const std::string& path, std::string& error,
                                                         std::vector<std::string>* issues = nullptr);
  /// TGD per GPS PRN, s. The data format's times are not tied to GPS time,
  /// so each satellite gets one value: the one most of its records carry.
  static GroupDelayCorrection fromEphemerides(const std::vector<io::KeplerEphemeris>& records);
  explicit GroupDelayCorrection(std::map<int, double> tgd_s) : tgd_s_(std::move(tgd_s)) {}

  /// Subtracts c·TGD from each GPS pseudorange of the epoch whose satellite
  /// has a TGD; returns how many it corrected. Other constellations have no
  /// TGD in their broadcast message and are left alone, as are GPS
  /// satellites the file does not list (counted in uncorrected()).
  int apply(Epoch& epoch);

  const std::map<int, double>& tgd() const { return tgd_s_; }
  /// PRNs whose records in the file disagree on TGD (the majority value is used).
  const std::vector<int>& varying() const { return varying_; }
  long corrected() const { return corrected_; }
  long uncorrected() const { return uncorrected_; }

 private:
  std::map<int, double> tgd_s_;
  std::vector<int> varying_;
  long corrected_ = 0;
  long uncorrected_ = 0;
};

}  // namespace fixlag::gnss
