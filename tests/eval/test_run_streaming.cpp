// The run loop streams: it holds an epoch and its pseudoranges only while
// they are in the smoother's window, writes the CSV rows as they become
// final, and computes the summary from its compact per-epoch records. The
// bounds and statistics are checked against what the data file and the kept
// outcomes (RunOptions::keep_outcomes) give independently.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "fixlag/eval/fault_injection.hpp"
#include "fixlag/eval/run_output.hpp"
#include "fixlag/eval/scoring.hpp"
#include "fixlag/io/summary_writer.hpp"
#include "run_test_util.hpp"

namespace fixlag::eval {
namespace {

/// Epoch times and pseudoranges per epoch of a data file, read here by hand.
struct FileEpochs {
  std::vector<double> times;
  std::vector<int> pseudoranges;
};
FileEpochs readEpochs(const std::string& path, long max_epochs) {
  FileEpochs f;
  std::ifstream in(path);
  std::string line, type;
  double t = 0;
  while (std::getline(in, line)) {
    std::istringstream ss(line);
    if (!(ss >> type >> t) || type != "pseudorange3") continue;
    if (f.times.empty() || t != f.times.back()) {
      if (static_cast<long>(f.times.size()) == max_epochs) break;
      f.times.push_back(t);
      f.pseudoranges.push_back(0);
    }
    ++f.pseudoranges.back();
  }
  return f;
}

/// The most a runner that drops what leaves the window can hold when epoch
/// n arrives: the epochs k <= n whose time is within the lag of epoch n-1's
/// (the window before update n, marginalized after it: time < newest - lag),
/// their pseudoranges, and the variables of the epochs that update n
/// marginalizes (a state, an inter-system bias and a switch per pseudorange
/// each at most), plus two static biases.
struct Bound {
  std::size_t epochs = 0, pseudoranges = 0, values = 0;
};
Bound windowBound(const FileEpochs& f, double lag) {
  Bound b;
  for (std::size_t n = 0; n < f.times.size(); ++n) {
    const double oldest = n == 0 ? f.times[0] : f.times[n - 1] - lag;
    std::size_t e = 0, p = 0, v = 2;
    for (std::size_t k = n + 1; k-- > 0 && f.times[k] >= oldest;) {
      ++e;
      p += static_cast<std::size_t>(f.pseudoranges[k]);
      if (f.times[k] < f.times[n] - lag) v += static_cast<std::size_t>(f.pseudoranges[k]) + 2;
    }
    b.epochs = std::max(b.epochs, e);
    b.pseudoranges = std::max(b.pseudoranges, p);
    b.values = std::max(b.values, v);
  }
  return b;
}

TEST(RunStreaming, WhatTheRunnerHoldsIsBoundedByTheWindowNotTheDrive) {
  const double lag = 2.0;
  const FileEpochs f = readEpochs(test::berlinInput(), -1);
  ASSERT_EQ(f.times.size(), 1372u);
  EXPECT_FALSE(RunOptions{}.keep_outcomes);  // what fixlag run and the sweep use
  const Bound bound = windowBound(f, lag);
  ASSERT_LT(bound.epochs, 40u) << "the bound must be far below the drive's 1372 epochs for this test to mean anything";
  for (const std::string problem : {"gnss-cv", "gnss-odo"})
    for (const std::string kernel : {"cauchy", "switch"}) {
      SCOPED_TRACE(problem + " " + kernel);
      RunOptions o = test::berlinOptions(problem, kernel, 0);
      o.max_epochs.reset();
      o.lag = lag;
      o.keep_outcomes = RunOptions{}.keep_outcomes;
      long records = 0;
      const RunResult r = run(o, test::registry(), {}, [&](const EpochRecord&) { ++records; });
      ASSERT_TRUE(r.ok) << r.error;
      ASSERT_EQ(r.epochs_read, 1372);
      EXPECT_EQ(records, 1372);
      EXPECT_TRUE(r.epochs.empty() && r.measurements.empty());
      EXPECT_GE(r.retained.epochs, 2u);  // the window is used at all
      EXPECT_LE(r.retained.epochs, bound.epochs);
      EXPECT_LE(r.retained.measurements, bound.pseudoranges);
      EXPECT_GE(r.retained.values, 1u);
      EXPECT_LE(r.retained.values, bound.values);
    }
}

TEST(RunStreaming, StreamedFilesAreTheKeptOutcomesInFileOrder) {
  // Faulted pseudoranges make the switch kernel down-weight some, so that
  // n_downweighted and the weights are exercised.
  const std::string input = test::tempPath("streaming_faulted_Input.txt");
  const std::string faults = test::tempPath("streaming_faulted_faults.txt");
  FaultOptions fo;
  fo.fraction = 0.2;
  const Result<FaultedFile> faulted = writeFaultedFile(test::berlinInput(), input, faults, fo);
  ASSERT_TRUE(faulted.ok()) << faulted.status().message();
  RunOptions o = test::berlinOptions("gnss-odo", "switch", 400);
  o.data_path = input;
  o.faults_path = faults;
  o.output_dir = test::tempPath("streaming_out");
  o.keep_outcomes = true;
  std::vector<EpochRecord> records;
  const RunResult kept = run(o, test::registry(), {}, [&](const EpochRecord& e) { records.push_back(e); });
  ASSERT_TRUE(kept.ok) << kept.error;
  ASSERT_EQ(kept.epochs.size(), 400u);
  ASSERT_EQ(records.size(), 400u);
  const std::string written = test::tempPath("streaming_rewritten");
  ASSERT_TRUE(writeRunOutputs(kept, written).ok());
  const auto slurp = [](const std::string& path) {
    std::ifstream in(path);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  for (const char* file : {"/trajectory.csv", "/measurements.csv"})
    EXPECT_EQ(slurp(*o.output_dir + file), slurp(written + file)) << file;

  // File order: the epochs' times as in the data file, the measurements by epoch.
  const FileEpochs f = readEpochs(input, 400);
  for (std::size_t k = 0; k < kept.epochs.size(); ++k) {
    EXPECT_EQ(kept.epochs[k].time, f.times[k]) << k;
    EXPECT_EQ(records[k].time, f.times[k]) << k;
  }
  std::map<double, int> used_in_epoch, downweighted_in_epoch;
  for (std::size_t i = 0; i < kept.measurements.size(); ++i) {
    const MeasurementOutcome& m = kept.measurements[i];
    if (i > 0) {
      EXPECT_LE(kept.measurements[i - 1].time, m.time) << i;
    }
    ++used_in_epoch[m.time];
    downweighted_in_epoch[m.time] += m.excluded;
  }
  long downweighted = 0;
  for (const auto& e : kept.epochs) {
    if (!e.solved) continue;
    EXPECT_EQ(e.n_used, used_in_epoch[e.time]) << e.time;
    EXPECT_EQ(e.n_downweighted, downweighted_in_epoch[e.time]) << e.time;
    downweighted += e.n_downweighted;
  }
  EXPECT_GT(downweighted, 0);

  // The same run without keep_outcomes writes the same files and summary
  // (but the wall-clock latencies).
  RunOptions streamed_options = o;
  streamed_options.keep_outcomes = false;
  streamed_options.output_dir = test::tempPath("streaming_out_only");
  const RunResult streamed = run(streamed_options, test::registry());
  ASSERT_TRUE(streamed.ok) << streamed.error;
  EXPECT_EQ(slurp(*streamed_options.output_dir + "/measurements.csv"), slurp(*o.output_dir + "/measurements.csv"));
  const auto withoutLatency = [&](const std::string& path) {
    std::vector<std::string> rows;
    std::istringstream in(slurp(path));
    std::string row;
    while (std::getline(in, row)) {
      auto cells = test::splitCsv(row);
      cells.erase(cells.end() - 5);  // latency_us, the fifth column from the end
      std::string joined;
      for (const auto& c : cells) joined += c + ",";
      rows.push_back(joined);
    }
    return rows;
  };
  EXPECT_EQ(withoutLatency(*streamed_options.output_dir + "/trajectory.csv"),
            withoutLatency(*o.output_dir + "/trajectory.csv"));
  nlohmann::json a = summaryJson(kept), b = summaryJson(streamed);
  a.erase("latency_us");
  b.erase("latency_us");
  EXPECT_EQ(a, b);
}

TEST(RunStreaming, SummaryStatisticsEqualThoseOfTheWholeRun) {
  const std::string input = test::tempPath("streaming_stats_Input.txt");
  const std::string faults = test::tempPath("streaming_stats_faults.txt");
  FaultOptions fo;
  fo.fraction = 0.3;
  fo.seed = 11;
  const Result<FaultedFile> faulted = writeFaultedFile(test::berlinInput(), input, faults, fo);
  ASSERT_TRUE(faulted.ok()) << faulted.status().message();
  for (const std::string problem : {"gnss-cv", "spp"}) {
    SCOPED_TRACE(problem);
    RunOptions o = test::berlinOptions(problem, "switch", 500);
    o.data_path = input;
    o.faults_path = faults;
    o.keep_outcomes = true;
    const RunResult r = run(o, test::registry());
    ASSERT_TRUE(r.ok) << r.error;
    ASSERT_TRUE(r.fault_detection.has_value());

    // Errors: scored from the kept estimates and the truth file.
    std::vector<double> f2, f3, s2, s3, latency;
    for (const auto& e : r.epochs) {
      if (e.solved) latency.push_back(e.latency_us);
      if (!e.solved || !e.truth) continue;
      f2.push_back(truthError(e.filtered, *e.truth).horizontal_m);
      f3.push_back(truthError(e.filtered, *e.truth).spatial_m);
      s2.push_back(truthError(e.smoothed, *e.truth).horizontal_m);
      s3.push_back(truthError(e.smoothed, *e.truth).spatial_m);
    }
    ASSERT_GT(f2.size(), 400u);
    const auto same = [](const std::optional<io::ErrorStats>& got, const std::vector<double>& values) {
      const auto want = io::computeErrorStats(values);
      ASSERT_TRUE(got && want);
      EXPECT_EQ(got->count, want->count);
      EXPECT_EQ(got->median, want->median);
      EXPECT_EQ(got->p95, want->p95);
      EXPECT_EQ(got->max, want->max);
      EXPECT_EQ(got->rmse, want->rmse);
    };
    same(r.filtered_errors.horizontal, f2);
    same(r.filtered_errors.spatial, f3);
    same(r.smoothed_errors.horizontal, s2);
    same(r.smoothed_errors.spatial, s3);
    std::sort(latency.begin(), latency.end());
    const auto l = latencyStats(r);
    ASSERT_TRUE(l.has_value());
    EXPECT_EQ(l->p50, io::quantileSorted(latency, 0.5));
    EXPECT_EQ(l->max, latency.back());

    // Fault detection: each listed fault against every kept measurement of
    // its satellite, the earliest at or after (t - 1 ms) matching within 1 ms.
    const auto list = readFaultList(faults);
    ASSERT_TRUE(list.ok());
    std::set<std::size_t> faulty;
    long matched = 0, unmatched = 0;
    for (const auto& fault : *list) {
      std::optional<std::size_t> first;
      for (std::size_t i = 0; i < r.measurements.size() && !first; ++i) {
        const MeasurementOutcome& m = r.measurements[i];
        if (m.satellite_id == fault.satellite_id && m.system == fault.system && m.time >= fault.time - 1e-3) first = i;
      }
      if (first && std::abs(r.measurements[*first].time - fault.time) <= 1e-3) {
        faulty.insert(*first);
        ++matched;
      } else {
        ++unmatched;
      }
    }
    long tp = 0, fp = 0, excluded = 0;
    for (std::size_t i = 0; i < r.measurements.size(); ++i) {
      if (!r.measurements[i].excluded) continue;
      ++excluded;
      if (faulty.count(i)) ++tp;
      else ++fp;
    }
    EXPECT_GT(matched, 100);
    EXPECT_GT(unmatched, 100);  // every fault after epoch 500
    EXPECT_EQ(r.fault_detection->faults, matched);
    EXPECT_EQ(r.fault_detection->unmatched, unmatched);
    EXPECT_EQ(r.fault_detection->true_positives, tp);
    EXPECT_EQ(r.fault_detection->false_positives, fp);
    EXPECT_GT(tp, 0);
    EXPECT_EQ(r.measurements_used, static_cast<long>(r.measurements.size()));
    EXPECT_EQ(r.measurements_downweighted, excluded);
  }
}

TEST(RunStreaming, FailedEpochsKeepTheirReasonAsAnIndex) {
  // The 1e4 s outage of RunRobustness.AStateFarFromItsFixStartsAfresh
  // without restarts: the epochs after it that the fix check judges fail
  // (one a second while far off), each record points at its reason's text.
  const std::string input = test::tempPath("streaming_gap_Input.txt");
  test::copyEdited(test::berlinInput(), input, [](const std::string& line, int) {
    std::istringstream ss(line);
    std::vector<std::string> f;
    for (std::string w; ss >> w;) f.push_back(w);
    if (f.size() < 2 || !(std::stod(f[1]) > 12.0)) return line;
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.6f", std::stod(f[1]) + 1e4);
    f[1] = buf;
    std::string joined;
    for (const auto& w : f) joined += (joined.empty() ? "" : " ") + w;
    return joined;
  });
  RunOptions o = test::berlinOptions("gnss-odo", "skew", 120);
  o.data_path = input;
  o.truth_path.reset();
  o.restart_after_failed_epochs = 0;
  o.keep_outcomes = true;
  std::vector<EpochRecord> records;
  const RunResult r = run(o, test::registry(), {}, [&](const EpochRecord& e) { records.push_back(e); });
  ASSERT_TRUE(r.ok) << r.error;
  ASSERT_GE(r.epochs_failed, 3);
  ASSERT_EQ(r.epochs.size(), records.size());
  std::map<std::string, long> counted;
  for (std::size_t k = 0; k < r.epochs.size(); ++k) {
    const EpochRecord& rec = records[k];
    EXPECT_EQ(rec.solved, r.epochs[k].solved);
    if (rec.solved) {
      EXPECT_EQ(rec.failure, -1);
      continue;
    }
    ASSERT_GE(rec.failure, 0);
    ASSERT_LT(static_cast<std::size_t>(rec.failure), r.failure_texts.size());
    EXPECT_EQ(r.failure_texts[static_cast<std::size_t>(rec.failure)], r.epochs[k].failure);
    ++counted[r.epochs[k].failure];
  }
  EXPECT_EQ(counted, r.failure_reasons);
  EXPECT_EQ(r.failure_texts.size(), r.failure_reasons.size());
}

}  // namespace
}  // namespace fixlag::eval
