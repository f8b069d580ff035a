// The layers, checked on the real tree: every #include of every source file
// under the module folders points down the table (include_graph.cpp), the
// module graph has no cycle, and only the sweep's plots start a process
// (gnuplot). The checker itself is tried first on small fake trees with
// known wrong includes.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>

#include "include_graph.hpp"

namespace fs = std::filesystem;
using fixlag::layering::checkTree;
using fixlag::layering::Report;
using fixlag::layering::Violation;

namespace {

// A fresh, empty directory for one fake tree.
class FakeTree {
 public:
  explicit FakeTree(const std::string& name) : root_(fs::path(testing::TempDir()) / ("fixlag_layering_" + name)) {
    fs::remove_all(root_);
    fs::create_directories(root_);
  }
  ~FakeTree() { fs::remove_all(root_); }
  void write(const std::string& rel, const std::string& text) const {
    fs::create_directories((root_ / rel).parent_path());
    std::ofstream(root_ / rel) << text;
  }
  Report check() const { return checkTree(root_); }

 private:
  fs::path root_;
};

std::string listViolations(const Report& r) {
  std::string out;
  for (const auto& v : r.violations) out += "  " + v.toString() + "\n";
  for (const auto& c : r.cycles) out += "  cycle: " + c + "\n";
  return out;
}

// The one violation of `r`, which must be at file:line (else an empty one).
Violation onlyViolation(const Report& r, const std::string& file, int line) {
  EXPECT_EQ(r.violations.size(), 1u) << listViolations(r);
  if (r.violations.size() != 1) return {};
  EXPECT_EQ(r.violations[0].file, file);
  EXPECT_EQ(r.violations[0].line, line);
  return r.violations[0];
}

// The public headers the fake trees include.
void writeHeaders(const FakeTree& t) {
  t.write("common/include/fixlag/common/status.hpp", "#pragma once\n");
  t.write("common/include/fixlag/common/geodesy.hpp", "#pragma once\n#include \"fixlag/common/status.hpp\"\n");
  t.write("core/include/fixlag/core/smoother.hpp", "#pragma once\n#include \"fixlag/common/status.hpp\"\n");
  t.write("core/src/ordering.hpp", "#pragma once\n");
  t.write("kernels/include/fixlag/kernels/kernel_registry.hpp", "#pragma once\n#include \"fixlag/core/smoother.hpp\"\n");
  t.write("io/include/fixlag/io/load.hpp", "#pragma once\n#include \"fixlag/common/geodesy.hpp\"\n");
  t.write("gnss/include/fixlag/gnss/problem.hpp",
          "#pragma once\n#include \"fixlag/kernels/kernel_registry.hpp\"\n#include \"fixlag/io/load.hpp\"\n");
  t.write("eval/include/fixlag/eval/run.hpp", "#pragma once\n#include \"fixlag/gnss/problem.hpp\"\n");
  t.write("apps/commands.hpp", "#pragma once\n#include <vector>\n");
}

}  // namespace

TEST(LayeringChecker, NamesTheFileAndLineOfAnIncludeThatPointsUp) {
  const FakeTree t("up");
  writeHeaders(t);
  t.write("core/src/x.cpp",
          "// a core source that knows too much\n"
          "#include <vector>\n"
          "#include \"fixlag/gnss/problem.hpp\"\n"
          "#include \"ordering.hpp\"\n");
  const Report r = t.check();
  const Violation v = onlyViolation(r, "core/src/x.cpp", 3);
  EXPECT_EQ(v.include, "fixlag/gnss/problem.hpp");
  EXPECT_EQ(v.from, "core");
  EXPECT_EQ(v.to, "gnss");
  EXPECT_EQ(v.toString().rfind("core/src/x.cpp:3: core -> gnss: #include \"fixlag/gnss/problem.hpp\"", 0), 0u)
      << v.toString();
  // gnss is above core, so the wrong edge also closes a cycle through the right ones.
  ASSERT_EQ(r.cycles.size(), 1u) << listViolations(r);
  EXPECT_EQ(r.cycles[0].rfind("core -> gnss -> kernels -> core (core/src/x.cpp:3 includes fixlag/gnss/problem.hpp;", 0),
            0u)
      << r.cycles[0];
}

