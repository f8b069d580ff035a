// Per-epoch latency of the incremental smoother against the batch one on a
// synthetic problem of the GNSS shape: an 8-dimensional state per epoch
// (position, velocity, clock, drift), 15 non-linear range factors an epoch
// plus a constant-velocity motion factor, 10 Hz.
//
//   bench_smoother_latency [--epochs-after-fill N] [--lags 1,10,30,60] [--no-batch]
//
// Prints p50 / p99 / max of the update wall time (factors added, re-solved,
// marginalized, newest estimate and covariance extracted) over the epochs
// after the window has filled, and the batch/incremental ratio of medians
// measured in the same run.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "fixlag/core/smoother.hpp"

namespace {

using fixlag::Factor;
using fixlag::Key;
using fixlag::NoiseModel;
using fixlag::symbol;

constexpr int kStateDim = 8;
constexpr double kRate = 10.0;
constexpr int kSatellites = 15;

// pred = |s − p| + b, the shape of a pseudorange.
class RangeClockFactor final : public Factor {
 public:
  RangeClockFactor(Key key, Eigen::Vector3d sat, double z, double sigma)
      : Factor({key}, NoiseModel::isotropic(1, sigma)), sat_(sat), z_(z) {}
  bool evaluate(std::span<const double* const> x, Eigen::Ref<Eigen::VectorXd> r,
                std::span<Eigen::MatrixXd> J) const override {
    const Eigen::Map<const Eigen::Vector3d> p(x[0]);
    const Eigen::Vector3d los = p - sat_;
    const double range = los.norm();
    r[0] = range + x[0][6] - z_;
    if (!J.empty()) {
      J[0].setZero();
      J[0].block<1, 3>(0, 0) = (los / range).transpose();
      J[0](0, 6) = 1.0;
    }
    return true;
  }

 private:
  Eigen::Vector3d sat_;
  double z_;
};

// Constant velocity on position and clock: x_k − F x_{k−1}, covariance Q.
class MotionFactor final : public Factor {
 public:
  MotionFactor(Key a, Key b, double dt) : Factor({a, b}, noise(dt)), dt_(dt) {}
  bool evaluate(std::span<const double* const> x, Eigen::Ref<Eigen::VectorXd> r,
                std::span<Eigen::MatrixXd> J) const override {
    const Eigen::Map<const Eigen::Matrix<double, kStateDim, 1>> x0(x[0]), x1(x[1]);
    const auto F = transition(dt_);
    r = x1 - F * x0;
    if (!J.empty()) {
      J[0] = -F;
      J[1].setIdentity();
    }
    return true;
  }
  static Eigen::Matrix<double, kStateDim, kStateDim> transition(double dt) {
    Eigen::Matrix<double, kStateDim, kStateDim> F = Eigen::Matrix<double, kStateDim, kStateDim>::Identity();
    F.block<3, 3>(0, 3) = dt * Eigen::Matrix3d::Identity();
    F(6, 7) = dt;
    return F;
  }

 private:
  static fixlag::Result<fixlag::NoiseModelPtr> noise(double dt) {
    Eigen::MatrixXd Q = Eigen::MatrixXd::Zero(kStateDim, kStateDim);
    const double qa = 1.0, qb = 0.1, qd = 0.01;
    for (int i = 0; i < 3; ++i) {
      Q(i, i) = qa * dt * dt * dt / 3;
      Q(i, i + 3) = Q(i + 3, i) = qa * dt * dt / 2;
      Q(i + 3, i + 3) = qa * dt;
    }
    Q(6, 6) = qb * dt + qd * dt * dt * dt / 3;
    Q(6, 7) = Q(7, 6) = qd * dt * dt / 2;
    Q(7, 7) = qd * dt;
    return NoiseModel::covariance(Q);
  }
  double dt_;
};

class PriorFactor final : public Factor {
 public:
  PriorFactor(Key key, Eigen::VectorXd mean, Eigen::VectorXd sigmas)
      : Factor({key}, NoiseModel::diagonal(sigmas)), mean_(std::move(mean)) {}
  bool evaluate(std::span<const double* const> x, Eigen::Ref<Eigen::VectorXd> r,
                std::span<Eigen::MatrixXd> J) const override {
    r = Eigen::Map<const Eigen::VectorXd>(x[0], mean_.size()) - mean_;
    if (!J.empty()) J[0].setIdentity();
    return true;
  }

