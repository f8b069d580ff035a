// Line-level parsing and epoch grouping on small hand-written inputs.
#include <gtest/gtest.h>

#include <sstream>

#include "fixlag/io/data_reader.hpp"
#include "fixlag/io/line_parser.hpp"

namespace fixlag::io {
namespace {

TEST(LineParser, BlankCommentAndUnknown) {
  EXPECT_EQ(parseLine("", "f", 1).kind, ParsedLine::Kind::kEmpty);
  EXPECT_EQ(parseLine("   \t \r", "f", 1).kind, ParsedLine::Kind::kEmpty);
  EXPECT_EQ(parseLine("  # pseudorange3 1 2 3", "f", 1).kind, ParsedLine::Kind::kEmpty);
  const ParsedLine u = parseLine("gyro3 1 2 3", "f", 1);
  EXPECT_EQ(u.kind, ParsedLine::Kind::kUnknown);
  EXPECT_EQ(u.type, "gyro3");
}

TEST(LineParser, ImuWithCrLfAndTabs) {
  const ParsedLine p = parseLine("imu\t0.01 1 2 3 4 5 6 0.1 0.2 0.3 0.4 0.5 0.6\r", "f", 7);
  ASSERT_EQ(p.kind, ParsedLine::Kind::kRecord) << p.issue.toString();
  const auto& r = std::get<ImuRecord>(p.record);
  EXPECT_EQ(r.time, 0.01);
  EXPECT_EQ(r.specific_force[2], 3.0);
  EXPECT_EQ(r.angular_rate[0], 4.0);
  EXPECT_EQ(r.variances[5], 0.6);
  EXPECT_EQ(r.line, 7);
}

TEST(LineParser, IssueText) {
  const ParsedLine p = parseLine("pseudorange3 1 2e7 -3 2e7 1e7 1e7 5 1 40 45", "data.txt", 12);
  ASSERT_EQ(p.kind, ParsedLine::Kind::kInvalid);
  EXPECT_EQ(p.issue.toString(), "data.txt:12: field 'variance' (column 4): negative value -3");
}

TEST(LineParser, EveryConstellationCode) {
  for (int code : {1, 2, 4, 8, 16, 32}) {
    const ParsedLine p = parseLine("pseudorange3 1 2e7 3 2e7 1e7 1e7 5 " + std::to_string(code) + " 40 45", "f", 1);
    ASSERT_EQ(p.kind, ParsedLine::Kind::kRecord);
    EXPECT_EQ(static_cast<int>(std::get<PseudorangeRecord>(p.record).system), code);
  }
  for (int code : {0, 3, 64, -1})
    EXPECT_EQ(parseLine("pseudorange3 1 2e7 3 2e7 1e7 1e7 5 " + std::to_string(code) + " 40 45", "f", 1).kind,
              ParsedLine::Kind::kInvalid);
}

// IMU at 100 Hz interleaved with 10 Hz pseudoranges, the order of the
// simulated files: each epoch must get the IMU samples in (t_prev, t].
TEST(Epochs, InterleavedImuGoesToTheRightEpoch) {
  std::stringstream s;
  s << "# header comment\n\n";
  for (int k = 0; k <= 20; ++k) {
    const double t = k * 0.01;
    s << "imu " << t << " 0 0 9.8 0 0 0 1 1 1 1 1 1\n";
    if (k % 10 == 0) {
      s << "pseudorange3 " << t << " 2e7 4 2e7 1e7 1e7 5 1 40 45\n";
      s << "pseudorange3 " << t << " 2e7 4 2e7 1e7 1e7 6 8 40 45\n";
      s << "sbas_msg " << t << " whatever\n";
    }
  }
  DataReader reader(s, "mem");
  Epoch e;
  ASSERT_EQ(reader.nextEpoch(e), ReadStatus::kOk);
  EXPECT_EQ(e.time, 0.0);
  EXPECT_EQ(e.pseudoranges.size(), 2u);
  EXPECT_EQ(e.imu.size(), 1u);  // only t = 0
  ASSERT_EQ(reader.nextEpoch(e), ReadStatus::kOk);
  EXPECT_DOUBLE_EQ(e.time, 0.1);
  EXPECT_EQ(e.imu.size(), 10u);  // 0.01 .. 0.1
  EXPECT_DOUBLE_EQ(e.imu.front().time, 0.01);
  EXPECT_DOUBLE_EQ(e.imu.back().time, 0.1);
  ASSERT_EQ(reader.nextEpoch(e), ReadStatus::kOk);
  EXPECT_DOUBLE_EQ(e.time, 0.2);
  EXPECT_EQ(e.imu.size(), 10u);
  EXPECT_EQ(reader.nextEpoch(e), ReadStatus::kEndOfInput);
  EXPECT_EQ(reader.stats().unknown_lines, 3);
  EXPECT_EQ(reader.stats().unknown_types.at("sbas_msg"), 3);
  EXPECT_EQ(reader.stats().epochs, 3);
  EXPECT_TRUE(reader.issues().empty());
}

TEST(Epochs, OdometryAfterTheLastEpochIsCountedAsTrailing) {
  std::stringstream s("odom3 0.5 1 0 0 0 0 0 1 1 1 1 1 1\n"
                      "pseudorange3 0 2e7 4 2e7 1e7 1e7 5 1 40 45\n"
                      "odom3 1.5 1 0 0 0 0 0 1 1 1 1 1 1\n"
                      "pseudorange3 1 2e7 4 2e7 1e7 1e7 5 1 40 45\n");
  DataReader reader(s, "mem");
  Epoch e;
  ASSERT_EQ(reader.nextEpoch(e), ReadStatus::kOk);
  EXPECT_TRUE(e.odometry.empty());
  ASSERT_EQ(reader.nextEpoch(e), ReadStatus::kOk);
  ASSERT_EQ(e.odometry.size(), 1u);
  EXPECT_EQ(e.odometry[0].time, 0.5);
  EXPECT_EQ(reader.nextEpoch(e), ReadStatus::kEndOfInput);
  EXPECT_EQ(reader.stats().trailing_records, 1);
}


TEST(Epochs, EveryLineEndingReadsTheSame) {
  // "\n" (Unix), "\r\n" (Windows) and a lone "\r" (classic Mac).
  const std::string lines[] = {"# comment", "odom3 0 1 0 0 0 0 0 1 1 1 1 1 1",
                               "pseudorange3 0 2e7 4 2e7 1e7 1e7 5 1 40 45",
                               "pseudorange3 0 2e7 4 2e7 1e7 1e7 6 1 40 45", "",
                               "pseudorange3 1 2e7 4 2e7 1e7 1e7 5 1 40 45"};
  for (const char* eol : {"\n", "\r\n", "\r"}) {
    SCOPED_TRACE(testing::PrintToString(std::string(eol)));
    std::string text;
    for (const auto& l : lines) text += l + eol;
    std::stringstream s(text);
    DataReader reader(s, "mem");
    Epoch e;
    ASSERT_EQ(reader.nextEpoch(e), ReadStatus::kOk);
    EXPECT_EQ(e.pseudoranges.size(), 2u);
    EXPECT_EQ(e.odometry.size(), 1u);
    ASSERT_EQ(reader.nextEpoch(e), ReadStatus::kOk);
    EXPECT_EQ(e.pseudoranges.size(), 1u);
    EXPECT_EQ(reader.nextEpoch(e), ReadStatus::kEndOfInput);
    EXPECT_EQ(reader.stats().lines, 6);
    EXPECT_TRUE(reader.issues().empty());
  }
}

}  // namespace
}  // namespace fixlag::io
