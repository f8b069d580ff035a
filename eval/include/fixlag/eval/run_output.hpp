// The files of a run (docs/outputs.md): trajectory.csv, measurements.csv and
// summary.json, and the summary as JSON for `fixlag run --json`.
#pragma once

#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "fixlag/common/status.hpp"
#include "fixlag/eval/run.hpp"

namespace fixlag::eval {

struct LatencyStats {
  double p50 = 0, p99 = 0, max = 0, mean = 0;  ///< µs
};
/// Over the solved epochs (RunStatistics::latency_us); nullopt when none was solved.
std::optional<LatencyStats> latencyStats(const RunResult& result);

/// The summary (keys in docs/outputs.md), from RunResult's counters and
/// RunStatistics: it needs no RunOptions::keep_outcomes.
nlohmann::json summaryJson(const RunResult& result);

/// trajectory.csv header and one row per epoch; `inertial` (gnss-imu) adds
/// the columns of inertialCsvHeader() (inertial.hpp).
const char* trajectoryCsvHeader(bool inertial = false);
std::string trajectoryCsvRow(const EpochOutcome& epoch, bool inertial = false);
/// measurements.csv header and one row per measurement.
const char* measurementsCsvHeader();
std::string measurementsCsvRow(const MeasurementOutcome& m);

/// The three files of a run written as it goes: the CSV rows one by one, in
/// the order they are given, summary.json at the end. What run() does with
/// RunOptions::output_dir. Never throws.
class RunOutputStream {
 public:
  /// Creates `dir` if missing and trajectory.csv and measurements.csv in it,
  /// each with its header; an I/O error naming the directory or file.
  /// `inertial`: trajectory.csv with gnss-imu's columns.
  static Result<RunOutputStream> open(const std::string& dir, bool inertial = false);

  void addEpoch(const EpochOutcome& epoch);                  ///< one trajectory.csv row
  void addMeasurement(const MeasurementOutcome& measurement);  ///< one measurements.csv row

  /// Flushes both CSV files and writes summary.json of `result`: ok, or the
  /// first failure ("write to '.../trajectory.csv' failed").
  Status finish(const RunResult& result);

 private:
  RunOutputStream() = default;
  std::string dir_, trajectory_path_, measurements_path_;
  bool inertial_ = false;
  std::ofstream trajectory_, measurements_;
};

/// Writes the three files of a result held in memory (RunOptions::keep_outcomes:
/// RunResult::epochs and measurements) into `dir`, created if missing: the
/// same bytes as the run's own streamed files. Fails as RunOutputStream does.
Status writeRunOutputs(const RunResult& result, const std::string& dir);

}  // namespace fixlag::eval
