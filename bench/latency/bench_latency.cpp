// bench_latency: per-epoch latency of `fixlag run` (eval::run, the same
// latency_us) on the bundled drive and on simulated 10 Hz drives with BeiDou,
// for every kernel of the default registry, several lags and fault levels:
// p50, p90, p99, p99.9 and max, the work per update (cliques re-eliminated,
// factors relinearized), peak resident memory and the filtered accuracy.
// Optional: --json, a gnuplot plot of p99 against lag per kernel, and
// --per-minute (p99 and resident memory for every minute of a drive, for the
// one-hour drift check). Usage: bench_latency --help; docs/benchmarks.md.
//
// Peak resident memory: every configuration (and every repeat) runs in a
// child process, this program started again with --child-out. The child
// reads its own VmHWM from /proc/self/status after the run: a fresh process
// has a fresh high-water mark, so the figure is that configuration's peak
// (the program's baseline included, given separately), untouched by what
// earlier runs left in the allocator. (wait4's ru_maxrss is not used: Linux
// carries the parent's high-water mark into a child's at exec, and resetting
// VmHWM in one process through /proc/self/clear_refs would still count pages
// that earlier runs freed but malloc kept.) The children also give each run
// a fresh heap, so one configuration's timings do not depend on the order.
#include <malloc.h>
#include <sched.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "fixlag/common/realtime_memory.hpp"
#include "fixlag/eval/fault_injection.hpp"
#include "fixlag/eval/run.hpp"
#include "fixlag/io/summary_writer.hpp"
#include "fixlag/plugins/plugin_loader.hpp"
#include "process.hpp"

namespace fs = std::filesystem;
using namespace fixlag;

namespace {

const double kNaN = std::numeric_limits<double>::quiet_NaN();

// ---------------------------------------------------------------- options

struct Options {
  std::string data = FIXLAG_REPO_DATA_DIR "/Berlin_Potsdamer_Platz_Input.txt";
  std::vector<std::string> problems = {"gnss-cv", "gnss-odo"};
  std::vector<std::string> kernels;  // empty: every name of the default registry
  std::vector<double> lags = {1, 5, 10, 30, 60, 120};
  std::vector<std::string> drives = {"berlin", "sim"};
  std::vector<double> faults = {0.0, 0.3};
  double fault_sigma = eval::FaultOptions{}.sigma_m;
  std::uint64_t fault_seed = eval::FaultOptions{}.seed;
  double duration = 300;  // s, simulated drives
  std::string scenario = "deep-urban";
  int sim_seed = 7;
  std::string simulator;
  std::string work_dir = (fs::temp_directory_path() / "fixlag_bench_latency").string();
  double relinearize_horizon = eval::RunOptions{}.relinearize_horizon;
  double iteration_horizon = eval::RunOptions{}.iteration_horizon;
  int repeats = 1;
  bool quick = false;
  bool per_minute = false;
  int prefault_mb = 256;  // the real-time memory set-up of each run's process (0: none)
  bool fifo = false;
  std::string json_path;
  std::string plot_dir;
  // child mode: run one configuration and write its figures to this file
  std::string child_out;
  // --updates-dir: one CSV of every update's work per configuration and repeat
  std::string updates_dir;
  std::string updates_csv;  // child mode: that CSV
  std::string truth;
  std::string commit;  // recorded as is (for a tree exported without .git); default: read from .git
};

const char* kUsage =
    "usage: bench_latency [options]\n"
    "  --data FILE            bundled drive (default: data/Berlin_Potsdamer_Platz_Input.txt)\n"
    "  --drives LIST          berlin,sim,file (default berlin,sim; file: --data under its own name)\n"
    "  --problems LIST        gnss-cv,gnss-odo,gnss-imu (gnss-odo only on drives with odometry,\n"
    "                         gnss-imu only on drives with imu lines); the problems of one kernel and lag\n"
    "                         run one after the other, and gnss-imu's p50/p99 are also given as a\n"
    "                         ratio to gnss-cv's on the same drive (the issue's target: p99 <= 1.5x)\n"
    "  --kernels LIST         default: every kernel of the default registry\n"
    "  --lags LIST            s (default 1,5,10,30,60,120)\n"
    "  --faults LIST          fault fractions f (default 0,0.3; sigma 50 m, seed 7)\n"
    "  --fault-sigma M, --fault-seed N\n"
    "  --simulator PATH       gnss_ins_sim (else $FIXLAG_GNSS_INS_SIM, else the CMake cache\n"
    "                         variable FIXLAG_GNSS_INS_SIM); without one the sim drives are skipped\n"
    "  --duration S           simulated drive length (default 300)\n"
    "  --scenario NAME        open-sky|suburban|deep-urban (default deep-urban), always with --bds\n"
    "  --sim-seed N           simulator seed (default 7)\n"
    "  --work-dir DIR         simulated drives (cached) and faulted copies (default $TMPDIR/fixlag_bench_latency)\n"
    "  --relinearize-horizon S  as fixlag run (default 10)\n"
    "  --iteration-horizon S    as fixlag run (default: fixlag run's)\n"
    "  --repeats N            N runs per configuration, every figure the median of the N\n"
    "  --quick                l2,cauchy,switch; lags 1,10,60; clean; 60 s sim drive (unless given)\n"
    "  --per-minute           also p99 and resident memory per minute of drive\n"
    "  --prefault-mb N        before the run, set malloc up as a real-time program does and touch N MB of\n"
    "                         heap (fixlag/common/realtime_memory.hpp; default 256, 0: off): without it the\n"
    "                         worst updates while a long window fills are first-touch page faults\n"
    "  --updates-dir DIR      write DIR/<drive>_<problem>_<kernel>_lag<s>_f<f>_r<repeat>.csv: every epoch's\n"
    "                         latency, stage times and work (cliques, factors, weights), to find what sets p99\n"
    "  --fifo                 run the configurations under SCHED_FIFO priority 1 (needs CAP_SYS_NICE), so\n"
    "                         that other jobs of a shared machine do not preempt the timed updates\n"
    "  --json FILE            everything printed, as JSON\n"
    "  --plot DIR             gnuplot script, data and PNG of p99 against lag per kernel\n"
    "  --commit ID            the commit to record (default: read from the source tree's .git)\n";

std::vector<std::string> splitList(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string item; std::getline(ss, item, ',');)
    if (!item.empty()) out.push_back(item);
  return out;
}

Result<double> toNumber(const std::string& flag, const std::string& text) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0' || !std::isfinite(v))
    return Status::invalidArgument(flag + " takes a number; got '" + text + "'");
  return v;
}

