// Problems found in input files, and how the readers react to them.
#pragma once

#include <cstddef>
#include <string>

#include "fixlag/common/status.hpp"

namespace fixlag::io {

/// One problem in an input file: where it is and what is wrong.
struct Issue {
  std::string file;    ///< the name the reader was given
  int line = 0;        ///< 1-based; 0 when not about a line (file unreadable)
  std::string field;   ///< field name, empty when not about one field
  int column = 0;      ///< 1-based column (the type word is column 1), 0 if none
  std::string message;

  /// "data.txt:12: field 'variance' (column 4): negative value -3"
  std::string toString() const;
  /// The failed Status a loader returns for this issue: its toString() as the
  /// message; a parse error when it is about a line, an I/O error when it is
  /// about the whole file (line 0: missing, unreadable).
  Status toStatus() const;
};

struct ReaderOptions {
  /// strict: stop at the first problem (the reader reports an error and
  /// yields nothing more). lenient: skip the bad line, record the issue, go on.
  bool strict = false;
  /// At most this many issues are kept (all are counted), so that a garbage
  /// file of a million lines cannot exhaust memory.
  std::size_t max_stored_issues = 1000;
  /// Lenient mode: when this many lines of one type in a row go back in time
  /// but carry on in order from before the latest forward step, that step
  /// was a corrupted time shared by several lines (a whole epoch at 1e300):
  /// its lines are dropped and reading goes on, instead of rejecting the rest
  /// of the file as "time goes backwards". (A single line whose time runs
  /// ahead is caught at once, by the line after it.) More than a few lines,
  /// so that a short block of late lines is not taken for such a step.
  /// 0 turns this off.
  int resequence_after = 8;
};

}  // namespace fixlag::io
