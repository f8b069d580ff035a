// The files of a run (docs/outputs.md): trajectory.csv, measurements.csv and
// summary.json, and the summary as JSON for `fixlag run --json`.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "fixlag/eval/run.hpp"

namespace fixlag::eval {

struct LatencyStats {
  double p50 = 0, p99 = 0, max = 0, mean = 0;  ///< µs
};
/// Over the solved epochs; nullopt when none was solved.
std::optional<LatencyStats> latencyStats(const RunResult& result);

/// The summary (keys in docs/outputs.md).
nlohmann::json summaryJson(const RunResult& result);

/// trajectory.csv header and one row per epoch.
const char* trajectoryCsvHeader();
std::string trajectoryCsvRow(const EpochOutcome& epoch);
/// measurements.csv header and one row per measurement.
const char* measurementsCsvHeader();
std::string measurementsCsvRow(const MeasurementOutcome& m);

/// Writes the three files into `dir` (created if missing). Never throws;
/// false with `why` set when a file cannot be written.
bool writeRunOutputs(const RunResult& result, const std::string& dir, std::string* why = nullptr);

}  // namespace fixlag::eval