Result<std::vector<double>> toNumbers(const std::string& flag, const std::string& text) {
  std::vector<double> out;
  for (const auto& item : splitList(text)) {
    const auto v = toNumber(flag, item);
    if (!v) return v.status();
    out.push_back(*v);
  }
  if (out.empty()) return Status::invalidArgument(flag + " takes a comma-separated list; got '" + text + "'");
  return out;
}

Result<Options> parseOptions(int argc, char** argv) {
  Options o;
  bool kernels_given = false, lags_given = false, faults_given = false, duration_given = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> Result<std::string> {
      if (i + 1 >= argc) return Status::invalidArgument(a + " needs a value");
      return std::string(argv[++i]);
    };
    auto number = [&]() -> Result<double> {
      const auto v = value();
      if (!v) return v.status();
      return toNumber(a, *v);
    };
    auto list = [&]() -> Result<std::vector<std::string>> {
      const auto v = value();
      if (!v) return v.status();
      auto l = splitList(*v);
      if (l.empty()) return Status::invalidArgument(a + " takes a comma-separated list; got '" + *v + "'");
      return l;
    };
    if (a == "--help" || a == "-h") {
      std::fputs(kUsage, stdout);
      std::exit(0);
    } else if (a == "--quick") {
      o.quick = true;
    } else if (a == "--per-minute") {
      o.per_minute = true;
    } else if (a == "--fifo") {
      o.fifo = true;
    } else if (a == "--data" || a == "--simulator" || a == "--scenario" || a == "--work-dir" || a == "--json" ||
               a == "--plot" || a == "--child-out" || a == "--truth" || a == "--commit" ||
               a == "--updates-dir" || a == "--updates-csv") {
      const auto v = value();
      if (!v) return v.status();
      std::string& target = a == "--data"        ? o.data
                            : a == "--simulator" ? o.simulator
                            : a == "--scenario"  ? o.scenario
                            : a == "--work-dir"  ? o.work_dir
                            : a == "--json"      ? o.json_path
                            : a == "--plot"      ? o.plot_dir
                            : a == "--truth"     ? o.truth
                            : a == "--commit"    ? o.commit
                            : a == "--updates-dir" ? o.updates_dir
                            : a == "--updates-csv" ? o.updates_csv
                                                 : o.child_out;
      target = *v;
    } else if (a == "--drives" || a == "--problems" || a == "--kernels") {
      const auto l = list();
      if (!l) return l.status();
      (a == "--drives" ? o.drives : a == "--problems" ? o.problems : o.kernels) = *l;
      kernels_given |= a == "--kernels";
    } else if (a == "--lags" || a == "--faults") {
      const auto v = value();
      if (!v) return v.status();
      const auto l = toNumbers(a, *v);
      if (!l) return l.status();
      (a == "--lags" ? o.lags : o.faults) = *l;
      lags_given |= a == "--lags";
      faults_given |= a == "--faults";
    } else if (a == "--duration" || a == "--relinearize-horizon" || a == "--iteration-horizon" || a == "--fault-sigma" || a == "--fault-seed" ||
               a == "--sim-seed" || a == "--repeats" || a == "--prefault-mb") {
      const auto v = number();
      if (!v) return v.status();
      if (a == "--duration") o.duration = *v, duration_given = true;
      else if (a == "--relinearize-horizon") o.relinearize_horizon = *v;
      else if (a == "--iteration-horizon") o.iteration_horizon = *v;
      else if (a == "--fault-sigma") o.fault_sigma = *v;
      else if (a == "--fault-seed") o.fault_seed = static_cast<std::uint64_t>(*v);
      else if (a == "--sim-seed") o.sim_seed = static_cast<int>(*v);
      else if (a == "--prefault-mb") o.prefault_mb = static_cast<int>(*v);
      else o.repeats = static_cast<int>(*v);
    } else {
      return Status::invalidArgument("unknown option '" + a + "' (--help lists them)");
    }
  }
  if (o.quick) {
    if (!kernels_given) o.kernels = {"l2", "cauchy", "switch"};
    if (!lags_given) o.lags = {1, 10, 60};
    if (!faults_given) o.faults = {0.0};
    if (!duration_given) o.duration = 60;
  }
  if (o.repeats < 1) return Status::invalidArgument("--repeats must be >= 1; got " + std::to_string(o.repeats));
  if (o.duration <= 0) return Status::invalidArgument("--duration must be > 0");
  if (o.prefault_mb < 0 || o.prefault_mb > 65536)
    return Status::invalidArgument("--prefault-mb must be in [0, 65536]; got " + std::to_string(o.prefault_mb));
  for (double l : o.lags)
    if (l <= 0) return Status::invalidArgument("every lag must be > 0; got " + std::to_string(l));
  for (const auto& d : o.drives)
    if (d != "berlin" && d != "sim" && d != "file")
      return Status::invalidArgument("--drives takes berlin, sim and/or file; got '" + d + "'");
  for (const auto& p : o.problems)
    if (p != "gnss-cv" && p != "gnss-odo" && p != "gnss-imu")
      return Status::invalidArgument("--problems takes gnss-cv, gnss-odo and/or gnss-imu; got '" + p + "'");
  for (double f : o.faults) {
    eval::FaultOptions fo;
    fo.fraction = f;
    fo.sigma_m = o.fault_sigma;
    if (Status s = eval::checkFaultOptions(fo); !s) return s;
  }
  return o;
}

// ---------------------------------------------------------------- figures

// One configuration's figures. All doubles, so that they are written,
// read back from a child, taken the median of over repeats and put into JSON
// by one table (kFields).
struct Figures {
  double epochs_read = 0, epochs_solved = 0, ranges_per_epoch = 0;
  double p50 = kNaN, p90 = kNaN, p99 = kNaN, p999 = kNaN, max = kNaN;  // µs, solved epochs
  double cliques_p50 = kNaN, cliques_p99 = kNaN;                      // cliques re-eliminated per update
  double summed_p50 = kNaN;  // of those, cliques that summed their factors anew (no cached sum)
  double factors_p50 = kNaN, factors_p99 = kNaN;                      // factors relinearized per update
  double backsub_p50 = kNaN, backsub_p99 = kNaN;                      // cliques back-substituted per update
  double rss_peak_mb = kNaN, rss_base_mb = kNaN;  // VmHWM after the run / before it (registry loaded)
  double err2d_median = kNaN, err3d_median = kNaN;  // filtered, m
  double wall_s = kNaN;                             // the whole eval::run
};

