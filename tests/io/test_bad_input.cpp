// The malformed-input corpus tests/data/bad/: every file must give the
// problem listed in tests/data/bad/EXPECTED.txt, in strict and lenient mode,
// through both the whole-file and the streaming interface.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>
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

// The text of a bad-line problem names the file, the line and the field.
std::string expectedPrefix(const Expected& x) {
  return kBadDir + x.file + ":" + std::to_string(x.line) + ": field '" + x.field + "' (column " +
         std::to_string(x.column) + "): ";
}

void expectIssue(const Issue& issue, const Expected& x) {
  EXPECT_EQ(issue.line, x.line) << issue.toString();
  EXPECT_EQ(issue.field, x.field) << issue.toString();
  EXPECT_EQ(issue.column, x.column) << issue.toString();
  EXPECT_NE(issue.message.find(x.message), std::string::npos)
      << "got: " << issue.toString() << "\nwant: " << x.message;
  EXPECT_EQ(issue.toString().rfind(expectedPrefix(x), 0), 0u) << issue.toString();
}

// A load that failed on the listed line: a parse error whose message is that Issue's text.
void expectFailure(const Status& status, const Expected& x) {
  EXPECT_EQ(status.code(), StatusCode::kParseError) << status.message();
  EXPECT_EQ(status.message().rfind(expectedPrefix(x), 0), 0u) << status.message();
  EXPECT_NE(status.message().find(x.message), std::string::npos)
      << "got: " << status.message() << "\nwant: " << x.message;
}

TEST(BadInput, EveryCorpusFileHasOneExpectationAndEveryExpectationAFile) {
  std::set<std::string> files;
  for (const auto& entry : std::filesystem::directory_iterator(kBadDir))
    if (entry.is_regular_file() && entry.path().filename() != "EXPECTED.txt")
      files.insert(entry.path().filename().string());
  std::set<std::string> listed;
  for (const Expected& x : readExpected()) {
    EXPECT_TRUE(listed.insert(x.file).second) << "EXPECTED.txt lists " << x.file << " twice";
    EXPECT_TRUE(files.count(x.file)) << "EXPECTED.txt lists " << x.file << ", which is not in " << kBadDir;
  }
  for (const std::string& f : files)
    EXPECT_TRUE(listed.count(f)) << kBadDir << f << " has no line in EXPECTED.txt";
  EXPECT_FALSE(files.empty());
}

TEST(BadInput, StrictStopsAtTheListedProblem) {
  for (const Expected& x : readExpected()) {
    SCOPED_TRACE(x.file);
    const Result<LoadedData> r = loadFile(kBadDir + x.file, {.strict = true});
    ASSERT_FALSE(r.ok());
    expectFailure(r.status(), x);
  }
}

TEST(BadInput, LenientSkipsTheLineAndGoesOn) {
  for (const Expected& x : readExpected()) {
    SCOPED_TRACE(x.file);
    const Result<LoadedData> r = loadFile(kBadDir + x.file, {.strict = false});
    ASSERT_TRUE(r.ok()) << r.status().message();
    ASSERT_EQ(r->issues.size(), 1u);
    expectIssue(r->issues[0], x);
    EXPECT_EQ(r->stats.invalid_lines, 1);
    EXPECT_EQ(r->epochs.size(), x.epochs);
    EXPECT_EQ(countPseudoranges(r->epochs), x.pseudoranges);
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
    expectFailure(reader.status(), x);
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
