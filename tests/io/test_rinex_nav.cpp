// RINEX navigation files: GPS records of versions 2 and 3 read field by field
// as written, other constellations skipped, bad fields reported by line and
// field; the bundled Berlin navigation file read whole.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "fixlag/io/rinex_nav.hpp"

namespace fixlag::io {
namespace {

std::string writeTemp(const std::string& name, const std::string& text) {
  const auto path = std::filesystem::temp_directory_path() / ("fixlag_nav_" + name);
  std::ofstream(path) << text;
  return path.string();
}

// Header and one GPS record (PRN 2, 2016-06-06 02:00), values as IGS writes
// them; the last orbit line has only its first two fields.
const std::string kRinex2 =
    "     2              NAVIGATION DATA                         RINEX VERSION / TYPE\n"
    "                                                            END OF HEADER\n"
    " 2 16  6  6  2  0  0.0 0.587324146181D-03-0.250111042988D-11 0.000000000000D+00\n"
    "    0.470000000000D+02-0.178125000000D+02 0.418660610856D-08 0.150282546729D+01\n"
    "   -0.101514160633D-05 0.157549993601D-01 0.821053981781D-05 0.515367315102D+04\n"
    "    0.936000000000D+05 0.111758708954D-07-0.249064838765D+01-0.931322574615D-08\n"
    "    0.958988726064D+00 0.231062500000D+03-0.235034048467D+01-0.784175237218D-08\n"
    "    0.137148570240D-09 0.100000000000D+01 0.189900000000D+04 0.000000000000D+00\n"
    "    0.200000000000D+01 0.000000000000D+00-0.200234353542D-07 0.470000000000D+02\n"
    "    0.864180000000D+05 0.400000000000D+01\n";

TEST(RinexNav, Version2RecordReadsEveryField) {
  const Result<NavFile> loaded = loadRinexNav(writeTemp("v2.16n", kRinex2));
  ASSERT_TRUE(loaded.ok()) << loaded.status().message();
  const NavFile& r = *loaded;
  EXPECT_DOUBLE_EQ(r.version, 2.0);
  ASSERT_EQ(r.gps.size(), 1u);
  const GpsEphemeris& e = r.gps[0];
  EXPECT_EQ(e.prn, 2);
  EXPECT_EQ(e.line, 3);
  EXPECT_EQ(e.year, 2016);
  EXPECT_EQ(e.month, 6);
  EXPECT_EQ(e.day, 6);
  EXPECT_EQ(e.hour, 2);
  EXPECT_DOUBLE_EQ(e.af0, 0.587324146181e-03);
  EXPECT_DOUBLE_EQ(e.af1, -0.250111042988e-11);
  EXPECT_DOUBLE_EQ(e.orbit[0], 47.0);                 // IODE
  EXPECT_DOUBLE_EQ(e.orbit[7], 0.515367315102e+04);   // sqrt(A)
  EXPECT_DOUBLE_EQ(e.orbit[8], 93600.0);              // toe
  EXPECT_DOUBLE_EQ(e.tgd(), -0.200234353542e-07);
  EXPECT_DOUBLE_EQ(e.health(), 0.0);
  EXPECT_DOUBLE_EQ(e.iodc(), 47.0);
  EXPECT_DOUBLE_EQ(e.orbit[24], 86418.0);  // transmission time
  EXPECT_DOUBLE_EQ(e.orbit[25], 4.0);      // fit interval
  EXPECT_DOUBLE_EQ(e.orbit[26], 0.0);      // blank spares are 0
  EXPECT_TRUE(r.issues.empty());
}

TEST(RinexNav, Version3MixedFileKeepsGpsAndSkipsTheRest) {
  const std::string text =
      "     3.03           N: GNSS NAV DATA    M: MIXED            RINEX VERSION / TYPE\n"
      "                                                            END OF HEADER\n"
      "R05 2016 06 05 23 45 00 1.229695044458e-05 0.000000000000e+00 8.640000000000e+04\n"
      "     1.101316210938e+04-1.534471511841e+00 0.000000000000e+00 0.000000000000e+00\n"
      "    -1.041127148438e+04-2.231559753418e+00 9.313225746155e-10 1.000000000000e+00\n"
      "     1.912963281250e+04 2.190470695496e-01-2.793967723846e-09 0.000000000000e+00\n"
      "G30 2016 06 05 09 59 44 1.307763159275e-04 2.842170943040e-12 0.000000000000e+00\n"
      "     1.200000000000e+01 1.564062500000e+02 4.707696010797e-09 7.019229196442e-01\n"
      "     7.973983883858e-06 2.157996059395e-03 5.176290869713e-06 5.153604461670e+03\n"
      "     3.598400000000e+04 5.215406417847e-08 7.945381332339e-01-3.725290298462e-09\n"
      "     9.522069731396e-01 2.702812500000e+02 3.022687702001e+00-8.357133651771e-09\n"
      "     1.714357128479e-10 1.000000000000e+00 1.900000000000e+03 0.000000000000e+00\n"
      "     2.000000000000e+00 0.000000000000e+00 3.259629011154e-09 1.200000000000e+01\n"
      "     2.871000000000e+04 0.000000000000e+00\n"
      "E11 2016 06 05 10 00 00 1.0e-04 1.0e-12 0.0e+00\n"
      "     1.0e+00 1.0e+00 1.0e+00 1.0e+00\n     1.0e+00 1.0e+00 1.0e+00 1.0e+00\n"
      "     1.0e+00 1.0e+00 1.0e+00 1.0e+00\n     1.0e+00 1.0e+00 1.0e+00 1.0e+00\n"
      "     1.0e+00 1.0e+00 1.0e+00 1.0e+00\n     1.0e+00 1.0e+00 1.0e+00 1.0e+00\n"
      "     1.0e+00 1.0e+00\n";
  const Result<NavFile> loaded = loadRinexNav(writeTemp("v3.rnx", text));
  ASSERT_TRUE(loaded.ok()) << loaded.status().message();
  const NavFile& r = *loaded;
  EXPECT_NEAR(r.version, 3.03, 1e-12);
  ASSERT_EQ(r.gps.size(), 1u);
  EXPECT_EQ(r.gps[0].prn, 30);
  EXPECT_EQ(r.gps[0].line, 7);
  EXPECT_EQ(r.gps[0].second, 44.0);
  EXPECT_DOUBLE_EQ(r.gps[0].af0, 1.307763159275e-04);
  EXPECT_DOUBLE_EQ(r.gps[0].tgd(), 3.259629011154e-09);
  EXPECT_EQ(r.other_records, 2);
  EXPECT_TRUE(r.issues.empty());
}

TEST(RinexNav, ABadFieldSkipsItsRecordAndNamesLineAndField) {
  std::string text = kRinex2 + kRinex2.substr(kRinex2.find(" 2 16"));  // the record twice
  // The second record's TGD (line 17, column 42 onwards): not a number.
  const std::size_t at = text.rfind("-0.200234353542D-07");
  text.replace(at, 19, "  -0.2002343x542D-7");
  const Result<NavFile> loaded = loadRinexNav(writeTemp("bad.16n", text));
  ASSERT_TRUE(loaded.ok()) << loaded.status().message();
  const NavFile& r = *loaded;
  EXPECT_EQ(r.gps.size(), 1u);
  ASSERT_EQ(r.issues.size(), 1u);
  EXPECT_EQ(r.issues[0].line, 17);
  EXPECT_EQ(r.issues[0].field, "TGD");
  EXPECT_EQ(r.issues[0].column, 42);
  EXPECT_NE(r.issues[0].message.find("not a number"), std::string::npos) << r.issues[0].toString();
}

TEST(RinexNav, AGroupDelayTheMessageCannotCarryIsReported) {
  std::string text = kRinex2;
  text.replace(text.find("-0.200234353542D-07"), 19, "-0.200234353542D-05");
  const Result<NavFile> loaded = loadRinexNav(writeTemp("tgd.16n", text));
  ASSERT_TRUE(loaded.ok()) << loaded.status().message();
  const NavFile& r = *loaded;
  EXPECT_TRUE(r.gps.empty());
  ASSERT_EQ(r.issues.size(), 1u);
  EXPECT_EQ(r.issues[0].line, 9);
  EXPECT_EQ(r.issues[0].field, "TGD");
  EXPECT_NE(r.issues[0].message.find("5.96e-8"), std::string::npos) << r.issues[0].toString();
}

TEST(RinexNav, ARecordCutShortIsReported) {
  const std::string text = kRinex2.substr(0, kRinex2.find("    0.200000000000D+01"));
  const Result<NavFile> loaded = loadRinexNav(writeTemp("short.16n", text));
  ASSERT_TRUE(loaded.ok()) << loaded.status().message();
  const NavFile& r = *loaded;
  EXPECT_TRUE(r.gps.empty());
  ASSERT_EQ(r.issues.size(), 1u);
  EXPECT_EQ(r.issues[0].line, 3);
  EXPECT_NE(r.issues[0].message.find("cut short"), std::string::npos);
}

TEST(RinexNav, WhatIsNotAGpsNavigationFileIsAnError) {
  const Result<NavFile> missing = loadRinexNav("/nonexistent/brdc.16n");
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.status().code(), StatusCode::kIoError);
  EXPECT_EQ(missing.status().message(), "/nonexistent/brdc.16n: cannot open the file for reading");