 private:
  Eigen::VectorXd mean_;
};

struct Drive {
  std::vector<Eigen::Matrix<double, kStateDim, 1>> truth;
  std::vector<std::vector<std::pair<Eigen::Vector3d, double>>> ranges;
};

// A car on a 200 m circle near Berlin at 10 m/s; satellites on a 26 560 km
// orbit sphere moving slowly; 3 m range noise.
Drive makeDrive(int epochs, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 3.0);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  const Eigen::Vector3d centre(3785000.0, 900000.0, 5037000.0);
  const Eigen::Vector3d up = centre.normalized();
  const Eigen::Vector3d east = Eigen::Vector3d::UnitZ().cross(up).normalized();
  const Eigen::Vector3d north = up.cross(east);
  std::vector<Eigen::Vector3d> dirs;
  while (static_cast<int>(dirs.size()) < kSatellites) {
    Eigen::Vector3d d(uni(rng), uni(rng), uni(rng));
    if (d.norm() > 1.0 || d.norm() < 0.1) continue;
    d.normalize();
    if (d.dot(up) < 0.2) continue;  // above the horizon, roughly
    dirs.push_back(d);
  }
  Drive drive;
  for (int k = 0; k < epochs; ++k) {
    const double t = k / kRate, w = 10.0 / 200.0;
    Eigen::Matrix<double, kStateDim, 1> x;
    x.head<3>() = centre + 200.0 * (std::cos(w * t) * east + std::sin(w * t) * north);
    x.segment<3>(3) = 10.0 * (-std::sin(w * t) * east + std::cos(w * t) * north);
    x[6] = 1000.0 + 0.5 * t;
    x[7] = 0.5;
    drive.truth.push_back(x);
    std::vector<std::pair<Eigen::Vector3d, double>> epoch;
    for (int s = 0; s < kSatellites; ++s) {
      const Eigen::Vector3d sat = 26560e3 * (dirs[s] + 1e-4 * t * east).normalized();
      epoch.push_back({sat, (sat - x.head<3>()).norm() + x[6] + noise(rng)});
    }
    drive.ranges.push_back(std::move(epoch));
  }
  return drive;
}

struct Figures {
  double p50 = 0, p99 = 0, max = 0, mean_cliques = 0, max_cliques = 0, rms_error = 0;
  int failures = 0;
};

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const double idx = p * (v.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(idx));
  const auto hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (idx - lo) * (v[hi] - v[lo]);
}

Figures runSmoother(fixlag::Smoother& smoother, const Drive& drive, int skip,
                    const Eigen::VectorXd& thresholds) {
  std::vector<double> times, cliques;
  double sq = 0;
  Eigen::Matrix<double, kStateDim, 1> previous;
  Figures out;
  for (std::size_t k = 0; k < drive.truth.size(); ++k) {
    fixlag::UpdateRequest req;
    const Key key = symbol('x', k);
    Eigen::VectorXd init(kStateDim);
    if (k == 0) {
      init = drive.truth[0];
      init.head<3>() += Eigen::Vector3d(5, -3, 4);
      Eigen::VectorXd sig(kStateDim);
      sig << 100, 100, 100, 10, 10, 10, 1000, 100;
      req.addFactor(std::make_shared<PriorFactor>(key, init, sig));
    } else {
      init = MotionFactor::transition(1.0 / kRate) * previous;
      req.addFactor(std::make_shared<MotionFactor>(symbol('x', k - 1), key, 1.0 / kRate));
    }
    req.addVector(key, init, k / kRate);
    req.variables.back().relinearize_threshold = thresholds;
    for (const auto& [sat, z] : drive.ranges[k])
      req.addFactor(std::make_shared<RangeClockFactor>(key, sat, z, 3.0));
    const auto t0 = std::chrono::steady_clock::now();
    const fixlag::UpdateResult r = smoother.update(req);
    const double us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
    if (!r.ok()) {
      ++out.failures;
      continue;
    }
    previous = r.newest_estimate;
    if (static_cast<int>(k) >= skip) {
      times.push_back(us);
      cliques.push_back(r.stats.cliques_reeliminated);
      sq += (r.newest_estimate.head<3>() - drive.truth[k].head<3>()).squaredNorm();
    }
  }
  out.p50 = percentile(times, 0.5);
  out.p99 = percentile(times, 0.99);
  out.max = times.empty() ? 0 : *std::max_element(times.begin(), times.end());
  for (double c : cliques) out.mean_cliques += c / cliques.size();
  out.max_cliques = cliques.empty() ? 0 : *std::max_element(cliques.begin(), cliques.end());
  out.rms_error = std::sqrt(sq / std::max<std::size_t>(1, times.size()));
  return out;
}

