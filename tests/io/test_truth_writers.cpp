// Ground-truth lookup, the trajectory CSV and the JSON summary.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "fixlag/common/geodesy.hpp"
#include "fixlag/io/load.hpp"
#include "fixlag/io/summary_writer.hpp"
#include "fixlag/io/trajectory_writer.hpp"
#include "fixlag/io/truth.hpp"

namespace fixlag::io {
namespace {

const std::string kGt = std::string(FIXLAG_REPO_DATA_DIR) + "/Berlin_Potsdamer_Platz_GT.txt";

TEST(Truth, BerlinGroundTruthCoversEveryEpoch) {
  const Result<LoadedTruth> loaded = loadTruth(kGt, {.strict = true});
  ASSERT_TRUE(loaded.ok()) << loaded.status().message();
  const LoadedTruth& t = *loaded;
  EXPECT_EQ(t.truth.size(), 1372u);
  EXPECT_EQ(t.other_records, 0);
  // First line: point3 0 3785108.1107158 899901.49390314 5037234.4571748
  const PointRecord* p = t.truth.nearest(0.0005);
  ASSERT_NE(p, nullptr);
  EXPECT_DOUBLE_EQ(p->position[0], 3785108.1107158);
  EXPECT_DOUBLE_EQ(p->position[2], 5037234.4571748);
  // The measurement times and the truth times agree within 1 ms at every epoch.
  const Result<LoadedData> data = loadFile(std::string(FIXLAG_REPO_DATA_DIR) + "/Berlin_Potsdamer_Platz_Input.txt");
  ASSERT_TRUE(data.ok()) << data.status().message();
  std::size_t covered = 0;
  for (const Epoch& e : data->epochs) covered += t.truth.nearest(e.time) != nullptr;
  EXPECT_EQ(covered, 1372u);
  // The Berlin drive is near 52.51 N, 13.38 E.
  const Geodetic g = ecefToGeodetic({p->position[0], p->position[1], p->position[2]});
  EXPECT_NEAR(degrees(g.lat_rad), 52.51, 0.01);
  EXPECT_NEAR(degrees(g.lon_rad), 13.37, 0.01);
}

TEST(Truth, NearestWithinTolerance) {
  Truth t({{2.0, {2, 0, 0}, 1}, {1.0, {1, 0, 0}, 2}, {3.0, {3, 0, 0}, 3}});  // unsorted on purpose
  ASSERT_NE(t.nearest(2.0004), nullptr);
  EXPECT_EQ(t.nearest(2.0004)->position[0], 2.0);
  EXPECT_EQ(t.nearest(0.9995)->position[0], 1.0);
  EXPECT_EQ(t.nearest(2.5), nullptr);           // 0.5 s from both: outside 1 ms
  EXPECT_EQ(t.nearest(2.5, 0.6)->position[0], 2.0);  // the earlier one wins a tie
  EXPECT_EQ(t.nearest(2.8, 0.6)->position[0], 3.0);
  EXPECT_EQ(t.nearest(3.0011), nullptr);
  EXPECT_EQ(Truth().nearest(1.0), nullptr);
}

TEST(TrajectoryWriter, HeaderAndRowWithTruth) {
  std::ostringstream out;
  TrajectoryWriter w(out);
  const Eigen::Vector3d truth(6378137.0, 0, 0);  // lat 0, lon 0: E = +Y, N = +Z, U = +X;
  // lon of the estimate = atan(3 / 6378141) = 2.69493e-5 deg, h = 4.0000007 m
  const Eigen::Vector3d est = truth + Eigen::Vector3d(4.0, 3.0, 0.0);  // 3 m east, 4 m up
  w.write(makeTrajectoryRow(1.5, est, truth, 12.25, 9, 2));
  w.write(makeTrajectoryRow(1.7, est, std::nullopt, -1.0, 8, 0));
  EXPECT_TRUE(w.ok());
  std::istringstream lines(out.str());
  std::string header, row1, row2;
  std::getline(lines, header);
  std::getline(lines, row1);
  std::getline(lines, row2);
  EXPECT_EQ(header, "t,x,y,z,lat_deg,lon_deg,h_m,e_err,n_err,u_err,err_2d,err_3d,clock_m,n_used,n_downweighted");
  EXPECT_EQ(row1, "1.500000,6378141.0000,3.0000,0.0000,0.000000000,0.000026949,4.0000,"
                  "3.0000,0.0000,4.0000,3.0000,5.0000,12.2500,9,2");
  EXPECT_EQ(row2, "1.700000,6378141.0000,3.0000,0.0000,0.000000000,0.000026949,4.0000,"
                  ",,,,,-1.0000,8,0");
}

TEST(TrajectoryWriter, UnwritableFileIsReported) {
  TrajectoryWriter w(std::string("/nonexistent/dir/out.csv"));
  EXPECT_FALSE(w.ok());
  w.write(makeTrajectoryRow(0, Eigen::Vector3d(6378137.0, 0, 0), std::nullopt, 0, 0, 0));  // no crash
}

TEST(Summary, ErrorStatsByHand) {
  // 1..20: median 10.5, mean 10.5, rmse sqrt(287/2) (sum of squares 2870 / 20),
  // p95 at position 0.95*19 = 18.05 -> 19.05, max 20.
  std::vector<double> v;
  for (int i = 20; i >= 1; --i) v.push_back(i);
  v.push_back(std::nan(""));  // ignored
  const auto s = computeErrorStats(v);
  ASSERT_TRUE(s.has_value());
  EXPECT_EQ(s->count, 20u);
  EXPECT_DOUBLE_EQ(s->median, 10.5);
  EXPECT_DOUBLE_EQ(s->mean, 10.5);
  EXPECT_DOUBLE_EQ(s->rmse, std::sqrt(143.5));
  EXPECT_NEAR(s->p95, 19.05, 1e-12);
  EXPECT_DOUBLE_EQ(s->max, 20.0);
  EXPECT_FALSE(computeErrorStats({}).has_value());
}

TEST(Summary, JsonFileRoundTrip) {
  const auto path = std::filesystem::temp_directory_path() / "fixlag_test_summary.json";
  nlohmann::json j = {{"input", "x.txt"}, {"epochs", 3}};
  j["err_3d"] = toJson(*computeErrorStats({1.0, 2.0, 3.0}));
  const Status written = writeJsonFile(path.string(), j);
  ASSERT_TRUE(written.ok()) << written.message();
  std::ifstream in(path);
  const nlohmann::json back = nlohmann::json::parse(in);
  EXPECT_EQ(back.at("epochs"), 3);
  EXPECT_DOUBLE_EQ(back.at("err_3d").at("median").get<double>(), 2.0);
  EXPECT_DOUBLE_EQ(back.at("err_3d").at("max").get<double>(), 3.0);
  std::filesystem::remove(path);
  const Status refused = writeJsonFile("/nonexistent/dir/x.json", j);
  EXPECT_EQ(refused.code(), StatusCode::kIoError);
  EXPECT_EQ(refused.message(), "cannot open /nonexistent/dir/x.json for writing");
}

}  // namespace
}  // namespace fixlag::io
