#include "fixlag/eval/run_output.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <tuple>
#include <utility>

#include "fixlag/eval/scoring.hpp"
#include "fixlag/io/trajectory_writer.hpp"

namespace fixlag::eval {
namespace {

std::string number(double v) {
  if (!std::isfinite(v)) return "nan";
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}
std::string fixed(double v, int digits) {
  if (!std::isfinite(v)) return "nan";
  char buf[512];  // "%.*f" of 1e308 is over 300 characters: no value is ever cut
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

nlohmann::json errorsJson(const ErrorSummary& e) {
  nlohmann::json j = nlohmann::json::object();
  j["2d"] = e.horizontal ? io::toJson(*e.horizontal) : nlohmann::json(nullptr);
  j["3d"] = e.spatial ? io::toJson(*e.spatial) : nlohmann::json(nullptr);
  return j;
}

nlohmann::json meanMax(const UpdateWork& w, const UpdateWork::MeanMax& m) {
  return {{"mean", w.epochs ? m.sum / double(w.epochs) : 0.0}, {"max", m.max}};
}

}  // namespace

void UpdateWork::add(const UpdateStats& s) {
  const auto take = [](MeanMax& m, double v) {
    m.sum += v;
    m.max = std::max(m.max, v);
  };
  ++epochs;
  take(cliques_reeliminated, double(s.cliques_reeliminated));
  take(cliques_backsubstituted, double(s.cliques_backsubstituted));
  take(weights_checked, double(s.weights_checked));
  take(factors_relinearized, double(s.factors_relinearized));
  take(variables_in_window, double(s.variables_in_window));
}

std::optional<LatencyStats> latencyStats(const RunResult& result) {
  const StreamingQuantiles& q = result.statistics.latency_us;
  if (q.empty()) return std::nullopt;
  LatencyStats s;
  s.p50 = q.quantile(0.5);
  s.p99 = q.quantile(0.99);
  s.max = q.max();
  s.mean = q.mean();
  return s;
}

nlohmann::json summaryJson(const RunResult& r) {
  nlohmann::json j;
  j["data"] = r.options.data_path;
  j["truth"] = r.truth_used.empty() ? nlohmann::json(nullptr) : nlohmann::json(r.truth_used);
  if (r.options.rinex) {
    const gnss::RinexInput& in = *r.options.rinex;
    nlohmann::json rinex = {{"obs", in.obs},
                            {"nav", in.nav},
                            {"sp3", in.sp3.empty() ? nlohmann::json(nullptr) : nlohmann::json(in.sp3)},
                            {"dcb", in.dcb.empty() ? nlohmann::json(nullptr) : nlohmann::json(in.dcb)},
                            {"systems", in.model.systems},
                            {"ionosphere_free", in.model.ionosphere_free},
                            {"elevation_mask_deg", in.model.elevation_mask_deg},
                            {"cn0_mask_dbhz", in.model.cn0_mask_dbhz},
                            {"elevation_weighting", in.model.elevation_weighting},
                            {"cn0_weighting_reference_dbhz", in.model.cn0_weighting_reference_dbhz},
                            {"carrier_smoothing_window_s", in.model.carrier_smoothing.window_s},
                            {"carrier_smoothing_divergence_free", in.model.carrier_smoothing.divergence_free},
                            {"odometry", r.options.odometry_path ? nlohmann::json(*r.options.odometry_path)
                                                                 : nlohmann::json(nullptr)}};
    if (const auto& c = r.rinex_conversion)
      rinex["conversion"] = {{"epochs", c->epochs},           {"ranges", c->ranges},
                             {"no_code", c->no_code},         {"no_ephemeris", c->no_ephemeris},
                             {"below_mask", c->below_mask},   {"below_cn0_mask", c->below_cn0_mask},
                             {"other_system", c->other_system},
                             {"no_fix", c->no_fix},           {"event_epochs", c->event_epochs},
                             {"code_bias_applied", c->code_bias_applied},
                             {"group_delay_from_dcb", c->group_delay_from_dcb},
                             {"carrier_smoothed", c->carrier_smoothed},
                             {"carrier_restarts", c->carrier_restarts}};
    j["rinex"] = rinex;
  }
  j["problem"] = r.problem;
  j["kernel"] = r.kernel;
  j["kernel_spec"] = r.options.kernel;
  j["lag"] = r.options.lag;
  // Only the incremental smoother relinearizes selectively.
  j["relinearize_horizon"] = r.problem != "spp" && r.options.solver == "incremental"
                                 ? nlohmann::json(r.options.relinearize_horizon)
                                 : nlohmann::json(nullptr);
  j["iteration_horizon"] = r.problem != "spp" && r.options.solver == "incremental"
                               ? nlohmann::json(r.options.iteration_horizon)
                               : nlohmann::json(nullptr);
  j["reweight_threshold"] = r.problem != "spp" && r.options.solver == "incremental"
                                ? nlohmann::json(r.options.reweight_threshold)
                                : nlohmann::json(nullptr);
  j["iterations"] = r.problem != "spp" && r.options.solver == "incremental"
                        ? nlohmann::json(r.options.iterations.value_or(defaultIterations(r.problem)))
                        : nlohmann::json(nullptr);
  j["guard_fix_distance_m"] =
      r.options.guard_fix_distance_m ? nlohmann::json(*r.options.guard_fix_distance_m) : nlohmann::json(nullptr);
  j["solver"] = r.problem == "spp" ? "single-epoch" : r.options.solver;
  j["wet_delay"] = r.problem != "spp" && r.options.wet_delay;
  j["epochs"] = {{"read", r.epochs_read}, {"solved", r.epochs_solved}, {"failed", r.epochs_failed},
                 {"failure_reasons", r.failure_reasons}, {"clock_jumps", r.clock_jumps},
                 {"lock_in_recovery", r.lock_in_recovery_epochs},
                 {"clean_regime", r.clean_regime_epochs}, {"start_window", r.start_window_epochs},
                 {"restarts", r.restarts}};
  if (r.auto_fit.attempted > 0 || !r.auto_fit.mixture.empty()) {
    const AutoFitSummary& a = r.auto_fit;
    j["auto_fit"] = {{"attempted", a.attempted},       {"fitted", a.fitted},
                     {"too_few", a.too_few},           {"no_spread", a.no_spread},
                     {"failed", a.failed},             {"not_improved", a.not_improved},
                     {"unsettled", a.unsettled},
                     {"fit_us_mean", a.fit_us_mean},   {"fit_us_max", a.fit_us_max},
                     {"latency_us_p50_fit", a.latency_us_p50_fit},
                     {"latency_us_p50_no_fit", a.latency_us_p50_no_fit},
                     {"mixture", a.mixture}};
  } else {
    j["auto_fit"] = nullptr;
  }
  const long n_truth = r.statistics.epochs_with_truth;
  j["measurements"] = {{"used", r.measurements_used}, {"downweighted", r.measurements_downweighted}};
  j["errors"] = {{"epochs_with_truth", n_truth},
                 {"filtered", errorsJson(r.filtered_errors)},
                 {"smoothed", errorsJson(r.smoothed_errors)}};
  if (auto l = latencyStats(r)) {
    j["latency_us"] = {{"p50", l->p50}, {"p99", l->p99}, {"max", l->max}, {"mean", l->mean}};
    // The smoother's own share (Smoother::update), without building the request.
    const StreamingQuantiles& u = r.statistics.update_us;
    j["latency_us"]["update"] = {{"p50", u.quantile(0.5)}, {"p99", u.quantile(0.99)}};
  } else {
    j["latency_us"] = nullptr;
  }
  const UpdateWork& w = r.updates;
  j["updates"] = {{"cliques_reeliminated", meanMax(w, w.cliques_reeliminated)},
                  {"cliques_backsubstituted", meanMax(w, w.cliques_backsubstituted)},
                  {"weights_checked", meanMax(w, w.weights_checked)},
                  {"factors_relinearized", meanMax(w, w.factors_relinearized)},
                  {"variables_in_window", meanMax(w, w.variables_in_window)}};
  if (r.fault_detection) {
    const FaultDetection& f = *r.fault_detection;
    j["fde"] = {{"precision", f.precision}, {"recall", f.recall}, {"faults", f.faults},
                {"unmatched_faults", f.unmatched}, {"true_positives", f.true_positives},
                {"false_positives", f.false_positives}};
  }
  j["reader"] = {{"issues", r.reader_issue_count}, {"messages", r.reader_issues}};
  if (r.group_delay) {
    const GroupDelaySummary& g = *r.group_delay;
    j["group_delay"] = {{"nav", g.file}, {"satellites", g.satellites}, {"corrected", g.corrected},
                        {"uncorrected_gps", g.uncorrected_gps}, {"varying", g.varying}};
  } else {
    j["group_delay"] = nullptr;
  }
  if (!r.inertial.is_null()) j["imu"] = r.inertial;
  j["warnings"] = r.warnings;
  return j;
}

const char* trajectoryCsvHeader(bool inertial) {
  static const std::string header = std::string(io::TrajectoryWriter::header()) +
                                    ",solved,sx,sy,sz,s_err_2d,s_err_3d,s_clock_m,latency_us,clock_jump,lock_in_recovery,clean_regime,start_window";
  static const std::string with_imu = header + "," + inertialCsvHeader();
  return inertial ? with_imu.c_str() : header.c_str();
}

namespace {

// The columns every problem writes.
std::string commonTrajectoryColumns(const EpochOutcome& e) {
  if (!e.solved) {
    // Same columns, the estimate left empty so that scripts see the gap.
    std::string row = fixed(e.time, 6);
    for (int i = 0; i < 14; ++i) row += ",";  // x .. n_downweighted
    row += ",0";                              // solved
    for (int i = 0; i < 6; ++i) row += ",";   // sx .. s_clock_m
    // Appended piece by piece: GCC 12 warns (-Wrestrict, a false positive)
    // about `"," + std::string` here once this function is inlined.
    row += ',';
    row += fixed(e.latency_us, 2);
    row += ",0,0,0,0";  // clock_jump .. start_window
    return row;
  }
  // The error columns are scored here (scoring.hpp), not by the io row.
  io::TrajectoryRow filtered = io::makeTrajectoryRow(e.time, e.filtered, std::nullopt, e.clock_filtered_m, e.n_used,
                                                     e.n_downweighted);
  if (e.truth) {
    const TruthError error = truthError(e.filtered, *e.truth);
    filtered.enu_error = error.enu;
    filtered.err_2d = error.horizontal_m;
    filtered.err_3d = error.spatial_m;
  }
  std::string row = io::formatTrajectoryRow(filtered);
  row += ",1," + fixed(e.smoothed.x(), 4) + "," + fixed(e.smoothed.y(), 4) + "," + fixed(e.smoothed.z(), 4) + ",";
  if (e.truth) {
    const TruthError error = truthError(e.smoothed, *e.truth);
    row += fixed(error.horizontal_m, 4) + "," + fixed(error.spatial_m, 4);
  } else {
    row += ",";
  }
  row += ',';
  row += fixed(e.clock_smoothed_m, 4);
  row += ',';
  row += fixed(e.latency_us, 2);
  for (bool flag : {e.clock_jump, e.lock_in_recovery, e.clean_regime, e.start_window}) row += flag ? ",1" : ",0";
  return row;
}

}  // namespace

std::string trajectoryCsvRow(const EpochOutcome& e, bool inertial) {
  std::string row = commonTrajectoryColumns(e);
  if (inertial) {
    // An unsolved epoch leaves them empty, like the other estimate columns.
    row += ',';
    row += inertialCsvColumns(e.solved ? e.inertial : std::nullopt, e.filtered);
  }
  return row;
}

const char* measurementsCsvHeader() { return "t,satellite_id,system,whitened_residual,weight,excluded"; }

std::string measurementsCsvRow(const MeasurementOutcome& m) {
  return fixed(m.time, 6) + "," + std::to_string(m.satellite_id) + "," + std::to_string(m.system) + "," +
         number(m.whitened_residual) + "," + number(m.weight) + "," + (m.excluded ? "1" : "0");
}

Result<RunOutputStream> RunOutputStream::open(const std::string& dir, bool inertial) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) return Status::ioError("cannot create '" + dir + "': " + ec.message());
  RunOutputStream s;
  s.dir_ = dir;
  s.inertial_ = inertial;
  s.trajectory_path_ = (fs::path(dir) / "trajectory.csv").string();
  s.measurements_path_ = (fs::path(dir) / "measurements.csv").string();
  for (auto [out, path, header] : {std::tuple{&s.trajectory_, &s.trajectory_path_, trajectoryCsvHeader(inertial)},
                                   std::tuple{&s.measurements_, &s.measurements_path_, measurementsCsvHeader()}}) {
    out->open(*path);
    if (!*out) return Status::ioError("cannot write '" + *path + "'");
    *out << header << '\n';
  }
  return s;
}

void RunOutputStream::addEpoch(const EpochOutcome& epoch) {
  trajectory_ << trajectoryCsvRow(epoch, inertial_) << '\n';
}

void RunOutputStream::addMeasurement(const MeasurementOutcome& m) { measurements_ << measurementsCsvRow(m) << '\n'; }

Status RunOutputStream::finish(const RunResult& result) {
  for (auto [out, path] : {std::pair{&trajectory_, &trajectory_path_}, std::pair{&measurements_, &measurements_path_}}) {
    out->flush();
    if (!*out) return Status::ioError("write to '" + *path + "' failed");
  }
  return io::writeJsonFile((std::filesystem::path(dir_) / "summary.json").string(), summaryJson(result));
}

Status writeRunOutputs(const RunResult& result, const std::string& dir) {
  Result<RunOutputStream> out = RunOutputStream::open(dir, result.problem == "gnss-imu");
  if (!out.ok()) return out.status();
  for (const auto& e : result.epochs) out->addEpoch(e);
  for (const auto& m : result.measurements) out->addMeasurement(m);
  return out->finish(result);
}

}  // namespace fixlag::eval