struct Field {
  const char* name;
  double Figures::*member;
};
const Field kFields[] = {
    {"epochs_read", &Figures::epochs_read},   {"epochs_solved", &Figures::epochs_solved},
    {"ranges_per_epoch", &Figures::ranges_per_epoch},
    {"p50_us", &Figures::p50},                {"p90_us", &Figures::p90},
    {"p99_us", &Figures::p99},                {"p999_us", &Figures::p999},
    {"max_us", &Figures::max},                {"cliques_reeliminated_p50", &Figures::cliques_p50},
    {"cliques_reeliminated_p99", &Figures::cliques_p99}, {"cliques_summed_p50", &Figures::summed_p50}, {"factors_relinearized_p50", &Figures::factors_p50},
    {"factors_relinearized_p99", &Figures::factors_p99}, {"cliques_backsubstituted_p50", &Figures::backsub_p50},
    {"cliques_backsubstituted_p99", &Figures::backsub_p99}, {"peak_rss_mb", &Figures::rss_peak_mb},
    {"baseline_rss_mb", &Figures::rss_base_mb}, {"err2d_median_m", &Figures::err2d_median},
    {"err3d_median_m", &Figures::err3d_median}, {"run_wall_s", &Figures::wall_s},
};

// One minute of drive (--per-minute).
struct Minute {
  double index = 0, t_start = 0, epochs = 0;
  double p50 = kNaN, p99 = kNaN, max = kNaN;  // µs, solved epochs of the minute
  double rss_mb = kNaN;                       // largest VmRSS sampled in the minute
  double heap_mb = kNaN;                      // largest heap in use (mallinfo2) sampled in the minute
};

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return kNaN;
  std::sort(v.begin(), v.end());
  return io::quantileSorted(v, q);
}

// kB of a "Name:   123 kB" line of /proc/self/status, NaN if missing.
double statusKb(const char* name) {
  std::ifstream in("/proc/self/status");
  const std::string key = std::string(name) + ":";
  for (std::string line; std::getline(in, line);)
    if (line.rfind(key, 0) == 0) return std::strtod(line.c_str() + key.size(), nullptr);
  return kNaN;
}

// Resident set now, kB: /proc/self/statm (one short line, cheaper than status).
double residentKb() {
  std::FILE* f = std::fopen("/proc/self/statm", "r");
  if (!f) return kNaN;
  long size = 0, resident = 0;
  const int n = std::fscanf(f, "%ld %ld", &size, &resident);
  std::fclose(f);
  return n == 2 ? double(resident) * double(sysconf(_SC_PAGESIZE)) / 1024.0 : kNaN;
}

// Bytes the program holds in malloc'd blocks now (mallinfo2: arena blocks in
// use plus mmap'd ones), MB: what resident memory would be without the
// allocator's free lists and fragmentation.
double heapInUseMb() {
  const struct mallinfo2 mi = mallinfo2();
  return double(mi.uordblks + mi.hblkhd) / (1024.0 * 1024.0);
}

// The figures of a run: its streamed statistics (RunResult::statistics)
// and, from each epoch's record as the run hands it on, the work per update,
// in memory that does not grow with the drive (this process's resident
// memory is what --per-minute measures).
class FigureStream {
 public:
  void epoch(const eval::EpochRecord& e) {
    ++records_;
    if (!e.solved) return;
    cliques_.add(e.cliques_reeliminated);
    summed_.add(e.cliques_summed);
    factors_.add(e.factors_relinearized);
    backsub_.add(e.cliques_backsubstituted);
  }
  Figures figures(const eval::RunResult& r) const {
    Figures f;
    const eval::StreamingQuantiles& lat = r.statistics.latency_us;
    f.epochs_read = double(records_);
    f.epochs_solved = double(lat.count());
    f.ranges_per_epoch = records_ ? double(r.statistics.pseudoranges_read) / double(records_) : kNaN;
    f.p50 = lat.quantile(0.5);
    f.p90 = lat.quantile(0.9);
    f.p99 = lat.quantile(0.99);
    f.p999 = lat.quantile(0.999);
    f.max = lat.max();
    f.cliques_p50 = cliques_.quantile(0.5);
    f.cliques_p99 = cliques_.quantile(0.99);
    f.summed_p50 = summed_.quantile(0.5);
    f.factors_p50 = factors_.quantile(0.5);
    f.factors_p99 = factors_.quantile(0.99);
    f.backsub_p50 = backsub_.quantile(0.5);
    f.backsub_p99 = backsub_.quantile(0.99);
    if (r.filtered_errors.horizontal) f.err2d_median = r.filtered_errors.horizontal->median;
    if (r.filtered_errors.spatial) f.err3d_median = r.filtered_errors.spatial->median;
    return f;
  }

 private:
  long records_ = 0;
  eval::StreamingQuantiles cliques_, summed_, factors_, backsub_;
};

// --per-minute: minute m holds the epochs with t in [t0 + 60 m, t0 + 60 (m + 1)),
// t0 the first epoch's time. Each record comes as the run hands it on (once
// its state left the window); every 10th one (1 s at 10 Hz) samples VmRSS
// into its minute. Only the current minute's latencies are held.
class MinuteStream {
 public:
  MinuteStream() { latencies_.reserve(1 << 13); }
  void epoch(const eval::EpochRecord& e) {
    if (minutes_.empty()) {
      t0_ = e.time;
      open(0);
    }
    const auto m = static_cast<std::size_t>(std::max(0.0, std::floor((e.time - t0_) / 60.0)));
    while (m > minutes_.size() - 1) {
      close();
      open(minutes_.size());
    }
    Minute& cur = minutes_.back();
    cur.epochs += 1;
    if (e.solved) latencies_.push_back(e.latency_us);
    if (++records_ % 10 == 0) {
      const double mb = residentKb() / 1024.0;
      if (std::isnan(cur.rss_mb) || mb > cur.rss_mb) cur.rss_mb = mb;
      const double heap = heapInUseMb();
      if (std::isnan(cur.heap_mb) || heap > cur.heap_mb) cur.heap_mb = heap;
    }
  }
  std::vector<Minute> finish() {
    if (!minutes_.empty()) close();
    return minutes_;
  }

 private:
  void open(std::size_t index) {
    Minute& m = minutes_.emplace_back();
    m.index = double(index);
    m.t_start = t0_ + 60.0 * double(index);
    latencies_.clear();
  }
  void close() {
    Minute& m = minutes_.back();
    m.p50 = quantile(latencies_, 0.5);
    m.p99 = quantile(latencies_, 0.99);
    m.max = quantile(latencies_, 1.0);
  }
  double t0_ = 0;
  long records_ = 0;
  std::vector<double> latencies_;
  std::vector<Minute> minutes_;
};

