// Per-epoch latency on the Berlin drive: both problems, every kernel of the
// default registry, lags 1, 10, 30, 60 s with the incremental smoother, and
// the batch/incremental ratio at 10 s (batch on the first 300 epochs).
// Usage: bench_berlin_latency [data file] [--quick]  (--quick: lag 10 s only)
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "fixlag/eval/run.hpp"
#include "fixlag/eval/run_output.hpp"
#include "fixlag/plugins/plugin_loader.hpp"

using namespace fixlag;

int main(int argc, char** argv) {
  std::string data = FIXLAG_REPO_DATA_DIR "/Berlin_Potsdamer_Platz_Input.txt";
  bool quick = false;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--quick") == 0) quick = true;
    else data = argv[i];
  }
  DefaultKernelRegistry loaded = makeDefaultKernelRegistry();
  for (const auto& e : loaded.errors) std::fprintf(stderr, "warning: %s\n", e.c_str());
  const std::vector<double> lags = quick ? std::vector<double>{10.0} : std::vector<double>{1.0, 10.0, 30.0, 60.0};
  const long batch_epochs = 300;

  std::printf("relinearize horizon %g s (fixlag run's default)\n", eval::RunOptions{}.relinearize_horizon);
  std::printf("%-9s %-14s %5s %10s %10s %10s %8s %8s\n", "problem", "kernel", "lag", "p50_us", "p99_us", "max_us",
              "2d_med", "3d_med");
  for (const std::string problem : {"gnss-cv", "gnss-odo"}) {
    for (const auto& kernel : loaded.registry.names()) {
      double incremental_p50_short = 0;
      for (double lag : lags) {
        eval::RunOptions o;
        o.data_path = data;
        o.kernel = kernel;
        o.lag = lag;
        o.problem = problem;
        const eval::RunResult r = eval::run(o, loaded.registry);
        const auto l = eval::latencyStats(r);
        if (!r.ok || !l) {
          std::printf("%-9s %-14s %5.0f  failed: %s\n", problem.c_str(), kernel.c_str(), lag, r.error.c_str());
          continue;
        }
        const double m2 = r.filtered_errors.horizontal ? r.filtered_errors.horizontal->median : -1;
        const double m3 = r.filtered_errors.spatial ? r.filtered_errors.spatial->median : -1;
        std::printf("%-9s %-14s %5.0f %10.1f %10.1f %10.1f %8.2f %8.2f\n", problem.c_str(), kernel.c_str(), lag,
                    l->p50, l->p99, l->max, m2, m3);
        std::fflush(stdout);
        if (lag == 10.0) {
          o.max_epochs = batch_epochs;
          const auto ls = eval::latencyStats(eval::run(o, loaded.registry));
          incremental_p50_short = ls ? ls->p50 : 0;
        }
      }
      if (incremental_p50_short > 0) {
        eval::RunOptions o;
        o.data_path = data;
        o.kernel = kernel;
        o.lag = 10.0;
        o.problem = problem;
        o.solver = "batch";
        o.max_epochs = batch_epochs;
        const auto lb = eval::latencyStats(eval::run(o, loaded.registry));
        if (lb)
          std::printf("%-9s %-14s batch/incremental p50 at 10 s (first %ld epochs): %.1f us / %.1f us = %.1fx\n",
                      problem.c_str(), kernel.c_str(), batch_epochs, lb->p50, incremental_p50_short,
                      lb->p50 / incremental_p50_short);
      }
    }
  }
  return 0;
}