TEST(LayeringChecker, EdgesTheTableAllowsPass) {
  const FakeTree t("allowed");
  writeHeaders(t);
  t.write("core/src/smoother.cpp", "#include \"fixlag/core/smoother.hpp\"\n#include \"ordering.hpp\"\n");
  t.write("eval/src/run.cpp", "#include \"fixlag/eval/run.hpp\"\n#include \"fixlag/common/geodesy.hpp\"\n");
  t.write("apps/main.cpp", "#include \"commands.hpp\"\n#include \"fixlag/eval/run.hpp\"\n");
  t.write("bench/b.cpp", "#include \"fixlag/eval/run.hpp\"\n");
  t.write("include/fixlag/fixlag.hpp", "#pragma once\n#include \"fixlag/gnss/problem.hpp\"\n");
  t.write("examples/loop.cpp", "#include <fixlag/fixlag.hpp>\n#include <fixlag/gnss/problem.hpp>\n");
  t.write("tests/core/test_ordering.cpp", "#include \"ordering.hpp\"\n#include \"helpers.hpp\"\n");
  t.write("tests/core/helpers.hpp", "#pragma once\n");
  t.write("tests/apps/test_cli.cpp", "#include \"commands.hpp\"\n");
  t.write("tests/gnss/test_problem.cpp", "#include \"fixlag/gnss/problem.hpp\"\n#include \"helpers.hpp\"\n");
  const Report r = t.check();
  EXPECT_TRUE(r.violations.empty()) << listViolations(r);
  EXPECT_TRUE(r.cycles.empty()) << listViolations(r);
  EXPECT_EQ(r.files, 19u);
  // Every include above is of the tree except <vector> in commands.hpp.
  EXPECT_EQ(r.includes, 22u);
}

TEST(LayeringChecker, CoreTakesOnlyTheStatusFromCommon) {
  const FakeTree t("core_common");
  writeHeaders(t);
  t.write("core/src/geo.cpp", "#include \"fixlag/common/status.hpp\"\n#include \"fixlag/common/geodesy.hpp\"\n");
  onlyViolation(t.check(), "core/src/geo.cpp", 2);
}

TEST(LayeringChecker, PrivateHeadersStayInTheirModuleAndItsTests) {
  const FakeTree t("private");
  writeHeaders(t);
  t.write("gnss/src/a.cpp", "#include \"../../core/src/ordering.hpp\"\n");      // another module's private header
  t.write("tests/gnss/test_a.cpp", "#include \"ordering.hpp\"\n");              // found on an include path
  t.write("tests/eval/test_b.cpp", "#include \"commands.hpp\"\n");              // apps' header outside tests/apps
  t.write("eval/src/c.cpp", "#include \"commands.hpp\"\n");                     // nothing includes apps
  t.write("core/include/fixlag/core/d.hpp", "#pragma once\n#include \"../../../src/ordering.hpp\"\n");  // not installed
  const Report r = t.check();
  ASSERT_EQ(r.violations.size(), 5u) << listViolations(r);
  std::vector<std::string> where;
  for (const auto& v : r.violations) where.push_back(v.file + ":" + std::to_string(v.line) + " " + v.to);
  std::sort(where.begin(), where.end());
  EXPECT_EQ(where, (std::vector<std::string>{"core/include/fixlag/core/d.hpp:2 core", "eval/src/c.cpp:1 apps",
                                             "gnss/src/a.cpp:1 core", "tests/eval/test_b.cpp:1 apps",
                                             "tests/gnss/test_a.cpp:1 core"}));
}

TEST(LayeringChecker, ReportsACycleFromTheIncludesAsTheyAre) {
  const FakeTree t("cycle");
  writeHeaders(t);
  t.write("io/src/reader.cpp", "#include \"fixlag/io/load.hpp\"\n\n#include \"fixlag/gnss/problem.hpp\"\n");
  const Report r = t.check();
  onlyViolation(r, "io/src/reader.cpp", 3);
  ASSERT_EQ(r.cycles.size(), 1u) << listViolations(r);
  EXPECT_EQ(r.cycles[0].rfind("gnss -> io -> gnss (", 0), 0u) << r.cycles[0];
  EXPECT_NE(r.cycles[0].find("io/src/reader.cpp:3 includes fixlag/gnss/problem.hpp"), std::string::npos) << r.cycles[0];
}

