// Reader of differential code bias files of the CODE .DCB kind (P1-C1,
// P1-P2, P2-C2; monthly or 30-day solutions): the biases of satellites and
// receivers, as written, in ns. Never throws; a bad line is skipped and
// reported with its file, line and field, a file that is not a DCB file fails.
#pragma once

#include <string>
#include <vector>

#include "fixlag/common/status.hpp"
#include "fixlag/io/issue.hpp"

namespace fixlag::io {

struct CodeBias {
  char system = 'G';
  int prn = 0;            ///< a satellite's; 0 for a station
  std::string station;    ///< a station's name (and domes number); empty for a satellite
  double value_ns = 0;    ///< bias of the first code minus the second, ns
  double rms_ns = 0;
  int line = 0;
};

struct CodeBiasFile {
  std::string kind;  ///< "P1-C1", "P1-P2", "P2-C2", ... from the title line
  std::vector<CodeBias> satellites;
  std::vector<CodeBias> stations;
  std::vector<Issue> issues;
};

/// Reads a CODE DCB file. The kind comes from "DIFFERENTIAL (P1-C1) CODE
/// BIASES" (or the first line); without it, or without the "***" column
/// line that precedes the values, the file fails (parse error).
Result<CodeBiasFile> loadCodeBiases(const std::string& path);

}  // namespace fixlag::io
