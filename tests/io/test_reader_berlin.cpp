// The bundled Berlin drive: known counts (data/README.md, and counted with
// awk on the file), streaming and whole-file reading agree.
#include <gtest/gtest.h>

#include <fstream>
#include <set>

#include "fixlag/io/data_reader.hpp"
#include "fixlag/io/load.hpp"

namespace fixlag::io {
namespace {

const std::string kBerlin = std::string(FIXLAG_REPO_DATA_DIR) + "/Berlin_Potsdamer_Platz_Input.txt";

TEST(BerlinFile, WholeFileHasTheKnownCounts) {
  const Result<LoadedData> loaded = loadFile(kBerlin, {.strict = true});
  ASSERT_TRUE(loaded.ok()) << loaded.status().message();
  const LoadedData& r = *loaded;
  EXPECT_TRUE(r.issues.empty());
  ASSERT_EQ(r.epochs.size(), 1372u);
  std::size_t prs = 0, odo = 0, imu = 0, min_pr = 1000, max_pr = 0;
  for (const Epoch& e : r.epochs) {
    prs += e.pseudoranges.size();
    odo += e.odometry.size();
    imu += e.imu.size();
    min_pr = std::min(min_pr, e.pseudoranges.size());
    max_pr = std::max(max_pr, e.pseudoranges.size());
    for (const auto& p : e.pseudoranges) EXPECT_EQ(p.time, e.time);
  }
  EXPECT_EQ(prs, 20038u);
  EXPECT_EQ(odo, 1372u);  // every odometry record lands in an epoch
  EXPECT_EQ(imu, 0u);
  EXPECT_EQ(min_pr, 7u);   // data/README: 7 to 17 pseudoranges an epoch
  EXPECT_EQ(max_pr, 17u);
  EXPECT_EQ(r.stats.late_records, 0);
  EXPECT_EQ(r.stats.trailing_records, 0);
  EXPECT_EQ(r.stats.lines, 1372 + 20038);
  // First and last epoch times as written in the file.
  EXPECT_EQ(r.epochs.front().time, 0.0);
  EXPECT_DOUBLE_EQ(r.epochs.back().time, 282.7990000248);
  // The first line of the pseudoranges, field by field.
  const PseudorangeRecord& p = r.epochs.front().pseudoranges.front();
  EXPECT_DOUBLE_EQ(p.pseudorange, 19949087.65382);
  EXPECT_DOUBLE_EQ(p.variance, 25);
  EXPECT_DOUBLE_EQ(p.satellite[0], 14567933.924248);
  EXPECT_DOUBLE_EQ(p.satellite[2], 21875628.068424);
  EXPECT_EQ(p.satellite_id, 12);
  EXPECT_EQ(p.system, Constellation::kGps);
  EXPECT_DOUBLE_EQ(p.elevation_deg, 85.146780644512);
  EXPECT_DOUBLE_EQ(p.cn0_dbhz, 49);
  EXPECT_EQ(p.line, 1373);  // after the 1372 odom3 lines
  // Epoch 0 gets the odom3 record at t = 0 (interval (-inf, 0]).
  ASSERT_EQ(r.epochs.front().odometry.size(), 1u);
  EXPECT_DOUBLE_EQ(r.epochs.front().odometry[0].velocity[0], 5.85);
  EXPECT_DOUBLE_EQ(r.epochs.front().odometry[0].variances[0], 0.0025);
  // GPS and GLONASS only.
  std::set<Constellation> systems;
  for (const Epoch& e : r.epochs)
    for (const auto& q : e.pseudoranges) systems.insert(q.system);
  EXPECT_EQ(systems, (std::set<Constellation>{Constellation::kGps, Constellation::kGlonass}));
}

TEST(BerlinFile, StreamingEpochsMatchWholeFile) {
  const Result<LoadedData> loaded = loadFile(kBerlin);
  ASSERT_TRUE(loaded.ok()) << loaded.status().message();
  const LoadedData& whole = *loaded;
  std::ifstream in(kBerlin);
  DataReader reader(in, "berlin");
  Epoch e;
  std::size_t k = 0;
  while (reader.nextEpoch(e) == ReadStatus::kOk) {
    ASSERT_LT(k, whole.epochs.size());
    const Epoch& w = whole.epochs[k];
    EXPECT_EQ(e.time, w.time);
    ASSERT_EQ(e.pseudoranges.size(), w.pseudoranges.size());
    for (std::size_t i = 0; i < e.pseudoranges.size(); ++i) {
      EXPECT_EQ(e.pseudoranges[i].pseudorange, w.pseudoranges[i].pseudorange);
      EXPECT_EQ(e.pseudoranges[i].line, w.pseudoranges[i].line);
    }
    ASSERT_EQ(e.odometry.size(), w.odometry.size());
    for (std::size_t i = 0; i < e.odometry.size(); ++i)
      EXPECT_EQ(e.odometry[i].time, w.odometry[i].time);
    ++k;
  }
  EXPECT_TRUE(reader.ok());
  EXPECT_EQ(k, 1372u);
}

TEST(BerlinFile, RecordStreamCountsEachType) {
  DataReader reader(kBerlin);
  ASSERT_TRUE(reader.ok());
  Record r;
  long pr = 0, od = 0;
  std::set<double> times;
  while (reader.next(r) == ReadStatus::kOk) {
    if (const auto* p = std::get_if<PseudorangeRecord>(&r)) {
      ++pr;
      times.insert(p->time);
    } else if (std::holds_alternative<OdometryRecord>(r)) {
      ++od;
    }
  }
  EXPECT_EQ(pr, 20038);
  EXPECT_EQ(od, 1372);
  EXPECT_EQ(times.size(), 1372u);  // distinct pseudorange timestamps = epochs
  EXPECT_EQ(reader.stats().pseudoranges, 20038);
  EXPECT_EQ(reader.stats().odometry, 1372);
}

TEST(DataReader, MissingFileIsAnErrorNotAThrow) {
  DataReader reader("/nonexistent/dir/file.txt");
  EXPECT_FALSE(reader.ok());
  Epoch e;
  EXPECT_EQ(reader.nextEpoch(e), ReadStatus::kError);
  ASSERT_TRUE(reader.error().has_value());
  EXPECT_EQ(reader.error()->toString(), "/nonexistent/dir/file.txt: cannot open the file for reading");
  EXPECT_EQ(reader.status().code(), StatusCode::kIoError);
  EXPECT_EQ(reader.status().message(), reader.error()->toString());
  const Result<LoadedData> r = loadFile("/nonexistent/dir/file.txt");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kIoError);
  EXPECT_EQ(r.status().message(), "/nonexistent/dir/file.txt: cannot open the file for reading");
}

}  // namespace
}  // namespace fixlag::io
