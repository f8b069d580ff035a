// The NLOS-aware pieces on the real Berlin drive (bundled data, faults made
// here with the sweep's generator): the skew kernel holds where l2 carries the
// NLOS bias, the lock-in guard brings back a kernel that is lost without it,
// and the NLOS-aware epoch-0 fix keeps switchable constraints on track.
// Errors are against the drive's ground truth; the bounds leave room for
// small changes but not for losing track.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <optional>
#include <nlohmann/json.hpp>

#include "fixlag/io/load.hpp"
#include "fixlag/eval/fault_injection.hpp"
#include "fixlag/eval/run_output.hpp"
#include "run_test_util.hpp"

namespace fixlag::eval {
namespace {

// `tag` keeps tests that ctest runs in parallel off each other's files.
std::string faultedBerlin(double f, std::uint64_t seed, const std::string& tag) {
  const std::string path = test::tempPath(tag + "_" + faultedInputName("Berlin_Potsdamer_Platz", f, seed));
  FaultOptions o;
  o.fraction = f;
  o.seed = seed;
  const Result<FaultedFile> r = writeFaultedFile(test::berlinInput(), path, "", o);
  EXPECT_TRUE(r.ok()) << r.status().message();
  return path;
}

struct Errors {
  double median_2d, median_3d, mean_3d, rmse_3d, max_3d;
  long solved, recovery_epochs, clean_regime_epochs, start_window_epochs;
};

Errors runErrors(const RunOptions& o) {
  const RunResult r = run(o, test::registry());
  EXPECT_TRUE(r.ok) << r.error;
  const nlohmann::json j = summaryJson(r);
  const auto& f = j["errors"]["filtered"];
  return {f["2d"]["median"].get<double>(), f["3d"]["median"].get<double>(), f["3d"]["mean"].get<double>(),
          f["3d"]["rmse"].get<double>(),   f["3d"]["max"].get<double>(),    r.epochs_solved,
          j["epochs"]["lock_in_recovery"].get<long>(), j["epochs"]["clean_regime"].get<long>(),
          j["epochs"]["start_window"].get<long>()};
}

// gnss-odo on the whole of a data file, lag 10 s.
Errors runBerlin(const std::string& data, const std::string& kernel, bool guard = true, bool nlos_fix = true,
                 bool adapt = true, double start_window_s = 10.0) {
  RunOptions o = test::berlinOptions("gnss-odo", kernel, 0);
  o.max_epochs.reset();
  o.data_path = data;
  o.lock_in_guard = guard;
  o.nlos_aware_initial_fix = nlos_fix;
  o.skew_adaptation = adapt;
  o.start_window_s = start_window_s;
  return runErrors(o);
}

TEST(NlosRobustness, SkewBeatsTheNlosBiasCleanAndFaulted) {
  const Errors l2 = runBerlin(test::berlinInput(), "l2");
  const Errors skew = runBerlin(test::berlinInput(), "skew");
  EXPECT_EQ(skew.solved, 1372);
  // Measured 7.3 m 2D median and 11.5 m 3D RMSE; l2 25 m and 64 m.
  EXPECT_LT(skew.median_2d, 9.0);
  EXPECT_LT(skew.rmse_3d, 14.0);
  EXPECT_GT(l2.median_2d, 20.0);
  for (double f : {0.3, 0.49}) {
    SCOPED_TRACE(f);
    const std::string data = faultedBerlin(f, 1, "skew");
    const Errors fl2 = runBerlin(data, "l2");
    const Errors fskew = runBerlin(data, "skew");
    EXPECT_EQ(fskew.solved, 1372);
    EXPECT_LT(fskew.median_3d, 0.5 * fl2.median_3d);
    EXPECT_LT(fskew.mean_3d, 0.5 * fl2.mean_3d);
    EXPECT_LT(fskew.max_3d, 300.0);
  }
}

TEST(NlosRobustness, SkewAdaptsToTheNlosOnlyRegime) {
  // The real drive's errors are NLOS delays only: the monitor finds no
  // early outliers and skew switches to its clean-regime parameters, which
  // discount more of each delay (measured 3D RMSE 9.7 m against 11.5 m).
  const Errors fixed = runBerlin(test::berlinInput(), "skew", true, true, false);
  const Errors adapted = runBerlin(test::berlinInput(), "skew", true, true, true);
  EXPECT_EQ(fixed.clean_regime_epochs, 0);
  EXPECT_GT(adapted.clean_regime_epochs, 0.9 * 1372);
  EXPECT_LT(adapted.rmse_3d, 0.9 * fixed.rmse_3d);
  EXPECT_LT(adapted.rmse_3d, 10.5);
  EXPECT_LT(adapted.median_2d, fixed.median_2d);
  // With symmetric faults the early outliers are there from the start, so
  // the parameters stay as given: the same run, to the last bit.
  const std::string data = faultedBerlin(0.3, 1, "adapt");
  const Errors f_fixed = runBerlin(data, "skew", true, true, false);
  const Errors f_adapted = runBerlin(data, "skew", true, true, true);
  EXPECT_EQ(f_adapted.clean_regime_epochs, 0);
  EXPECT_EQ(f_adapted.median_3d, f_fixed.median_3d);
  EXPECT_EQ(f_adapted.max_3d, f_fixed.max_3d);
}

TEST(NlosRobustness, LockInGuardBringsBackALostKernel) {
  // DCS on this draw, started without the start window, follows its
  // odometry away from the drive (hundreds of metres: measured 3D max 968 m,
  // median 643 m; with the guard 164 / 62 m) once every pseudorange looks
  // like an outlier to it.
  const std::string data = faultedBerlin(0.49, 3, "guard");
  const Errors off = runBerlin(data, "dcs", false, true, true, 0.0);
  const Errors on = runBerlin(data, "dcs", true, true, true, 0.0);
  EXPECT_GT(off.max_3d, 300.0) << "the draw no longer makes DCS lose track: pick another";
  EXPECT_EQ(off.recovery_epochs, 0);
  EXPECT_GT(on.recovery_epochs, 0);
  EXPECT_LT(on.max_3d, 300.0);
  EXPECT_LT(on.median_3d, 0.5 * off.median_3d);
}

// gnss-cv on a data file, lag 10 s, every safeguard on; `distance` overrides
// the guard's fix distance (unset: the problem's default).
Errors runBerlinCv(const std::string& data, const std::string& kernel, std::optional<double> distance = {},
                   std::optional<int> iterations = {}) {
  RunOptions o = test::berlinOptions("gnss-cv", kernel, 0);
  o.max_epochs.reset();
  o.data_path = data;
  o.guard_fix_distance_m = distance;
  o.iterations = iterations;
  return runErrors(o);
}

TEST(NlosRobustness, CvGuardDistanceFitsHowFarEachKernelIsFromTheFixes) {
  // The sweep's own draw (seed 7) at f = 0.4. Without odometry switch drifts
  // up with the clock; at the 150 m that suits gnss-odo the guard does not see
  // it (measured 73.5 m 3D median against l2's 73.7: no better than l2), at
  // gnss-cv's 90 m it does (42.1 / 50.2 m median / mean against 73.7 / 73.3).
  // One iteration an update: gnss-cv's default of 5 keeps switch on track
  // here by itself, even at 150 m (measured 43.9 m against l2's 73.7), and
  // the guard is for the updates that drift all the same.
  const std::string data = faultedBerlin(0.4, 7, "cvguard");
  const Errors l2 = runBerlinCv(data, "l2", {}, 1);
  const Errors wide = runBerlinCv(data, "switch", 150.0, 1);
  const Errors cv = runBerlinCv(data, "switch", {}, 1);
  EXPECT_GT(wide.median_3d, 0.95 * l2.median_3d) << "the draw no longer loses switch at 150 m: pick another";
  EXPECT_GT(cv.recovery_epochs, wide.recovery_epochs);
  EXPECT_LT(cv.median_3d, 0.8 * l2.median_3d);
  EXPECT_LT(cv.mean_3d, 0.8 * l2.mean_3d);
  EXPECT_EQ(cv.solved, 1372);
  // skew (signed) keeps 150 m: it is 20 m off, the fixes 30-80 m, and at 90 m
  // their own errors raise false alarms (measured 22.5 against 25.3 m).
  const Errors skew = runBerlinCv(data, "skew", {}, 1);
  const Errors skew_narrow = runBerlinCv(data, "skew", 90.0, 1);
  EXPECT_LT(skew.median_3d, 0.92 * skew_narrow.median_3d);
  EXPECT_LT(skew.recovery_epochs, skew_narrow.recovery_epochs);
}

TEST(NlosRobustness, NlosAwareInitialFixKeepsSwitchOnTrack) {
  // Without the start window, which would hide what the fix alone does.
  const Errors cauchy_fix = runBerlin(test::berlinInput(), "switch", true, false, true, 0.0);
  const Errors nlos_fix = runBerlin(test::berlinInput(), "switch", true, true, true, 0.0);
  // Measured 14 m against 108 m (3D median).
  EXPECT_LT(nlos_fix.median_3d, 30.0);
  EXPECT_LT(nlos_fix.median_3d, 0.5 * cauchy_fix.median_3d);
}

TEST(NlosRobustness, StartWindowPutsRedescendingKernelsInTheRightBasin) {
  // On this draw three 50 m faults among the 17 ranges of the first epoch
  // put its fix about 100 m off. DCS, switch and max-mixture started there
  // stay in that basin, at or beyond l2's NLOS-biased error (measured 3D
  // median 63.5, 89.5 and 78.1 m; l2 62.3 m); started with skew for the
  // first 10 s, they come in at 18.0, 43.9 and 32.5 m.
  const std::string data = faultedBerlin(0.2, 1, "start");
  const Errors l2 = runBerlin(data, "l2");
  for (const std::string kernel : {"dcs", "switch", "maxmix"}) {
    SCOPED_TRACE(kernel);
    const Errors off = runBerlin(data, kernel, true, true, true, 0.0);
    const Errors on = runBerlin(data, kernel, true, true, true, 10.0);
    EXPECT_EQ(off.start_window_epochs, 0);
    EXPECT_GT(off.median_3d, 0.95 * l2.median_3d);
    EXPECT_LT(on.median_3d, 0.8 * l2.median_3d);
    EXPECT_LT(on.mean_3d, 0.8 * l2.mean_3d);
    EXPECT_LT(on.median_3d, 0.75 * off.median_3d);
    EXPECT_EQ(on.solved, 1372);
  }
}

TEST(NlosRobustness, StartWindowCoversItsSecondsOnlyAndNotSkewOrConvexKernels) {
  const Result<io::LoadedData> data = io::loadFile(test::berlinInput());
  ASSERT_TRUE(data.ok()) << data.status().message();
  long expected = 0;
  for (const auto& e : data->epochs) expected += e.time - data->epochs.front().time < 10.0;
  ASSERT_GT(expected, 20);
  EXPECT_EQ(runBerlin(test::berlinInput(), "dcs").start_window_epochs, expected);
  EXPECT_EQ(runBerlin(test::berlinInput(), "dcs", true, false).start_window_epochs, 0);  // cauchy initial fix
  for (const std::string kernel : {"l2", "huber", "skew"}) {
    SCOPED_TRACE(kernel);
    EXPECT_EQ(runBerlin(test::berlinInput(), kernel).start_window_epochs, 0);
  }
}

TEST(NlosRobustness, RecoveryIsReportedPerEpoch) {
  RunOptions o = test::berlinOptions("gnss-odo", "dcs", 0);
  o.max_epochs.reset();
  o.data_path = faultedBerlin(0.49, 1, "report");
  o.output_dir = test::tempPath("out_guard");
  const RunResult r = run(o, test::registry());
  ASSERT_TRUE(r.ok) << r.error;
  std::ifstream traj(*o.output_dir + "/trajectory.csv");
  std::string header, row;
  std::getline(traj, header);
  const auto columns = test::splitCsv(header);
  const auto at = std::find(columns.begin(), columns.end(), "lock_in_recovery");
  ASSERT_NE(at, columns.end());
  const auto column = static_cast<std::size_t>(at - columns.begin());
  long flagged = 0;
  while (std::getline(traj, row)) {
    const auto cells = test::splitCsv(row);
    ASSERT_EQ(cells.size(), columns.size());
    flagged += cells[column] == "1";
  }
  EXPECT_EQ(flagged, r.lock_in_recovery_epochs);
  EXPECT_GT(flagged, 0);
}

}  // namespace
}  // namespace fixlag::eval
