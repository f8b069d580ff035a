#include "fixlag/io/issue.hpp"

namespace fixlag::io {

std::string Issue::toString() const {
  std::string text = file.empty() ? std::string("<input>") : file;
  if (line > 0) text += ":" + std::to_string(line);
  text += ": ";
  if (!field.empty()) {
    text += "field '" + field + "'";
    if (column > 0) text += " (column " + std::to_string(column) + ")";
    text += ": ";
  }
  text += message;
  return text;
}

}  // namespace fixlag::io
