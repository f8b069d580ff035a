#include "fixlag/io/issue.hpp"

namespace fixlag::io {

// Built with append() only: `"literal" + std::string` trips a false
// -Wrestrict in GCC 12 at -O2.
std::string Issue::toString() const {
  std::string text = file.empty() ? std::string("<input>") : file;
  if (line > 0) text.append(":").append(std::to_string(line));
  text.append(": ");
  if (!field.empty()) {
    text.append("field '").append(field).append("'");
    if (column > 0) text.append(" (column ").append(std::to_string(column)).append(")");
    text.append(": ");
  }
  text.append(message);
  return text;
}

Status Issue::toStatus() const { return line > 0 ? Status::parseError(toString()) : Status::ioError(toString()); }

}  // namespace fixlag::io
