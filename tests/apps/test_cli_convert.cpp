// `fixlag convert` on the Berlin RINEX files: one pseudorange3 line per
// modelled range, readable by the text reader, satellites where the
// library puts them; bad options and files exit with status 1, naming them.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "fixlag/io/data_reader.hpp"

namespace {

struct ConvertRun {
  int status = -1;
  std::string err;
};

ConvertRun convert(const std::string& args, const std::string& out_file) {
  const std::string err_file = testing::TempDir() + "fixlag_convert_stderr.txt";
  const std::string cmd = std::string("'") + FIXLAG_CLI + "' convert " + args + " -o '" + out_file + "' 2>'" + err_file + "'";
  ConvertRun r;
  const int st = std::system(cmd.c_str());
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  std::ifstream e(err_file);
  std::stringstream s;
  s << e.rdbuf();
  r.err = s.str();
  return r;
}

const std::string kSet = std::string(FIXLAG_SHARED_DIR) + "/data/rinex/smartloc_berlin_potsdamer_platz/";

TEST(CliConvert, BerlinRinexBecomesTheTextFormat) {
  if (!std::filesystem::exists(kSet + "Berlin_Potsdamer_Platz.obs")) GTEST_SKIP() << kSet << " is absent";
  const std::string out = testing::TempDir() + "fixlag_convert_berlin.txt";
  const ConvertRun r = convert("--obs '" + kSet + "Berlin_Potsdamer_Platz.obs' --nav '" + std::string(FIXLAG_REPO_DATA_DIR) +
                            "/brdc1580.16n' --nav '" + kSet + "brdc1580.16g'",
                        out);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("converted 21237 ranges in 1375 epochs"), std::string::npos) << r.err;
  fixlag::io::DataReader reader(out, {.strict = true});
  fixlag::Epoch e;
  long epochs = 0, ranges = 0, glonass = 0;
  while (reader.nextEpoch(e) == fixlag::io::ReadStatus::kOk) {
    ++epochs;
    for (const auto& m : e.pseudoranges) {
      ++ranges;
      glonass += m.system == fixlag::Constellation::kGlonass;
      EXPECT_GT(m.elevation_deg, -1.0);
      EXPECT_NEAR(std::hypot(m.satellite[0], m.satellite[1], m.satellite[2]), 26e6, 1.5e6);
    }
  }
  EXPECT_TRUE(reader.ok()) << reader.status().message();
  EXPECT_EQ(epochs, 1375);
  EXPECT_EQ(ranges, 21237);
  EXPECT_GT(glonass, 8000);
}

// Dual frequency on ARL1 with SP3: every epoch's satellites with P1 and P2.
TEST(CliConvert, IonosphereFreeWithSp3) {
  const std::string dir = std::string(FIXLAG_SHARED_DIR) + "/data/rinex/gpstk_arl1_20150719/";
  if (!std::filesystem::exists(dir + "arlm200b.15o")) GTEST_SKIP() << dir << " is absent";
  const std::string out = testing::TempDir() + "fixlag_convert_arl1.txt";
  const ConvertRun r = convert("--obs '" + dir + "arlm200b.15o' --sp3 '" + dir + "test_input_sp3_nav_2015_200.sp3' --ionosphere-free", out);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("in 120 epochs"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("0 without ephemeris"), std::string::npos) << r.err;
}

TEST(CliConvert, BadOptionsAndFilesExitWithOne) {
  const std::string out = testing::TempDir() + "fixlag_convert_bad.txt";
  const std::string obs = std::string(FIXLAG_TEST_DATA_DIR) + "/rinex/zimm0010_excerpt.21o";
  const std::string nav = std::string(FIXLAG_TEST_DATA_DIR) + "/rinex/brdc_mixed_excerpt.rnx";
  ConvertRun r = convert("--obs '" + obs + "'", out);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("--nav FILE"), std::string::npos) << r.err;
  r = convert("--obs '" + obs + "' --nav '" + nav + "' --systems GX", out);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("unknown system letter 'X'"), std::string::npos) << r.err;
  r = convert("--obs '" + nav + "' --nav '" + nav + "'", out);  // a navigation file as observations
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find(":1: field 'file_type' (column 21)"), std::string::npos) << r.err;
  r = convert("--obs '" + obs + "' --nav '" + obs + "'", out);  // observations as navigation
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("file_type"), std::string::npos) << r.err;
}

}  // namespace
