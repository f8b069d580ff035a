// The real-receiver behaviours a run must absorb: a whole-millisecond clock
// jump, epochs with too few (or no) pseudoranges, garbage lines; and the
// output files.
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>

#include "fixlag/eval/run_output.hpp"
#include "run_test_util.hpp"

namespace fixlag::eval {
namespace {

std::vector<std::string> fields(const std::string& line) {
  std::istringstream ss(line);
  std::vector<std::string> f;
  std::string w;
  while (ss >> w) f.push_back(w);
  return f;
}
std::string join(const std::vector<std::string>& f) {
  std::string s;
  for (const auto& w : f) s += (s.empty() ? "" : " ") + w;
  return s;
}

/// Berlin copy with c·k ms added to every pseudorange from the `from`-th epoch on.
std::string clockJumped(int from_epoch, int ms, const std::string& name) {
  const std::string out = test::tempPath(name);
  std::map<std::string, int> epoch_of_time;
  test::copyEdited(test::berlinInput(), out, [&](const std::string& line, int) {
    auto f = fields(line);
    if (f.size() < 3 || f[0] != "pseudorange3") return line;
    const int idx = epoch_of_time.emplace(f[1], static_cast<int>(epoch_of_time.size())).first->second;
    if (idx < from_epoch) return line;
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.6f", std::stod(f[2]) + ms * 299792.458);
    f[2] = buf;
    return join(f);
  });
  return out;
}

TEST(RunRobustness, ClockJumpLeavesTrajectoryUnchanged) {
  const std::string jumped = clockJumped(100, 1, "clock_jump_Input.txt");
  for (const std::string problem : {"gnss-cv", "gnss-odo"}) {
    RunOptions o = test::berlinOptions(problem, "cauchy", 200);
    const RunResult clean = run(o, test::registry());
    o.data_path = jumped;
    const RunResult jump = run(o, test::registry());
    ASSERT_TRUE(clean.ok && jump.ok) << jump.error;
    EXPECT_EQ(jump.clock_jumps, 1) << problem;
    ASSERT_EQ(clean.epochs.size(), jump.epochs.size());
    double worst = 0;
    for (std::size_t i = 0; i < clean.epochs.size(); ++i) {
      ASSERT_TRUE(jump.epochs[i].solved);
      worst = std::max(worst, (clean.epochs[i].filtered - jump.epochs[i].filtered).norm());
      worst = std::max(worst, (clean.epochs[i].smoothed - jump.epochs[i].smoothed).norm());
    }
    EXPECT_LT(worst, 0.03) << problem;
    // The reported clock carries the jump: the receiver's clock did jump.
    EXPECT_NEAR(jump.epochs[150].clock_filtered_m - clean.epochs[150].clock_filtered_m, 299792.458, 0.05);
    EXPECT_TRUE(jump.epochs[100].clock_jump);
  }
}

TEST(RunRobustness, NegativeMultiMillisecondJump) {
  const std::string jumped = clockJumped(50, -3, "clock_jump_m3_Input.txt");
  RunOptions o = test::berlinOptions("gnss-cv", "l2", 100);
  const RunResult clean = run(o, test::registry());
  o.data_path = jumped;
  const RunResult jump = run(o, test::registry());
  ASSERT_TRUE(jump.ok);
  EXPECT_EQ(jump.clock_jumps, 1);
  EXPECT_LT((clean.epochs.back().filtered - jump.epochs.back().filtered).norm(), 0.03);
}

TEST(RunRobustness, EpochsWithTwoAndNoPseudorangesAreSolved) {
  // Epoch 30 keeps 2 pseudoranges; epoch 31 loses all of them except its
  // odometry (the reader then sees no epoch at that time, so the epoch
  // after it is a longer step) — and epoch 40 has exactly one.
  const std::string out = test::tempPath("sparse_Input.txt");
  std::map<std::string, int> epoch_of_time, kept;
  test::copyEdited(test::berlinInput(), out, [&](const std::string& line, int) {
    auto f = fields(line);
    if (f.size() < 3 || f[0] != "pseudorange3") return line;
    const int idx = epoch_of_time.emplace(f[1], static_cast<int>(epoch_of_time.size())).first->second;
    const int n = kept[f[1]]++;
    if ((idx == 30 && n >= 2) || idx == 31 || (idx == 40 && n >= 1)) return std::string();
    return line;
  });
  for (const std::string problem : {"gnss-cv", "gnss-odo"}) {
    RunOptions o = test::berlinOptions(problem, "huber", 80);
    o.data_path = out;
    const RunResult r = run(o, test::registry());
    ASSERT_TRUE(r.ok) << r.error;
    EXPECT_EQ(r.epochs_failed, 0) << problem;
    bool saw_two = false, saw_one = false;
    for (const auto& e : r.epochs) {
      ASSERT_TRUE(e.solved && e.filtered.allFinite()) << problem << " t=" << e.time << " " << e.failure;
      saw_two |= e.n_pseudoranges == 2;
      saw_one |= e.n_pseudoranges == 1;
      if (e.truth) {
        EXPECT_LT((e.filtered - *e.truth).norm(), 500.0) << problem << " t=" << e.time;
      }
    }
    EXPECT_TRUE(saw_two && saw_one) << problem;
  }
}

TEST(RunRobustness, GarbageLinesAreReportedAndTheRunGoesOn) {
  const std::string out = test::tempPath("garbage_Input.txt");
  test::copyEdited(test::berlinInput(), out, [&](const std::string& line, int n) {
    if (n == 200) return "this is not a measurement line\n" + line;
    if (n == 400) return std::string("pseudorange3 12.5 not-a-number 4 1 2 3 7 1 30 40");
    return line;
  });
  RunOptions o = test::berlinOptions("gnss-cv", "cauchy", 150);
  o.data_path = out;
  const RunResult r = run(o, test::registry());
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_GE(r.reader_issue_count + 0, 1);
  EXPECT_EQ(r.epochs_read, 150);
  EXPECT_EQ(r.epochs_failed, 0);
  const nlohmann::json j = summaryJson(r);
  EXPECT_GE(j["reader"]["issues"].get<long>(), 1);
}

TEST(RunRobustness, ACorruptedTimeCostsOneLineNotTheRestOfTheDrive) {
  // One pseudorange line with its time turned into 1e300 among the 150
  // epochs: the reader drops that line and nothing else, so every epoch is
  // solved and the trajectory is the run's without that one pseudorange.
  const std::string out = test::tempPath("corrupted_time_Input.txt");
  int bad_line = 0;
  test::copyEdited(test::berlinInput(), out, [&](const std::string& line, int n) {
    auto f = fields(line);
    if (bad_line == 0 && f.size() > 2 && f[0] == "pseudorange3" && std::stod(f[1]) > 15.0) {
      bad_line = n;
      f[1] = "1e300";
      return join(f);
    }
    return line;
  });
  ASSERT_GT(bad_line, 0);
  const RunResult clean = run(test::berlinOptions("gnss-odo", "skew", 150), test::registry());
  RunOptions o = test::berlinOptions("gnss-odo", "skew", 150);
  o.data_path = out;
  const RunResult r = run(o, test::registry());
  ASSERT_TRUE(clean.ok) << clean.error;
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.epochs_read, 150);
  EXPECT_EQ(r.epochs_failed, 0);
  ASSERT_EQ(r.epochs.size(), clean.epochs.size());
  for (std::size_t k = 0; k < r.epochs.size(); ++k) EXPECT_EQ(r.epochs[k].time, clean.epochs[k].time) << k;
  // The lost pseudorange moves the estimate a little; 5 s later it is gone.
  double worst = 0;
  for (std::size_t k = 0; k < r.epochs.size(); ++k)
    if (r.epochs[k].time > 20.0) worst = std::max(worst, (r.epochs[k].filtered - clean.epochs[k].filtered).norm());
  EXPECT_LT(worst, 0.5);
  EXPECT_EQ(r.reader_issue_count, 1);
  long used = 0, used_clean = 0;
  for (const auto& e : r.epochs) used += e.n_pseudoranges;
  for (const auto& e : clean.epochs) used_clean += e.n_pseudoranges;
  EXPECT_EQ(used, used_clean - 1);
}

TEST(RunRobustness, FileWithoutPseudorangesIsAnErrorThatNamesIt) {
  // The ground-truth file instead of the data file: point3 lines only.
  RunOptions o = test::berlinOptions("gnss-odo", "l2", 0);
  o.max_epochs.reset();
  o.data_path = test::berlinTruth();
  const RunResult r = run(o, test::registry());
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.epochs_read, 0);
  EXPECT_NE(r.error.find(test::berlinTruth()), std::string::npos) << r.error;
  EXPECT_NE(r.error.find("no pseudorange3 line"), std::string::npos) << r.error;
}

