#include "fixlag/gnss/code_bias_estimation.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <map>

#include "fixlag/common/constants.hpp"
#include "fixlag/common/geodesy.hpp"
#include "fixlag/gnss/atmosphere.hpp"
#include "fixlag/gnss/gnss_time.hpp"
#include "fixlag/gnss/signal_frequency.hpp"

namespace fixlag::gnss {

namespace {

constexpr double kF1 = 1575.42e6, kF2 = 1227.60e6;
constexpr double kGamma = (kF1 / kF2) * (kF1 / kF2);
constexpr double kEarthRadius = 6371e3;

// The value of the first of `codes` present at the satellite, and its code.
const io::ObservationValue* firstPresent(const io::ObservationHeader& header, const io::SatelliteObservations& sat,
                                         const std::vector<std::string>& codes, std::string& which) {
  for (const auto& c : codes) {
    const int i = header.typeIndex(sat.system, c);
    if (i >= 0 && sat.values[static_cast<std::size_t>(i)].present) {
      which = c;
      return &sat.values[static_cast<std::size_t>(i)];
    }
  }
  return nullptr;
}

// The carrier of a code's band and tracking ("L1" for "C1", "L2W" for "C2W"), cycles.
const io::ObservationValue* carrierOf(const io::ObservationHeader& header, const io::SatelliteObservations& sat,
                                      std::string code) {
  code[0] = 'L';
  const int i = header.typeIndex(sat.system, code);
  return i >= 0 && sat.values[static_cast<std::size_t>(i)].present ? &sat.values[static_cast<std::size_t>(i)]
                                                                   : nullptr;
}

}  // namespace

Status CodeBiasEstimationOptions::validate() const {
  if (!(elevation_mask_deg >= 0 && elevation_mask_deg < 90))
    return Status::invalidArgument("code bias estimation: elevation_mask_deg must be in [0, 90); got " +
                                   std::to_string(elevation_mask_deg));
  if (!(shell_height_m > 0 && shell_height_m < 2e6))
    return Status::invalidArgument("code bias estimation: shell_height_m must be in (0, 2e6); got " +
                                   std::to_string(shell_height_m));
  if (!(vtec_node_spacing_s >= 60))
    return Status::invalidArgument("code bias estimation: vtec_node_spacing_s must be >= 60; got " +
                                   std::to_string(vtec_node_spacing_s));
  if (min_arc_ranges < 3)
    return Status::invalidArgument("code bias estimation: min_arc_ranges must be >= 3; got " +
                                   std::to_string(min_arc_ranges));
  if (!(arc_gap_s > 0) || !(slip_jump_m > 0))
    return Status::invalidArgument("code bias estimation: arc_gap_s and slip_jump_m must be > 0");
  if (ca_codes.empty() || p2_codes.empty())
    return Status::invalidArgument("code bias estimation: ca_codes and p2_codes must name at least one code");
  return Status::success();
}

P1C1BiasEstimator::P1C1BiasEstimator(const SatelliteEphemerides& orbits, const SatelliteEphemerides& group_delays,
                                     const io::ObservationHeader& header, const Eigen::Vector3d& receiver,
                                     CodeBiasEstimationOptions options)
    : orbits_(orbits), group_delays_(group_delays), header_(header), receiver_(receiver), options_(std::move(options)) {}

void P1C1BiasEstimator::add(const io::ObservationEpoch& epoch) {
  if (epoch.flag != io::EpochFlag::kOk && epoch.flag != io::EpochFlag::kPowerFailure) return;
  const GpsSeconds t = toGpst(epoch.time, header_.time_system);
  const Geodetic geo = ecefToGeodetic(receiver_);
  const double lambda1 = kSpeedOfLight / kF1, lambda2 = kSpeedOfLight / kF2;
  for (const auto& sat : epoch.satellites) {
    if (sat.system != 'G') continue;
    std::string ca, p2;
    const io::ObservationValue* c1 = firstPresent(header_, sat, options_.ca_codes, ca);
    const io::ObservationValue* p = firstPresent(header_, sat, options_.p2_codes, p2);
    if (!c1 || !p) continue;
    const io::ObservationValue* l1 = carrierOf(header_, sat, ca);
    const io::ObservationValue* l2 = carrierOf(header_, sat, p2);
    if (!l1 || !l2) continue;
    const auto state = orbits_.state('G', sat.prn, t - c1->value / kSpeedOfLight);
    const auto broadcast = group_delays_.state('G', sat.prn, t);
    if (!state || !broadcast) continue;
    const LookAngles look = lookAngles(receiver_, state->position);
    if (look.elevation < options_.elevation_mask_deg * M_PI / 180.0) continue;
    // Thin-shell pierce point and mapping.
    const double shell = kEarthRadius + options_.shell_height_m;
    const double zenith = std::asin(kEarthRadius / shell * std::cos(look.elevation));
    const double psi = M_PI / 2 - look.elevation - zenith;
    const double lat = std::asin(std::sin(geo.lat_rad) * std::cos(psi) +
                                 std::cos(geo.lat_rad) * std::sin(psi) * std::cos(look.azimuth));
    const double lon =
        geo.lon_rad + std::asin(std::clamp(std::sin(psi) * std::sin(look.azimuth) / std::cos(lat), -1.0, 1.0));
    Range r;
    r.t = t;
    r.prn = sat.prn;
    // C1 − P2 with P2 − P1 = c (γ−1) TGD taken off: −(γ−1) I + (C1 − P1) + receiver.
    r.code = c1->value - p->value + kSpeedOfLight * (kGamma - 1) * broadcast->group_delay;
    // λ1 L1 − λ2 L2 = (γ−1) I + constant: negated to carry the code's sign.
    r.carrier = -(lambda1 * l1->value - lambda2 * l2->value);
    r.mapping = 1.0 / std::cos(zenith);
    r.north = (lat - geo.lat_rad) * shell / 1e6;  // 1000 km
    r.east = (lon - geo.lon_rad) * std::cos(geo.lat_rad) * shell / 1e6;
    if (!std::isfinite(r.code) || !std::isfinite(r.carrier) || !std::isfinite(r.north) || !std::isfinite(r.east))
      continue;  // a value the reader let through that no fit can use
    ranges_.push_back(r);
  }
}

Result<CodeBiasEstimate> P1C1BiasEstimator::estimate() const {
  if (const Status s = options_.validate(); !s.ok()) return s;
  // Arcs: per satellite in time order, broken at gaps and carrier slips.
  std::vector<Range> sorted = ranges_;
  std::sort(sorted.begin(), sorted.end(),
            [](const Range& a, const Range& b) { return a.prn != b.prn ? a.prn < b.prn : a.t < b.t; });
  struct Arc {
    std::size_t begin, end;
    double level;
  };
  std::vector<Arc> arcs;
  for (std::size_t i = 0; i < sorted.size();) {
    std::size_t j = i + 1;
    while (j < sorted.size() && sorted[j].prn == sorted[i].prn && sorted[j].t - sorted[j - 1].t <= options_.arc_gap_s &&
           std::abs((sorted[j].code - sorted[j].carrier) - (sorted[j - 1].code - sorted[j - 1].carrier)) <=
               options_.slip_jump_m)
      ++j;
    if (static_cast<int>(j - i) >= options_.min_arc_ranges) {
      double level = 0;
      for (std::size_t k = i; k < j; ++k) level += sorted[k].code - sorted[k].carrier;
      arcs.push_back({i, j, level / static_cast<double>(j - i)});
    }
    i = j;
  }
  std::map<int, int> column_of;  // prn -> bias index
  for (const Arc& a : arcs) column_of.emplace(sorted[a.begin].prn, 0);
  if (column_of.size() < 2)
    return Status::invalidArgument("code bias estimation: fewer than two GPS satellites with a C/A code, an L2 "
                                   "P-code and both carriers over " +
                                   std::to_string(options_.min_arc_ranges) + " epochs");
  int index = 0;
  for (auto& [prn, column] : column_of) column = index++;
  double t0 = sorted[arcs.front().begin].t, t1 = t0;
  for (const Arc& a : arcs)
    for (std::size_t k = a.begin; k < a.end; ++k) t0 = std::min(t0, sorted[k].t), t1 = std::max(t1, sorted[k].t);
  const int nodes = std::max(2, static_cast<int>(std::ceil((t1 - t0) / options_.vtec_node_spacing_s)) + 1);
  const double step = std::max(t1 - t0, 1.0) / (nodes - 1);
  const int satellites = static_cast<int>(column_of.size());
  // Columns: vertical delay at the nodes, north and east gradient, receiver
  // constant, biases of satellites 1..n-1 (satellite 0's is minus their sum).
  const int n = nodes + 3 + satellites - 1;
  Eigen::MatrixXd normal = Eigen::MatrixXd::Zero(n, n);
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(n);
  Eigen::VectorXd row(n);
  auto fill = [&](const Range& r) {
    row.setZero();
    const double f = -(kGamma - 1) * r.mapping;
    const double u = (r.t - t0) / step;
    const int k = std::min(static_cast<int>(u), nodes - 2);
    const double w = u - k;
    row(k) = f * (1 - w);
    row(k + 1) = f * w;
    row(nodes) = f * r.north;
    row(nodes + 1) = f * r.east;
    row(nodes + 2) = 1.0;
    const int c = column_of.at(r.prn);
    if (c == 0) row.segment(nodes + 3, satellites - 1).setConstant(-1.0);
    else row(nodes + 2 + c) = 1.0;
  };
  long count = 0;
  for (const Arc& a : arcs)
    for (std::size_t k = a.begin; k < a.end; ++k) {
      fill(sorted[k]);
      const double y = sorted[k].carrier + a.level;
      normal.selfadjointView<Eigen::Lower>().rankUpdate(row);
      rhs += row * y;
      ++count;
    }
  normal = normal.selfadjointView<Eigen::Lower>();
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(normal, Eigen::EigenvaluesOnly);
  if (!(eig.eigenvalues()(0) > 1e-10 * eig.eigenvalues()(n - 1)))
    return Status::invalidArgument("code bias estimation: the ionosphere and the satellite biases cannot be told "
                                   "apart (too short or too few arcs)");
  const Eigen::VectorXd x = normal.ldlt().solve(rhs);
  double sum_sq = 0;
  for (const Arc& a : arcs)
    for (std::size_t k = a.begin; k < a.end; ++k) {
      fill(sorted[k]);
      const double e = sorted[k].carrier + a.level - row.dot(x);
      sum_sq += e * e;
    }
  CodeBiasEstimate out;
  out.biases.kind = "P1-C1";
  out.ranges = count;
  out.arcs = static_cast<int>(arcs.size());
  out.fit_rms_m = std::sqrt(sum_sq / static_cast<double>(count));
  const double first = -x.segment(nodes + 3, satellites - 1).sum();
  for (const auto& [prn, column] : column_of) {
    const double c1_minus_p1 = column == 0 ? first : x(nodes + 2 + column);
    io::CodeBias b;
    b.system = 'G';
    b.prn = prn;
    b.value_ns = -c1_minus_p1 / kSpeedOfLight * 1e9;  // P1 − C1
    out.biases.satellites.push_back(b);
  }
  return out;
}

}  // namespace fixlag::gnss
