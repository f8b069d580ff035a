// Every set of ../shared/data/rinex straight from RINEX (fixlag run --obs's
// path, eval::run with RunOptions::rinex): the single-epoch fix and the
// smoother with each kernel (static stations processed as kinematic, each
// epoch a new state), 2D and 3D errors (median, RMSE, p95, max) and the
// share of observation epochs solved, next to RTKLIB's best single-point
// case of the same set and signals from its rtklib/summary.txt (the case
// with the smallest 3D median, whatever its availability). Prints a
// Markdown table (docs/gnss_frontend.md).
//   bench_rinex_sets [--sets berlin,geonet,arl1,zimm] [--kernels l2,huber,cauchy,skew,dcs] [--lag S]
//                    [--lag-epochs N] [--problem gnss-cv] [--mask DEG] [--cn0-mask DBHZ]
//                    [--cn0-weighting DBHZ] [--elevation-weighting on|off] [--wet-delay on|off|both]
//                    [--carrier-smoothing 600s] [--divergence-free on|off] [--estimate-p1c1 off|if|all] [--verbose]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include "fixlag/eval/run.hpp"
#include "fixlag/gnss/carrier_smoothing.hpp"
#include "fixlag/io/rinex_obs.hpp"
#include "fixlag/plugins/plugin_loader.hpp"

namespace {

using namespace fixlag;

const std::string kRinex = std::string(FIXLAG_SHARED_DIR) + "/data/rinex/";

struct SetCase {
  std::string set, label;  ///< set folder key, row label
  std::string obs;
  std::vector<std::string> nav;
  std::string sp3;
  bool ionosphere_free = false;
  std::string systems = "GR";
  std::string truth_file;                    ///< point3, or
  std::optional<std::array<double, 3>> ecef;  ///< a station's coordinates
  std::string rtklib_summary, rtklib_prefix, rtklib_signal;  ///< rows of summary.txt: prefix and "_l1_" / "_if_"
  bool is_static = true;
  bool dual_frequency = true;  ///< C1/P2 and both carriers (the P1-C1 estimation's input)
};

// A station's line of truth_ecef.txt: "NAME X Y Z # ...".
std::optional<std::array<double, 3>> stationTruth(const std::string& file, const std::string& name) {
  std::ifstream in(file);
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream ss(line);
    std::string n;
    std::array<double, 3> x{};
    if (ss >> n >> x[0] >> x[1] >> x[2] && n == name) return x;
  }
  return std::nullopt;
}

struct RtklibRow {
  std::string name;
  double avail = 0, h_median = 0, h_rmse = 0, h_p95 = 0, h_max = 0, s_median = 0, s_rmse = 0, s_p95 = 0, s_max = 0;
};

// The case with the smallest 3D median among the rows of `prefix` and `signal`.
std::optional<RtklibRow> bestRtklib(const std::string& file, const std::string& prefix, const std::string& signal) {
  std::ifstream in(file);
  std::string line;
  std::optional<RtklibRow> best;
  while (std::getline(in, line)) {
    std::istringstream ss(line);
    RtklibRow r;
    long n_sol = 0, n_cmp = 0;
    std::string bar;
    double h_mean = 0, s_mean = 0;
    if (!(ss >> r.name >> n_sol >> n_cmp >> r.avail >> bar >> r.h_median >> h_mean >> r.h_rmse >> r.h_p95 >> r.h_max >>
          bar >> r.s_median >> s_mean >> r.s_rmse >> r.s_p95 >> r.s_max))
      continue;
    if (r.name.rfind(prefix, 0) != 0 || r.name.find(signal) == std::string::npos) continue;
    if (!best || r.s_median < best->s_median) best = r;
  }
  return best;
}

