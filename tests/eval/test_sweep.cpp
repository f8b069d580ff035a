// The sweep: a tiny real one on Berlin (files, CSV rows, Markdown rows, the
// numbers against the runs' own trajectory files), and the aggregation,
// worker pool and target check with a scripted runner.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <thread>

#include "fixlag/eval/fault_injection.hpp"
#include "fixlag/eval/sweep.hpp"
#include "fixlag/eval/sweep_plots.hpp"
#include "fixlag/eval/sweep_report.hpp"

namespace fs = std::filesystem;
using namespace fixlag;
using namespace fixlag::eval;

namespace {

const std::string kBerlin = std::string(FIXLAG_REPO_DATA_DIR) + "/Berlin_Potsdamer_Platz_Input.txt";

fs::path scratchDir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("fixlag_test_sweep_" + name);
  fs::remove_all(dir);
  return dir;
}

std::string readAll(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<std::string> splitCsv(const std::string& line) {
  std::vector<std::string> out(1);
  bool quoted = false;
  for (char c : line) {
    if (c == '"') quoted = !quoted;
    else if (c == ',' && !quoted) out.emplace_back();
    else out.back() += c;
  }
  return out;
}

struct Csv {
  std::vector<std::string> header;
  std::vector<std::map<std::string, std::string>> rows;
};

Csv readCsv(const fs::path& p) {
  Csv csv;
  std::ifstream in(p);
  std::string line;
  if (!std::getline(in, line)) return csv;
  csv.header = splitCsv(line);
  while (std::getline(in, line)) {
    const auto f = splitCsv(line);
    EXPECT_EQ(f.size(), csv.header.size()) << line;
    std::map<std::string, std::string> row;
    for (std::size_t i = 0; i < f.size() && i < csv.header.size(); ++i) row[csv.header[i]] = f[i];
    csv.rows.push_back(row);
  }
  return csv;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// Lines of the Markdown table under `### title`.
std::vector<std::string> markdownTable(const std::string& md, const std::string& title) {
  std::vector<std::string> rows;
  std::istringstream in(md);
  std::string line;
  bool inside = false;
  while (std::getline(in, line)) {
    if (line.rfind("### ", 0) == 0) {
      inside = line == "### " + title;
      continue;
    }
    if (inside && line.rfind("| ", 0) == 0 && line.rfind("| kernel", 0) != 0) rows.push_back(line);
    if (inside && line.empty() && !rows.empty()) break;
  }
  return rows;
}

}  // namespace

TEST(Sweep, TinyBerlinSweepWritesEveryFile) {
  const fs::path out = scratchDir("berlin");
  SweepOptions o;
  o.run.data_path = kBerlin;
  o.kernels = {"l2", "huber"};
  o.fault_levels = {0.0, 0.3};
  o.run.max_epochs = 150;
  o.out_dir = out.string();
  o.jobs = 2;
  o.run.relinearize_horizon = 4.0;  // reaches every run
  std::size_t last_done = 0, calls = 0;
  const Result<SweepResult> swept = runSweep(o, [&](std::size_t done, std::size_t total) {
    EXPECT_EQ(total, 4u);
    EXPECT_GE(done, last_done);
    last_done = done;
    ++calls;
  });
  ASSERT_TRUE(swept.ok()) << swept.status().message();
  const SweepResult& r = *swept;
  EXPECT_EQ(last_done, 4u);
  EXPECT_GE(calls, 5u);
  ASSERT_EQ(r.runs.size(), 4u);
  for (const auto& run : r.runs) ASSERT_TRUE(run.summary.ok) << run.job.kernel << ": " << run.summary.error;
  EXPECT_EQ(r.problem, "gnss-odo");  // auto: Berlin has odometry

  const auto reports = writeSweepReports(r, o.out_dir);
  ASSERT_TRUE(reports.ok()) << reports.status().message();
  EXPECT_EQ(reports->size(), 3u);
  const SweepPlots plots = writeSweepPlots(r, o.out_dir);
  for (const char* f : {"sweep.md", "sweep.csv", "sweep.json", "error_vs_faults.gp", "error_vs_faults.dat",
                        "tracks_f0.30.gp", "tracks_f0.30.dat", "data/Berlin_Potsdamer_Platz_f0.30_s7_Input.txt",
                        "data/Berlin_Potsdamer_Platz_f0.30_s7_faults.txt", "runs/l2_f0.00_s7/trajectory.csv",
                        "runs/huber_f0.30_s7/trajectory.csv"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  EXPECT_EQ(plots.gnuplot_found, gnuplotOnPath());
  if (plots.gnuplot_found) {
    EXPECT_TRUE(plots.warnings.empty()) << plots.warnings.front();
    for (const char* f : {"error_vs_faults.png", "error_vs_faults.svg", "tracks_f0.30.png", "tracks_f0.30.svg"}) {
      ASSERT_TRUE(fs::exists(out / f)) << f;
      EXPECT_GT(fs::file_size(out / f), 1000u) << f;
    }
    EXPECT_EQ(readAll(out / "error_vs_faults.png").substr(1, 3), "PNG");
    EXPECT_NE(readAll(out / "tracks_f0.30.svg").find("<svg"), std::string::npos);
  }

  // The faulted copy is faulted at about the requested rate.
  const auto faults = readFaultList((out / "data/Berlin_Potsdamer_Platz_f0.30_s7_faults.txt").string());
  ASSERT_TRUE(faults.ok()) << faults.status().message();
  EXPECT_NEAR(double(faults->size()) / 20038.0, 0.3, 0.02);

  // CSV: one row per kernel × level, every value where it must be.
  const Csv csv = readCsv(out / "sweep.csv");
  ASSERT_EQ(csv.rows.size(), 4u);
  std::set<std::pair<std::string, std::string>> seen;
  for (const auto& row : csv.rows) {
    seen.insert({row.at("kernel"), row.at("fault_level")});
    EXPECT_EQ(row.at("epochs_read"), "150");
    EXPECT_EQ(std::stol(row.at("epochs_solved")) + std::stol(row.at("epochs_failed")), 150);
    EXPECT_GT(std::stod(row.at("err3d_median")), 0.0);
    EXPECT_LE(std::stod(row.at("err3d_median")), std::stod(row.at("err3d_max")));
    EXPECT_LE(std::stod(row.at("err2d_median")), std::stod(row.at("err3d_median")) + 1e-9);
    if (row.at("fault_level") == "0.00") {
      EXPECT_TRUE(row.at("fde_recall").empty());
    } else {
      ASSERT_FALSE(row.at("fde_recall").empty());
      EXPECT_GE(std::stod(row.at("fde_recall")), 0.0);
      EXPECT_LE(std::stod(row.at("fde_recall")), 1.0);
    }
  }
  EXPECT_EQ(seen, (std::set<std::pair<std::string, std::string>>{
                      {"l2", "0.00"}, {"l2", "0.30"}, {"huber", "0.00"}, {"huber", "0.30"}}));

  // The sweep's median is that of the run's own per-epoch file.
  const Csv traj = readCsv(out / "runs/l2_f0.30_s7/trajectory.csv");
  std::vector<double> e3;
  for (const auto& row : traj.rows)
    if (!row.at("err_3d").empty()) e3.push_back(std::stod(row.at("err_3d")));
  ASSERT_FALSE(e3.empty());
  for (const auto& row : csv.rows) {
    if (row.at("kernel") == "l2" && row.at("fault_level") == "0.30") {
      EXPECT_NEAR(std::stod(row.at("err3d_median")), median(e3), 1e-3);
    }
  }

  // Markdown: every table has one row per kernel.
  const std::string md = readAll(out / "sweep.md");
  for (const char* title : {"3D error median (m)", "3D error mean (m)", "3D error max (m)", "Fault detection recall",
                            "Epochs solved / read"}) {
    const auto rows = markdownTable(md, title);
    ASSERT_EQ(rows.size(), 2u) << title;
    EXPECT_EQ(rows[0].rfind("| l2 |", 0), 0u) << rows[0];
    EXPECT_EQ(rows[1].rfind("| huber |", 0), 0u) << rows[1];
    EXPECT_EQ(std::count(rows[0].begin(), rows[0].end(), '|'), 4);  // kernel + 2 levels
  }
  EXPECT_NE(md.find("## Targets"), std::string::npos);

  const auto json = nlohmann::json::parse(readAll(out / "sweep.json"));
  EXPECT_EQ(json["cells"].size(), 4u);
  EXPECT_EQ(json["runs"].size(), 4u);
  EXPECT_EQ(json["options"]["relinearize_horizon_s"], 4.0);
  for (const char* run : {"l2_f0.00_s7", "huber_f0.30_s7"})
    EXPECT_EQ(nlohmann::json::parse(readAll(out / "runs" / run / "summary.json"))["relinearize_horizon"], 4.0) << run;
  fs::remove_all(out);
}

// A runner that makes up numbers from the job, so the aggregation can be
// checked exactly; it also records which registry each concurrent job had.
struct ScriptedRunner {
  std::mutex mutex;
  std::map<const KernelRegistry*, int> active;
  bool shared_registry = false;
  std::set<std::thread::id> threads;

  RunSummary operator()(const SweepJob& job, const SweepOptions&, KernelRegistry& registry) {
    {
      std::lock_guard<std::mutex> lock(mutex);
      if (active[&registry]++ > 0) shared_registry = true;
      threads.insert(std::this_thread::get_id());
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    RunSummary s;
    s.ok = !(job.kernel == "cauchy" && job.seed == 2 && job.level > 0.25);
    if (!s.ok) s.error = "scripted failure";
    s.problem = "gnss-cv";
    s.epochs_read = 10;
    s.epochs_solved = job.kernel == "huber" && job.level > 0.25 ? 9 : 10;
    s.epochs_failed = s.epochs_read - s.epochs_solved;
    const double scale = job.kernel == "l2" ? 1.0 + 10.0 * job.level : 1.0 + job.level;
    for (int i = 0; i < 5; ++i) {
      s.err_3d.push_back(scale * (i + 1) + double(job.seed));  // seed 1: 2..6, seed 2: 3..7 (×scale)
      s.err_2d.push_back(0.5 * s.err_3d.back());
    }
    if (job.level > 0.0) {
      s.fde_true_positives = 3 * static_cast<long>(job.seed);
      s.fde_false_positives = 1;
      s.fde_false_negatives = 2;
    }
    s.latency_p50_ms = double(job.seed);
    s.latency_p99_ms = 10.0 * double(job.seed);
    {
      std::lock_guard<std::mutex> lock(mutex);
      --active[&registry];
    }
    return s;
  }
};

TEST(Sweep, AggregatesSeedsAndReportsFailures) {
  const fs::path out = scratchDir("scripted");
  SweepOptions o;
  o.run.data_path = kBerlin;
  o.kernels = {"l2", "huber", "cauchy"};
  o.fault_levels = {0.0, 0.3};
  o.seeds = {1, 2};
  o.out_dir = out.string();
  o.jobs = 2;
  ScriptedRunner script;
  const Result<SweepResult> swept =
      runSweep(o, {}, [&](const SweepJob& j, const SweepOptions& so, KernelRegistry& reg) { return script(j, so, reg); });
  ASSERT_TRUE(swept.ok()) << swept.status().message();
  const SweepResult& r = *swept;
  EXPECT_FALSE(script.shared_registry);  // no two concurrent runs shared a registry
  EXPECT_EQ(script.threads.size(), 2u);
  ASSERT_EQ(r.cells.size(), 6u);
  EXPECT_EQ(r.runs.size(), 12u);

  // l2 at f = 0.3: scale 4, seed 1 → 5 9 13 17 21, seed 2 → 6 10 14 18 22.
  const SweepCell* l2 = r.cell("l2", 0.3);
  ASSERT_NE(l2, nullptr);
  ASSERT_TRUE(l2->err_3d);
  EXPECT_EQ(l2->err_3d->count, 10u);
  EXPECT_DOUBLE_EQ(l2->err_3d->median, 13.5);
  EXPECT_DOUBLE_EQ(l2->err_3d->mean, 13.5);
  EXPECT_DOUBLE_EQ(l2->err_3d->max, 22.0);
  EXPECT_DOUBLE_EQ(l2->err_2d->max, 11.0);
  // Pooled counts: TP 3 + 6, FP 1 + 1, FN 2 + 2.
  EXPECT_DOUBLE_EQ(*l2->fde_precision, 9.0 / 11.0);
  EXPECT_DOUBLE_EQ(*l2->fde_recall, 9.0 / 13.0);
  EXPECT_DOUBLE_EQ(l2->latency_p50_ms, 1.5);
  EXPECT_DOUBLE_EQ(l2->latency_p99_ms, 20.0);
  EXPECT_FALSE(r.cell("l2", 0.0)->fde_recall);

  const SweepCell* cauchy = r.cell("cauchy", 0.3);
  EXPECT_EQ(cauchy->runs, 2);
  EXPECT_EQ(cauchy->runs_failed, 1);
  ASSERT_EQ(cauchy->errors.size(), 1u);
  EXPECT_EQ(cauchy->err_3d->count, 5u);  // only the run that completed

  // Targets: huber missed epochs and cauchy lost a run at 0.3; both beat l2 there.
  const auto targets = checkSweepTargets(r);
  ASSERT_EQ(targets.size(), 3u);
  EXPECT_FALSE(targets[0].met);
  EXPECT_EQ(targets[0].misses.size(), 2u);
  EXPECT_TRUE(targets[1].met);  // nothing above 300 m
  EXPECT_TRUE(targets[2].met);
  const std::string md = formatSweepMarkdown(r);
  EXPECT_NE(md.find("scripted failure"), std::string::npos);
  EXPECT_NE(md.find("huber f=0.30: 18/20"), std::string::npos) << md;
  EXPECT_NE(formatSweepText(r).find("run failed: scripted failure"), std::string::npos);
  fs::remove_all(out);
}

TEST(Sweep, RefusesBadOptions) {
  SweepOptions o;
  o.run.data_path = kBerlin;
  o.out_dir = scratchDir("bad").string();
  auto noRun = [](const SweepJob&, const SweepOptions&, KernelRegistry&) -> RunSummary {
    ADD_FAILURE() << "no run expected";
    return {};
  };
  // Fails with `code`, before any run, and the message names what is wrong.
  auto expectFailure = [&](const SweepOptions& bad, StatusCode code, const std::string& says) {
    const Result<SweepResult> r = runSweep(bad, {}, noRun);
    ASSERT_FALSE(r.ok()) << "accepted: " << says;
    EXPECT_EQ(r.status().code(), code) << r.status().message();
    EXPECT_NE(r.status().message().find(says), std::string::npos) << r.status().message();
    // What validateSweepOptions() refuses, runSweep() refuses with the same status.
    const Status valid = validateSweepOptions(bad);
    if (!valid.ok()) {
      EXPECT_EQ(valid.code(), r.status().code());
      EXPECT_EQ(valid.message(), r.status().message());
    }
  };
  ASSERT_TRUE(validateSweepOptions(o).ok()) << validateSweepOptions(o).message();
  SweepOptions b = o;
  b.kernels = {"l2", "no-such-kernel"};
  expectFailure(b, StatusCode::kInvalidArgument, "kernel 'no-such-kernel'");
  b = o;
  b.kernels = {"l2", "l2"};
  expectFailure(b, StatusCode::kInvalidArgument, "a kernel is listed twice");
  b = o;
  b.fault_levels = {0.1, 1.2};
  expectFailure(b, StatusCode::kInvalidArgument, "fault level 1.200000 is not in [0, 1]");
  b = o;
  b.fault_levels = {0.1, 0.101};  // same name f0.10
  expectFailure(b, StatusCode::kInvalidArgument, "fault levels must differ in their first two decimals");
  b = o;
  b.sigma_m = 0.0;
  expectFailure(b, StatusCode::kInvalidArgument, "--sigma must be > 0");
  b = o;
  b.jobs = 0;
  expectFailure(b, StatusCode::kInvalidArgument, "--jobs must be at least 1");
  b = o;
  b.run.lag = -1.0;
  expectFailure(b, StatusCode::kInvalidArgument, "--lag must be > 0");
  b = o;
  b.run.data_path = "/nonexistent/x_Input.txt";
  expectFailure(b, StatusCode::kNotFound, "data file '/nonexistent/x_Input.txt' does not exist");
  b = o;
  b.run.truth_path = "/nonexistent/gt.txt";
  expectFailure(b, StatusCode::kNotFound, "truth file '/nonexistent/gt.txt' does not exist");
  b = o;
  b.run.data_path = fs::path(kBerlin).parent_path().string();  // a directory
  expectFailure(b, StatusCode::kInvalidArgument, "is a directory");
  b = o;
  b.run.problem = "spp";  // no smoother to sweep
  expectFailure(b, StatusCode::kInvalidArgument, "the sweep runs smoothers");
  b = o;
  b.run.max_epochs = 0;  // unset is the whole file; zero epochs is no run
  expectFailure(b, StatusCode::kInvalidArgument, "max_epochs must be at least 1");
  b = o;
  b.plugins = {"/nonexistent/plugin.so"};  // an explicit plug-in that does not load
  expectFailure(b, StatusCode::kInvalidArgument, "/nonexistent/plugin.so");
  b = o;
  b.faulted_dir = o.out_dir + "/empty";
  fs::create_directories(b.faulted_dir);
  // No faulted copies there: the first one the sweep looks for is named.
  const std::string first_copy =
      (fs::path(b.faulted_dir) / faultedInputName(dataStem(kBerlin), b.fault_levels.at(1), b.seeds.at(0))).string();
  expectFailure(b, StatusCode::kNotFound, "no faulted copy '" + first_copy + "'");
  fs::remove_all(o.out_dir);
}

TEST(Sweep, AFaultedCopyThatCannotBeWrittenFailsTheSweep) {
  SweepOptions o;
  o.run.data_path = kBerlin;
  o.kernels = {"l2"};
  o.fault_levels = {0.0, 0.2};
  o.out_dir = scratchDir("unwritable_copy").string();
  // A directory where the faulted copy must go: the copy cannot be opened for writing.
  const fs::path copy = fs::path(o.out_dir) / "data" / faultedInputName(dataStem(kBerlin), 0.2, o.seeds.at(0));
  fs::create_directories(copy);
  auto noRun = [](const SweepJob&, const SweepOptions&, KernelRegistry&) -> RunSummary {
    ADD_FAILURE() << "no run expected";
    return {};
  };
  const Result<SweepResult> r = runSweep(o, {}, noRun);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kIoError);
  EXPECT_EQ(r.status().message(), "cannot make the faulted copy: cannot write '" + copy.string() + "'");
  fs::remove_all(o.out_dir);
}

TEST(Sweep, ReportsThatCannotBeWrittenAreAFailedResult) {
  const fs::path out = scratchDir("unwritable_reports");
  fs::create_directories(out / "sweep.csv");  // a directory where sweep.csv must go
  SweepResult r;
  r.options.kernels = {"l2"};
  r.options.fault_levels = {0.0};
  const auto written = writeSweepReports(r, out.string());
  ASSERT_FALSE(written.ok());
  EXPECT_EQ(written.status().code(), StatusCode::kIoError);
  EXPECT_EQ(written.status().message(), "cannot write '" + (out / "sweep.csv").string() + "'");
  fs::remove_all(out);
}

TEST(Sweep, JobsAreNamedAfterKernelLevelAndSeed) {
  SweepOptions o;
  o.run.data_path = "/d/Berlin_Potsdamer_Platz_Input.txt";
  o.kernels = {"huber:k=2"};
  o.fault_levels = {0.0, 0.49};
  o.seeds = {7, 9};
  o.out_dir = "out";
  const auto jobs = planSweepJobs(o);
  ASSERT_EQ(jobs.size(), 4u);
  EXPECT_EQ(jobs[0].data_path, o.run.data_path);
  EXPECT_TRUE(jobs[0].faults_path.empty());
  EXPECT_EQ(jobs[3].data_path, "out/data/Berlin_Potsdamer_Platz_f0.49_s9_Input.txt");
  EXPECT_EQ(jobs[3].faults_path, "out/data/Berlin_Potsdamer_Platz_f0.49_s9_faults.txt");
  EXPECT_EQ(jobs[3].run_dir, "out/runs/huber_k_2_f0.49_s9");
  o.faulted_dir = "/shared/faults";
  EXPECT_EQ(planSweepJobs(o)[1].data_path, o.run.data_path);  // level 0 is always the clean file
  EXPECT_EQ(planSweepJobs(o)[2].data_path, "/shared/faults/Berlin_Potsdamer_Platz_f0.49_s7_Input.txt");
}

// Every run gets the sweep's RunOptions whole, whatever field it is, with the
// job's own data file, kernel, faults list and output directory.
TEST(Sweep, EachJobRunsTheSweepsRunOptionsWithItsOwnFiles) {
  SweepOptions o;
  o.run.data_path = "/d/Berlin_Potsdamer_Platz_Input.txt";
  o.run.truth_path = "/d/truth.txt";
  o.run.kernel = "not-used";
  o.run.faults_path = "/d/not-used_faults.txt";
  o.run.output_dir = "/d/not-used";
  o.run.lag = 7.5;
  o.run.problem = "gnss-cv";
  o.run.solver = "batch";
  o.run.nav_path = "/d/brdc.16n";
  o.run.max_epochs = 33;
  o.run.strict_reader = true;
  o.run.iterations = 4;
  o.run.relinearize_horizon = 2.5;
  o.run.lock_in_guard = false;
  o.run.guard_fix_distance_m = 75.0;
  o.run.nlos_aware_initial_fix = false;
  o.run.start_window_s = 3.0;
  o.run.skew_adaptation = false;
  o.run.restart_after_failed_epochs = 0;
  o.run.keep_outcomes = true;
  o.kernels = {"huber:k=2"};
  o.fault_levels = {0.0, 0.3};
  o.out_dir = "out";
  const auto jobs = planSweepJobs(o);
  ASSERT_EQ(jobs.size(), 2u);
  for (const SweepJob& job : jobs) {
    SCOPED_TRACE(job.run_dir);
    const RunOptions r = jobRunOptions(job, o);
    EXPECT_EQ(r.data_path, job.data_path);
    EXPECT_EQ(r.kernel, "huber:k=2");
    EXPECT_EQ(r.output_dir, job.run_dir);
    EXPECT_EQ(r.faults_path, job.level == 0.0 ? std::nullopt : std::optional<std::string>(job.faults_path));
    EXPECT_EQ(r.truth_path, o.run.truth_path);
    EXPECT_EQ(r.lag, 7.5);
    EXPECT_EQ(r.problem, "gnss-cv");
    EXPECT_EQ(r.solver, "batch");
    EXPECT_EQ(r.nav_path, o.run.nav_path);
    EXPECT_EQ(r.max_epochs, 33);
    EXPECT_TRUE(r.strict_reader);
    EXPECT_EQ(r.iterations, 4);
    EXPECT_EQ(r.relinearize_horizon, 2.5);
    EXPECT_FALSE(r.lock_in_guard);
    EXPECT_EQ(r.guard_fix_distance_m, 75.0);
    EXPECT_FALSE(r.nlos_aware_initial_fix);
    EXPECT_EQ(r.start_window_s, 3.0);
    EXPECT_FALSE(r.skew_adaptation);
    EXPECT_EQ(r.restart_after_failed_epochs, 0);
    EXPECT_TRUE(r.keep_outcomes);
  }
  EXPECT_EQ(jobs[1].data_path, "out/data/Berlin_Potsdamer_Platz_f0.30_s7_Input.txt");
}
