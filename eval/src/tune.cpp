#include "fixlag/eval/tune.hpp"

#include <nlopt.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "fixlag/kernels/error_mixture.hpp"
#include "fixlag/kernels/mixture_kernel.hpp"

namespace fixlag::eval {
namespace {

std::string formatNumber(double v) {
  std::ostringstream os;
  os.precision(5);
  os << v;
  return os.str();
}

// Objective value a failed evaluation gets: worse than any real one.
constexpr double kFailedValue = 1e12;

}  // namespace

Result<TuneObjective> parseTuneObjective(const std::string& name) {
  if (name == "2d-median") return TuneObjective::k2dMedian;
  if (name == "3d-rmse") return TuneObjective::k3dRmse;
  if (name == "nll") return TuneObjective::kNll;
  return Status::invalidArgument("objective '" + name + "': use 2d-median, 3d-rmse or nll");
}

const char* toString(TuneObjective objective) {
  switch (objective) {
    case TuneObjective::k2dMedian: return "2d-median";
    case TuneObjective::k3dRmse: return "3d-rmse";
    case TuneObjective::kNll: return "nll";
  }
  return "?";
}

std::string TuneDimension::label() const { return list ? parameter + "[" + std::to_string(index) + "]" : parameter; }

Status TuneOptions::validate() const {
  if (kernel.empty()) return Status::invalidArgument("tune: a kernel spec is needed (--kernel)");
  if (max_evaluations < 1) return Status::invalidArgument("tune: max_evaluations must be >= 1");
  if (!(relative_tolerance > 0)) return Status::invalidArgument("tune: relative_tolerance must be > 0");
  for (const auto& [label, b] : bounds)
    if (!(b.first < b.second) || !std::isfinite(b.first) || !std::isfinite(b.second))
      return Status::invalidArgument("tune: bounds of " + label + " must be finite with lower < upper");
  return Status::success();
}

Result<std::vector<TuneDimension>> tuneDimensions(const TuneOptions& options, const KernelRegistry& registry) {
  const Result<KernelInstance> kernel = registry.create(options.kernel);
  if (!kernel.ok()) return kernel.status();
  const KernelDescriptor& d = *kernel->descriptor;
  std::vector<std::string> names = options.params;
  if (names.empty())
    for (const auto& p : d.parameters) names.push_back(p.name);
  std::vector<TuneDimension> dims;
  for (const std::string& name : names) {
    if (!d.findParameter(name)) {
      std::string known;
      for (const auto& p : d.parameters) {
        if (!known.empty()) known += ", ";
        known += p.name;
      }
      return Status::notFound("kernel '" + d.name + "' has no parameter '" + name + "' (it has: " +
                              (known.empty() ? std::string("none") : known) + ")");
    }
    const std::vector<double>& values = kernel->params.list(name);
    for (std::size_t i = 0; i < values.size(); ++i) {
      TuneDimension dim;
      dim.parameter = name;
      dim.index = i;
      dim.start = values[i];
      dim.list = d.findParameter(name)->is_list || values.size() > 1;
      // Whole numbers only? A non-whole value the factory refuses says so.
      if (values[i] == std::floor(values[i])) {
        TuneDimension probe = dim;
        dim.whole = registry.create(tuneSpec(*kernel, {probe}, {values[i] + 0.37})).ok() == false &&
                    registry.create(tuneSpec(*kernel, {}, {})).ok();
      }
      if (const auto b = options.bounds.find(dim.label()); b != options.bounds.end()) {
        dim.lower = b->second.first;
        dim.upper = b->second.second;
      } else if (values[i] > 0) {
        dim.lower = values[i] / 5;
        dim.upper = values[i] * 5;
      } else if (values[i] < 0) {
        dim.lower = values[i] * 5;
        dim.upper = values[i] / 5;
      } else {
        continue;  // a zero default stays as it is
      }
      dim.start = std::clamp(dim.start, dim.lower, dim.upper);
      dim.log_scale = (dim.lower > 0) || (dim.upper < 0);
      dims.push_back(dim);
    }
  }
  for (const auto& [label, b] : options.bounds) {
    bool used = false;
    for (const auto& dim : dims) used |= dim.label() == label;
    if (!used) return Status::invalidArgument("tune: bounds for '" + label + "', which is not a tuned dimension");
  }
  if (dims.empty()) return Status::invalidArgument("kernel '" + d.name + "': nothing to tune (no parameter with a non-zero value)");
  return dims;
}

std::string tuneSpec(const KernelInstance& kernel, const std::vector<TuneDimension>& dims,
                     const std::vector<double>& values) {
  KernelParams p = kernel.params;
  for (std::size_t k = 0; k < dims.size() && k < values.size(); ++k) {
    std::vector<double> v = p.list(dims[k].parameter);
    if (dims[k].index < v.size()) v[dims[k].index] = dims[k].whole ? std::round(values[k]) : values[k];
    p.set(dims[k].parameter, v);
  }
  std::string spec = kernel.descriptor->name;
  for (const auto& param : kernel.descriptor->parameters) {
    std::vector<double> v = p.list(param.name);
    if (param.name == "w" && param.is_list) {  // weights: rescaled to sum to 1
      double total = 0;
      for (double x : v) total += x;
      if (total > 0)
        for (double& x : v) x /= total;
    }
    spec += ":" + param.name + "=";
    for (std::size_t k = 0; k < v.size(); ++k) {
      if (k) spec += ',';
      spec += formatNumber(v[k]);
    }
  }
  return spec;
}

Result<TuneResult> tuneKernel(const TuneOptions& options, const KernelRegistry& registry,
                              const TuneEvaluator& evaluate, const TuneProgress& progress) noexcept {
  try {
    if (Status s = options.validate(); !s.ok()) return s;
    const Result<KernelInstance> kernel = registry.create(options.kernel);
    if (!kernel.ok()) return kernel.status();
    Result<std::vector<TuneDimension>> dims_or = tuneDimensions(options, registry);
    if (!dims_or.ok()) return dims_or.status();
    const std::vector<TuneDimension>& dims = *dims_or;
    const std::size_t n = dims.size();

    // Searched in [0, 1] per dimension: linear, or logarithmic in |v|.
    auto toValue = [&](std::size_t k, double u) {
      const TuneDimension& d = dims[k];
      if (!d.log_scale) return d.lower + u * (d.upper - d.lower);
      const double sign = d.lower > 0 ? 1.0 : -1.0;
      const double a = std::log(std::abs(d.lower)), b = std::log(std::abs(d.upper));
      return sign * std::exp(a + u * (b - a));
    };
    auto toUnit = [&](std::size_t k, double v) {
      const TuneDimension& d = dims[k];
      if (!d.log_scale) return (v - d.lower) / (d.upper - d.lower);
      const double a = std::log(std::abs(d.lower)), b = std::log(std::abs(d.upper));
      return (std::log(std::abs(v)) - a) / (b - a);
    };

    TuneResult result;
    result.dimensions = dims;
    struct Context {
      int done = 0;
      double best = std::numeric_limits<double>::infinity();
      double first = std::numeric_limits<double>::quiet_NaN();  ///< at the start: NLopt evaluates it first
      std::vector<double> best_values;
    } ctx;
    auto values = [&](const std::vector<double>& u) {
      std::vector<double> v(n);
      for (std::size_t k = 0; k < n; ++k) v[k] = toValue(k, std::clamp(u[k], 0.0, 1.0));
      return v;
    };
    auto objective = [&](const std::vector<double>& u) {
      const std::vector<double> v = values(u);
      const Result<double> f = evaluate(tuneSpec(*kernel, dims, v));
      const double value = f.ok() && std::isfinite(*f) ? *f : kFailedValue;
      if (ctx.done++ == 0) ctx.first = value;
      if (value < ctx.best) {
        ctx.best = value;
        ctx.best_values = v;
      }
      if (progress) progress(ctx.done, options.max_evaluations, ctx.best);
      return value;
    };

    std::vector<double> u(n);
    for (std::size_t k = 0; k < n; ++k) u[k] = std::clamp(toUnit(k, dims[k].start), 0.0, 1.0);
    std::vector<double> start_values(n);
    for (std::size_t k = 0; k < n; ++k) start_values[k] = dims[k].start;
    result.start_spec = tuneSpec(*kernel, dims, start_values);

    using Objective = decltype(objective);
    nlopt::opt opt(n >= 2 ? nlopt::LN_BOBYQA : nlopt::LN_COBYLA, static_cast<unsigned>(n));
    opt.set_lower_bounds(std::vector<double>(n, 0.0));
    opt.set_upper_bounds(std::vector<double>(n, 1.0));
    opt.set_maxeval(options.max_evaluations);
    opt.set_xtol_abs(options.relative_tolerance);
    opt.set_initial_step(std::vector<double>(n, 0.2));
    opt.set_min_objective(
        [](const std::vector<double>& x, std::vector<double>&, void* data) -> double {
          return (*static_cast<Objective*>(data))(x);
        },
        &objective);
    double f = 0;
    try {
      opt.optimize(u, f);
    } catch (const nlopt::roundoff_limited&) {
    } catch (const std::invalid_argument& e) {
      return Status::invalidArgument(std::string("tune: NLopt refused the problem: ") + e.what());
    } catch (const std::runtime_error&) {
      if (ctx.best_values.empty()) return Status::internal("tune: the optimizer failed before any evaluation");
    }
    result.evaluations = ctx.done;
    result.start_value = ctx.first;
    result.best = ctx.best_values;
    result.best_value = ctx.best;
    result.best_spec = tuneSpec(*kernel, dims, ctx.best_values);
    return result;
  } catch (const std::exception& e) {
    return Status::internal(std::string("tune: ") + e.what());
  }
}

Result<double> evaluateRunObjective(const RunOptions& run_options, TuneObjective objective, const std::string& spec,
                                    const KernelRegistry& registry) {
  RunOptions o = run_options;
  o.kernel = spec;
  o.output_dir.reset();
  o.keep_outcomes = objective == TuneObjective::kNll;
  const RunResult r = run(o, registry);
  if (!r.ok) return Status::invalidArgument(r.error);
  switch (objective) {
    case TuneObjective::k2dMedian:
      if (!r.filtered_errors.horizontal) return Status::invalidArgument("no epoch with truth: 2d-median needs --truth");
      return r.filtered_errors.horizontal->median;
    case TuneObjective::k3dRmse:
      if (!r.filtered_errors.spatial) return Status::invalidArgument("no epoch with truth: 3d-rmse needs --truth");
      return r.filtered_errors.spatial->rmse;
    case TuneObjective::kNll: {
      std::vector<double> e;
      e.reserve(r.measurements.size());
      for (const auto& m : r.measurements)
        if (std::isfinite(m.whitened_residual)) e.push_back(m.whitened_residual);
      const MixtureFitResult fit = fitErrorMixture(e, autoDefaultMixture());
      if (fit.outcome == MixtureFitOutcome::kTooFew || fit.outcome == MixtureFitOutcome::kNoSpread)
        return Status::invalidArgument(std::string("nll: ") + toString(fit.outcome));
      return fit.nll;
    }
  }
  return Status::internal("unknown objective");
}

}  // namespace fixlag::eval