TEST(RunRobustness, BadHorizonOrGuardDistanceIsAnErrorThatSaysWhatIsAllowed) {
  for (double h : {-1.0, std::nan("")}) {
    RunOptions o = test::berlinOptions("gnss-odo", "l2", 5);
    o.relinearize_horizon = h;
    const RunResult r = run(o, test::registry());
    EXPECT_FALSE(r.ok);
    EXPECT_NE(r.error.find("relinearization horizon"), std::string::npos) << r.error;
  }
  for (double d : {0.0, -5.0, std::nan(""), std::numeric_limits<double>::infinity()}) {
    RunOptions o = test::berlinOptions("gnss-cv", "dcs", 5);
    o.guard_fix_distance_m = d;
    const RunResult r = run(o, test::registry());
    EXPECT_FALSE(r.ok);
    EXPECT_NE(r.error.find("fix distance"), std::string::npos) << r.error;
  }
}

TEST(RunRobustness, SummaryRecordsTheHorizonOnlyWhereItActs) {
  RunOptions o = test::berlinOptions("gnss-odo", "l2", 20);
  o.relinearize_horizon = 4.0;
  o.iteration_horizon = 1.5;
  o.guard_fix_distance_m = 120.0;
  nlohmann::json j = summaryJson(run(o, test::registry()));
  EXPECT_EQ(j["relinearize_horizon"], 4.0);
  EXPECT_EQ(j["iteration_horizon"], 1.5);
  EXPECT_EQ(j["guard_fix_distance_m"], 120.0);
  o.solver = "batch";
  o.guard_fix_distance_m.reset();
  j = summaryJson(run(o, test::registry()));
  EXPECT_TRUE(j["relinearize_horizon"].is_null());  // the batch solver relinearizes everything
  EXPECT_TRUE(j["iteration_horizon"].is_null());
  EXPECT_TRUE(j["guard_fix_distance_m"].is_null());
}