  const std::string data_path = writeTemp("data.txt", "pseudorange3 0 2e7 4 2e7 1e7 1e7 5 1 40 45\n");
  const Result<NavFile> data = loadRinexNav(data_path);
  ASSERT_FALSE(data.ok());
  EXPECT_EQ(data.status().code(), StatusCode::kParseError);
  EXPECT_EQ(data.status().message().rfind(data_path + ":1: ", 0), 0u) << data.status().message();
  EXPECT_NE(data.status().message().find("not a RINEX file"), std::string::npos);

  const std::string glonass =
      "     2.01           GLONASS NAV DATA                        RINEX VERSION / TYPE\n"
      "                                                            END OF HEADER\n";
  const Result<NavFile> g = loadRinexNav(writeTemp("glo.16g", glonass));
  ASSERT_FALSE(g.ok());
  EXPECT_NE(g.status().message().find(":1: field 'file_type' (column 21): "), std::string::npos) << g.status().message();

  const std::string rinex4 = "     4.00           N: GNSS NAV DATA    M: MIXED            RINEX VERSION / TYPE\n";
  const Result<NavFile> v4 = loadRinexNav(writeTemp("v4.rnx", rinex4));
  ASSERT_FALSE(v4.ok());
  EXPECT_NE(v4.status().message().find(":1: field 'version' (column 1): "), std::string::npos) << v4.status().message();
}

TEST(RinexNav, TheBundledBerlinFileReadsWhole) {
  const Result<NavFile> loaded = loadRinexNav(std::string(FIXLAG_REPO_DATA_DIR) + "/brdc1580.16n");
  ASSERT_TRUE(loaded.ok()) << loaded.status().message();
  const NavFile& r = *loaded;
  // 418 records (3352 lines: 8 header lines + 418 x 8), counted with awk.
  EXPECT_EQ(r.gps.size(), 418u);
  EXPECT_TRUE(r.issues.empty());
  int prn2 = 0;
  for (const auto& e : r.gps) {
    EXPECT_GE(e.prn, 1);
    EXPECT_LE(e.prn, 32);
    EXPECT_EQ(e.year, 2016);
    if (e.prn == 2) {
      ++prn2;
      EXPECT_DOUBLE_EQ(e.tgd(), -0.200234353542e-07);
    }
  }
  EXPECT_GT(prn2, 5);
}

}  // namespace
}  // namespace fixlag::io
