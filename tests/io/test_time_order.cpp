// Time order in the reader: a line with a corrupted time (a flipped digit,
// 1e300) must cost that line, not the rest of the file; a line that really
// is late is still reported and skipped.
#include <gtest/gtest.h>

#include <sstream>
#include <string>
#include <vector>

#include "fixlag/io/data_reader.hpp"

namespace fixlag::io {
namespace {

// Epochs at 0, 0.2, ..., 1.8 s: two pseudoranges each, odometry interleaved
// just before its epoch. `insert_after` puts `extra` after that many lines.
std::string drive(int insert_after = -1, const std::string& extra = "") {
  std::vector<std::string> lines;
  for (int k = 0; k < 10; ++k) {
    const std::string t = std::to_string(0.2 * k);
    lines.push_back("odom3 " + t + " 5 0 0 0 0 0.01 0.01 0.01 0.01 1e-4 1e-4 1e-4");
    lines.push_back("pseudorange3 " + t + " 2e7 4 2e7 1e7 1e7 5 1 40 45");
    lines.push_back("pseudorange3 " + t + " 2.1e7 4 1e7 2e7 1e7 6 1 40 45");
  }
  std::string text;
  for (int i = 0; i < static_cast<int>(lines.size()); ++i) {
    text += lines[static_cast<std::size_t>(i)] + "\n";
    if (i + 1 == insert_after) text += extra + "\n";
  }
  return text;
}

struct Read {
  std::vector<Epoch> epochs;
  std::vector<Issue> issues;
  ReaderStats stats;
};

Read readAll(const std::string& text, ReaderOptions options = {}) {
  std::stringstream s(text);
  DataReader reader(s, "mem", options);
  Read r;
  Epoch e;
  while (reader.nextEpoch(e) == ReadStatus::kOk) r.epochs.push_back(e);
  r.issues = reader.issues();
  r.stats = reader.stats();
  return r;
}

std::size_t pseudorangeCount(const Read& r) {
  std::size_t n = 0;
  for (const Epoch& e : r.epochs) n += e.pseudoranges.size();
  return n;
}

// The clean drive's ten epochs, 0 to 1.8 s.
void expectEveryEpoch(const Read& r) {
  ASSERT_EQ(r.epochs.size(), 10u);
  for (std::size_t k = 0; k < 10; ++k) EXPECT_NEAR(r.epochs[k].time, 0.2 * static_cast<double>(k), 1e-12) << k;
}

std::size_t odometryCount(const Read& r) {
  std::size_t n = 0;
  for (const Epoch& e : r.epochs) n += e.odometry.size();
  return n;
}

TEST(TimeOrder, CleanDriveHasTenEpochsWithOdometry) {
  const Read r = readAll(drive());
  ASSERT_EQ(r.epochs.size(), 10u);
  EXPECT_EQ(odometryCount(r), 10u);
  EXPECT_TRUE(r.issues.empty());
}

TEST(TimeOrder, APseudorangeWithACorruptedTimeCostsOnlyItsLine) {
  for (const char* t : {"1e300", "5.0", "1.9"}) {  // absurd, a shifted digit, just past the end
    SCOPED_TRACE(t);
    // Inside epoch 0.8, after its first line (line 14).
    const std::string bad = std::string("pseudorange3 ") + t + " 2e7 4 2e7 1e7 1e7 7 1 40 45";
    const Read r = readAll(drive(14, bad));
    expectEveryEpoch(r);
    // Only the bad line is lost: epoch 0.8 keeps both of its lines.
    EXPECT_EQ(pseudorangeCount(r), 20u);
    EXPECT_EQ(r.stats.pseudoranges, 20);
    EXPECT_EQ(r.stats.out_of_sequence, 1);
    ASSERT_EQ(r.issues.size(), 1u);
    EXPECT_EQ(r.issues.front().line, 15);
    EXPECT_EQ(r.issues.front().field, "time");
    EXPECT_NE(r.issues.front().message.find("runs ahead"), std::string::npos) << r.issues.front().toString();
  }
}

// Epoch 0.8's two pseudoranges (lines 14 and 15) at a time of 1e300.
std::string driveWithEpochAt1e300() {
  std::string text = drive();
  for (int i = 0; i < 2; ++i) text.replace(text.find("pseudorange3 0.800000"), 21, "pseudorange3 1e300");
  return text;
}

TEST(TimeOrder, AWholeEpochWithACorruptedTimeCostsOnlyThatEpoch) {
  // The two lines vouch for each other; the lines after them show them wrong.
  const Read r = readAll(driveWithEpochAt1e300());
  ASSERT_EQ(r.epochs.size(), 9u);
  EXPECT_NEAR(r.epochs[4].time, 1.0, 1e-12);  // 0.8 is gone, 1.0 follows 0.6
  EXPECT_EQ(odometryCount(r), 10u);           // 0.8's odometry has no epoch of its own: it joins 1.0
  EXPECT_EQ(r.epochs[4].odometry.size(), 2u);
  EXPECT_EQ(r.stats.out_of_sequence, 2);
  ASSERT_FALSE(r.issues.empty());
  EXPECT_EQ(r.issues.front().line, 14);
  EXPECT_NE(r.issues.front().message.find("out of sequence"), std::string::npos) << r.issues.front().toString();
}

TEST(TimeOrder, WithoutResequencingTheRestOfTheFileWouldBeLost) {
  // The same file with that recovery off: what the reader used to do.
  const Read r = readAll(driveWithEpochAt1e300(), ReaderOptions{.resequence_after = 0});
  // 0 .. 0.6, then the bad epoch; everything after it is lost.
  ASSERT_EQ(r.epochs.size(), 5u);
  EXPECT_EQ(r.epochs.back().time, 1e300);
}

// Epoch 0.8 with a line at 1e300 and one at 1e15 among its own two:
// 1e300 first, or (`rising`) 1e15 first.
std::string driveWithTwoBadTimes(bool rising) {
  std::string text = drive(14, "pseudorange3 1e300 2e7 4 2e7 1e7 1e7 7 1 40 45");
  const std::size_t at = rising ? text.find("pseudorange3 1e300") : text.find("pseudorange3 0.800000 2.1e7");
  text.insert(at, "pseudorange3 1e15 2e7 4 2e7 1e7 1e7 8 1 40 45\n");
  return text;
}

TEST(TimeOrder, TwoCorruptedTimesTogetherCostTwoLines) {
  // Each runs ahead of the lines around it.
  const Read r = readAll(driveWithTwoBadTimes(false));
  expectEveryEpoch(r);
  EXPECT_EQ(pseudorangeCount(r), 20u);
  EXPECT_EQ(r.stats.out_of_sequence, 2);
  EXPECT_EQ(r.issues.size(), 2u);
}

TEST(TimeOrder, TwoCorruptedTimesInRisingOrderCostThemAndAtMostOneLineMore) {
  // In order with each other, so the first is taken until the lines after
  // them show both wrong; by then epoch 0.8 was closed, and its last line
  // comes too late for it.
  const Read r = readAll(driveWithTwoBadTimes(true));
  expectEveryEpoch(r);
  EXPECT_GE(pseudorangeCount(r), 19u);
  EXPECT_EQ(r.stats.out_of_sequence, 2);
}

TEST(TimeOrder, ALastLineFarBeyondEveryStepIsSkipped) {
  // 2.0 s after 1.8 is in step; 18 s (a decimal point moved) is not.
  const Read ok = readAll(drive() + "pseudorange3 2.0 2e7 4 2e7 1e7 1e7 5 1 40 45\n");
  EXPECT_EQ(ok.epochs.size(), 11u);
  const Read r = readAll(drive() + "pseudorange3 18.0 2e7 4 2e7 1e7 1e7 5 1 40 45\n");
  EXPECT_EQ(r.epochs.size(), 10u);
  ASSERT_EQ(r.issues.size(), 1u);
  EXPECT_EQ(r.issues.front().line, 31);
  EXPECT_NE(r.issues.front().message.find("far beyond"), std::string::npos) << r.issues.front().toString();
}

TEST(TimeOrder, AnOdometryRecordWithACorruptedTimeCostsOnlyItsLine) {
  // After epoch 0.4 (line 9), before the odometry of 0.6.
  const Read r = readAll(drive(9, "odom3 1e300 5 0 0 0 0 0.01 0.01 0.01 0.01 1e-4 1e-4 1e-4"));
  ASSERT_EQ(r.epochs.size(), 10u);
  EXPECT_EQ(r.stats.out_of_sequence, 1);
  EXPECT_EQ(r.stats.trailing_records, 0);  // the bad record is not left pending
  EXPECT_EQ(r.stats.late_records, 0);
  for (std::size_t k = 0; k < 10; ++k) EXPECT_EQ(r.epochs[k].odometry.size(), 1u) << k;
  ASSERT_EQ(r.issues.size(), 1u);
  EXPECT_EQ(r.issues.front().line, 10);
}

TEST(TimeOrder, ARealStrayLateLineIsStillReportedAndSkipped) {
  // One late line between epochs 0.6 and 0.8 (t = 0.5): the next line goes on
  // after 0.6, so 0.6 was right and the stray line is what is skipped.
  const Read r = readAll(drive(12, "pseudorange3 0.5 2e7 4 2e7 1e7 1e7 7 1 40 45"));
  ASSERT_EQ(r.epochs.size(), 10u);
  EXPECT_EQ(r.stats.out_of_sequence, 0);
  ASSERT_EQ(r.issues.size(), 1u);
  EXPECT_EQ(r.issues.front().line, 13);
  EXPECT_NE(r.issues.front().message.find("time goes backwards: 0.5 after 0.6"), std::string::npos)
      << r.issues.front().toString();
}

TEST(TimeOrder, StrictModeStopsAtTheCorruptedLine) {
  std::stringstream s(drive(14, "pseudorange3 1e300 2e7 4 2e7 1e7 1e7 7 1 40 45"));
  DataReader reader(s, "mem", ReaderOptions{.strict = true});
  Epoch e;
  ReadStatus st;
  while ((st = reader.nextEpoch(e)) == ReadStatus::kOk) {
  }
  EXPECT_EQ(st, ReadStatus::kError);
  ASSERT_TRUE(reader.error().has_value());
  EXPECT_EQ(reader.error()->line, 15);  // the corrupted line, found by the line after it
  EXPECT_NE(reader.error()->message.find("runs ahead"), std::string::npos);
}

}  // namespace
}  // namespace fixlag::io