/// `file` with every line after time `after` moved `shift` seconds later.
std::string timeShifted(const std::string& file, double after, double shift, const std::string& name) {
  const std::string out = test::tempPath(name);
  test::copyEdited(file, out, [&](const std::string& line, int) {
    auto f = fields(line);
    if (f.size() < 2 || f[0].front() == '#' || !(std::stod(f[1]) > after)) return line;
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.6f", std::stod(f[1]) + shift);
    f[1] = buf;
    return join(f);
  });
  return out;
}

TEST(RunRobustness, AStateFarFromItsFixStartsAfresh) {
  // A 1e4 s outage (a car parked for three hours, the receiver kept on)
  // leaves gnss-odo's state far off: its heading and clock drifted without
  // bound, and the first epochs after it are solved 45 km from the truth
  // with a covariance of metres. The runner's check against the epoch's own
  // fix (FixPlausibilityCheck) judges them failed and restarts.
  RunOptions o = test::berlinOptions("gnss-odo", "skew", 120);
  o.data_path = timeShifted(test::berlinInput(), 12.0, 1e4, "gap4_input.txt");
  o.truth_path = timeShifted(test::berlinTruth(), 12.0, 1e4, "gap4_truth.txt");
  const auto worstAfter = [](const RunResult& r, double t0) {
    double worst = 0;
    for (const EpochOutcome& e : r.epochs)
      if (e.solved && e.time >= t0 && e.truth) worst = std::max(worst, (e.filtered - *e.truth).norm());
    return worst;
  };
  o.fix_plausibility.enabled = false;
  const RunResult unchecked = run(o, test::registry());
  ASSERT_TRUE(unchecked.ok) << unchecked.error;
  ASSERT_EQ(unchecked.epochs_read, 120);
  EXPECT_EQ(unchecked.restarts, 0);
  ASSERT_GT(worstAfter(unchecked, 1e4 + 12.0), 1e4) << "the outage no longer throws the smoother off: pick another";

  o.fix_plausibility.enabled = true;
  const RunResult r = run(o, test::registry());
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_GE(r.restarts, 1);
  bool warned = false;
  for (const auto& w : r.warnings) warned = warned || w.find("far from the single-epoch fix") != std::string::npos;
  EXPECT_TRUE(warned);
  // Three checks a second apart, then a fresh start from the fix: from 3 s
  // after the outage on every solved epoch is within what a fresh start on
  // this drive allows (one epoch's fix is 30-100 m off; measured 15-42 m).
  EXPECT_LT(worstAfter(r, 1e4 + 12.0 + 3.0), 150.0);
  EXPECT_GE(r.failure_reasons.count("estimate far from the single-epoch fix (chi-square test of its covariance)"), 1u);
  // Without the outage the check never fires.
  RunOptions clean = test::berlinOptions("gnss-odo", "skew", 120);
  const RunResult c = run(clean, test::registry());
  ASSERT_TRUE(c.ok) << c.error;
  EXPECT_EQ(c.restarts, 0);
  EXPECT_EQ(c.epochs_failed, 0);
}

