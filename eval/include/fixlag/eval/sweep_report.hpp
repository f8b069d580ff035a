// Tables of a sweep: text (terminal), Markdown, CSV and JSON, and the check
// of the targets the project sets for the experiment.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "fixlag/eval/sweep.hpp"

namespace fixlag::eval {

/// One row per kernel × level, fixed-width columns.
std::string formatSweepText(const SweepResult& result);

/// Set-up, then one table per quantity with one row per kernel and one
/// column per fault level (how the paper's plots read), then the targets.
std::string formatSweepMarkdown(const SweepResult& result);

/// Header `kernel,fault_level,runs,...` and one row per kernel × level;
/// empty fields where a value does not exist.
std::string formatSweepCsv(const SweepResult& result);

/// Options, cells and per-run summaries.
nlohmann::json sweepToJson(const SweepResult& result);

/// One target of the experiment and whether the sweep met it.
struct SweepTarget {
  std::string name;
  bool met = false;
  std::vector<std::string> misses;  ///< "dcs f=0.30: 3D max 412.0 m"
};
/// Every robust kernel solves every epoch; none loses track (3D max below
/// 300 m); at f >= 0.2 every robust kernel beats l2 on 3D median and mean.
/// Targets whose kernels or levels are not in the sweep are left out.
std::vector<SweepTarget> checkSweepTargets(const SweepResult& result);

/// Writes sweep.md, sweep.csv and sweep.json into `dir` (created if missing).
/// Returns the paths written, or an I/O error naming the first file (or the
/// directory) that cannot be written.
Result<std::vector<std::string>> writeSweepReports(const SweepResult& result, const std::string& dir);

}  // namespace fixlag::eval
