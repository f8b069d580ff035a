// The malformed-input corpus tests/data/bad/: every file must give the
// problem listed in tests/data/bad/EXPECTED.txt, in strict and lenient mode,
// through both the whole-file and the streaming interface.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "fixlag/io/data_reader.hpp"
#include "fixlag/io/load.hpp"

namespace fixlag::io {
namespace {

const std::string kBadDir = std::string(FIXLAG_TEST_DATA_DIR) + "/bad/";

struct Expected {
  std::string file;
  int line = 0;
  std::string field;
  int column = 0;
  std::size_t epochs = 0;
  std::size_t pseudoranges = 0;
  std::string message;
};

std::vector<Expected> readExpected() {
  std::vector<Expected> out;
  std::ifstream in(kBadDir + "EXPECTED.txt");
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream s(line);
    Expected e;
    s >> e.file >> e.line >> e.field >> e.column >> e.epochs >> e.pseudoranges;
    std::getline(s >> std::ws, e.message);
    out.push_back(e);
  }
  return out;
}

std::size_t countPseudoranges(const std::vector<Epoch>& epochs) {
  std::size_t n = 0;
  for (const Epoch& e : epochs) n += e.pseudoranges.size();
  return n;
}

void expectIssue(const Issue& issue, const Expected& x) {
  EXPECT_EQ(issue.line, x.line) << issue.toString();
  EXPECT_EQ(issue.field, x.field) << issue.toString();
  EXPECT_EQ(issue.column, x.column) << issue.toString();
  EXPECT_NE(issue.message.find(x.message), std::string::npos)
      << "got: " << issue.toString() << "\nwant: " << x.message;
  // The text names the file, the line and the field.
  const std::string prefix = kBadDir + x.file + ":" + std::to_string(x.line) + ": field '" +
                             x.field + "' (column " + std::to_string(x.column) + "): ";
  EXPECT_EQ(issue.toString().rfind(prefix, 0), 0u) << issue.toString();
}

TEST(BadInput, CorpusIsComplete) {
  // One case per kind of problem the reader must catch; the table lists 16.
  EXPECT_EQ(readExpected().size(), 16u);
}

TEST(BadInput, StrictStopsAtTheListedProblem) {
  for (const Expected& x : readExpected()) {
    SCOPED_TRACE(x.file);
    const LoadResult r = loadFile(kBadDir + x.file, {.strict = true});
    EXPECT_FALSE(r.ok);
    ASSERT_TRUE(r.error.has_value());
    expectIssue(*r.error, x);
    EXPECT_TRUE(r.issues.empty());  // strict: the error is the only report
  }
}

TEST(BadInput, LenientSkipsTheLineAndGoesOn) {
  for (const Expected& x : readExpected()) {
    SCOPED_TRACE(x.file);
    const LoadResult r = loadFile(kBadDir + x.file, {.strict = false});
    EXPECT_TRUE(r.ok);
    EXPECT_FALSE(r.error.has_value());
    ASSERT_EQ(r.issues.size(), 1u);
    expectIssue(r.issues[0], x);
    EXPECT_EQ(r.stats.invalid_lines, 1);
    EXPECT_EQ(r.epochs.size(), x.epochs);
    EXPECT_EQ(countPseudoranges(r.epochs), x.pseudoranges);
  }
}

TEST(BadInput, StreamingStrictReturnsErrorAndStaysStopped) {
  for (const Expected& x : readExpected()) {
    SCOPED_TRACE(x.file);
    DataReader reader(kBadDir + x.file, {.strict = true});
    Epoch e;
    ReadStatus st;
    int guard = 0;
    while ((st = reader.nextEpoch(e)) == ReadStatus::kOk && ++guard < 100) {
    }
    EXPECT_EQ(st, ReadStatus::kError);
    EXPECT_FALSE(reader.ok());
    ASSERT_TRUE(reader.error().has_value());
    expectIssue(*reader.error(), x);
    EXPECT_EQ(reader.nextEpoch(e), ReadStatus::kError);  // no resurrection
    Record rec;
    EXPECT_EQ(reader.next(rec), ReadStatus::kError);
  }
}

TEST(BadInput, GarbageNeverCrashes) {
  // Binary junk, huge numbers, overlong lines: lenient reading reports and survives.
  std::string junk = "pseudorange3 1e999 2 3 4 5 6 7 1 9 10\n";
  junk += std::string("\0\x01\xff\xfe pseudorange3", 18) + "\n";
  junk += "odom3 " + std::string(100000, '9') + "\n";
  junk += "pseudorange3\n";
  junk += "imu -0 -0 -0 -0 -0 -0 -0 1 1 1 1 1 1\n";
  std::istringstream in(junk);
  DataReader reader(in, "junk");
  Epoch e;
  EXPECT_EQ(reader.nextEpoch(e), ReadStatus::kEndOfInput);
  EXPECT_EQ(reader.stats().issues, 3);  // 1e999, overlong odom3, bare pseudorange3
  EXPECT_EQ(reader.stats().unknown_lines, 1);
  EXPECT_EQ(reader.stats().imu, 1);
  EXPECT_EQ(reader.stats().trailing_records, 1);  // the imu line, no epoch after it
  EXPECT_EQ(reader.issues()[0].message, "number out of range '1e999'");
}

TEST(BadInput, IssueStorageIsCappedButCounted) {
  std::string text;
  for (int i = 0; i < 50; ++i) text += "pseudorange3 x\n";
  std::istringstream in(text);
  DataReader reader(in, "many", {.strict = false, .max_stored_issues = 10});
  Record r;
  EXPECT_EQ(reader.next(r), ReadStatus::kEndOfInput);
  EXPECT_EQ(reader.issues().size(), 10u);
  EXPECT_EQ(reader.stats().issues, 50);
}

}  // namespace
}  // namespace fixlag::io