TEST(RunRobustness, ASmootherThatCannotGoOnStartsAfresh) {
  // A 1e8 s outage leaves gnss-odo's state with no information that holds:
  // the updates after it fail. Without a restart none recovers. (A 1e4 s
  // outage is solved, far off: AStateFarFromItsFixStartsAfresh.)
  RunOptions o = test::berlinOptions("gnss-odo", "skew", 120);
  o.data_path = timeShifted(test::berlinInput(), 12.0, 1e8, "gap_input.txt");
  o.truth_path = timeShifted(test::berlinTruth(), 12.0, 1e8, "gap_truth.txt");
  o.restart_after_failed_epochs = 0;
  const RunResult stuck = run(o, test::registry());
  ASSERT_TRUE(stuck.ok) << stuck.error;
  ASSERT_EQ(stuck.epochs_read, 120);
  EXPECT_GT(stuck.epochs_failed, 40) << "the outage no longer breaks the smoother: pick another";
  EXPECT_EQ(stuck.restarts, 0);

  o.restart_after_failed_epochs = 10;
  const RunResult r = run(o, test::registry());
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_GE(r.restarts, 1);
  EXPECT_LE(r.epochs_failed, 20);
  // The tail is solved, as well as a fresh start allows (one epoch's fix on
  // this drive is 30-100 m off, and the restart is 10 s old; measured 65-69 m).
  for (std::size_t i = r.epochs.size() - 30; i < r.epochs.size(); ++i) {
    ASSERT_TRUE(r.epochs[i].solved) << "t=" << r.epochs[i].time << ": " << r.epochs[i].failure;
    ASSERT_TRUE(r.epochs[i].truth.has_value());
    EXPECT_LT((r.epochs[i].filtered - *r.epochs[i].truth).norm(), 150.0) << "t=" << r.epochs[i].time;
  }
  bool warned = false;
  for (const auto& w : r.warnings) warned = warned || w.find("restarted the smoother") != std::string::npos;
  EXPECT_TRUE(warned);
  EXPECT_EQ(summaryJson(r)["epochs"]["restarts"], r.restarts);
}

