// Shared by the runner tests (tests/eval): the Berlin data, the default kernel
// registry and a way to write modified copies of a data file.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include "fixlag/eval/run.hpp"
#include "fixlag/plugins/plugin_loader.hpp"

namespace fixlag::eval::test {

inline std::string berlinInput() { return FIXLAG_REPO_DATA_DIR "/Berlin_Potsdamer_Platz_Input.txt"; }
inline std::string berlinTruth() { return FIXLAG_REPO_DATA_DIR "/Berlin_Potsdamer_Platz_GT.txt"; }

inline const KernelRegistry& registry() {
  static const DefaultKernelRegistry loaded = makeDefaultKernelRegistry();
  return loaded.registry;
}

inline std::string tempPath(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / "fixlag_pipeline_tests";
  std::filesystem::create_directories(dir);
  return (dir / name).string();
}

/// Copies `input` to `output`, passing every line through `edit` (which may
/// return an empty string to drop it, or several lines).
inline void copyEdited(const std::string& input, const std::string& output,
                       const std::function<std::string(const std::string&, int)>& edit) {
  std::ifstream in(input);
  std::ofstream out(output);
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    const std::string edited = edit(line, ++n);
    if (!edited.empty()) out << edited << '\n';
  }
}

/// The comma-separated cells of one CSV line (no quoting in fixlag's files).
inline std::vector<std::string> splitCsv(const std::string& line) {
  std::vector<std::string> cells;
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, ',')) cells.push_back(cell);
  if (!line.empty() && line.back() == ',') cells.emplace_back();
  return cells;
}

/// With RunOptions::keep_outcomes: the runner tests read RunResult::epochs
/// and measurements (the streaming tests turn it off).
inline RunOptions berlinOptions(const std::string& problem, const std::string& kernel, long epochs) {
  RunOptions o;
  o.keep_outcomes = true;
  o.data_path = berlinInput();
  o.truth_path = berlinTruth();
  o.problem = problem;
  o.kernel = kernel;
  o.max_epochs = epochs;
  return o;
}

}  // namespace fixlag::eval::test
