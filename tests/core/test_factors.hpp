// Small factors for the core tests: vector prior, constant-velocity motion,
// position measurement, range to a beacon, single-component measurement,
// scalar measurement with a kernel, and misbehaving factors. State layout:
// [position (d); velocity (d)]. Also used by the plug-in tests.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <limits>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "fixlag/core/factor.hpp"
#include "fixlag/core/noise_model.hpp"
#include "fixlag/core/robust_kernel.hpp"

namespace fixlag::test {

/// x_b − x_a on scalar variables (a random walk), unit-free σ.
class RandomWalk final : public Factor {
 public:
  RandomWalk(Key a, Key b, double sigma) : Factor({a, b}, NoiseModel::isotropic(1, sigma)) {}
  bool evaluate(std::span<const double* const> x, Eigen::Ref<Eigen::VectorXd> r,
                std::span<Eigen::MatrixXd> J) const override {
    r[0] = x[1][0] - x[0][0];
    if (!J.empty()) {
      J[0](0, 0) = -1.0;
      J[1](0, 0) = 1.0;
    }
    return true;
  }
};

/// (k²/2) log(1 + e²/k²): a weight that moves with the residual.
class CauchyLike final : public RobustKernel {
 public:
  explicit CauchyLike(double k = 1.0) : k2_(k * k) {}
  double rho(double e) const override { return 0.5 * k2_ * std::log1p(e * e / k2_); }
  double derivative(double e) const override { return e / (1 + e * e / k2_); }
  double weight(double e) const override { return 1 / (1 + e * e / k2_); }
  std::string name() const override { return "cauchy-like"; }

 private:
  double k2_;
};

/// r = x − mean.
class PriorFactor final : public Factor {
 public:
  PriorFactor(Key key, Eigen::VectorXd mean, Result<NoiseModelPtr> noise)
      : Factor({key}, std::move(noise)), mean_(std::move(mean)) {}
  bool evaluate(std::span<const double* const> x, Eigen::Ref<Eigen::VectorXd> r,
                std::span<Eigen::MatrixXd> J) const override {
    const auto n = mean_.size();
    r = Eigen::Map<const Eigen::VectorXd>(x[0], n) - mean_;
    if (!J.empty()) J[0].setIdentity(n, n);
    return true;
  }

 private:
  Eigen::VectorXd mean_;
};

/// Constant-velocity transition matrix F for position dimension d.
inline Eigen::MatrixXd cvTransition(int d, double dt) {
  Eigen::MatrixXd F = Eigen::MatrixXd::Identity(2 * d, 2 * d);
  F.topRightCorner(d, d) = dt * Eigen::MatrixXd::Identity(d, d);
  return F;
}

/// Process noise of a constant-velocity model driven by white acceleration of
/// spectral density q.
inline Eigen::MatrixXd cvProcessNoise(int d, double dt, double q) {
  Eigen::MatrixXd Q(2 * d, 2 * d);
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(d, d);
  Q << q * dt * dt * dt / 3 * I, q * dt * dt / 2 * I, q * dt * dt / 2 * I, q * dt * I;
  return Q;
}

/// r = x1 − F x0, noise Q (full covariance).
class CvFactor final : public Factor {
 public:
  CvFactor(Key k0, Key k1, int d, double dt, double q)
      : Factor({k0, k1}, NoiseModel::covariance(cvProcessNoise(d, dt, q))),
        F_(cvTransition(d, dt)) {}
  bool evaluate(std::span<const double* const> x, Eigen::Ref<Eigen::VectorXd> r,
                std::span<Eigen::MatrixXd> J) const override {
    const auto n = F_.rows();
    r = Eigen::Map<const Eigen::VectorXd>(x[1], n) - F_ * Eigen::Map<const Eigen::VectorXd>(x[0], n);
    if (!J.empty()) {
      J[0] = -F_;
      J[1].setIdentity(n, n);
    }
    return true;
  }

 private:
  Eigen::MatrixXd F_;
};

/// r = position − z.
class PositionFactor final : public Factor {
 public:
  PositionFactor(Key key, Eigen::VectorXd z, double sigma)
      : Factor({key}, NoiseModel::isotropic(static_cast<int>(z.size()), sigma)), z_(std::move(z)) {}
  bool evaluate(std::span<const double* const> x, Eigen::Ref<Eigen::VectorXd> r,
                std::span<Eigen::MatrixXd> J) const override {
    const auto d = z_.size();
    r = Eigen::Map<const Eigen::VectorXd>(x[0], d) - z_;
    if (!J.empty()) {  // works for [p] and [p; v] variables alike
      J[0].setZero(d, J[0].cols());
      J[0].leftCols(d).setIdentity();
    }
    return true;
  }