std::vector<SetCase> allCases(const std::vector<std::string>& sets) {
  auto want = [&](const std::string& s) { return std::find(sets.begin(), sets.end(), s) != sets.end(); };
  std::vector<SetCase> cases;
  if (want("berlin")) {
    const std::string d = kRinex + "smartloc_berlin_potsdamer_platz/";
    SetCase c;
    c.set = "berlin";
    c.label = "Berlin, GPS+GLONASS L1";
    c.obs = d + "Berlin_Potsdamer_Platz.obs";
    c.nav = {d + "brdc1580.16n", d + "brdc1580.16g"};
    c.truth_file = d + "Berlin_Potsdamer_Platz_GT.txt";
    c.rtklib_summary = d + "rtklib/summary.txt";
    c.rtklib_prefix = "spp_";
    c.rtklib_signal = "_l1_";
    c.is_static = false;
    c.dual_frequency = false;
    cases.push_back(c);
  }
  if (want("geonet")) {
    const std::string d = kRinex + "geonet_0759_3040_20050402/";
    for (const std::string st : {"0759", "3040"})
      for (bool iff : {false, true}) {
        SetCase c;
        c.set = "geonet";
        c.label = "GEONET " + st + (iff ? ", GPS IF C1/P2" : ", GPS L1");
        c.obs = d + st + "0920.05o";
        c.nav = {d + st + "0920.05n"};
        c.systems = "G";
        c.ionosphere_free = iff;
        c.ecef = stationTruth(d + "truth_ecef.txt", st);
        c.rtklib_summary = d + "rtklib/summary.txt";
        c.rtklib_prefix = st + "_";
        c.rtklib_signal = iff ? "_if_" : "_l1_";
        cases.push_back(c);
      }
  }
  if (want("arl1")) {
    const std::string d = kRinex + "gpstk_arl1_20150719/";
    for (int v = 0; v < 3; ++v) {
      SetCase c;
      c.set = "arl1";
      c.label = v == 0 ? "ARL1 b, GPS L1" : v == 1 ? "ARL1 b, GPS IF" : "ARL1 b, GPS IF, SP3";
      c.obs = d + "arlm200b.15o";
      c.nav = {d + "arlm2000.15n"};
      if (v == 2) c.sp3 = d + "test_input_sp3_nav_2015_200.sp3";
      c.systems = "G";
      c.ionosphere_free = v > 0;
      c.ecef = stationTruth(d + "truth_ecef.txt", "ARL1");
      c.rtklib_summary = d + "rtklib/summary.txt";
      c.rtklib_prefix = "b_";
      c.rtklib_signal = v == 0 ? "_l1_" : v == 1 ? "_if_el1" : "_sp3";
      cases.push_back(c);
    }
  }
  if (want("zimm")) {
    const std::string d = kRinex + "igs_zimm_20210101/";
    for (bool iff : {false, true}) {
      SetCase c;
      c.set = "zimm";
      c.label = iff ? "ZIMM 24 h, GPS IF C1/P2" : "ZIMM 24 h, GPS L1";
      c.obs = d + "zimm0010.21o";
      c.nav = {d + "brdc0010.21n"};
      c.systems = "G";
      c.ionosphere_free = iff;
      c.ecef = stationTruth(d + "truth_ecef.txt", "ZIMM");
      c.rtklib_summary = d + "rtklib/summary.txt";
      c.rtklib_prefix = "";
      c.rtklib_signal = iff ? "_if_" : "_l1_";
      cases.push_back(c);
    }
  }
  return cases;
}

struct Figures {
  io::ErrorStats h, s;
  double solved = 0;  ///< share of observation epochs solved
  bool ok = false;
  std::string error;
};

struct Settings {
  /// The window: at least this, s, and at least `lag_epochs` observation intervals.
  double lag = 10;
  int lag_epochs = 10;
  std::string problem = "gnss-cv";
  double mask_deg = 10;
  double cn0_mask = 0;
  bool elevation_weighting = false;
  double cn0_reference = 40;
  /// Smoother rows without the wet-delay state, with it, or both (static sets only for "both").
  std::string wet_delay = "both";
  double carrier_smoothing_s = 0;  ///< Hatch window, s; 0: off
  bool divergence_free = false;
  /// P1-C1 estimated from the file (dual-frequency sets): "off", "if" (the
  /// ionosphere-free rows only) or "all" (the L1 rows of those sets too).
  std::string estimate_p1_c1 = "off";
  bool verbose = false;
};