TEST(LayeringChecker, IgnoresCommentsAndStringsAndFindsProcessCallsInCode) {
  const FakeTree t("lexing");
  writeHeaders(t);
  t.write("core/src/quiet.cpp",
          "/* an old include, kept for the record:\n"
          "#include \"fixlag/gnss/problem.hpp\"\n"
          "*/\n"
          "const char* text = \"#include \\\"fixlag/eval/run.hpp\\\" and system(\\\"ls\\\")\";\n"
          "const char* raw = R\"x(\n"
          "#include \"fixlag/eval/run.hpp\"\n"
          ")x\";\n"
          "// std::system(\"gnuplot\") would be wrong here\n"
          "int n = 1'000; char q = '\"';\n"
          "int f() { return obj.system(1); }\n");
  t.write("eval/src/plots.cpp", "#include <cstdlib>\nint draw() {\n  return std::system(\"gnuplot x.gp\");\n}\n");
  const Report r = t.check();
  EXPECT_TRUE(r.violations.empty()) << listViolations(r);
  ASSERT_EQ(r.process_calls.size(), 1u);
  EXPECT_EQ(r.process_calls[0].toString(), "eval/src/plots.cpp:3: system(");
}

TEST(LayeringChecker, TheUmbrellaHeaderIsForWhatIsAboveTheLibrary) {
  const FakeTree t("umbrella");
  writeHeaders(t);
  t.write("include/fixlag/fixlag.hpp", "#pragma once\n#include \"fixlag/gnss/problem.hpp\"\n");
  t.write("gnss/src/all.cpp", "#include \"fixlag/fixlag.hpp\"\n");
  const Report r = t.check();
  EXPECT_EQ(onlyViolation(r, "gnss/src/all.cpp", 1).to, "include");
  EXPECT_EQ(r.cycles.size(), 1u) << listViolations(r);
}

TEST(LayeringChecker, AnIncludeOfNoModuleIsReported) {
  const FakeTree t("unknown");
  writeHeaders(t);
  t.write("gnss/src/old.cpp", "#include \"fixlag/pipeline/run.hpp\"\n");
  const Violation v = onlyViolation(t.check(), "gnss/src/old.cpp", 1);
  EXPECT_NE(v.why.find("no module 'pipeline'"), std::string::npos) << v.why;
}

// The real tree.
TEST(Layering, EveryIncludePointsDownTheLayers) {
  const Report r = checkTree(FIXLAG_SOURCE_DIR);
  // The tree was found and read: every module folder, and a plausible number of files.
  for (const char* m : {"common", "core", "kernels", "factors", "io", "plugins", "gnss", "eval", "apps", "bench",
                        "tests"})
    EXPECT_NE(std::find(r.modules_seen.begin(), r.modules_seen.end(), m), r.modules_seen.end()) << m;
  EXPECT_GT(r.files, 200u);
  EXPECT_GT(r.includes, 300u);
  for (const auto& v : r.violations) ADD_FAILURE() << v.toString();
  for (const auto& c : r.cycles) ADD_FAILURE() << "cycle: " << c;
  std::cout << r.files << " files, " << r.includes << " includes of the tree checked\n";
}

// The library proper does not shell out: gnuplot belongs to the sweep's plots
// (eval), which treat a missing gnuplot as a warning. Tests may run programs,
// and so may the latency bench, in its one process file (the simulator, its
// own child runs for a per-configuration peak memory, gnuplot).
TEST(Layering, OnlyTheSweepPlotsStartAProcess) {
  const Report r = checkTree(FIXLAG_SOURCE_DIR);
  bool plots_found = false;
  for (const auto& c : r.process_calls) {
    if (c.file == "eval/src/sweep_plots.cpp") plots_found = true;
    else if (c.file.rfind("tests/", 0) != 0 && c.file != "bench/latency/process.cpp")
      ADD_FAILURE() << c.toString() << " starts a process";
  }
  EXPECT_TRUE(plots_found) << "the gnuplot call in eval/src/sweep_plots.cpp was not seen";
}
