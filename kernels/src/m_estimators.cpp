#include "fixlag/kernels/m_estimators.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>

namespace fixlag {
namespace {
// The constructors' precondition (see the header); the registry's factories check it first.
double positive(double value) {
  assert(value > 0 && std::isfinite(value) && "kernel parameters must be positive and finite");
  return value;
}
}  // namespace

HuberKernel::HuberKernel(double k) : k_(positive(k)) {}
double HuberKernel::rho(double e) const {
  const double a = std::abs(e);
  return a <= k_ ? 0.5 * e * e : k_ * (a - 0.5 * k_);
}
double HuberKernel::derivative(double e) const { return std::clamp(e, -k_, k_); }
double HuberKernel::weight(double e) const {
  const double a = std::abs(e);
  return a <= k_ ? 1.0 : k_ / a;
}

CauchyKernel::CauchyKernel(double k) : k_(positive(k)) {}
double CauchyKernel::rho(double e) const {
  const double u = e / k_;
  return 0.5 * k_ * k_ * std::log1p(u * u);
}
double CauchyKernel::derivative(double e) const { return e * weight(e); }
double CauchyKernel::weight(double e) const {
  const double u = e / k_;
  return 1.0 / (1.0 + u * u);
}

DcsKernel::DcsKernel(double phi) : phi_(positive(phi)) {}
double DcsKernel::scaling(double e) const { return std::min(1.0, 2.0 * phi_ / (phi_ + e * e)); }
double DcsKernel::rho(double e) const {
  const double e2 = e * e;
  if (e2 <= phi_) return 0.5 * e2;
  return 1.5 * phi_ - 2.0 * phi_ * phi_ / (phi_ + e2);
}
double DcsKernel::derivative(double e) const { return e * weight(e); }
double DcsKernel::weight(double e) const {
  const double s = scaling(e);
  return s * s;
}

TukeyKernel::TukeyKernel(double c) : c_(positive(c)) {}
double TukeyKernel::rho(double e) const {
  const double c2 = c_ * c_;
  if (std::abs(e) >= c_) return c2 / 6.0;
  const double v = 1.0 - e * e / c2;
  return c2 / 6.0 * (1.0 - v * v * v);
}
double TukeyKernel::derivative(double e) const { return e * weight(e); }
double TukeyKernel::weight(double e) const {
  if (std::abs(e) >= c_) return 0.0;
  const double v = 1.0 - e * e / (c_ * c_);
  return v * v;
}

GemanMcClureKernel::GemanMcClureKernel(double c) : c_(positive(c)) {}
double GemanMcClureKernel::rho(double e) const {
  const double c2 = c_ * c_, e2 = e * e;
  return 0.5 * c2 * e2 / (c2 + e2);
}
double GemanMcClureKernel::derivative(double e) const { return e * weight(e); }
double GemanMcClureKernel::weight(double e) const {
  const double c2 = c_ * c_;
  const double d = c2 + e * e;
  return (c2 / d) * (c2 / d);  // c⁴/d² without overflowing c⁴ or d²
}

WelschKernel::WelschKernel(double c) : c_(positive(c)) {}
double WelschKernel::rho(double e) const {
  const double u = e / c_;
  return -0.5 * c_ * c_ * std::expm1(-u * u);
}
double WelschKernel::derivative(double e) const { return e * weight(e); }
double WelschKernel::weight(double e) const {
  const double u = e / c_;
  return std::exp(-u * u);
}

}  // namespace fixlag