// The drift check of the one-hour drive: the first minute that starts once
// the window is full (t0 + lag) against the last complete minute.
struct Drift {
  int first = -1, last = -1;
  double p99_ratio = kNaN, rss_ratio = kNaN, heap_ratio = kNaN;
};
Drift driftOf(const std::vector<Minute>& minutes, double lag) {
  Drift d;
  d.first = static_cast<int>(std::ceil(lag / 60.0 - 1e-9));
  d.last = static_cast<int>(minutes.size()) - 1;
  // a last minute with less than 90 % of the first one's epochs is cut short by the end of the drive
  if (d.first >= 0 && d.last > d.first && minutes[std::size_t(d.last)].epochs < 0.9 * minutes[std::size_t(d.first)].epochs)
    --d.last;
  if (d.first >= d.last) return Drift{};
  const Minute& a = minutes[std::size_t(d.first)];
  const Minute& b = minutes[std::size_t(d.last)];
  d.p99_ratio = b.p99 / a.p99;
  d.rss_ratio = b.rss_mb / a.rss_mb;
  d.heap_ratio = b.heap_mb / a.heap_mb;
  return d;
}

// ------------------------------------------------------ child: one configuration

int childMain(const Options& o) {
  if (o.prefault_mb > 0) {
    RealTimeMemoryOptions rt;
    rt.prefault_bytes = std::size_t(o.prefault_mb) << 20;
    if (const Status st = prepareRealTimeMemory(rt); !st.ok())
      std::fprintf(stderr, "warning: --prefault-mb: %s\n", st.message().c_str());
  }
  DefaultKernelRegistry loaded = makeDefaultKernelRegistry();
  for (const auto& e : loaded.errors) std::fprintf(stderr, "warning: %s\n", e.c_str());
  eval::RunOptions ro;
  ro.data_path = o.data;
  if (!o.truth.empty()) ro.truth_path = o.truth;
  ro.problem = o.problems.at(0);
  ro.kernel = o.kernels.at(0);
  ro.lag = o.lags.at(0);
  ro.relinearize_horizon = o.relinearize_horizon;
  ro.iteration_horizon = o.iteration_horizon;
  FigureStream figures;
  MinuteStream minutes;
  // Under a real-time policy (--fifo) the kernel throttles a task that runs
  // longer than sched_rt_runtime_us (0.95 s) of every second, for the rest
  // of the second: a 50 ms stall inside some update. The run pauses 5 ms
  // after every 50 ms instead, between epochs (outside the timed update),
  // which keeps it under the limit; a real receiver idles between epochs too.
  const int policy = sched_getscheduler(0);
  const bool realtime = policy == SCHED_FIFO || policy == SCHED_RR;
  auto last_pause = std::chrono::steady_clock::now();
  const bool per_minute = o.per_minute;
  eval::ProgressCallback progress = [&, realtime](long) {
    if (realtime) {
      const auto now = std::chrono::steady_clock::now();
      if (now - last_pause > std::chrono::milliseconds(50)) {
        const timespec pause{0, 5'000'000};
        nanosleep(&pause, nullptr);
        last_pause = std::chrono::steady_clock::now();
      }
    }
  };
  const double base_kb = statusKb("VmHWM");
  const auto start = std::chrono::steady_clock::now();
  // Outside the timed update; reading statm costs a few µs.
  std::ofstream updates;
  if (!o.updates_csv.empty()) {
    updates.open(o.updates_csv);
    updates << "time,solved,latency_us,update_us,linearize_us,eliminate_us,backsubstitute_us,marginalize_us,"
               "cliques_reeliminated,cliques_summed,cliques_backsubstituted,factors_relinearized,"
               "factors_reweighted,variables_relinearized,weights_checked\n";
  }
  const eval::EpochCallback on_epoch = [&](const eval::EpochRecord& e) {
    figures.epoch(e);
    if (per_minute) minutes.epoch(e);
    if (updates.is_open())
      updates << e.time << ',' << int(e.solved) << ',' << e.latency_us << ',' << e.update_us << ',' << e.linearize_us
              << ',' << e.eliminate_us << ',' << e.backsubstitute_us << ',' << e.marginalize_us << ','
              << e.cliques_reeliminated << ',' << e.cliques_summed << ',' << e.cliques_backsubstituted << ','
              << e.factors_relinearized << ',' << e.factors_reweighted << ',' << e.variables_relinearized << ','
              << e.weights_checked << '\n';
  };
  const eval::RunResult r = eval::run(ro, loaded.registry, progress, on_epoch);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const double peak_kb = statusKb("VmHWM");
  std::ofstream out(o.child_out);
  if (!r.ok) {
    out << "error " << r.error << "\n";
    return 2;
  }
  Figures f = figures.figures(r);
  f.rss_peak_mb = peak_kb / 1024.0;
  f.rss_base_mb = base_kb / 1024.0;
  f.wall_s = wall;
  char buf[64];
  for (const auto& field : kFields) {
    std::snprintf(buf, sizeof buf, "%.17g", f.*field.member);
    out << "figure " << field.name << " " << buf << "\n";
  }
  if (o.per_minute)
    for (const auto& m : minutes.finish()) {
      out << "minute";
      for (double v : {m.index, m.t_start, m.epochs, m.p50, m.p99, m.max, m.rss_mb, m.heap_mb}) {
        std::snprintf(buf, sizeof buf, " %.17g", v);
        out << buf;
      }
      out << "\n";
    }
  out << "end\n";
  return out ? 0 : 3;
}

struct ChildResult {
  Figures figures;
  std::vector<Minute> minutes;
};

Result<ChildResult> readChildOutput(const std::string& path) {
  std::ifstream in(path);
  if (!in) return Status::ioError("no output from the child run (" + path + ")");
  ChildResult c;
  bool complete = false;
  for (std::string line; std::getline(in, line);) {
    std::istringstream ls(line);
    std::string tag;
    ls >> tag;
    if (tag == "error") return Status::internal(line.substr(6));
    if (tag == "end") complete = true;
    if (tag == "figure") {
      std::string name, v;
      ls >> name >> v;
      for (const auto& field : kFields)
        if (name == field.name) c.figures.*field.member = std::strtod(v.c_str(), nullptr);
    } else if (tag == "minute") {
      Minute m;
      std::string v[8];
      for (auto& s : v) ls >> s;
      double* dst[] = {&m.index, &m.t_start, &m.epochs, &m.p50, &m.p99, &m.max, &m.rss_mb, &m.heap_mb};
      for (int k = 0; k < 8; ++k) *dst[k] = std::strtod(v[k].c_str(), nullptr);
      c.minutes.push_back(m);
    }
  }
  if (!complete) return Status::parseError(path + ": the child run's output is incomplete");
  return c;
}

