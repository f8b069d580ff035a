// Streaming reader of RINEX observation files, versions 2.10/2.11 and
// 3.02-3.05: the header (observation types per system, approximate position,
// antenna delta, time system, GLONASS channels), then one epoch at a time
// with its flag (events, power failure, cycle-slip records), the receiver
// clock offset when given, and every value with its LLI and signal strength.
// Never throws; problems come back as Issues naming the file, line and
// field, and lenient reading goes on with the next epoch it can read.
#pragma once

#include <array>
#include <fstream>
#include <istream>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "fixlag/common/status.hpp"
#include "fixlag/io/civil_time.hpp"
#include "fixlag/io/data_reader.hpp"
#include "fixlag/io/issue.hpp"

namespace fixlag::io {

/// One observation as written: value, loss-of-lock indicator, signal strength.
struct ObservationValue {
  double value = 0;
  bool present = false;  ///< false: blank (or 0.0 in RINEX 2, which writes missing values so)
  int lli = 0;  ///< bit 0: lost lock (cycle slip possible), bit 1: half-cycle ambiguity, bit 2: BOC tracking / AS
  int ssi = 0;  ///< signal strength 1 (minimum) to 9 (maximum), 0 unknown
};

/// The observations of one satellite at one epoch, in the order of
/// ObservationHeader::types(system).
struct SatelliteObservations {
  char system = 'G';  ///< G R E C J S I (a blank in RINEX 2 is G)
  int prn = 0;
  std::vector<ObservationValue> values;
};

/// Epoch flags (RINEX 2.11 and 3.0x, table "epoch flag").
enum class EpochFlag : int {
  kOk = 0,
  kPowerFailure = 1,   ///< power failure between the previous epoch and this one; observations follow
  kStartMoving = 2,    ///< kinematic: antenna starts moving
  kNewSite = 3,        ///< new site occupation (end of kinematic data)
  kHeaderInfo = 4,     ///< header information follows
  kExternalEvent = 5,  ///< external event, epoch is the event time
  kCycleSlip = 6,      ///< cycle-slip records follow, in the observation format
};

/// One epoch record.
struct ObservationEpoch {
  CivilTime time;  ///< in the header's time system
  bool has_time = true;  ///< event records (flags 2-5) may leave the epoch blank
  EpochFlag flag = EpochFlag::kOk;
  int line = 0;  ///< the epoch line (1-based)
  std::optional<double> clock_offset;  ///< receiver clock offset, s, when the file gives it
  /// Flags 0, 1: the observations; flag 6: the cycle-slip records.
  std::vector<SatelliteObservations> satellites;
  /// Flags 2-5: the special records (header lines) that follow, as written.
  /// Those that change the header (new observation types, position, antenna)
  /// have been applied to header() by the time this epoch is yielded.
  std::vector<std::string> special_records;
};

struct ObservationHeader {
  double version = 0;
  char system = 'G';  ///< the file's: G R E C J S or M (mixed)
  std::string marker_name, marker_number, receiver_type, antenna_type;
  std::array<double, 3> approx_position{};  ///< ECEF, m (0 0 0 when not given)
  bool has_approx_position = false;
  std::array<double, 3> antenna_delta_hen{};  ///< height, east, north of the antenna reference point over the marker, m
  /// Observation codes as written ("C1", "P2" in RINEX 2; "C1C", "L2W" in
  /// RINEX 3) per system letter; RINEX 2 files have one list under '*'.
  std::map<char, std::vector<std::string>> observation_types;
  double interval = 0;  ///< s, 0 when not given
  std::optional<CivilTime> first_observation;
  TimeSystem time_system = TimeSystem::kGps;  ///< of every epoch in the file
  int leap_seconds = -1;  ///< -1 when not given
  /// "RCV CLOCK OFFS APPL": 1 when the epochs, ranges and phases were
  /// corrected by the receiver clock offset given with each epoch, 0 when
  /// not, -1 when the header does not say.
  int receiver_clock_offset_applied = -1;
  std::map<int, int> glonass_frequency;  ///< slot -> frequency number k (RINEX 3 "GLONASS SLOT / FRQ #")
  int lines = 0;  ///< header lines

  /// The observation codes of a system ('*' list in RINEX 2); empty when none.
  const std::vector<std::string>& types(char system) const;
  /// Index of a code in types(system); -1 when absent.
  int typeIndex(char system, const std::string& code) const;
};

struct ObservationStats {
  long lines = 0;
  long epochs = 0;              ///< yielded, all flags
  long observation_epochs = 0;  ///< flags 0 and 1
  long satellites = 0;          ///< satellite records yielded (flags 0, 1)
  long power_failures = 0;
  long events = 0;              ///< flags 2-5
  long cycle_slip_records = 0;  ///< satellite records of flag-6 epochs
  long skipped_epochs = 0;      ///< epochs dropped for a problem (lenient)
  long issues = 0;              ///< all issues, also those not stored
};

class RinexObsReader {
 public:
  /// Opens the file and reads its header; check ok() / error().
  explicit RinexObsReader(const std::string& path, ReaderOptions options = {});
  /// Reads from a caller-owned stream that must outlive the reader.
  RinexObsReader(std::istream& in, std::string name, ReaderOptions options = {});
  RinexObsReader(const RinexObsReader&) = delete;
  RinexObsReader& operator=(const RinexObsReader&) = delete;
  ~RinexObsReader();

  /// The header; complete once the reader is ok() after construction.
  const ObservationHeader& header() const { return header_; }
  /// The next epoch record of any flag, in file order.
  ReadStatus next(ObservationEpoch& out) noexcept;

  bool ok() const { return !error_.has_value(); }
  const std::optional<Issue>& error() const { return error_; }
  Status status() const { return error_ ? error_->toStatus() : Status::success(); }
  const std::vector<Issue>& issues() const { return issues_; }
  const ObservationStats& stats() const { return stats_; }
  const std::string& name() const { return name_; }

 private:
  class Parser;
  void start() noexcept;

  std::unique_ptr<std::ifstream> owned_;
  std::istream* in_ = nullptr;
  std::string name_;
  ReaderOptions options_;
  std::optional<Issue> error_;
  std::vector<Issue> issues_;
  ObservationStats stats_;
  ObservationHeader header_;
  std::unique_ptr<Parser> parser_;
};

/// Reads a whole observation file (header and every epoch); fails on an
/// unreadable file or header, or in strict mode on the first problem.
struct ObservationFile {
  ObservationHeader header;
  std::vector<ObservationEpoch> epochs;
  ObservationStats stats;
  std::vector<Issue> issues;
};
Result<ObservationFile> loadRinexObs(const std::string& path, ReaderOptions options = {});

}  // namespace fixlag::io