Figures runOne(const SetCase& c, const std::string& problem, const std::string& kernel, const Settings& st,
               bool wet_delay, const KernelRegistry& registry) {
  eval::RunOptions o;
  gnss::RinexInput in;
  in.obs = c.obs;
  in.nav = c.nav;
  in.sp3 = c.sp3;
  in.model.systems = c.systems;
  in.model.ionosphere_free = c.ionosphere_free;
  in.model.elevation_mask_deg = st.mask_deg;
  in.model.cn0_mask_dbhz = st.cn0_mask;
  in.model.elevation_weighting = st.elevation_weighting;
  in.model.cn0_weighting_reference_dbhz = st.cn0_reference;
  in.model.carrier_smoothing.window_s = st.carrier_smoothing_s;
  in.model.carrier_smoothing.divergence_free = st.divergence_free;
  in.estimate_p1_c1 =
      c.dual_frequency && (st.estimate_p1_c1 == "all" || (st.estimate_p1_c1 == "if" && c.ionosphere_free));
  o.rinex = in;
  o.data_path = c.obs;
  o.problem = problem;
  o.kernel = kernel;
  o.wet_delay = wet_delay;
  const io::RinexObsReader header(c.obs);
  o.lag = std::max(st.lag, st.lag_epochs * header.header().interval);
  if (c.ecef) o.truth_position = *c.ecef;
  else o.truth_path = c.truth_file;
  const eval::RunResult r = eval::run(o, registry);
  Figures f;
  if (!r.ok || !r.smoothed_errors.spatial) {
    f.error = r.ok ? "no epoch with truth" : r.error;
    return f;
  }
  f.ok = true;
  f.h = *r.smoothed_errors.horizontal;
  f.s = *r.smoothed_errors.spatial;
  const long epochs = r.rinex_conversion ? r.rinex_conversion->epochs : r.epochs_read;
  f.solved = epochs > 0 ? static_cast<double>(r.epochs_solved) / static_cast<double>(epochs) : 0.0;
  return f;
}