// ---------------------------------------------------------------- parent

struct Drive {
  std::string label;  // berlin, sim-deep-urban-s7-300s
  std::string data, truth;
};

struct Row {
  std::string problem, drive, data, truth;
  double fault = 0;
  std::string kernel;
  double lag = 0;
  Figures figures;            // medians over the repeats
  std::vector<Minute> minutes;  // first repeat's
  std::string error;
};

std::string selfPath() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string() : p.string();
}

std::string readFirstLine(const fs::path& p) {
  std::ifstream in(p);
  std::string line;
  std::getline(in, line);
  while (!line.empty() && (line.back() == '\n' || line.back() == '\r' || line.back() == ' ')) line.pop_back();
  return line;
}

// The commit of the source tree, read from .git without running git
// (HEAD, the ref it names, or packed-refs); "unknown" without a repository.
std::string gitCommit(const fs::path& source) {
  fs::path git = source / ".git";
  std::error_code ec;
  if (fs::is_regular_file(git, ec)) {  // a worktree: "gitdir: <path>"
    const std::string l = readFirstLine(git);
    if (l.rfind("gitdir: ", 0) != 0) return "unknown";
    git = fs::path(l.substr(8));
    if (git.is_relative()) git = source / git;
  }
  const std::string head = readFirstLine(git / "HEAD");
  if (head.rfind("ref: ", 0) != 0) return head.empty() ? "unknown" : head;
  const std::string ref = head.substr(5);
  std::vector<fs::path> dirs = {git};
  const std::string common = readFirstLine(git / "commondir");
  if (!common.empty()) dirs.push_back(fs::path(common).is_relative() ? git / common : fs::path(common));
  for (const auto& d : dirs) {
    const std::string h = readFirstLine(d / ref);
    if (!h.empty()) return h;
    std::ifstream packed(d / "packed-refs");
    for (std::string line; std::getline(packed, line);)
      if (line.size() > 41 && line.compare(41, std::string::npos, ref) == 0) return line.substr(0, 40);
  }
  return "unknown";
}

std::string utcNow() {
  const std::time_t t = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M:%S UTC", std::gmtime(&t));
  return buf;
}

// /proc/loadavg's first three fields (the machine is shared: a busy one shows in p99 and max).
std::string loadAverage() {
  std::string l = readFirstLine("/proc/loadavg");
  std::istringstream in(l);
  std::string a, b, c;
  in >> a >> b >> c;
  return a + " " + b + " " + c;
}

std::string fmt(double v, const char* f = "%.1f") {
  if (std::isnan(v)) return "-";
  char buf[32];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

// The simulator: --simulator, $FIXLAG_GNSS_INS_SIM, the CMake cache variable.
std::string findSimulator(const Options& o) {
  if (!o.simulator.empty()) return o.simulator;
  if (const char* e = std::getenv("FIXLAG_GNSS_INS_SIM"); e && *e) return e;
  return FIXLAG_GNSS_INS_SIM;
}

// The simulated drive of the options, made with the simulator unless an
// earlier run left it (a `.done` marker is written after the simulator
// succeeds, so an interrupted run is not reused).
Result<Drive> simulatedDrive(const Options& o, const std::string& simulator) {
  char name[128];
  std::snprintf(name, sizeof name, "%s_s%d_d%g_bds", o.scenario.c_str(), o.sim_seed, o.duration);
  const fs::path dir = fs::path(o.work_dir) / "sim";
  const std::string prefix = (dir / name).string();
  Drive d;
  d.label = "sim-" + o.scenario + "-s" + std::to_string(o.sim_seed) + "-" + fmt(o.duration, "%g") + "s";
  d.data = prefix + "_Input.txt";
  d.truth = prefix + "_GT.txt";
  std::error_code ec;
  if (fs::exists(prefix + ".done", ec) && fs::exists(d.data, ec) && fs::exists(d.truth, ec)) return d;
  fs::create_directories(dir, ec);
  if (ec) return Status::ioError("cannot create " + dir.string() + ": " + ec.message());
  char seed[32], duration[32];
  std::snprintf(seed, sizeof seed, "%d", o.sim_seed);
  std::snprintf(duration, sizeof duration, "%g", o.duration);
  const std::vector<std::string> argv = {simulator, "--out-prefix", prefix, "--seed", seed, "--duration", duration,
                                         "--scenario", o.scenario, "--bds"};
  std::string cmd;
  for (const auto& a : argv) cmd += (cmd.empty() ? "" : " ") + a;
  std::fprintf(stderr, "making the simulated drive: %s\n", cmd.c_str());
  const auto rc = bench::runProcess(argv, prefix + "_sim.log");
  if (!rc) return rc.status();
  if (*rc != 0) return Status::internal(cmd + " exited with " + std::to_string(*rc) + " (log: " + prefix + "_sim.log)");
  std::ofstream(prefix + ".done") << cmd << "\n";
  return d;
}

// The data file of a drive at fault level f: the drive itself, or a faulted
// copy (eval::writeFaultedFile, fixed seed) in the work directory.
Result<std::string> faultedData(const Options& o, const Drive& d, double f) {
  if (f == 0) return d.data;
  eval::FaultOptions fo;
  fo.fraction = f;
  fo.sigma_m = o.fault_sigma;
  fo.seed = o.fault_seed;
  const fs::path dir = fs::path(o.work_dir) / "faulted";
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) return Status::ioError("cannot create " + dir.string() + ": " + ec.message());
  const std::string stem = eval::dataStem(d.data);
  const std::string input = (dir / eval::faultedInputName(stem, f, fo.seed)).string();
  const auto w = eval::writeFaultedFile(d.data, input, (dir / eval::faultListName(stem, f, fo.seed)).string(), fo);
  if (!w) return w.status();
  return input;
}

double median(std::vector<double> v) {
  std::erase_if(v, [](double x) { return std::isnan(x); });
  return quantile(std::move(v), 0.5);
}