std::vector<double> parseList(const std::string& s) {
  std::vector<double> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) out.push_back(std::stod(item));
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  int after_fill = 600;
  std::vector<double> lags{1, 10, 30, 60};
  bool batch = true;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--epochs-after-fill" && i + 1 < argc) after_fill = std::atoi(argv[++i]);
    else if (a == "--lags" && i + 1 < argc) lags = parseList(argv[++i]);
    else if (a == "--no-batch") batch = false;
    else {
      std::fprintf(stderr, "usage: %s [--epochs-after-fill N] [--lags 1,10,30,60] [--no-batch]\n", argv[0]);
      return 2;
    }
  }
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // figures appear as they are measured
  std::printf("GNSS-shaped synthetic problem: %d-dim state, %d range factors + 1 motion factor per epoch, %.0f Hz\n",
              kStateDim, kSatellites, kRate);
  std::printf("latency per update in microseconds, over %d epochs after the window filled\n\n", after_fill);
  std::printf("%-6s %-12s %9s %9s %9s %14s %9s %8s\n\n", "lag_s", "solver", "p50", "p99", "max",
              "cliques_mean", "rms_m", "failed");
  // Two relinearization settings: the generic 0.1 on every component (what
  // GTSAM's default does), and thresholds set from the factors' curvature:
  // the range is linear in position to δ²/(2·2e7 m) (2.5e-6 m at δ = 10 m),
  // and velocity, clock and drift enter only linear factors.
  Eigen::VectorXd generic = Eigen::VectorXd::Constant(kStateDim, 0.1);
  Eigen::VectorXd curvature(kStateDim);
  curvature << 10, 10, 10, 100, 100, 100, 1e3, 1e3;
  const std::vector<std::pair<const char*, Eigen::VectorXd>> settings{{"curvature", curvature},
                                                                      {"generic-0.1", generic}};
  for (const auto& [name, thresholds] : settings) {
    std::printf("relinearization thresholds: %s\n", name);
    double p99_at_1 = 0, p99_at_60 = 0;
    for (double lag : lags) {
      const int skip = static_cast<int>(lag * kRate) + 1;
      const Drive drive = makeDrive(skip + after_fill, 42);
      fixlag::SmootherOptions options;
      options.lag = lag;
      auto inc = fixlag::makeIncrementalSmoother(options).value();
      const Figures fi = runSmoother(*inc, drive, skip, thresholds);
      std::printf("%-6g %-12s %9.1f %9.1f %9.1f %14.2f %9.3f %8d\n", lag, "incremental", fi.p50,
                  fi.p99, fi.max, fi.mean_cliques, fi.rms_error, fi.failures);
      if (lag == 1) p99_at_1 = fi.p99;
      if (lag == 60) p99_at_60 = fi.p99;
      if (batch) {
        auto bat = fixlag::makeBatchSmoother(options).value();
        // The batch smoother is slow at long lags: time a shorter stretch.
        const int batch_epochs =
            std::min<int>(drive.truth.size(), skip + std::min(after_fill, 100));
        Drive shorter = drive;
        shorter.truth.resize(batch_epochs);
        shorter.ranges.resize(batch_epochs);
        const Figures fb = runSmoother(*bat, shorter, skip, thresholds);
        std::printf("%-6g %-12s %9.1f %9.1f %9.1f %14s %9.3f %8d   batch/incremental p50 = %.1fx\n",
                    lag, "batch", fb.p50, fb.p99, fb.max, "-", fb.rms_error, fb.failures,
                    fb.p50 / fi.p50);
      }
    }
    if (p99_at_1 > 0 && p99_at_60 > 0)
      std::printf("p99 ratio lag 60 s / lag 1 s (incremental): %.2f\n", p99_at_60 / p99_at_1);
    std::printf("\n");
  }
  return 0;
}
