// `fixlag tune`: offline calibration of a kernel's parameters on one drive
// (eval/tune.hpp): a derivative-free bounded NLopt search over full runs,
// with a progress bar; prints the best parameters as a spec for --kernel.
#include <iomanip>
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "fixlag/eval/tune.hpp"
#include "fixlag/plugins/plugin_loader.hpp"
#include "progress.hpp"

namespace fixlag::cli {
namespace {

struct TuneArgs {
  eval::RunOptions run;
  eval::TuneOptions tune;
  std::string truth, objective, params;
  std::vector<std::string> bounds;
  long max_epochs = 0;
  bool json = false;
};

std::vector<std::string> splitComma(const std::string& s) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (start <= s.size()) {
    const std::size_t end = s.find(',', start);
    std::string part = s.substr(start, end == std::string::npos ? std::string::npos : end - start);
    if (!part.empty()) out.push_back(part);
    if (end == std::string::npos) break;
    start = end + 1;
  }
  return out;
}

void tuneCommand(TuneArgs& a) {
  DefaultKernelRegistry loaded = makeDefaultKernelRegistry(pluginPaths());
  for (const auto& p : pluginPaths())
    for (const auto& e : loaded.errors)
      if (e.find("'" + p + "'") != std::string::npos) fail(e);

  eval::RunOptions& o = a.run;
  if (!a.truth.empty()) o.truth_path = a.truth;
  if (a.max_epochs > 0) o.max_epochs = a.max_epochs;
  const std::string objective_name = !a.objective.empty() ? a.objective : (a.truth.empty() ? "nll" : "2d-median");
  const Result<eval::TuneObjective> objective = eval::parseTuneObjective(objective_name);
  if (!objective.ok()) fail(objective.status().message());
  if (*objective != eval::TuneObjective::kNll && a.truth.empty())
    fail("objective " + objective_name + " needs --truth (without truth use --objective nll)");
  a.tune.params = splitComma(a.params);
  for (const std::string& b : a.bounds) {
    const std::size_t eq = b.find('='), colon = b.find(':', eq == std::string::npos ? 0 : eq);
    char* end1 = nullptr;
    char* end2 = nullptr;
    if (eq == std::string::npos || colon == std::string::npos) fail("--bounds '" + b + "': write LABEL=LOWER:UPPER, e.g. k=0.5:5 or s[1]=1:10");
    const std::string lo = b.substr(eq + 1, colon - eq - 1), hi = b.substr(colon + 1);
    const double l = std::strtod(lo.c_str(), &end1), u = std::strtod(hi.c_str(), &end2);
    if (lo.empty() || hi.empty() || *end1 || *end2) fail("--bounds '" + b + "': LOWER and UPPER must be numbers");
    a.tune.bounds[b.substr(0, eq)] = {l, u};
  }
  // The data must run at all before a search over it starts.
  const Result<double> first = eval::evaluateRunObjective(o, *objective, a.tune.kernel, loaded.registry);
  if (!first.ok()) fail(first.status().message());

  ProgressBar bar(std::cerr, ProgressBar::stderrIsTerminal(), "tune", static_cast<std::size_t>(a.tune.max_evaluations));
  const Result<eval::TuneResult> r = eval::tuneKernel(
      a.tune, loaded.registry,
      [&](const std::string& spec) { return eval::evaluateRunObjective(o, *objective, spec, loaded.registry); },
      [&](int done, int, double) { bar.update(static_cast<std::size_t>(done)); });
  bar.finish();
  if (!r.ok()) fail(r.status().message());
  if (a.json) {
    nlohmann::json j;
    j["objective"] = objective_name;
    j["start"] = {{"kernel", r->start_spec}, {"value", r->start_value}};
    j["best"] = {{"kernel", r->best_spec}, {"value", r->best_value}};
    j["evaluations"] = r->evaluations;
    for (std::size_t k = 0; k < r->dimensions.size(); ++k)
      j["dimensions"].push_back({{"label", r->dimensions[k].label()},
                                 {"lower", r->dimensions[k].lower},
                                 {"upper", r->dimensions[k].upper},
                                 {"best", r->best[k]}});
    std::cout << j.dump(2) << '\n';
    return;
  }
  std::cerr << "fixlag tune: " << objective_name << " " << std::setprecision(5) << r->start_value << " at "
            << r->start_spec << "\n             " << objective_name << " " << r->best_value << " after "
            << r->evaluations << " runs\n";
  std::cout << r->best_spec << '\n';
}

}  // namespace

void addTuneCommand(CLI::App& app) {
  auto a = std::make_shared<TuneArgs>();
  CLI::App* cmd = app.add_subcommand(
      "tune", "Calibrate a kernel's parameters on a drive (derivative-free bounded NLopt search over full runs); "
              "prints the best as a --kernel spec");
  cmd->add_option("--data", a->run.data_path, "Calibration drive (pseudorange3/odom3 lines)")->required();
  cmd->add_option("--truth", a->truth, "Ground truth (point3 lines); without it the objective is nll");
  cmd->add_option("--kernel", a->tune.kernel, "Kernel spec to start from, e.g. huber, auto, skew:late=0.8")->required();
  cmd->add_option("--params", a->params, "Parameters to tune, comma-separated (default: all with a non-zero value)");
  cmd->add_option("--objective", a->objective,
                  "2d-median | 3d-rmse (filtered positions against --truth) | nll (the final whitened residuals' "
                  "mean negative log-likelihood under their ML error mixture); default 2d-median with truth, else nll")
      ->check(CLI::IsMember({"2d-median", "3d-rmse", "nll"}));
  cmd->add_option("--bounds", a->bounds,
                  "LABEL=LOWER:UPPER for one tuned value (k=0.5:5, s[1]=1:10); default [v/5, 5v] around the start v")
      ->take_all();
  cmd->add_option("--evaluations", a->tune.max_evaluations, "Runs at most")->check(CLI::Range(1, 10000))->capture_default_str();
  cmd->add_option("--problem", a->run.problem, "auto | gnss-cv | gnss-odo | gnss-imu")
      ->check(CLI::IsMember({"auto", "gnss-cv", "gnss-odo", "gnss-imu"}))
      ->capture_default_str();
  cmd->add_option("--lag", a->run.lag, "Window length, s")->capture_default_str();
  cmd->add_option("--max-epochs", a->max_epochs, "Use only the first N epochs of the drive");
  cmd->add_flag("--json", a->json, "Print the result as JSON");
  cmd->callback([a] { tuneCommand(*a); });
}

}  // namespace fixlag::cli