// Runs one configuration `repeats` times, each in a child process.
Row runConfiguration(const Options& o, const std::string& self, const Row& key) {
  Row row = key;
  std::vector<ChildResult> runs;
  const std::string out_file = (fs::path(o.work_dir) / ("child_" + std::to_string(getpid()) + ".txt")).string();
  for (int rep = 0; rep < o.repeats; ++rep) {
    char lag[32];
    std::snprintf(lag, sizeof lag, "%.17g", key.lag);
    char horizon[32];
    std::snprintf(horizon, sizeof horizon, "%.17g", o.relinearize_horizon);
    char iteration_horizon[32];
    std::snprintf(iteration_horizon, sizeof iteration_horizon, "%.17g", o.iteration_horizon);
    std::vector<std::string> argv = {self,         "--child-out", out_file,   "--data", key.data,
                                     "--problems", key.problem,   "--kernels", key.kernel, "--lags",
                                     lag,          "--relinearize-horizon", horizon,
                                     "--iteration-horizon", iteration_horizon};
    if (!key.truth.empty()) argv.insert(argv.end(), {"--truth", key.truth});
    if (o.per_minute) argv.push_back("--per-minute");
    argv.insert(argv.end(), {"--prefault-mb", std::to_string(o.prefault_mb)});
    if (!o.updates_dir.empty()) {
      char name[256];
      std::snprintf(name, sizeof name, "%s_%s_%s_lag%g_f%g_r%d.csv", key.drive.c_str(), key.problem.c_str(),
                    key.kernel.c_str(), key.lag, key.fault, rep);
      argv.insert(argv.end(), {"--updates-csv", (fs::path(o.updates_dir) / name).string()});
    }
    std::error_code ec;
    fs::remove(out_file, ec);
    const auto rc = bench::runProcess(argv);
    const auto c = readChildOutput(out_file);
    if (!c) {
      row.error = c.status().message() + (rc ? "" : " (" + rc.status().message() + ")");
      return row;
    }
    runs.push_back(*c);
  }
  fs::remove(out_file);
  for (const auto& field : kFields) {
    std::vector<double> v;
    for (const auto& r : runs) v.push_back(r.figures.*field.member);
    row.figures.*field.member = median(v);
  }
  row.minutes = runs.front().minutes;
  return row;
}

void printHeader() {
  std::printf("%-8s %-24s %4s %-13s %5s %6s %5s %8s %8s %8s %8s %8s %5s %5s %5s %6s %6s %6s %7s %7s %7s\n", "problem",
              "drive", "f", "kernel", "lag", "epochs", "rng/e", "p50_us", "p90_us", "p99_us", "p99.9", "max_us", "cl50",
              "cl99", "sm50", "fr50", "fr99", "bs99", "rss_MB", "2d_med", "3d_med");
}

void printRow(const Row& r) {
  if (!r.error.empty()) {
    std::printf("%-8s %-24s %4.2f %-13s %5g  failed: %s\n", r.problem.c_str(), r.drive.c_str(), r.fault,
                r.kernel.c_str(), r.lag, r.error.c_str());
    return;
  }
  const Figures& f = r.figures;
  std::printf("%-8s %-24s %4.2f %-13s %5g %6.0f %5.1f %8s %8s %8s %8s %8s %5s %5s %5s %6s %6s %6s %7s %7s %7s\n",
              r.problem.c_str(), r.drive.c_str(), r.fault, r.kernel.c_str(), r.lag, f.epochs_solved,
              f.ranges_per_epoch, fmt(f.p50).c_str(), fmt(f.p90).c_str(), fmt(f.p99).c_str(), fmt(f.p999).c_str(),
              fmt(f.max).c_str(), fmt(f.cliques_p50, "%.0f").c_str(), fmt(f.cliques_p99, "%.0f").c_str(),
              fmt(f.summed_p50, "%.0f").c_str(), fmt(f.factors_p50, "%.0f").c_str(), fmt(f.factors_p99, "%.0f").c_str(),
              fmt(f.backsub_p99, "%.0f").c_str(), fmt(f.rss_peak_mb).c_str(),
              fmt(f.err2d_median, "%.2f").c_str(), fmt(f.err3d_median, "%.2f").c_str());
}

void printMinutes(const Row& r) {
  std::printf("  per minute (%s, %s, f=%.2f, %s, lag %g s):\n", r.problem.c_str(), r.drive.c_str(), r.fault,
              r.kernel.c_str(), r.lag);
  std::printf("  %6s %8s %6s %8s %8s %8s %8s %8s\n", "minute", "t0_s", "epochs", "p50_us", "p99_us", "max_us",
              "rss_MB", "heap_MB");
  for (const auto& m : r.minutes)
    std::printf("  %6.0f %8.1f %6.0f %8s %8s %8s %8s %8s\n", m.index, m.t_start, m.epochs, fmt(m.p50).c_str(),
                fmt(m.p99).c_str(), fmt(m.max).c_str(), fmt(m.rss_mb).c_str(), fmt(m.heap_mb).c_str());
  const Drift d = driftOf(r.minutes, r.lag);
  if (d.first < 0) {
    std::printf("  drift: the drive has no complete minute after the window fills\n");
    return;
  }
  auto within = [](double ratio) { return std::fabs(ratio - 1.0) <= 0.05 ? "within 5 %" : "NOT within 5 %"; };
  std::printf(
      "  drift: last minute (%d) / first minute after the window fills (%d): p99 %.3f (%s), RSS %.3f (%s), heap in "
      "use %.3f (%s)\n",
      d.last, d.first, d.p99_ratio, within(d.p99_ratio), d.rss_ratio, within(d.rss_ratio), d.heap_ratio,
      within(d.heap_ratio));
}

nlohmann::json toJson(double v) { return std::isnan(v) ? nlohmann::json(nullptr) : nlohmann::json(v); }

nlohmann::json rowJson(const Row& r) {
  nlohmann::json j = {{"problem", r.problem}, {"drive", r.drive},   {"data", r.data},
                      {"fault", r.fault},     {"kernel", r.kernel}, {"lag", r.lag}};
  if (!r.error.empty()) {
    j["error"] = r.error;
    return j;
  }
  for (const auto& field : kFields) j[field.name] = toJson(r.figures.*field.member);
  if (!r.minutes.empty()) {
    nlohmann::json ms = nlohmann::json::array();
    for (const auto& m : r.minutes)
      ms.push_back({{"minute", m.index}, {"t_start", m.t_start}, {"epochs", m.epochs}, {"p50_us", toJson(m.p50)},
                    {"p99_us", toJson(m.p99)}, {"max_us", toJson(m.max)}, {"rss_mb", toJson(m.rss_mb)},
                    {"heap_mb", toJson(m.heap_mb)}});
    j["minutes"] = ms;
    const Drift d = driftOf(r.minutes, r.lag);
    if (d.first >= 0)
      j["drift"] = {{"first_minute", d.first}, {"last_minute", d.last}, {"p99_ratio", toJson(d.p99_ratio)},
                    {"rss_ratio", toJson(d.rss_ratio)},
                    {"heap_ratio", toJson(d.heap_ratio)}};
  }
  return j;
}