 private:
  Eigen::VectorXd z_;
};

/// r = |position − beacon| − range.
class RangeFactor final : public Factor {
 public:
  RangeFactor(Key key, Eigen::VectorXd beacon, double range, double sigma,
              RobustKernelPtr kernel = nullptr)
      : Factor({key}, NoiseModel::isotropic(1, sigma), std::move(kernel)),
        beacon_(std::move(beacon)),
        range_(range) {}
  bool evaluate(std::span<const double* const> x, Eigen::Ref<Eigen::VectorXd> r,
                std::span<Eigen::MatrixXd> J) const override {
    const auto d = beacon_.size();
    const Eigen::VectorXd diff = Eigen::Map<const Eigen::VectorXd>(x[0], d) - beacon_;
    const double rho = diff.norm();
    if (!(rho > 0)) return false;
    r[0] = rho - range_;
    if (!J.empty()) {
      J[0].setZero(1, J[0].cols());
      J[0].leftCols(d) = (diff / rho).transpose();
    }
    return true;
  }

 private:
  Eigen::VectorXd beacon_;
  double range_;
};

/// r = x[index] − z: sees one component only; an optional kernel.
class ComponentFactor final : public Factor {
 public:
  ComponentFactor(Key key, int dim, int index, double z, double sigma, RobustKernelPtr kernel = nullptr)
      : Factor({key}, NoiseModel::isotropic(1, sigma), std::move(kernel)), dim_(dim), index_(index), z_(z) {}
  bool evaluate(std::span<const double* const> x, Eigen::Ref<Eigen::VectorXd> r,
                std::span<Eigen::MatrixXd> J) const override {
    r[0] = x[0][index_] - z_;
    if (!J.empty()) {
      J[0].setZero(1, dim_);
      J[0](0, index_) = 1.0;
    }
    return true;
  }

 private:
  int dim_, index_;
  double z_;
};

/// r = x − z on a scalar variable, with an optional kernel.
class ScalarMeasurement final : public Factor {
 public:
  ScalarMeasurement(Key key, double z, double sigma, RobustKernelPtr kernel = nullptr)
      : Factor({key}, NoiseModel::isotropic(1, sigma), std::move(kernel)), z_(z) {}
  bool evaluate(std::span<const double* const> x, Eigen::Ref<Eigen::VectorXd> r,
                std::span<Eigen::MatrixXd> J) const override {
    r[0] = x[0][0] - z_;
    if (!J.empty()) J[0](0, 0) = 1.0;
    return true;
  }

 private:
  double z_;
};

/// A broken measurement: residual NaN.
class NanFactor final : public Factor {
 public:
  NanFactor(Key key, int dim) : Factor({key}, NoiseModel::isotropic(1, 1.0)), dim_(dim) {}
  bool evaluate(std::span<const double* const>, Eigen::Ref<Eigen::VectorXd> r,
                std::span<Eigen::MatrixXd> J) const override {
    r[0] = std::numeric_limits<double>::quiet_NaN();
    if (!J.empty()) J[0].setZero(1, dim_);
    return true;
  }

 private:
  int dim_;
};

/// A factor that breaks its contract by throwing.
class ThrowingFactor final : public Factor {
 public:
  explicit ThrowingFactor(Key key) : Factor({key}, NoiseModel::isotropic(1, 1.0)) {}
  bool evaluate(std::span<const double* const>, Eigen::Ref<Eigen::VectorXd>,
                std::span<Eigen::MatrixXd>) const override {
    throw std::runtime_error("ThrowingFactor");
  }
};

/// r = Σ_j A_j x_j − b (a general linear measurement).
class LinearMeasurement final : public Factor {
 public:
  LinearMeasurement(std::vector<Key> keys, std::vector<Eigen::MatrixXd> A, Eigen::VectorXd b,
                    Result<NoiseModelPtr> noise)
      : Factor(std::move(keys), std::move(noise)), A_(std::move(A)), b_(std::move(b)) {}
  bool evaluate(std::span<const double* const> x, Eigen::Ref<Eigen::VectorXd> r,
                std::span<Eigen::MatrixXd> J) const override {
    r = -b_;
    for (std::size_t j = 0; j < A_.size(); ++j) {
      r += A_[j] * Eigen::Map<const Eigen::VectorXd>(x[j], A_[j].cols());
      if (!J.empty()) J[j] = A_[j];
    }
    return true;
  }
  const std::vector<Eigen::MatrixXd>& A() const { return A_; }
  const Eigen::VectorXd& b() const { return b_; }

 private:
  std::vector<Eigen::MatrixXd> A_;
  Eigen::VectorXd b_;
};

/// |a − b| ≤ tol · max(1, |b|).
inline bool nearRel(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, double tol) {
  return a.rows() == b.rows() && a.cols() == b.cols() &&
         (a - b).norm() <= tol * std::max(1.0, b.norm());
}

}  // namespace fixlag::test
