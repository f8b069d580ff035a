// RINEX observation files: headers and epochs of versions 2 and 3 read as
// written (values, LLI, signal strength, missing values, clock offsets,
// events, power failures, cycle-slip records), real files read whole, and
// malformed or truncated ones reported by line and field.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "fixlag/io/rinex_obs.hpp"

namespace fixlag::io {
namespace {

const std::string kRinexDir = std::string(FIXLAG_SHARED_DIR) + "/data/rinex/";

std::vector<ObservationEpoch> readAll(RinexObsReader& reader) {
  std::vector<ObservationEpoch> out;
  ObservationEpoch e;
  while (reader.next(e) == ReadStatus::kOk) out.push_back(e);
  return out;
}

// Header and three epochs of version 2.11 (values from zimm0010.21o, cut to
// two satellites), then a power failure, a header-information event that
// changes the observation types, an event without time, a cycle-slip record.
const std::string kHeader2 =
    "     2.11           OBSERVATION DATA    G (GPS)             RINEX VERSION / TYPE\n"
    "ZIMM                                                        MARKER NAME\n"
    "5429R49141          TRIMBLE NETR9       5.45                REC # / TYPE / VERS\n"
    "99390               TRM29659.00     NONE                    ANT # / TYPE\n"
    "  4331297.3480   567555.6390  4633133.7280                  APPROX POSITION XYZ\n"
    "        0.0500        0.0010       -0.0020                  ANTENNA: DELTA H/E/N\n"
    "     6    C1    L1    S1    C2    L2    S2                  # / TYPES OF OBSERV\n"
    "    30.0000                                                 INTERVAL\n"
    "  2021     1     1     0     0    0.0000000     GPS         TIME OF FIRST OBS\n"
    "                                                            END OF HEADER\n";
const std::string kEpochs2 =
    " 21  1  1  0  0  0.0000000  0  2G21G23                               0.000123456\n"
    "  23710570.930 6 124599890.588 6        39.100                    97090841.00847\n"
    "        25.100\n"
    "  21391295.109 9 112412028.458 9        48.900    21391299.391 9  87593808.48049\n"
    "        39.500\n"
    " 21  1  1  0  0 30.0000000  1  1G21\n"
    "  23695455.352 6 124520458.881 6        39.000\n"
    "\n"
    "                            4  1\n"
    "     3    C1    L1    S1                                    # / TYPES OF OBSERV\n"
    " 21  1  1  0  1  0.0000000  0  1G23\n"
    "  21397024.156 9 112442136.455 9        48.800\n"
    "                            5  0\n"
    " 21  1  1  0  1 30.0000000  6  1G23\n"
    "                112442136.455 1\n";

TEST(RinexObs, Version2HeaderAndEpochsReadAsWritten) {
  std::istringstream in(kHeader2 + kEpochs2);
  RinexObsReader reader(in, "v2.21o");
  ASSERT_TRUE(reader.ok()) << reader.error()->toString();
  const ObservationHeader& h = reader.header();
  EXPECT_DOUBLE_EQ(h.version, 2.11);
  EXPECT_EQ(h.system, 'G');
  EXPECT_EQ(h.marker_name, "ZIMM");
  EXPECT_EQ(h.receiver_type, "TRIMBLE NETR9");
  EXPECT_EQ(h.antenna_type, "TRM29659.00     NONE");
  EXPECT_TRUE(h.has_approx_position);
  EXPECT_DOUBLE_EQ(h.approx_position[1], 567555.639);
  EXPECT_DOUBLE_EQ(h.antenna_delta_hen[0], 0.05);
  EXPECT_DOUBLE_EQ(h.antenna_delta_hen[2], -0.002);
  EXPECT_DOUBLE_EQ(h.interval, 30.0);
  ASSERT_TRUE(h.first_observation.has_value());
  EXPECT_EQ(h.first_observation->year, 2021);
  EXPECT_EQ(h.time_system, TimeSystem::kGps);
  EXPECT_EQ(h.types('G'), (std::vector<std::string>{"C1", "L1", "S1", "C2", "L2", "S2"}));
  EXPECT_EQ(h.typeIndex('R', "L2"), 4);  // RINEX 2: one list for every system
  EXPECT_EQ(h.lines, 10);

  const auto epochs = readAll(reader);
  EXPECT_TRUE(reader.ok());
  EXPECT_TRUE(reader.issues().empty()) << reader.issues().front().toString();
  ASSERT_EQ(epochs.size(), 6u);

  const ObservationEpoch& e0 = epochs[0];
  EXPECT_EQ(e0.line, 11);
  EXPECT_EQ(e0.flag, EpochFlag::kOk);
  ASSERT_TRUE(e0.clock_offset.has_value());
  EXPECT_DOUBLE_EQ(*e0.clock_offset, 0.000123456);
  ASSERT_EQ(e0.satellites.size(), 2u);
  const SatelliteObservations& g21 = e0.satellites[0];
  EXPECT_EQ(g21.system, 'G');
  EXPECT_EQ(g21.prn, 21);
  ASSERT_EQ(g21.values.size(), 6u);
  EXPECT_DOUBLE_EQ(g21.values[0].value, 23710570.930);
  EXPECT_EQ(g21.values[0].ssi, 6);
  EXPECT_EQ(g21.values[0].lli, 0);
  EXPECT_DOUBLE_EQ(g21.values[2].value, 39.1);
  EXPECT_FALSE(g21.values[3].present);  // C2 blank
  EXPECT_DOUBLE_EQ(g21.values[4].value, 97090841.008);
  EXPECT_EQ(g21.values[4].lli, 4);
  EXPECT_EQ(g21.values[4].ssi, 7);
  EXPECT_DOUBLE_EQ(g21.values[5].value, 25.1);
  EXPECT_TRUE(e0.satellites[1].values[3].present);

  EXPECT_EQ(epochs[1].flag, EpochFlag::kPowerFailure);
  EXPECT_FALSE(epochs[1].clock_offset.has_value());
  ASSERT_EQ(epochs[1].satellites.size(), 1u);
  EXPECT_FALSE(epochs[1].satellites[0].values[5].present);  // an empty second line: all blank

  EXPECT_EQ(epochs[2].flag, EpochFlag::kHeaderInfo);
  EXPECT_FALSE(epochs[2].has_time);
  ASSERT_EQ(epochs[2].special_records.size(), 1u);
  // The types the event set apply from here on.
  EXPECT_EQ(reader.header().types('G').size(), 3u);
  ASSERT_EQ(epochs[3].satellites.size(), 1u);
  EXPECT_EQ(epochs[3].satellites[0].values.size(), 3u);
  EXPECT_DOUBLE_EQ(epochs[3].satellites[0].values[2].value, 48.8);

  EXPECT_EQ(epochs[4].flag, EpochFlag::kExternalEvent);
  EXPECT_FALSE(epochs[4].has_time);
  EXPECT_TRUE(epochs[4].special_records.empty());

  EXPECT_EQ(epochs[5].flag, EpochFlag::kCycleSlip);
  ASSERT_EQ(epochs[5].satellites.size(), 1u);
  EXPECT_FALSE(epochs[5].satellites[0].values[0].present);
  EXPECT_EQ(epochs[5].satellites[0].values[1].lli, 1);

  const ObservationStats& s = reader.stats();
  EXPECT_EQ(s.epochs, 6);
  EXPECT_EQ(s.observation_epochs, 3);
  EXPECT_EQ(s.power_failures, 1);
  EXPECT_EQ(s.events, 2);
  EXPECT_EQ(s.cycle_slip_records, 1);
  EXPECT_EQ(s.satellites, 4);
  EXPECT_EQ(s.lines, 25);
}

// A header line: content padded to column 60, then the label.
std::string hdr(const std::string& content, const std::string& label) {
  std::string l = content;
  l.resize(60, ' ');
  return l + label + "\n";
}
std::string value(double v, char lli = ' ', char ssi = ' ') {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%14.3f%c%c", v, lli, ssi);
  return buf;
}
std::string blank() { return std::string(16, ' '); }

// Version 3.04, mixed: GPS, GLONASS and Galileo with their own types.
const std::string kHeader3 =
    hdr("     3.04           OBSERVATION DATA    M", "RINEX VERSION / TYPE") +
    hdr("G    4 C1C L1C D1C S1C", "SYS / # / OBS TYPES") +
    hdr("R    2 C1C S1C", "SYS / # / OBS TYPES") +
    hdr("E   14 C1C L1C D1C S1C C5Q L5Q D5Q S5Q C7Q L7Q D7Q S7Q C8Q", "SYS / # / OBS TYPES") +
    hdr("       L8Q", "SYS / # / OBS TYPES") +
    hdr("  2016     6     6    11    10   41.7000000     GPS", "TIME OF FIRST OBS") +
    hdr("  3 R01  1 R02 -4 R10 -7", "GLONASS SLOT / FRQ #") +
    hdr("    17", "LEAP SECONDS") + hdr("     0", "RCV CLOCK OFFS APPL") + hdr("", "END OF HEADER");

std::string epoch3(int second_tenths, int flag, int n, const char* clock = "") {
  char buf[96];
  std::snprintf(buf, sizeof buf, "> 2016 06 06 11 10%11.7f  %1d%3d      %s\n", second_tenths / 10.0, flag, n, clock);
  return buf;
}

TEST(RinexObs, Version3MixedFileReadsTypesPerSystem) {
  std::string e14;
  for (int k = 0; k < 14; ++k) e14 += k == 5 ? blank() : value(1000.0 + k, k == 1 ? '1' : ' ', '7');
  const std::string text = kHeader3 + epoch3(417, 0, 3, " 0.000000123456") +
                           "G12" + value(19834589.652, ' ', '8') + value(104231461.634, ' ', '8') +
                           value(-221.941, ' ', '8') + value(49.0) + "\n" +
                           "R20" + value(19784632.158, ' ', '6') + "\n" +  // S1C cut off: missing
                           "E11" + e14 + "\n" +
                           epoch3(420, 1, 1) + "R01" + value(0.0) + value(40.0) + "\n";
  std::istringstream in(text);
  RinexObsReader reader(in, "v3.rnx");
  ASSERT_TRUE(reader.ok()) << reader.error()->toString();
  const ObservationHeader& h = reader.header();
  EXPECT_DOUBLE_EQ(h.version, 3.04);
  EXPECT_EQ(h.system, 'M');
  EXPECT_EQ(h.types('G').size(), 4u);
  EXPECT_EQ(h.types('R'), (std::vector<std::string>{"C1C", "S1C"}));
  ASSERT_EQ(h.types('E').size(), 14u);
  EXPECT_EQ(h.types('E')[13], "L8Q");
  EXPECT_TRUE(h.types('C').empty());
  EXPECT_EQ(h.typeIndex('E', "C7Q"), 8);
  EXPECT_EQ(h.glonass_frequency.at(2), -4);
  EXPECT_EQ(h.glonass_frequency.at(10), -7);
  EXPECT_EQ(h.leap_seconds, 17);
  EXPECT_EQ(h.receiver_clock_offset_applied, 0);
  const auto epochs = readAll(reader);
  EXPECT_TRUE(reader.issues().empty()) << reader.issues().front().toString();
  ASSERT_EQ(epochs.size(), 2u);
  const ObservationEpoch& e = epochs[0];
  EXPECT_EQ(e.time.second, 41.7);
  ASSERT_TRUE(e.clock_offset.has_value());
  EXPECT_DOUBLE_EQ(*e.clock_offset, 0.000000123456);
  ASSERT_EQ(e.satellites.size(), 3u);
  EXPECT_DOUBLE_EQ(e.satellites[0].values[2].value, -221.941);
  EXPECT_EQ(e.satellites[0].values[2].ssi, 8);
  EXPECT_EQ(e.satellites[1].system, 'R');
  ASSERT_EQ(e.satellites[1].values.size(), 2u);
  EXPECT_FALSE(e.satellites[1].values[1].present);
  const auto& gal = e.satellites[2].values;
  ASSERT_EQ(gal.size(), 14u);
  EXPECT_FALSE(gal[5].present);
  EXPECT_DOUBLE_EQ(gal[13].value, 1013.0);
  EXPECT_EQ(gal[1].lli, 1);
  EXPECT_EQ(epochs[1].flag, EpochFlag::kPowerFailure);
  // RINEX 3 writes a missing value as blank: 0.0 is a value.
  EXPECT_TRUE(epochs[1].satellites[0].values[0].present);
}

// A bad field is reported with its line and column; lenient reading drops
// what it must (the value, or the epoch) and goes on.
struct BadCase {
  std::string name;
  std::string text;       // whole file
  int line;
  std::string field;
  int column;
  std::string message;
  std::size_t epochs;     // yielded in lenient mode
};

std::vector<BadCase> badCases() {
  const std::string e0 = " 21  1  1  0  0  0.0000000  0  1G21\n"
                         "  23710570.930 6 124599890.588 6        39.100    23710574.906 6  97090841.00847\n"
                         "        25.100\n";
  const std::string e1 = " 21  1  1  0  0 30.0000000  0  1G21\n"
                         "  23695455.352 6 124520458.881 6        39.000\n"
                         "\n";
  std::vector<BadCase> c;
  std::string t = e0;
  t.replace(t.find("  0.0000000"), 11, " 6x.0000000");
  c.push_back({"bad epoch time", kHeader2 + t + e1, 11, "epoch", 1, "not a date and time", 1});
  t = e0;
  t.replace(t.find("124599890.588"), 13, "124599890,588");
  c.push_back({"bad value", kHeader2 + t + e1, 12, "L1", 17, "not a number '124599890,588'; the value is left out", 2});
  t = e0;
  t[t.find("890.588 6") + 7] = 'x';
  c.push_back({"bad LLI", kHeader2 + t + e1, 12, "lli", 31, "loss-of-lock indicator 'x'", 2});
  t = e0;
  t.replace(t.find("  1G21"), 6, "  1X21");
  c.push_back({"bad satellite", kHeader2 + t + e1, 11, "satellite", 33, "not a satellite 'X21'", 1});
  t = e0;
  t.replace(t.find("  0  1G21"), 9, "  9  1G21");
  c.push_back({"bad flag", kHeader2 + t + e1, 11, "epoch_flag", 29, "not a valid value '9'", 1});
  // The first epoch lists two satellites but carries one: cut short by the next epoch line.
  t = e0;
  t.replace(t.find("  1G21"), 6, "  2G21G23");
  c.push_back({"cut short inside", kHeader2 + t + e1, 11, "satellite_count", 30, "the epoch is cut short (2 satellites listed, 1 complete)", 1});
  c.push_back({"cut short at the end", kHeader2 + e1 + e0.substr(0, e0.find("        25.100")), 14, "satellite_count", 30,
               "the epoch is cut short", 1});
  t = kHeader2;
  t.replace(t.find("  4331297.3480"), 14, "  4331297.34x0");
  c.push_back({"bad header position", t + e0, 5, "approx_position", 1, "not a number", 1});
  c.push_back({"v3 cut short", kHeader3 + epoch3(417, 0, 2) + "G12" + value(1.0) + "\n" + epoch3(420, 0, 1) + "G12" + value(2.0) + "\n",
               11, "satellite_count", 33, "the epoch is cut short (2 satellites announced, 1 found)", 1});
  c.push_back({"v3 bad system", kHeader3 + epoch3(417, 0, 2) + "G12" + value(1.0) + "\n" + "X12" + value(1.0) + "\n",
               13, "satellite", 1, "not a satellite 'X12'", 1});
  c.push_back({"v3 no epoch marker", kHeader3 + "G12" + value(1.0) + "\n" + epoch3(420, 0, 1) + "G12" + value(2.0) + "\n",
               11, "epoch", 1, "an epoch line starts with '>'", 1});
  c.push_back({"v3 bad clock", kHeader3 + epoch3(417, 0, 1, " 0.0000001x3456") + "G12" + value(1.0) + "\n", 11,
               "clock_offset", 42, "not a clock offset", 1});
  return c;
}

TEST(RinexObs, MalformedFilesNameLineAndFieldAndLenientReadingGoesOn) {
  for (const BadCase& c : badCases()) {
    SCOPED_TRACE(c.name);
    {
      std::istringstream in(c.text);
      RinexObsReader reader(in, "bad.obs");
      ASSERT_TRUE(reader.ok()) << reader.error()->toString();
      const auto epochs = readAll(reader);
      EXPECT_TRUE(reader.ok());
      EXPECT_EQ(epochs.size(), c.epochs);
      ASSERT_EQ(reader.issues().size(), 1u);
      const Issue& i = reader.issues()[0];
      EXPECT_EQ(i.line, c.line) << i.toString();
      EXPECT_EQ(i.field, c.field) << i.toString();
      EXPECT_EQ(i.column, c.column) << i.toString();
      EXPECT_NE(i.message.find(c.message), std::string::npos) << i.toString();
      EXPECT_EQ(reader.stats().issues, 1);
    }
    {  // strict: the same problem stops the reader
      std::istringstream in(c.text);
      RinexObsReader reader(in, "bad.obs", {.strict = true});
      if (reader.ok()) {
        readAll(reader);
        ObservationEpoch e;
        EXPECT_EQ(reader.next(e), ReadStatus::kError);
      }
      ASSERT_FALSE(reader.ok());
      EXPECT_EQ(reader.error()->line, c.line);
      EXPECT_EQ(reader.status().code(), StatusCode::kParseError);
      EXPECT_EQ(reader.status().message().rfind("bad.obs:" + std::to_string(c.line) + ": field '" + c.field + "'", 0), 0u)
          << reader.status().message();
    }
  }
}

TEST(RinexObs, WhatIsNotAnObservationFileIsAnError) {
  const auto fails = [](const std::string& text, int line, const std::string& what) {
    std::istringstream in(text);
    RinexObsReader reader(in, "x");
    ASSERT_FALSE(reader.ok()) << what;
    EXPECT_EQ(reader.error()->line, line) << reader.error()->toString();
    EXPECT_NE(reader.error()->toString().find(what), std::string::npos) << reader.error()->toString();
    ObservationEpoch e;
    EXPECT_EQ(reader.next(e), ReadStatus::kError);
  };
  fails("", 0, "empty file");
  fails("pseudorange3 0 2e7 4 2e7 1e7 1e7 5 1 40 45\n", 1, "not a RINEX file");
  fails(hdr("     2.11           NAVIGATION DATA", "RINEX VERSION / TYPE"), 1, "file_type");
  fails(hdr("     4.00           OBSERVATION DATA    M", "RINEX VERSION / TYPE"), 1, "version");
  fails(hdr("     2.11           OBSERVATION DATA    G", "RINEX VERSION / TYPE") + hdr("", "END OF HEADER"), 2,
        "no '# / TYPES OF OBSERV'");
  fails(kHeader2.substr(0, kHeader2.find("    30.0000")), 7, "no 'END OF HEADER'");
  fails(hdr("     3.04           OBSERVATION DATA    M", "RINEX VERSION / TYPE") + hdr("G    2 C1C L1C", "SYS / # / OBS TYPES") +
            hdr("  2016     6     6    11    10   41.7000000     XYZ", "TIME OF FIRST OBS") + hdr("", "END OF HEADER"),
        3, "unknown time system 'XYZ'");
  RinexObsReader missing("/nonexistent/x.obs");
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.status().code(), StatusCode::kIoError);
}

// Every file of the shared RINEX sets reads without an issue, with the
// epoch and satellite counts of the file (counted with awk on the epoch lines).
TEST(RinexObs, TheSharedRealFilesReadWhole) {
  struct File {
    std::string path;
    long epochs, satellites, events;
    std::size_t types;
  } files[] = {
      {"smartloc_berlin_potsdamer_platz/Berlin_Potsdamer_Platz.obs", 1375, 21270, 0, 4},
      {"igs_zimm_20210101/zimm0010.21o", 2880, 28390, 0, 10},
      {"geonet_0759_3040_20050402/07590920.05o", 123, -1, 3, 4},
      {"gpstk_arl1_20150719/arlm200b.15o", 120, -1, 0, 10},
  };
  for (const File& f : files) {
    const std::string path = kRinexDir + f.path;
    if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " is absent";
    SCOPED_TRACE(f.path);
    RinexObsReader reader(path, {.strict = true});
    ASSERT_TRUE(reader.ok()) << reader.error()->toString();
    EXPECT_EQ(reader.header().types('G').size(), f.types);
    ObservationEpoch e;
    while (reader.next(e) == ReadStatus::kOk) {
      for (const auto& s : e.satellites) ASSERT_EQ(s.values.size(), reader.header().types(s.system).size());
    }
    ASSERT_TRUE(reader.ok()) << reader.error()->toString();
    EXPECT_EQ(reader.stats().epochs, f.epochs);
    if (f.satellites >= 0) {
      EXPECT_EQ(reader.stats().satellites, f.satellites);
    }
    EXPECT_EQ(reader.stats().events, f.events);
  }
}

TEST(RinexObs, BerlinFirstEpochAsWritten) {
  const std::string path = kRinexDir + "smartloc_berlin_potsdamer_platz/Berlin_Potsdamer_Platz.obs";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " is absent";
  RinexObsReader reader(path);
  ObservationEpoch e;
  ASSERT_EQ(reader.next(e), ReadStatus::kOk);
  EXPECT_EQ(reader.header().system, 'M');
  EXPECT_EQ(e.time.toString(), "2016-06-06 11:10:41.7000000");
  ASSERT_EQ(e.satellites.size(), 19u);
  EXPECT_EQ(e.satellites[1].system, 'R');
  EXPECT_EQ(e.satellites[1].prn, 20);
  EXPECT_DOUBLE_EQ(e.satellites[1].values[0].value, 19784632.158);
  EXPECT_EQ(e.satellites[18].system, 'S');
  EXPECT_EQ(e.satellites[18].prn, 20);
  EXPECT_EQ(e.line, 13);
}

}  // namespace
}  // namespace fixlag::io