// gnss-imu against gnss-cv on the same drive, fault level, kernel and lag.
struct Ratio {
  std::string drive, kernel;
  double fault = 0, lag = 0, p50 = kNaN, p99 = kNaN;
};

std::vector<Ratio> imuToCvRatios(const std::vector<Row>& rows) {
  std::vector<Ratio> out;
  for (const auto& imu : rows) {
    if (imu.problem != "gnss-imu" || !imu.error.empty()) continue;
    for (const auto& cv : rows)
      if (cv.problem == "gnss-cv" && cv.error.empty() && cv.drive == imu.drive && cv.fault == imu.fault &&
          cv.kernel == imu.kernel && cv.lag == imu.lag)
        out.push_back({imu.drive, imu.kernel, imu.fault, imu.lag, imu.figures.p50 / cv.figures.p50,
                       imu.figures.p99 / cv.figures.p99});
  }
  return out;
}

void printRatios(const std::vector<Ratio>& ratios) {
  if (ratios.empty()) return;
  std::printf("gnss-imu / gnss-cv (same drive, fault, kernel, lag; target p99 ratio <= 1.5):\n");
  std::printf("  %-24s %4s %-13s %5s %8s %8s\n", "drive", "f", "kernel", "lag", "p50", "p99");
  for (const auto& q : ratios)
    std::printf("  %-24s %4.2f %-13s %5g %8.2f %8.2f %s\n", q.drive.c_str(), q.fault, q.kernel.c_str(), q.lag, q.p50,
                q.p99, q.p99 <= 1.5 ? "met" : "NOT met");
}

std::string fileSafe(std::string s) {
  for (char& c : s)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '.')) c = '_';
  return s;
}

// One plot per problem, drive and fault level: p99 against lag, one line per kernel.
void writePlots(const Options& o, const std::vector<Row>& rows, const std::vector<std::string>& kernels,
                const std::string& commit, std::vector<std::string>& notes) {
  std::error_code ec;
  const fs::path dir = fs::absolute(o.plot_dir, ec);
  fs::create_directories(dir, ec);
  if (ec) {
    notes.push_back("cannot create the plot directory " + dir.string() + ": " + ec.message());
    return;
  }
  std::map<std::string, std::vector<const Row*>> groups;
  std::vector<std::string> order;
  for (const auto& r : rows) {
    if (!r.error.empty()) continue;
    char f[16];
    std::snprintf(f, sizeof f, "f%.2f", r.fault);
    const std::string key = r.problem + "_" + r.drive + "_" + f;
    if (!groups.count(key)) order.push_back(key);
    groups[key].push_back(&r);
  }
  for (const auto& key : order) {
    const auto& g = groups[key];
    std::vector<double> lags;
    std::vector<std::string> ks;
    for (const auto* r : g) {
      if (std::find(lags.begin(), lags.end(), r->lag) == lags.end()) lags.push_back(r->lag);
      if (std::find(ks.begin(), ks.end(), r->kernel) == ks.end()) ks.push_back(r->kernel);
    }
    std::sort(lags.begin(), lags.end());
    // kernels in the order of the run (the registry's)
    std::stable_sort(ks.begin(), ks.end(), [&](const std::string& a, const std::string& b) {
      return std::find(kernels.begin(), kernels.end(), a) < std::find(kernels.begin(), kernels.end(), b);
    });
    const std::string base = "p99_" + fileSafe(key);
    const fs::path dat = dir / (base + ".dat"), gp = dir / (base + ".gp"), png = dir / (base + ".png");
    std::ofstream d(dat);
    d << "# p99 per-epoch latency, us; commit " << commit << "\n# lag_s";
    for (const auto& k : ks) d << " " << k;
    d << "\n";
    for (double lag : lags) {
      d << lag;
      for (const auto& k : ks) {
        double v = kNaN;
        for (const auto* r : g)
          if (r->lag == lag && r->kernel == k) v = r->figures.p99;
        d << " " << (std::isnan(v) ? std::string("NaN") : fmt(v));
      }
      d << "\n";
    }
    std::ofstream s(gp);
    const Row& r0 = *g.front();
    s << "set terminal png size 960,640\n"
      << "set output '" << png.string() << "'\n"
      << "set title 'p99 latency per epoch vs lag: " << r0.problem << ", " << r0.drive << ", f = " << fmt(r0.fault, "%.2f")
      << " (commit " << commit.substr(0, 10) << ")'\n"
      << "set xlabel 'lag (s)'\nset ylabel 'p99 latency (us)'\nset logscale xy\nset grid\n"
      << "set key outside right\nset datafile missing 'NaN'\n"
      << "plot ";
    for (std::size_t i = 0; i < ks.size(); ++i)
      s << (i ? ", \\\n     " : "") << "'" << dat.string() << "' using 1:" << i + 2 << " with linespoints title '"
        << ks[i] << "'";
    s << "\n";
    s.close();
    d.close();
    const auto rc = bench::runProcess({"gnuplot", gp.string()});
    if (!rc) {
      notes.push_back("plot " + gp.string() + " written, not drawn: " + rc.status().message());
    } else if (*rc != 0) {
      notes.push_back("gnuplot " + gp.string() + " exited with " + std::to_string(*rc));
    } else {
      std::printf("plot: %s\n", png.string().c_str());
    }
  }
}

