// Offline calibration of a kernel's parameters (`fixlag tune`): the values
// that minimize an objective over a calibration drive, found by a
// derivative-free bounded NLopt method (BOBYQA; COBYLA for one parameter)
// and given back in the registry's spec form, ready for `--kernel`.
//
// Each value of a selected parameter is one dimension (a list parameter has
// one per entry). Bounds: [v/5, 5v] for a default v > 0, [5v, v/5] for v < 0
// (searched on a log scale), a zero default stays fixed unless bounds are
// given. A parameter the factory takes only as a whole number is rounded; a
// list parameter named `w` holds weights and is rescaled to sum to 1.
#pragma once

#include <functional>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "fixlag/common/status.hpp"
#include "fixlag/eval/run.hpp"
#include "fixlag/kernels/kernel_registry.hpp"

namespace fixlag::eval {

enum class TuneObjective {
  k2dMedian,  ///< median horizontal error of the filtered positions (needs truth)
  k3dRmse,    ///< RMS 3D error of the filtered positions (needs truth)
  kNll,       ///< mean NLL of the final whitened residuals under their ML error mixture
};
/// "2d-median", "3d-rmse", "nll"; fails (invalid argument) for another name.
Result<TuneObjective> parseTuneObjective(const std::string& name);
const char* toString(TuneObjective objective);

/// One searched dimension: `parameter[index]` in [lower, upper].
struct TuneDimension {
  std::string parameter;
  std::size_t index = 0;
  double start = 0, lower = 0, upper = 0;
  bool log_scale = false;
  bool whole = false;  ///< rounded (the factory takes whole numbers only)
  bool list = false;   ///< a list parameter: the label has the index
  std::string label() const;  ///< "k", "s[1]"
};

struct TuneOptions {
  std::string kernel;               ///< the spec to start from (`auto`, `huber:k=2`)
  std::vector<std::string> params;  ///< names to tune; empty: every parameter of the kernel
  /// Bounds by dimension label ("k", "s[1]"), replacing the default ones.
  std::map<std::string, std::pair<double, double>> bounds;
  int max_evaluations = 40;
  double relative_tolerance = 1e-3;  ///< on the parameters, in the searched scale

  Status validate() const;
};

/// The objective at a spec: finite, lower is better; a failure (the run
/// could not be made) comes back as a failed status and counts as the worst.
using TuneEvaluator = std::function<Result<double>(const std::string& spec)>;
/// After each evaluation: evaluations done, the most there will be, best so far.
using TuneProgress = std::function<void(int done, int total, double best)>;

struct TuneResult {
  std::string start_spec, best_spec;
  double start_value = 0, best_value = 0;
  int evaluations = 0;
  std::vector<TuneDimension> dimensions;
  std::vector<double> best;  ///< per dimension
};

/// The dimensions of `options` for its kernel; fails (not found / invalid
/// argument) for an unknown kernel or parameter name, or nothing to tune.
Result<std::vector<TuneDimension>> tuneDimensions(const TuneOptions& options, const KernelRegistry& registry);

/// The spec of `kernel`'s parameters with the dimensions set to `values`.
std::string tuneSpec(const KernelInstance& kernel, const std::vector<TuneDimension>& dims,
                     const std::vector<double>& values);

/// Minimizes `evaluate` over the dimensions (start: the kernel's values).
/// Never throws.
Result<TuneResult> tuneKernel(const TuneOptions& options, const KernelRegistry& registry,
                              const TuneEvaluator& evaluate, const TuneProgress& progress = {}) noexcept;

/// The objective of one run of `run_options` with its kernel replaced by `spec`.
Result<double> evaluateRunObjective(const RunOptions& run_options, TuneObjective objective, const std::string& spec,
                                    const KernelRegistry& registry);

}  // namespace fixlag::eval
