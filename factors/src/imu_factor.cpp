#include "fixlag/factors/imu_factor.hpp"

#include <cmath>
#include <string>

#include "factor_checks.hpp"
#include "fixlag/core/manifold.hpp"
#include "fixlag/common/constants.hpp"
#include "fixlag/factors/gravitation.hpp"

namespace fixlag {

namespace {
Result<NoiseModelPtr> imuNoise(const ImuPreintegration& pim) {
  if (!(pim.dt() > 0))
    return detail::invalidFactor("ImuFactor", "the preintegration holds no samples; give one "
                                              "that integrated the samples between the two epochs");
  Result<NoiseModelPtr> m = NoiseModel::covariance(pim.covariance());
  if (!m) return m.status().withContext("ImuFactor: preintegration covariance");
  return m;
}
}  // namespace

ImuFactor::ImuFactor(Key attitude_i, Key state_i, Key attitude_j, Key state_j, const GnssStateLayout& layout,
                     const ImuPreintegration& preintegration, const Eigen::Vector3d& gravity_reference,
                     std::optional<ImuReintegration> reintegration)
    : Factor({attitude_i, state_i, attitude_j, state_j}, imuNoise(preintegration)),
      layout_(layout),
      pim_(preintegration),
      gravitation_(gravitationEcef(gravity_reference)),
      reintegration_(reintegration) {
  if (reintegration_ && (!(reintegration_->accel_bias > 0) || !(reintegration_->gyro_bias > 0) ||
                         !std::isfinite(reintegration_->accel_bias) || !std::isfinite(reintegration_->gyro_bias)))
    invalidate("ImuFactor: re-integration thresholds must be positive and finite; give thresholds > 0");
  if (reintegration_ && pim_.steps().size() == 0)
    invalidate("ImuFactor: re-integration asked for a preintegration that kept no samples; give one made "
               "with keepSteps()");
  if (!layout.valid() || layout.velocity < 0 || layout.accel_bias < 0 || layout.gyro_bias < 0)
    invalidate("ImuFactor: the layout lacks velocity or an IMU bias; give a layout with position, "
               "velocity and both IMU biases");
  if (!gravitation_.allFinite() || gravity_reference.norm() < 1e6)
    invalidate("ImuFactor: the gravity reference is not near the earth; give an ECEF point "
               "(metres) near the receiver");
}

const ImuPreintegration& ImuFactor::preintegrationAt(const Eigen::Vector3d& ba, const Eigen::Vector3d& bg) const {
  if (!reintegration_) return pim_;
  const ImuReintegration& th = *reintegration_;
  if ((ba - pim_.accelBias()).cwiseAbs().maxCoeff() <= th.accel_bias &&
      (bg - pim_.gyroBias()).cwiseAbs().maxCoeff() <= th.gyro_bias)
    return pim_;
  // Snapped to a grid of half the threshold: the residual depends on the state only.
  const auto snap = [](const Eigen::Vector3d& b, double step) {
    return Eigen::Vector3d((b / step).array().round() * step);
  };
  const Eigen::Vector3d sa = snap(ba, 0.5 * th.accel_bias), sg = snap(bg, 0.5 * th.gyro_bias);
  if (!cached_ || cached_->accelBias() != sa || cached_->gyroBias() != sg) {
    if (!cached_) cached_.emplace();
    pim_.reintegrateInto(sa, sg, *cached_);
    ++reintegrations_;
  }
  return *cached_;
}

bool ImuFactor::evaluate(std::span<const double* const> x, Eigen::Ref<Eigen::VectorXd> residual,
                         std::span<Eigen::MatrixXd> jacobians) const {
  if (!status().ok()) return false;
  const GnssStateLayout& L = layout_;
  if (!detail::shapesMatch(x, residual, jacobians, 9, {3, L.dim, 3, L.dim})) return false;
  const VariableType so3 = VariableType::so3();
  if (!manifold::isValid(so3, x[0]) || !manifold::isValid(so3, x[2])) return false;
  if (!detail::allFinite(x[1], L.dim) || !detail::allFinite(x[3], L.dim)) return false;
  using manifold::hat;
  using V3 = Eigen::Map<const Eigen::Vector3d>;
  const Eigen::Matrix3d Ri = manifold::quaternionToMatrix(x[0]);
  const Eigen::Matrix3d Rj = manifold::quaternionToMatrix(x[2]);
  const V3 pi(x[1] + L.position), vi(x[1] + L.velocity);
  const V3 pj(x[3] + L.position), vj(x[3] + L.velocity);
  const ImuPreintegration& pim = preintegrationAt(V3(x[1] + L.accel_bias), V3(x[1] + L.gyro_bias));
  const Eigen::Vector3d dba = V3(x[1] + L.accel_bias) - pim.accelBias();
  const Eigen::Vector3d dbg = V3(x[1] + L.gyro_bias) - pim.gyroBias();

  // Bias-corrected preintegrated measurements.
  const Eigen::Vector3d phi_bg = pim.dR_dbg() * dbg;
  const Eigen::Matrix3d dR = pim.deltaR() * manifold::expSO3(phi_bg);
  const Eigen::Vector3d dV = pim.deltaV() + pim.dV_dba() * dba + pim.dV_dbg() * dbg;
  const Eigen::Vector3d dP = pim.deltaP() + pim.dP_dba() * dba + pim.dP_dbg() * dbg;

  const double T = pim.dt();
  const Eigen::Vector3d w_ie(0.0, 0.0, kEarthRotationRate);
  const Eigen::Matrix3d Omega = hat(w_ie);
  const Eigen::Matrix3d E = manifold::expSO3(w_ie * T);
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  const Eigen::Vector3d Gv = (T * I + 0.5 * T * T * Omega) * gravitation_;
  const Eigen::Vector3d Gp = (0.5 * T * T * I + T * T * T / 6.0 * Omega) * gravitation_;
  const Eigen::Vector3d vIi = vi + Omega * pi;  // inertial velocity at i
  const Eigen::Vector3d wv = E * (vj + Omega * pj) - vIi - Gv;
  const Eigen::Vector3d wp = E * pj - pi - vIi * T - Gp;

  const Eigen::Matrix3d M = dR.transpose() * Ri.transpose() * E * Rj;
  const Eigen::Vector3d rphi = manifold::logSO3(M);
  const Eigen::Vector3d uv = Ri.transpose() * wv, up = Ri.transpose() * wp;
  residual.segment<3>(0) = rphi;
  residual.segment<3>(3) = uv - dV;
  residual.segment<3>(6) = up - dP;
  if (!residual.allFinite()) return false;

  if (!jacobians.empty()) {
    const Eigen::Matrix3d Jri = manifold::rightJacobianInverseSO3(rphi);
    const Eigen::Matrix3d RiT = Ri.transpose();
    for (auto& J : jacobians) J.setZero();
    Eigen::MatrixXd& JRi = jacobians[0];
    JRi.block<3, 3>(0, 0) = -Jri * Rj.transpose() * E.transpose() * Ri;
    JRi.block<3, 3>(3, 0) = hat(uv);
    JRi.block<3, 3>(6, 0) = hat(up);

    Eigen::MatrixXd& Jxi = jacobians[1];
    Jxi.block<3, 3>(0, L.gyro_bias) =
        -Jri * M.transpose() * manifold::rightJacobianSO3(phi_bg) * pim.dR_dbg();
    Jxi.block<3, 3>(3, L.position) = -RiT * Omega;
    Jxi.block<3, 3>(3, L.velocity) = -RiT;
    Jxi.block<3, 3>(3, L.accel_bias) = -pim.dV_dba();
    Jxi.block<3, 3>(3, L.gyro_bias) = -pim.dV_dbg();
    Jxi.block<3, 3>(6, L.position) = -RiT * (I + Omega * T);
    Jxi.block<3, 3>(6, L.velocity) = -RiT * T;
    Jxi.block<3, 3>(6, L.accel_bias) = -pim.dP_dba();
    Jxi.block<3, 3>(6, L.gyro_bias) = -pim.dP_dbg();

    jacobians[2].block<3, 3>(0, 0) = Jri;

    Eigen::MatrixXd& Jxj = jacobians[3];
    Jxj.block<3, 3>(3, L.position) = RiT * E * Omega;
    Jxj.block<3, 3>(3, L.velocity) = RiT * E;
    Jxj.block<3, 3>(6, L.position) = RiT * E;
  }
  return true;
}

ImuNavState predictWithImu(const ImuPreintegration& pim, const ImuNavState& at_i, const Eigen::Vector3d& accel_bias,
                           const Eigen::Vector3d& gyro_bias, const Eigen::Vector3d& gravity_reference) {
  using manifold::hat;
  const Eigen::Vector3d dba = accel_bias - pim.accelBias();
  const Eigen::Vector3d dbg = gyro_bias - pim.gyroBias();
  const Eigen::Matrix3d dR = pim.deltaR() * manifold::expSO3(pim.dR_dbg() * dbg);
  const Eigen::Vector3d dV = pim.deltaV() + pim.dV_dba() * dba + pim.dV_dbg() * dbg;
  const Eigen::Vector3d dP = pim.deltaP() + pim.dP_dba() * dba + pim.dP_dbg() * dbg;
  const double T = pim.dt();
  const Eigen::Vector3d g = gravitationEcef(gravity_reference);
  const Eigen::Matrix3d Omega = hat(Eigen::Vector3d(0.0, 0.0, kEarthRotationRate));
  const Eigen::Matrix3d Et = manifold::expSO3(Eigen::Vector3d(0.0, 0.0, kEarthRotationRate) * T).transpose();
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  const Eigen::Vector3d Gv = (T * I + 0.5 * T * T * Omega) * g;
  const Eigen::Vector3d Gp = (0.5 * T * T * I + T * T * T / 6.0 * Omega) * g;
  const Eigen::Vector3d vI = at_i.velocity + Omega * at_i.position;
  ImuNavState out;
  // Residuals of ImuFactor set to zero and solved for the state at j.
  out.attitude = Et * at_i.attitude * dR;
  out.position = Et * (at_i.position + vI * T + Gp + at_i.attitude * dP);
  out.velocity = Et * (vI + Gv + at_i.attitude * dV) - Omega * out.position;
  return out;
}

}  // namespace fixlag