int parentMain(const Options& o, int argc, char** argv) {
  std::string command;
  for (int i = 0; i < argc; ++i) command += (i ? " " : "") + std::string(argv[i]);
  const std::string self = selfPath();
  if (self.empty()) {
    std::fprintf(stderr, "bench_latency: cannot find its own executable (/proc/self/exe)\n");
    return 2;
  }
  const std::string commit = o.commit.empty() ? gitCommit(FIXLAG_SOURCE_DIR) : o.commit;
  const std::string date = utcNow();
  std::vector<std::string> notes;
  DefaultKernelRegistry loaded = makeDefaultKernelRegistry();
  for (const auto& e : loaded.errors) notes.push_back("kernel registry: " + e);
  const std::vector<std::string> kernels = o.kernels.empty() ? loaded.registry.names() : o.kernels;
  std::error_code ec;
  fs::create_directories(o.work_dir, ec);
  if (ec) {
    std::fprintf(stderr, "bench_latency: cannot create %s: %s\n", o.work_dir.c_str(), ec.message().c_str());
    return 2;
  }
  if (!o.updates_dir.empty()) {
    fs::create_directories(o.updates_dir, ec);
    if (ec) {
      std::fprintf(stderr, "bench_latency: cannot create --updates-dir %s: %s\n", o.updates_dir.c_str(),
                   ec.message().c_str());
      return 2;
    }
  }

  std::vector<Drive> drives;
  std::string simulator;
  for (const auto& name : o.drives) {
    if (name == "berlin" || name == "file") {
      std::string label = name == "berlin" ? "berlin" : fs::path(o.data).stem().string();
      if (label.size() > 6 && label.compare(label.size() - 6, 6, "_Input") == 0) label.resize(label.size() - 6);
      drives.push_back({label, o.data, eval::defaultTruthPath(o.data).value_or("")});
      continue;
    }
    simulator = findSimulator(o);
    if (simulator.empty()) {
      notes.push_back("simulated drives skipped: no simulator (give --simulator PATH, set FIXLAG_GNSS_INS_SIM, or "
                      "configure with -DFIXLAG_GNSS_INS_SIM=PATH)");
      continue;
    }
    const auto d = simulatedDrive(o, simulator);
    if (!d) notes.push_back("simulated drive skipped: " + d.status().message());
    else drives.push_back(*d);
  }
  std::string scheduling = "SCHED_OTHER (normal)";
  if (o.fifo) {  // after the simulator ran: it would hold a core at real-time priority
    sched_param param{};
    param.sched_priority = 1;
    if (sched_setscheduler(0, SCHED_FIFO, &param) == 0)
      scheduling = "SCHED_FIFO 1 (--fifo; the children inherit it)";
    else
      notes.push_back(std::string("--fifo: cannot switch to SCHED_FIFO (") + std::strerror(errno) +
                      "); running with the normal policy");
  }
  for (const auto& n : notes) std::fprintf(stderr, "note: %s\n", n.c_str());

  std::printf("bench_latency  commit %s  %s\n", commit.c_str(), date.c_str());
  const std::string load_start = loadAverage();
  std::printf("command: %s\nload average at start: %s; scheduling: %s\n", command.c_str(), load_start.c_str(),
              scheduling.c_str());
  std::printf("relinearize horizon %g s, iteration horizon %g s, %d repeat(s) per configuration (figures: medians), faults sigma %g m seed "
              "%llu; latency = fixlag run's latency_us, solved epochs; cl/fr = cliques re-eliminated / factors "
              "relinearized per update (p50, p99), sm50 = cliques that summed their factors anew (p50; the rest reused their cached sum), bs99 = cliques back-substituted (p99); rss = peak resident "
              "set of the configuration's process (with --prefault-mb %d prefaulted: real-time memory set-up)\n",
              o.relinearize_horizon, o.iteration_horizon, o.repeats, o.fault_sigma, static_cast<unsigned long long>(o.fault_seed), o.prefault_mb);
  printHeader();
  std::fflush(stdout);

  std::vector<Row> rows;
  for (const auto& drive : drives) {
    for (double f : o.faults) {
      const auto data = faultedData(o, drive, f);
      if (!data) {
        notes.push_back(drive.label + " f=" + fmt(f, "%.2f") + " skipped: " + data.status().message());
        std::fprintf(stderr, "note: %s\n", notes.back().c_str());
        continue;
      }
      // What the drive supports: gnss-odo needs odom3 lines, gnss-imu imu lines.
      std::vector<std::string> problems;
      for (const auto& problem : o.problems) {
        eval::RunOptions probe;
        probe.data_path = *data;
        const bool usable = problem == "gnss-cv" || eval::resolveProblem(probe) == problem;
        if (usable) {
          problems.push_back(problem);
          continue;
        }
        const std::string n = problem + " skipped on " + drive.label + ": the drive has no " +
                              (problem == "gnss-odo" ? "odometry" : "imu lines");
        if (std::find(notes.begin(), notes.end(), n) == notes.end()) {
          notes.push_back(n);
          std::fprintf(stderr, "note: %s\n", n.c_str());
        }
      }
      // Problems innermost: the runs compared in a ratio are next to each
      // other in time, so a change in the machine's load hits both.
      for (const auto& kernel : kernels)
        for (double lag : o.lags)
          for (const auto& problem : problems) {
            Row key;
            key.problem = problem;
            key.drive = drive.label;
            key.data = *data;
            key.truth = drive.truth;
            key.fault = f;
            key.kernel = kernel;
            key.lag = lag;
            rows.push_back(runConfiguration(o, self, key));
            printRow(rows.back());
            if (o.per_minute && rows.back().error.empty()) printMinutes(rows.back());
            std::fflush(stdout);
          }
    }
  }
  const std::vector<Ratio> ratios = imuToCvRatios(rows);
  printRatios(ratios);
  if (!o.plot_dir.empty()) writePlots(o, rows, kernels, commit, notes);
  for (const auto& n : notes) std::printf("note: %s\n", n.c_str());
  const std::string load_end = loadAverage();
  std::printf("load average at end: %s\n", load_end.c_str());

  if (!o.json_path.empty()) {
    nlohmann::json j = {{"commit", commit},
                        {"date", date},
                        {"command", command},
                        {"relinearize_horizon", o.relinearize_horizon},
                        {"iteration_horizon", o.iteration_horizon},
                        {"prefault_mb", o.prefault_mb},
                        {"repeats", o.repeats},
                        {"fault_sigma_m", o.fault_sigma},
                        {"fault_seed", o.fault_seed},
                        {"simulator", simulator},
                        {"load_average_start", load_start},
                        {"scheduling", scheduling},
                        {"load_average_end", load_end},
                        {"notes", notes}};
    j["results"] = nlohmann::json::array();
    for (const auto& r : rows) j["results"].push_back(rowJson(r));
    j["imu_to_cv"] = nlohmann::json::array();
    for (const auto& q : ratios)
      j["imu_to_cv"].push_back({{"drive", q.drive},
                                {"fault", q.fault},
                                {"kernel", q.kernel},
                                {"lag", q.lag},
                                {"p50_ratio", toJson(q.p50)},
                                {"p99_ratio", toJson(q.p99)},
                                {"p99_within_1_5", q.p99 <= 1.5}});
    std::ofstream out(o.json_path);
    out << j.dump(2) << "\n";
    if (!out) {
      std::fprintf(stderr, "bench_latency: cannot write %s\n", o.json_path.c_str());
      return 1;
    }
  }
  for (const auto& r : rows)
    if (!r.error.empty()) return 1;
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const auto parsed = parseOptions(argc, argv);
  if (!parsed) {
    std::fprintf(stderr, "bench_latency: %s\n", parsed.status().message().c_str());
    return 2;
  }
  if (!parsed->child_out.empty()) return childMain(*parsed);
  return parentMain(*parsed, argc, argv);
}
