// The layering check: reads the #include lines of every source file under a
// source tree's module folders, resolves each to a file of the tree (or to
// nothing: a system or third-party header) and judges every edge against the
// table of which module may include which. Also finds cycles in the module
// graph the includes actually make, and calls that start a process.
//
// Kept apart from the GoogleTest program so that it can be run on the real
// tree and on small fake trees alike (test_layering.cpp).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace fixlag::layering {

/// One `#include` that points the wrong way.
struct Violation {
  std::string file;     ///< relative to the root, '/'-separated
  int line = 0;         ///< 1-based
  std::string include;  ///< as written, without the quotes or brackets
  std::string from;     ///< module of the including file
  std::string to;       ///< module of the included file
  std::string why;

  /// "core/src/x.cpp:3: core -> gnss: #include "fixlag/gnss/problem.hpp": <why>"
  std::string toString() const;
};

/// A call that starts another program (system, popen, fork, exec*,
/// posix_spawn*), outside comments and string literals.
struct ProcessCall {
  std::string file;
  int line = 0;
  std::string function;
  std::string toString() const;  ///< "eval/src/sweep_plots.cpp:60: system("
};

struct Report {
  std::size_t files = 0;     ///< source files read
  std::size_t includes = 0;  ///< #include lines that resolved to a file of the tree
  std::vector<std::string> modules_seen;  ///< module folders that held a source file
  std::vector<Violation> violations;
  /// Each a module path that closes on itself ("a -> b -> a"), from the
  /// includes as they are (whether or not the table allows each edge).
  std::vector<std::string> cycles;
  std::vector<ProcessCall> process_calls;
};

/// The module folders read, in layer order: common core kernels factors io
/// plugins gnss eval, include (the umbrella header fixlag/fixlag.hpp), apps
/// bench tests examples (those that exist).
const std::vector<std::string>& moduleFolders();

/// Reads every .h/.hpp/.c/.cc/.cpp/.cxx/.ipp/.inl file under root/<module>
/// for each module folder and checks its includes.
Report checkTree(const std::filesystem::path& root);

}  // namespace fixlag::layering
