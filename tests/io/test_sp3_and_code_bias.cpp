// SP3 orbit/clock files and CODE DCB code-bias files: read as written,
// units converted (km -> m, µs -> s, dm/s -> m/s), bad records reported by
// line and field, truncated files noticed.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "fixlag/io/code_bias.hpp"
#include "fixlag/io/sp3.hpp"

namespace fixlag::io {
namespace {

std::string writeTemp(const std::string& name, const std::string& text) {
  const auto path = std::filesystem::temp_directory_path() / ("fixlag_sp3_" + name);
  std::ofstream(path) << text;
  return path.string();
}

// SP3-c: two epochs of two satellites (values from the ARL1 SP3 file), a
// GLONASS satellite without a clock, the time system line.
const std::string kSp3c =
    "#cV2015  7 19  0  0  0.00000000       2 ORBIT IGb08 FIT  NGA\n"
    "## 1854      0.00000000   300.00000000 57222 0.0000000000000\n"
    "+    3   G01G02R03  0  0  0  0  0  0  0  0  0  0  0  0  0  0\n"
    "++         2  2  2  0  0  0  0  0  0  0  0  0  0  0  0  0  0\n"
    "%c M  cc GPS ccc cccc cccc cccc cccc ccccc ccccc ccccc ccccc\n"
    "%c cc cc ccc ccc cccc cccc cccc cccc ccccc ccccc ccccc ccccc\n"
    "/* excerpt for tests\n"
    "*  2015  7 19  0  0  0.00000000\n"
    "PG01  18829.174521  13507.523267 -13215.249720     -2.670218                    \n"
    "VG01 -16658.679468  -1539.361524 -25226.490071      0.005752                    \n"
    "PG02   3708.172032 -15380.790578  21695.248958    579.067633  7  7  7 120 E   MP\n"
    "VG02  26291.323915   4994.549696  -1412.194850      0.022758                    \n"
    "PR03  13652.481241  20791.848255   9285.060031 999999.999999                    \n"
    "*  2015  7 19  0  5  0.00000000\n"
    "PG01  18329.174521  13407.523267 -13915.249720     -2.670000                    \n"
    "PG02      0.000000      0.000000      0.000000    579.067633                    \n"
    "EOF\n";

TEST(Sp3, VersionCReadsPositionsVelocitiesClocksAndFlags) {
  const Result<Sp3File> loaded = loadSp3(writeTemp("c.sp3", kSp3c));
  ASSERT_TRUE(loaded.ok()) << loaded.status().message();
  const Sp3File& f = *loaded;
  EXPECT_EQ(f.version, 'c');
  EXPECT_TRUE(f.has_velocities);
  EXPECT_EQ(f.declared_epochs, 2);
  EXPECT_EQ(f.coordinate_system, "IGb08");
  EXPECT_EQ(f.agency, "NGA");
  EXPECT_DOUBLE_EQ(f.interval, 300.0);
  EXPECT_EQ(f.satellite_ids, (std::vector<std::string>{"G01", "G02", "R03"}));
  EXPECT_EQ(f.time_system, TimeSystem::kGps);
  EXPECT_TRUE(f.issues.empty()) << f.issues.front().toString();
  ASSERT_EQ(f.epochs.size(), 2u);
  const Sp3Epoch& e = f.epochs[0];
  EXPECT_EQ(e.line, 8);
  ASSERT_EQ(e.satellites.size(), 3u);
  const Sp3Satellite& g1 = e.satellites[0];
  EXPECT_DOUBLE_EQ(g1.position[0], 18829174.521);
  EXPECT_DOUBLE_EQ(g1.clock, -2.670218e-6);
  EXPECT_TRUE(g1.has_clock);
  EXPECT_TRUE(g1.has_velocity);
  EXPECT_NEAR(g1.velocity[2], -2522.6490071, 1e-9);
  EXPECT_NEAR(g1.clock_rate, 0.005752e-10, 1e-22);
  EXPECT_TRUE(e.satellites[1].clock_event);
  EXPECT_TRUE(e.satellites[1].maneuver);
  EXPECT_TRUE(e.satellites[1].orbit_predicted);
  EXPECT_FALSE(e.satellites[1].clock_predicted);
  EXPECT_EQ(e.satellites[2].system, 'R');
  EXPECT_FALSE(e.satellites[2].has_clock);
  EXPECT_TRUE(e.satellites[2].has_position);
  EXPECT_FALSE(f.epochs[1].satellites[1].has_position);
  EXPECT_FALSE(f.epochs[1].satellites[0].has_velocity);
}

// SP3-d: more than 85 satellites (six '+' lines, the count in columns 4-6),
// four systems, longer comment lines; one epoch of every satellite.
TEST(Sp3, VersionDReadsMoreThan85SatellitesOfFourSystems) {
  std::vector<std::string> ids;
  for (const auto& [system, count] : {std::pair{'G', 32}, {'R', 24}, {'E', 30}, {'C', 15}})
    for (int i = 1; i <= count; ++i) {
      char id[16];
      std::snprintf(id, sizeof id, "%c%02d", system, i);
      ids.emplace_back(id);
    }
  ASSERT_EQ(ids.size(), 101u);
  std::string text =
      "#dP2021  1  1  0  0  0.00000000       1 ORBIT IGS14 FIT  COD\n"
      "## 2138 432000.00000000   300.00000000 59215 0.0000000000000\n";
  for (std::size_t line = 0; line * 17 < ids.size(); ++line) {
    char head[16];
    std::snprintf(head, sizeof head, line == 0 ? "+  %3zu   " : "+        ", ids.size());
    std::string l = head;
    for (std::size_t j = line * 17; j < line * 17 + 17; ++j) l += j < ids.size() ? ids[j] : "  0";
    text += l + "\n";
  }
  for (std::size_t line = 0; line * 17 < ids.size(); ++line) text += "++         2  2  2  2  2  2  2  2  2  2  2  2  2  2  2  2  2\n";
  text += "%c M  cc GPS ccc cccc cccc cccc cccc ccccc ccccc ccccc ccccc\n";
  text += "%c cc cc ccc ccc cccc cccc cccc cccc ccccc ccccc ccccc ccccc\n";
  for (int c = 0; c < 4; ++c) {
    char comment[96];
    std::snprintf(comment, sizeof comment, "/* SP3-d allows any number of comment lines of up to 80 characters: %d\n", c);
    text += comment;
  }
  text += "*  2021  1  1  0  0  0.00000000\n";
  for (std::size_t k = 0; k < ids.size(); ++k) {
    char rec[96];
    std::snprintf(rec, sizeof rec, "P%s %13.6f %13.6f %13.6f %13.6f\n", ids[k].c_str(), 15000.0 + k, -12000.5 - k,
                  20000.25 + 0.5 * k, 100.0 + 0.125 * k);
    text += rec;
  }
  text += "EOF\n";
  const Result<Sp3File> loaded = loadSp3(writeTemp("d.sp3", text));
  ASSERT_TRUE(loaded.ok()) << loaded.status().message();
  const Sp3File& f = *loaded;
  EXPECT_EQ(f.version, 'd');
  EXPECT_FALSE(f.has_velocities);
  EXPECT_EQ(f.satellite_ids, ids);
  EXPECT_TRUE(f.issues.empty()) << f.issues.front().toString();
  ASSERT_EQ(f.epochs.size(), 1u);
  ASSERT_EQ(f.epochs[0].satellites.size(), 101u);
  const Sp3Satellite& last = f.epochs[0].satellites[100];
  EXPECT_EQ(last.system, 'C');
  EXPECT_DOUBLE_EQ(last.position[0], (15000.0 + 100) * 1e3);
  EXPECT_DOUBLE_EQ(last.position[2], (20000.25 + 50) * 1e3);
  EXPECT_DOUBLE_EQ(last.clock, (100.0 + 12.5) * 1e-6);
}

TEST(Sp3, BadRecordsAndTruncationAreReported) {
  std::string text = kSp3c;
  text.replace(text.find("13507.523267"), 12, "13507.5x3267");          // line 9: y
  text.replace(text.find("*  2015  7 19  0  5"), 19, "*  2015  7 19  0  0");  // line 14: not after line 8
  text = text.substr(0, text.find("EOF"));                                   // no EOF
  const Result<Sp3File> loaded = loadSp3(writeTemp("bad.sp3", text));
  ASSERT_TRUE(loaded.ok()) << loaded.status().message();
  const Sp3File& f = *loaded;
  ASSERT_EQ(f.epochs.size(), 1u);
  EXPECT_EQ(f.epochs[0].satellites.size(), 2u);  // G01 skipped, its V record too
  ASSERT_GE(f.issues.size(), 5u);
  EXPECT_EQ(f.issues[0].line, 9);
  EXPECT_EQ(f.issues[0].field, "y");
  EXPECT_EQ(f.issues[0].column, 19);
  EXPECT_EQ(f.issues[1].line, 10);  // the velocity of the skipped position
  EXPECT_EQ(f.issues[2].line, 14);
  EXPECT_NE(f.issues[2].message.find("not after the previous epoch"), std::string::npos);
  EXPECT_NE(f.issues[f.issues.size() - 2].message.find("without an 'EOF' line"), std::string::npos);
  EXPECT_NE(f.issues.back().message.find("declares 2 epochs, the file has 1"), std::string::npos);
}

TEST(Sp3, WhatIsNotSp3IsAnError) {
  EXPECT_EQ(loadSp3("/nonexistent.sp3").status().code(), StatusCode::kIoError);
  const Result<Sp3File> r = loadSp3(writeTemp("x.sp3", "     3.04           OBSERVATION DATA    M\n"));
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find(":1: field 'version' (column 1)"), std::string::npos) << r.status().message();
  const Result<Sp3File> t = loadSp3(writeTemp("t.sp3", "#cP2015 13 19  0  0  0.00000000       2 ORBIT IGb08 FIT  NGA\n"));
  ASSERT_FALSE(t.ok());
  EXPECT_NE(t.status().message().find("field 'start'"), std::string::npos) << t.status().message();
}

TEST(Sp3, TheArl1FileReadsWhole) {
  const std::string path = std::string(FIXLAG_SHARED_DIR) + "/data/rinex/gpstk_arl1_20150719/test_input_sp3_nav_2015_200.sp3";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " is absent";
  const Result<Sp3File> loaded = loadSp3(path);
  ASSERT_TRUE(loaded.ok()) << loaded.status().message();
  const Sp3File& f = *loaded;
  EXPECT_EQ(f.version, 'a');
  EXPECT_TRUE(f.issues.empty()) << f.issues.front().toString();
  EXPECT_EQ(f.satellite_ids.size(), 31u);
  // 288 epochs of 31 satellites (grep -c '^\*', '^P': 8928).
  ASSERT_EQ(f.epochs.size(), 288u);
  std::size_t records = 0;
  for (const auto& e : f.epochs) {
    records += e.satellites.size();
    for (const auto& s : e.satellites) {
      EXPECT_TRUE(s.has_velocity);
      const double r = std::hypot(s.position[0], s.position[1], s.position[2]);
      EXPECT_NEAR(r, 26.56e6, 0.7e6);  // GPS orbits (e < 0.03)
    }
  }
  EXPECT_EQ(records, 8928u);
  EXPECT_DOUBLE_EQ(f.epochs.back().satellites.back().position[1], 26380364.193);
}

TEST(CodeBias, TheCodeFormatReadsSatellitesAndStations) {
  const Result<CodeBiasFile> loaded = loadCodeBiases(std::string(FIXLAG_TEST_DATA_DIR) + "/gnss/P1C1_sample.DCB");
  ASSERT_TRUE(loaded.ok()) << loaded.status().message();
  const CodeBiasFile& f = *loaded;
  EXPECT_EQ(f.kind, "P1-C1");
  EXPECT_TRUE(f.issues.empty());
  ASSERT_EQ(f.satellites.size(), 4u);
  EXPECT_EQ(f.satellites[0].prn, 1);
  EXPECT_DOUBLE_EQ(f.satellites[0].value_ns, -0.781);
  EXPECT_DOUBLE_EQ(f.satellites[0].rms_ns, 0.008);
  EXPECT_EQ(f.satellites[3].system, 'R');
  ASSERT_EQ(f.stations.size(), 2u);
  EXPECT_EQ(f.stations[1].station, "ZIMM 14001M004");
  EXPECT_DOUBLE_EQ(f.stations[1].value_ns, 2.146);
  EXPECT_EQ(f.stations[1].line, 14);
}

TEST(CodeBias, BadLinesAreReportedAndOtherFilesFail) {
  std::ifstream in(std::string(FIXLAG_TEST_DATA_DIR) + "/gnss/P1C1_sample.DCB");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  text.replace(text.find("-0.496"), 6, "-0.4x6");
  text.replace(text.find("G32 "), 4, "X32 ");
  const Result<CodeBiasFile> loaded = loadCodeBiases(writeTemp("bad.DCB", text));
  ASSERT_TRUE(loaded.ok()) << loaded.status().message();
  EXPECT_EQ(loaded->satellites.size(), 2u);
  ASSERT_EQ(loaded->issues.size(), 2u);
  EXPECT_EQ(loaded->issues[0].line, 10);
  EXPECT_EQ(loaded->issues[0].field, "value");
  EXPECT_EQ(loaded->issues[0].column, 27);
  EXPECT_EQ(loaded->issues[1].line, 11);
  EXPECT_EQ(loaded->issues[1].field, "prn");

  EXPECT_EQ(loadCodeBiases("/nonexistent.DCB").status().code(), StatusCode::kIoError);
  const Result<CodeBiasFile> other = loadCodeBiases(writeTemp("other.DCB", "G01 -0.781 0.008\n"));
  ASSERT_FALSE(other.ok());
  EXPECT_NE(other.status().message().find("no '***' column line"), std::string::npos) << other.status().message();
}

}  // namespace
}  // namespace fixlag::io