TEST(RunRobustness, UnsolvedEpochRowsHaveEveryColumn) {
  EpochOutcome unsolved;
  unsolved.time = 12.5;
  unsolved.solved = false;
  unsolved.failure = "epoch time not after the previous epoch";
  EpochOutcome solved;
  solved.time = 12.7;
  solved.solved = true;
  solved.filtered = solved.smoothed = Eigen::Vector3d(3785108.1, 899901.5, 5037234.5);
  const std::size_t columns = test::splitCsv(trajectoryCsvHeader()).size();
  EXPECT_EQ(test::splitCsv(trajectoryCsvRow(unsolved)).size(), columns) << trajectoryCsvRow(unsolved);
  EXPECT_EQ(test::splitCsv(trajectoryCsvRow(solved)).size(), columns) << trajectoryCsvRow(solved);
}

TEST(RunRobustness, OutputFilesHaveTheDocumentedColumns) {
  RunOptions o = test::berlinOptions("gnss-odo", "switch", 80);
  o.output_dir = test::tempPath("out_switch");
  o.faults_path = FIXLAG_SHARED_DIR "/data/faults/Berlin_Potsdamer_Platz_f0.30_s7_faults.txt";
  o.data_path = FIXLAG_SHARED_DIR "/data/faults/Berlin_Potsdamer_Platz_f0.30_s7_Input.txt";
  if (!std::filesystem::exists(o.data_path)) GTEST_SKIP() << "no shared data";
  const RunResult r = run(o, test::registry());
  ASSERT_TRUE(r.ok) << r.error;
  std::ifstream traj(*o.output_dir + "/trajectory.csv");
  std::string header, row;
  std::getline(traj, header);
  EXPECT_EQ(header.rfind("t,x,y,z,", 0), 0u);
  EXPECT_NE(header.find("sx,sy,sz"), std::string::npos);
  long rows = 0;
  while (std::getline(traj, row)) ++rows;
  EXPECT_EQ(rows, 80);
  std::ifstream meas(*o.output_dir + "/measurements.csv");
  std::getline(meas, header);
  EXPECT_EQ(header, "t,satellite_id,system,whitened_residual,weight,excluded");
  std::ifstream js(*o.output_dir + "/summary.json");
  const nlohmann::json j = nlohmann::json::parse(js);
  for (const char* k : {"read", "solved", "failed"}) EXPECT_TRUE(j["epochs"].contains(k));
  for (const char* s : {"filtered", "smoothed"})
    for (const char* d : {"2d", "3d"})
      for (const char* q : {"median", "mean", "rmse", "p95", "max"}) EXPECT_TRUE(j["errors"][s][d].contains(q)) << s << d << q;
  for (const char* q : {"p50", "p99", "max"}) EXPECT_TRUE(j["latency_us"].contains(q));
  EXPECT_TRUE(j["updates"]["cliques_reeliminated"].contains("mean"));
  EXPECT_TRUE(j["updates"]["factors_relinearized"].contains("max"));
  ASSERT_TRUE(j.contains("fde"));
  // 30 % of the pseudoranges carry N(0, 50²) faults: switchable constraints
  // flag some of them, and most of what they flag is faulty.
  EXPECT_GT(j["fde"]["recall"].get<double>(), 0.05);
  EXPECT_GT(j["fde"]["precision"].get<double>(), 0.3);
  EXPECT_EQ(j["kernel"], "switch");
  EXPECT_EQ(j["problem"], "gnss-odo");
}

}  // namespace
}  // namespace fixlag::eval
