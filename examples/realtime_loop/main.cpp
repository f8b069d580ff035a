// A real-time epoch loop on fixlag, as a receiver's navigation software would
// run it: epochs come in one at a time, each becomes one smoother update, and
// the newest position with its uncertainty goes out right after.
//
//   realtime_loop DATA_FILE [--kernel SPEC] [--lag S] [--max-epochs N]
//
// DATA_FILE is in fixlag's text format (data/README.md); SPEC names a robust
// kernel as `fixlag kernels` lists them (cauchy, huber:k=2, switch, maxmix...).
// Output: one line per solved epoch, "t x y z sigma" (s, ECEF m, 1-sigma 3-D
// position m); failures go to stderr and the loop goes on.
//
// The model is the constant-velocity one (problem gnss-cv without its
// robustness policies, see docs/robustness.md): per epoch a state
// [position(3), velocity(3), clock, drift, ISBs], a motion factor to the
// previous state and one robust factor per pseudorange.
#include <fixlag/fixlag.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

namespace {

struct Arguments {
  std::string data_file;
  std::string kernel = "cauchy";
  double lag = 10.0;
  long max_epochs = -1;  // -1: the whole file
};

bool parseArguments(int argc, char** argv, Arguments& a) {
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    const bool has_value = i + 1 < argc;
    if (arg == "--kernel" && has_value) a.kernel = argv[++i];
    else if (arg == "--lag" && has_value) a.lag = std::atof(argv[++i]);
    else if (arg == "--max-epochs" && has_value) a.max_epochs = std::atol(argv[++i]);
    else if (a.data_file.empty() && arg.rfind("--", 0) != 0) a.data_file = arg;
    else return false;
  }
  return !a.data_file.empty();
}

constexpr int kNotUsed = -2;

// Where a constellation's ISB sits in the state: -1 for the clock reference
// (no ISB), i for isb_systems[i], kNotUsed for any other constellation.
int isbIndex(int system, int reference, const std::vector<int>& isb_systems) {
  if (system == reference) return -1;
  for (std::size_t i = 0; i < isb_systems.size(); ++i)
    if (isb_systems[i] == system) return static_cast<int>(i);
  return kNotUsed;
}

}  // namespace