std::string cell(const Figures& f) {
  if (!f.ok) return "failed: " + f.error + " | | | | | |";
  char b[256];
  std::snprintf(b, sizeof b, "%.2f / %.2f / %.2f / %.2f | %.2f / %.2f / %.2f / %.2f | %.1f %%", f.h.median, f.h.rmse,
                f.h.p95, f.h.max, f.s.median, f.s.rmse, f.s.p95, f.s.max, 100.0 * f.solved);
  return b;
}

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) out.push_back(item);
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> sets = {"berlin", "geonet", "arl1", "zimm"};
  std::vector<std::string> kernels = {"l2", "huber", "cauchy", "skew", "dcs"};
  Settings st;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has = i + 1 < argc;
    if (a == "--sets" && has) sets = split(argv[++i]);
    else if (a == "--kernels" && has) kernels = split(argv[++i]);
    else if (a == "--lag" && has) st.lag = std::atof(argv[++i]);
    else if (a == "--problem" && has) st.problem = argv[++i];
    else if (a == "--mask" && has) st.mask_deg = std::atof(argv[++i]);
    else if (a == "--lag-epochs" && has) st.lag_epochs = std::atoi(argv[++i]);
    else if (a == "--cn0-mask" && has) st.cn0_mask = std::atof(argv[++i]);
    else if (a == "--cn0-weighting" && has) st.cn0_reference = std::atof(argv[++i]);
    else if (a == "--elevation-weighting" && has) st.elevation_weighting = std::string(argv[++i]) == "on";
    else if (a == "--wet-delay" && has) st.wet_delay = argv[++i];
    else if (a == "--carrier-smoothing" && has) {
      const Result<double> w = gnss::parseSmoothingWindow(argv[++i]);
      if (!w.ok()) {
        std::fprintf(stderr, "--carrier-smoothing: %s\n", w.status().message().c_str());
        return 2;
      }
      st.carrier_smoothing_s = *w;
    } else if (a == "--divergence-free" && has) st.divergence_free = std::string(argv[++i]) == "on";
    else if (a == "--estimate-p1c1" && has) st.estimate_p1_c1 = argv[++i];
    else if (a == "--verbose") st.verbose = true;
    else {
      std::fprintf(stderr,
                   "usage: %s [--sets a,b] [--kernels k1,k2] [--lag S] [--lag-epochs N] [--problem P] [--mask DEG] "
                   "[--cn0-mask DBHZ] [--cn0-weighting DBHZ] [--elevation-weighting on|off] [--wet-delay on|off|both] "
                   "[--carrier-smoothing 600s] [--divergence-free on|off] [--estimate-p1c1 off|if|all] [--verbose]\n",
                   argv[0]);
      return 2;
    }
  }
  if (st.estimate_p1_c1 != "off" && st.estimate_p1_c1 != "if" && st.estimate_p1_c1 != "all") {
    std::fprintf(stderr, "--estimate-p1c1: off, if or all; got '%s'\n", st.estimate_p1_c1.c_str());
    return 2;
  }
  if (!std::filesystem::exists(kRinex)) {
    std::fprintf(stderr, "%s is absent\n", kRinex.c_str());
    return 1;
  }
  DefaultKernelRegistry loaded = makeDefaultKernelRegistry();
  std::printf("problem %s, lag max(%.0f s, %d intervals), elevation mask %.0f deg, C/N0 mask %.0f dBHz, elevation "
              "weighting %s, C/N0 weighting below %.0f dBHz, carrier smoothing %.0f s%s%s; errors m: 2D median / RMSE / p95 / max | 3D median / "
              "RMSE / p95 / max | share of observation epochs solved\n\n",
              st.problem.c_str(), st.lag, st.lag_epochs, st.mask_deg, st.cn0_mask, st.elevation_weighting ? "on" : "off",
              st.cn0_reference, st.carrier_smoothing_s, st.divergence_free ? " (divergence-free)" : "", st.estimate_p1_c1 == "all" ? ", P1-C1 estimated (dual-frequency sets)" : st.estimate_p1_c1 == "if" ? ", P1-C1 estimated (ionosphere-free rows)" : "");
  std::printf("| set | solution | 2D med / RMSE / p95 / max | 3D med / RMSE / p95 / max | solved |\n|---|---|---|---|---|\n");
  for (const SetCase& c : allCases(sets)) {
    const Figures fix = runOne(c, "spp", "cauchy", st, false, loaded.registry);
    std::printf("| %s | single-epoch fix | %s |\n", c.label.c_str(), cell(fix).c_str());
    std::vector<bool> wet;
    if (st.wet_delay != "on") wet.push_back(false);
    if (st.wet_delay == "on" || (st.wet_delay == "both" && c.is_static)) wet.push_back(true);
    for (bool w : wet) {
      std::string best_kernel;
      Figures best;
      for (const auto& k : kernels) {
        const Figures f = runOne(c, st.problem, k, st, w, loaded.registry);
        if (st.verbose) std::printf("|  | smoother%s, %s | %s |\n", w ? " + wet delay" : "", k.c_str(), cell(f).c_str());
        // The most epochs solved, then the smallest 3D median, then RMSE.
        const auto key = [](const Figures& x) { return std::make_tuple(-x.solved, x.s.median, x.s.rmse); };
        if (f.ok && (!best.ok || key(f) < key(best))) {
          best = f;
          best_kernel = k;
        }
      }
      std::printf("| | smoother%s, best kernel (%s) | %s |\n", w ? " + wet delay" : "", best_kernel.c_str(),
                  cell(best).c_str());
    }
    if (const auto r = bestRtklib(c.rtklib_summary, c.rtklib_prefix, c.rtklib_signal))
      std::printf("| | RTKLIB best (%s) | %.2f / %.2f / %.2f / %.2f | %.2f / %.2f / %.2f / %.2f | %.1f %% |\n",
                  r->name.c_str(), r->h_median, r->h_rmse, r->h_p95, r->h_max, r->s_median, r->s_rmse, r->s_p95,
                  r->s_max, 100.0 * r->avail);
    std::fflush(stdout);
  }
  return 0;
}
