// Parsing of one line of the text format into a typed record. Stateless:
// checks that need history (time order) live in DataReader.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <variant>

#include "fixlag/io/issue.hpp"
#include "fixlag/common/records.hpp"

namespace fixlag::io {

using Record = std::variant<PseudorangeRecord, OdometryRecord, ImuRecord, PointRecord>;

/// Time of any record.
double recordTime(const Record& record);

/// What one line turned out to be.
struct ParsedLine {
  enum class Kind {
    kEmpty,    ///< blank or a `#` comment
    kUnknown,  ///< first word is not a known type (its name in `type`)
    kRecord,   ///< a valid record in `record`
    kInvalid,  ///< a known type with a bad field, described by `issue`
  };
  Kind kind = Kind::kEmpty;
  std::string type;
  Record record;
  Issue issue;
};

/// Parses one line. `file` and `line_number` only label the record and the issue.
ParsedLine parseLine(std::string_view text, const std::string& file, int line_number);

/// True for the codes the format defines (1, 2, 4, 8, 16, 32).
bool isValidConstellationCode(long code);

/// "GPS", "GLONASS", ...
const char* constellationName(Constellation system);

}  // namespace fixlag::io