int main(int argc, char** argv) {
  Arguments args;
  if (!parseArguments(argc, argv, args)) {
    std::fprintf(stderr, "usage: realtime_loop DATA_FILE [--kernel SPEC] [--lag S] [--max-epochs N]\n");
    return 2;
  }

  // Kernels by name: the built-ins plus the plug-ins fixlag ships (maxmix,
  // adaptive). A plug-in that does not load is reported; the others still work.
  fixlag::DefaultKernelRegistry kernels = fixlag::makeDefaultKernelRegistry();
  for (const std::string& e : kernels.errors) std::fprintf(stderr, "warning: %s\n", e.c_str());
  const fixlag::Result<fixlag::KernelInstance> kernel = kernels.registry.create(args.kernel);
  if (!kernel.ok()) {
    std::fprintf(stderr, "kernel '%s': %s\n", args.kernel.c_str(), kernel.status().message().c_str());
    return 1;
  }
  // The first fix ends with an IRLS pass under `skew`, which discounts ranges
  // longer than predicted (NLOS delays): a redescending kernel stays in the
  // basin it starts in, and a symmetric fix is pulled off by the delays. Its
  // early side is widened to Φ = 6 (about Cauchy's k² = 2.38²) so that the
  // line-of-sight ranges, which look early against that biased start, keep
  // their pull. (fixlag's own problems do more: docs/robustness.md.)
  const fixlag::Result<fixlag::KernelInstance> fix_kernel = kernels.registry.create("skew:early=6");

  fixlag::io::DataReader reader(args.data_file);
  if (!reader.ok()) {
    std::fprintf(stderr, "%s\n", reader.error()->toString().c_str());
    return 1;
  }
  // The factory checks the options (a lag <= 0, say) and says what to change.
  fixlag::Result<std::unique_ptr<fixlag::Smoother>> made = fixlag::makeIncrementalSmoother({.lag = args.lag});
  if (!made.ok()) {
    std::fprintf(stderr, "smoother: %s\n", made.status().message().c_str());
    return 1;
  }
  std::unique_ptr<fixlag::Smoother> smoother = std::move(made).value();

  // The state of the loop: the last accepted epoch, and the constellations of
  // the first fix. To keep it simple the first epoch's constellations are the
  // only ones used: the reference clock, plus one ISB (inside the state) for
  // each other constellation the fix saw; ranges of any other constellation
  // are skipped.
  bool initialized = false;
  int reference = 0;
  std::vector<int> isb_systems;
  fixlag::GnssStateLayout layout;
  fixlag::Key previous_key = 0;
  Eigen::VectorXd previous_state;
  double previous_time = 0;
  std::uint64_t epoch_index = 0, switch_index = 0;
  long read = 0, solved = 0;

  fixlag::Epoch epoch;
  while ((args.max_epochs < 0 || read < args.max_epochs) &&
         reader.nextEpoch(epoch) == fixlag::io::ReadStatus::kOk) {
    ++read;
    const fixlag::Key key = fixlag::symbol('x', epoch_index++);
    fixlag::UpdateRequest request;

    if (!initialized) {
      // First epoch: a robust single-epoch fix (Cauchy, outlier rejection,
      // then the skew pass) gives the initial state, held by a loose prior
      // (velocity and drift start at 0).
      fixlag::gnss::SingleEpochFixOptions fix_options = fixlag::gnss::robustSingleEpochFixOptions();
      fix_options.refine_kernel = fix_kernel.ok() ? fix_kernel->kernel : nullptr;
      const fixlag::gnss::SingleEpochFix fix = fixlag::gnss::solveSingleEpochFix(epoch.pseudoranges, fix_options);
      if (!fix.ok()) {
        std::fprintf(stderr, "%.3f: no single-epoch fix yet (%s)\n", epoch.time, toString(fix.status).c_str());
        continue;
      }
      reference = fix.reference_constellation;
      isb_systems = fix.isb_constellations;
      const int n_isb = static_cast<int>(isb_systems.size());
      layout = fixlag::GnssStateLayout::constantVelocity(n_isb);
      Eigen::VectorXd x = Eigen::VectorXd::Zero(layout.dim);
      Eigen::VectorXd sigma(layout.dim);
      x.head<3>() = fix.position;
      x[layout.clock] = fix.clock;
      sigma.head(8) << 100, 100, 100, 10, 10, 10, 1000, 100;  // m, m/s, m, m/s
      for (int i = 0; i < n_isb; ++i) {
        x[layout.isb + i] = fix.isb_observed[i] ? fix.isb[i] : 0.0;
        sigma[layout.isb + i] = 1000;  // m
      }
      request.addVector(key, x, epoch.time);
      request.addFactor(std::make_shared<fixlag::PriorFactor>(key, x, fixlag::NoiseModel::diagonal(sigma)));
    } else {
      // Later epochs: the motion model predicts the state and links it to the
      // previous one (white-noise acceleration, clock drift, ISB random walk).
      const double dt = epoch.time - previous_time;
      if (!(dt > 0)) continue;  // the reader delivers rising times; be safe anyway
      Eigen::VectorXd x = previous_state;
      x.segment<3>(layout.position) += dt * previous_state.segment<3>(layout.velocity);
      x[layout.clock] += dt * previous_state[layout.drift];
      request.addVector(key, x, epoch.time);
      request.addFactor(std::make_shared<fixlag::ConstantVelocityFactor>(previous_key, key, layout, dt));
    }

    // One factor per pseudorange. addPseudorange adds whatever the kernel
    // needs (the kernel on the factor, or a switch variable with its prior).
    for (const fixlag::PseudorangeRecord& m : epoch.pseudoranges) {
      const int isb_index = isbIndex(static_cast<int>(m.system), reference, isb_systems);
      if (isb_index == kNotUsed) continue;  // a constellation the first fix did not see
      const fixlag::gnss::PseudorangeTarget target{key, layout, isb_index, 0, epoch.time};
      const auto added = fixlag::gnss::addPseudorange(request, target, Eigen::Vector3d(m.satellite.data()),
                                                      m.pseudorange, m.variance, *kernel,
                                                      fixlag::symbol('s', switch_index++));
      if (!added.ok())
        std::fprintf(stderr, "%.3f: line %d skipped: %s\n", epoch.time, m.line, added.status().message().c_str());
    }

    // Never throws. On failure the smoother is as it was: keep the previous
    // state (the next epoch links to it) and go on.
    const fixlag::UpdateResult result = smoother->update(request);
    if (!result.ok()) {
      std::fprintf(stderr, "%.3f: update failed (%s): %s\n", epoch.time, fixlag::toString(result.status),
                   result.message.c_str());
      continue;
    }
    initialized = true;
    previous_key = key;
    previous_state = result.newest_estimate;
    previous_time = epoch.time;
    ++solved;

    // The newest estimate and its marginal covariance (in the state's own
    // coordinates here): 1-sigma 3-D position from its trace.
    const Eigen::Vector3d p = result.newest_estimate.segment<3>(layout.position);
    const double sigma = std::sqrt(result.newest_covariance.block<3, 3>(layout.position, layout.position).trace());
    std::printf("%.3f %.3f %.3f %.3f %.2f\n", epoch.time, p.x(), p.y(), p.z(), sigma);
  }

  if (!reader.ok()) std::fprintf(stderr, "%s\n", reader.error()->toString().c_str());
  std::fprintf(stderr, "%ld epochs read, %ld solved, kernel %s\n", read, solved, kernel->name().c_str());
  return reader.ok() ? 0 : 1;
}
