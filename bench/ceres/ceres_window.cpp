#include "ceres_window.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <unordered_map>

#include "fixlag/common/constants.hpp"
#include "fixlag/factors/constant_velocity_factor.hpp"
#include "fixlag/factors/gnss_state.hpp"
#include "fixlag/factors/pseudorange_model.hpp"
#include "fixlag/gnss/clock_jump.hpp"
#include "fixlag/gnss/single_epoch_fix.hpp"
#include "fixlag/kernels/m_estimators.hpp"

namespace fixlag::bench {
namespace {

using RowJacobian = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
constexpr int kDim = cv_state::dim(0);  // 8
constexpr double kQIsb = 1e-4;          // m²/s, ISB random walk (PROBLEM.md)

// e = (pred − ρ)/σ, pred = |s − p| + Sagnac + b [+ isb]: on x_k, or on x_k
// and the constellation's ISB variable.
class PseudorangeCost final : public ceres::CostFunction {
 public:
  PseudorangeCost(const Eigen::Vector3d& satellite, double rho, double sigma, bool with_isb)
      : s_(satellite), rho_(rho), inv_sigma_(1.0 / sigma), with_isb_(with_isb) {
    set_num_residuals(1);
    mutable_parameter_block_sizes()->push_back(kDim);
    if (with_isb) mutable_parameter_block_sizes()->push_back(1);
  }
  bool Evaluate(double const* const* x, double* residual, double** jacobians) const override {
    const Eigen::Map<const Eigen::Vector3d> p(x[0] + cv_state::kPosition);
    Eigen::Vector3d d_dp;
    const double range = sagnacRange(s_, p, jacobians ? &d_dp : nullptr);
    const double isb = with_isb_ ? x[1][0] : 0.0;
    residual[0] = (range + x[0][cv_state::kClock] + isb - rho_) * inv_sigma_;
    if (!std::isfinite(residual[0])) return false;
    if (jacobians && jacobians[0]) {
      Eigen::Map<Eigen::Matrix<double, 1, kDim>> J(jacobians[0]);
      J.setZero();
      J.segment<3>(cv_state::kPosition) = inv_sigma_ * d_dp.transpose();
      J[cv_state::kClock] = inv_sigma_;
    }
    if (with_isb_ && jacobians && jacobians[1]) jacobians[1][0] = inv_sigma_;
    return true;
  }

 private:
  Eigen::Vector3d s_;
  double rho_, inv_sigma_;
  bool with_isb_;
};

// The two variants as fixed-size cost functions (analytic Jacobians).
class PseudorangeFactor final : public ceres::SizedCostFunction<1, kDim> {
 public:
  PseudorangeFactor(const Eigen::Vector3d& s, double rho, double sigma) : cost_(s, rho, sigma, false) {}
  bool Evaluate(double const* const* x, double* r, double** J) const override { return cost_.Evaluate(x, r, J); }

 private:
  PseudorangeCost cost_;
};
class PseudorangeIsbFactor final : public ceres::SizedCostFunction<1, kDim, 1> {
 public:
  PseudorangeIsbFactor(const Eigen::Vector3d& s, double rho, double sigma) : cost_(s, rho, sigma, true) {}
  bool Evaluate(double const* const* x, double* r, double** J) const override { return cost_.Evaluate(x, r, J); }

 private:
  PseudorangeCost cost_;
};

// The constant-velocity and clock factor between x_{k−1} and x_k, whitened
// by L⁻¹ with L Lᵀ = fixlag's ConstantVelocityFactor::covariance (PROBLEM.md's
// covariances, the clock step freed after a discontinuity).
class MotionFactor final : public ceres::SizedCostFunction<kDim, kDim, kDim> {
 public:
  MotionFactor(double dt, const ConstantVelocityNoise& noise) : dt_(dt) {
    const Eigen::Matrix<double, kDim, kDim> cov = ConstantVelocityFactor::covariance(dt, 0, noise);
    const Eigen::LLT<Eigen::Matrix<double, kDim, kDim>> llt(cov);
    W_ = llt.matrixL().solve(Eigen::Matrix<double, kDim, kDim>::Identity());
  }
  bool Evaluate(double const* const* x, double* residual, double** jacobians) const override {
    const Eigen::Map<const Eigen::Matrix<double, kDim, 1>> a(x[0]), b(x[1]);
    Eigen::Matrix<double, kDim, 1> r = b - a;
    r.segment<3>(cv_state::kPosition) -= dt_ * a.segment<3>(cv_state::kVelocity);
    r[cv_state::kClock] -= dt_ * a[cv_state::kDrift];
    Eigen::Map<Eigen::Matrix<double, kDim, 1>> out(residual);
    out = W_ * r;
    if (!jacobians) return true;
    if (jacobians[0]) {
      Eigen::Matrix<double, kDim, kDim> Ja = -Eigen::Matrix<double, kDim, kDim>::Identity();
      Ja.block<3, 3>(cv_state::kPosition, cv_state::kVelocity) = -dt_ * Eigen::Matrix3d::Identity();
      Ja(cv_state::kClock, cv_state::kDrift) = -dt_;
      Eigen::Map<Eigen::Matrix<double, kDim, kDim, Eigen::RowMajor>> J0(jacobians[0]);
      J0 = W_ * Ja;
    }
    if (jacobians[1]) {
      Eigen::Map<Eigen::Matrix<double, kDim, kDim, Eigen::RowMajor>> J1(jacobians[1]);
      J1 = W_;
    }
    return true;
  }

 private:
  double dt_;
  Eigen::Matrix<double, kDim, kDim> W_;
};

// (i_k − i_{k−1}) / σ, σ² = 1e-4 Δ.
class IsbWalkFactor final : public ceres::SizedCostFunction<1, 1, 1> {
 public:
  explicit IsbWalkFactor(double dt) : inv_sigma_(1.0 / std::sqrt(kQIsb * dt)) {}
  bool Evaluate(double const* const* x, double* r, double** J) const override {
    r[0] = (x[1][0] - x[0][0]) * inv_sigma_;
    if (J && J[0]) J[0][0] = -inv_sigma_;
    if (J && J[1]) J[1][0] = inv_sigma_;
    return true;
  }

 private:
  double inv_sigma_;
};

// Diagonal Gaussian prior (x − mean) / σ on an N-vector.
template <int N>
class DiagonalPrior final : public ceres::SizedCostFunction<N, N> {
 public:
  DiagonalPrior(const Eigen::Matrix<double, N, 1>& mean, const Eigen::Matrix<double, N, 1>& sigma)
      : mean_(mean), inv_sigma_(sigma.cwiseInverse()) {}
  bool Evaluate(double const* const* x, double* r, double** J) const override {
    const Eigen::Map<const Eigen::Matrix<double, N, 1>> v(x[0]);
    Eigen::Map<Eigen::Matrix<double, N, 1>> out(r);
    out = (v - mean_).cwiseProduct(inv_sigma_);
    if (J && J[0]) {
      Eigen::Map<Eigen::Matrix<double, N, N, Eigen::RowMajor>> Jm(J[0]);
      Jm = inv_sigma_.asDiagonal();
    }
    return true;
  }

 private:
  Eigen::Matrix<double, N, 1> mean_, inv_sigma_;
};

// The marginalization prior: r = r0 + J0 (x − x0) over the separator
// variables, with J0ᵀJ0 = the Schur complement and J0ᵀr0 = its gradient at
// the marginalization point x0 (all variables are vectors, so x − x0 is
// their tangent).
class MarginalPrior final : public ceres::CostFunction {
 public:
  MarginalPrior(std::vector<int> sizes, Eigen::VectorXd x0, RowJacobian J0, Eigen::VectorXd r0)
      : x0_(std::move(x0)), J0_(std::move(J0)), r0_(std::move(r0)) {
    set_num_residuals(static_cast<int>(r0_.size()));
    *mutable_parameter_block_sizes() = sizes;
    offsets_.reserve(sizes.size());
    int off = 0;
    for (int s : sizes) {
      offsets_.push_back(off);
      off += s;
    }
  }
  bool Evaluate(double const* const* x, double* residual, double** jacobians) const override {
    const std::vector<int32_t>& sizes = parameter_block_sizes();
    Eigen::VectorXd dx(x0_.size());
    for (std::size_t i = 0; i < sizes.size(); ++i)
      for (int j = 0; j < sizes[i]; ++j) dx[offsets_[i] + j] = x[i][j] - x0_[offsets_[i] + j];
    Eigen::Map<Eigen::VectorXd> out(residual, r0_.size());
    out = r0_ + J0_ * dx;
    if (!jacobians) return true;
    for (std::size_t i = 0; i < sizes.size(); ++i)
      if (jacobians[i]) {
        Eigen::Map<RowJacobian> J(jacobians[i], J0_.rows(), sizes[i]);
        J = J0_.middleCols(offsets_[i], sizes[i]);
      }
    return true;
  }

 private:
  Eigen::VectorXd x0_;
  RowJacobian J0_;
  Eigen::VectorXd r0_;
  std::vector<int> offsets_;
};

double microseconds(std::chrono::steady_clock::duration d) {
  return std::chrono::duration<double, std::micro>(d).count();
}

}  // namespace

Result<std::unique_ptr<ceres::LossFunction>> makeCeresLoss(const std::string& kernel) {
  // Ceres' cost is ½ρ(s) with s = e². HuberLoss(a): ρ = s (s ≤ a²), 2a√s − a²
  // beyond, so ½ρ = e²/2 or a(|e| − a/2); CauchyLoss(a): ρ = a² log(1 + s/a²),
  // so ½ρ = (a²/2) log(1 + e²/a²): PROBLEM.md's kernels with k = a.
  if (kernel == "l2") return std::unique_ptr<ceres::LossFunction>();
  if (kernel == "huber") return std::unique_ptr<ceres::LossFunction>(new ceres::HuberLoss(kHuberDefaultK));
  if (kernel == "cauchy") return std::unique_ptr<ceres::LossFunction>(new ceres::CauchyLoss(kCauchyDefaultK));
  return Status::invalidArgument("kernel '" + kernel + "': the Ceres window runs l2, huber and cauchy");
}

Result<std::unique_ptr<CeresWindow>> CeresWindow::make(const CeresWindowOptions& options) {
  if (!(options.lag > 0)) return Status::invalidArgument("the lag must be > 0 s");
  if (options.max_iterations < 1) return Status::invalidArgument("max_iterations must be >= 1");
  Result<std::unique_ptr<ceres::LossFunction>> loss = makeCeresLoss(options.kernel);
  if (!loss.ok()) return loss.status();
  std::unique_ptr<CeresWindow> w(new CeresWindow(options));
  w->loss_ = std::move(loss).value();
  return w;
}

CeresWindow::CeresWindow(const CeresWindowOptions& options) : options_(options) {
  ceres::Problem::Options po;
  po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;  // one loss shared by all pseudoranges
  po.enable_fast_removal = true;                              // marginalization removes a block an epoch
  problem_ = std::make_unique<ceres::Problem>(po);

  solver_options_.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  solver_options_.sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;
  solver_options_.trust_region_strategy_type = options.dogleg ? ceres::DOGLEG : ceres::LEVENBERG_MARQUARDT;
  solver_options_.max_num_iterations = options.max_iterations;
  solver_options_.function_tolerance = options.function_tolerance;
  solver_options_.gradient_tolerance = options.gradient_tolerance;
  solver_options_.parameter_tolerance = options.parameter_tolerance;
  solver_options_.num_threads = 1;
  solver_options_.logging_type = ceres::SILENT;
  solver_options_.minimizer_progress_to_stdout = false;
}

CeresWindow::~CeresWindow() {
  problem_.reset();  // before the loss and the parameter blocks it refers to
}

// The clock reference and ISB slots by the rule of fixlag's GnssProblemBase
// (gnss/src/gnss_problem_base.hpp, private to the gnss library): the first
// constellation seen is the reference, every other one the next slot.
void CeresWindow::registerConstellations(const Epoch& epoch) {
  for (const auto& m : epoch.pseudoranges) {
    const int sys = static_cast<int>(m.system);
    if (reference_ < 0) reference_ = sys;
    if (sys != reference_ && std::find(isb_systems_.begin(), isb_systems_.end(), sys) == isb_systems_.end())
      isb_systems_.push_back(sys);
  }
}

int CeresWindow::slotOf(int system) const {
  if (system == reference_) return -1;
  const auto it = std::find(isb_systems_.begin(), isb_systems_.end(), system);
  return it == isb_systems_.end() ? -2 : static_cast<int>(it - isb_systems_.begin());
}

bool CeresWindow::hasMeasurementOf(const Epoch& epoch, int slot) const {
  return std::any_of(epoch.pseudoranges.begin(), epoch.pseudoranges.end(),
                     [&](const PseudorangeRecord& m) { return slotOf(static_cast<int>(m.system)) == slot; });
}

double CeresWindow::isbGuess(const Epoch& epoch, int slot, const Eigen::Vector3d& p, double b,
                             double correction) const {
  std::vector<double> r;
  for (const auto& m : epoch.pseudoranges)
    if (slotOf(static_cast<int>(m.system)) == slot) {
      const Eigen::Vector3d s(m.satellite[0], m.satellite[1], m.satellite[2]);
      const double v = m.pseudorange - correction - predictPseudorange(s, p, b);
      if (std::isfinite(v)) r.push_back(v);
    }
  if (r.empty()) return 0.0;
  std::sort(r.begin(), r.end());
  const std::size_t n = r.size();
  return n % 2 ? r[n / 2] : 0.5 * (r[n / 2 - 1] + r[n / 2]);
}

void CeresWindow::addIsb(State& state, std::size_t slot, double value, bool with_prior) {
  state.isb[slot] = value;
  state.has_isb[slot] = 1;
  problem_->AddParameterBlock(&state.isb[slot], 1);
  if (with_prior)  // a chain's first variable: N(value, 1000²)
    problem_->AddResidualBlock(
        new DiagonalPrior<1>(Eigen::Matrix<double, 1, 1>(value), Eigen::Matrix<double, 1, 1>(1000.0)), nullptr,
        &state.isb[slot]);
}

void CeresWindow::dropNewest() {
  State& st = window_.back();
  problem_->RemoveParameterBlock(st.x);  // and every residual block on it
  for (std::size_t c = 0; c < st.has_isb.size(); ++c)
    if (st.has_isb[c]) problem_->RemoveParameterBlock(&st.isb[c]);
  window_.pop_back();
}

bool CeresWindow::addPseudoranges(const Epoch& epoch, State& state, double correction, std::string& why) {
  for (const auto& m : epoch.pseudoranges) {
    const Eigen::Vector3d s(m.satellite[0], m.satellite[1], m.satellite[2]);
    if (!(m.variance > 0) || !std::isfinite(m.variance) || !s.allFinite() || !std::isfinite(m.pseudorange)) {
      why = "could not build the epoch: a pseudorange with a non-finite value or a variance <= 0";
      return false;
    }
  }
  for (const auto& m : epoch.pseudoranges) {
    const int slot = slotOf(static_cast<int>(m.system));
    const Eigen::Vector3d s(m.satellite[0], m.satellite[1], m.satellite[2]);
    const double rho = m.pseudorange - correction, sigma = std::sqrt(m.variance);
    if (slot == -1) {
      problem_->AddResidualBlock(new PseudorangeFactor(s, rho, sigma), loss_.get(), state.x);
    } else if (slot >= 0 && static_cast<std::size_t>(slot) < state.has_isb.size() && state.has_isb[slot]) {
      problem_->AddResidualBlock(new PseudorangeIsbFactor(s, rho, sigma), loss_.get(), state.x,
                                 &state.isb[static_cast<std::size_t>(slot)]);
    }
  }
  return true;
}

bool CeresWindow::addFirst(const Epoch& epoch, std::string& why) {
  gnss::SingleEpochFixOptions o = gnss::robustSingleEpochFixOptions();
  o.reference_constellation = reference_;
  o.isb_constellations = isb_systems_;
  const gnss::SingleEpochFix fix = gnss::solveSingleEpochFix(epoch.pseudoranges, o, clock_correction_);
  if (!fix.ok()) {
    why = "no initial single-epoch fix yet (" + gnss::toString(fix.status) + ")";
    return false;
  }
  const std::size_t slots = isb_systems_.size();
  State& st = window_.emplace_back();
  st.time = epoch.time;
  st.isb.assign(slots, 0.0);
  st.has_isb.assign(slots, 0);
  Eigen::Map<Eigen::Matrix<double, kDim, 1>> x(st.x);
  x.setZero();
  x.segment<3>(cv_state::kPosition) = fix.position;
  x[cv_state::kClock] = fix.clock;
  problem_->AddParameterBlock(st.x, kDim);
  Eigen::Matrix<double, kDim, 1> sigma;
  sigma << 100, 100, 100, 10, 10, 10, 1000, 100;
  problem_->AddResidualBlock(new DiagonalPrior<kDim>(x, sigma), nullptr, st.x);
  for (std::size_t c = 0; c < slots; ++c) {
    if (!hasMeasurementOf(epoch, static_cast<int>(c))) continue;
    double isb = std::numeric_limits<double>::quiet_NaN();
    for (std::size_t j = 0; j < fix.isb_constellations.size(); ++j)
      if (fix.isb_constellations[j] == isb_systems_[c] && fix.isb_observed[j]) isb = fix.isb[static_cast<int>(j)];
    if (!std::isfinite(isb)) isb = isbGuess(epoch, static_cast<int>(c), fix.position, fix.clock, clock_correction_);
    addIsb(st, c, isb, true);
  }
  if (!addPseudoranges(epoch, st, clock_correction_, why)) {
    dropNewest();
    return false;
  }
  return true;
}

bool CeresWindow::addNext(const Epoch& epoch, std::string& why) {
  State& prev = window_.back();
  const double dt = epoch.time - prev.time;
  if (!(dt > 0)) {
    why = "epoch time not after the previous epoch";
    return false;
  }
  // The prediction, and fixlag's clock-jump check on it (GnssProblemBase::checkClock).
  Eigen::Matrix<double, kDim, 1> x = Eigen::Map<const Eigen::Matrix<double, kDim, 1>>(prev.x);
  x.segment<3>(cv_state::kPosition) += dt * x.segment<3>(cv_state::kVelocity);
  x[cv_state::kClock] += dt * x[cv_state::kDrift];
  std::vector<double> residuals;
  residuals.reserve(epoch.pseudoranges.size());
  for (const auto& m : epoch.pseudoranges) {
    const int slot = slotOf(static_cast<int>(m.system));
    double isb = 0;
    if (slot >= 0) {
      if (static_cast<std::size_t>(slot) >= prev.has_isb.size() || !prev.has_isb[slot]) continue;
      isb = prev.isb[static_cast<std::size_t>(slot)];
    } else if (slot < -1) {
      continue;
    }
    const Eigen::Vector3d s(m.satellite[0], m.satellite[1], m.satellite[2]);
    residuals.push_back(m.pseudorange - clock_correction_ -
                        predictPseudorange(s, x.segment<3>(cv_state::kPosition), x[cv_state::kClock], isb));
  }
  const gnss::ClockJumpCheck jump = gnss::checkClockJump(residuals);
  const double correction = clock_correction_ + jump.jump_ms * gnss::kClockJumpUnit;
  ConstantVelocityNoise noise;
  if (jump.discontinuity) {
    x[cv_state::kClock] += jump.remaining_m;
    noise.clock.q_bias = 1e10 / dt;
  }

  const std::size_t slots = isb_systems_.size();
  State& st = window_.emplace_back();  // `prev` stays valid: a deque's push_back keeps references
  st.time = epoch.time;
  st.isb.assign(slots, 0.0);
  st.has_isb.assign(slots, 0);
  Eigen::Map<Eigen::Matrix<double, kDim, 1>>(st.x) = x;
  problem_->AddParameterBlock(st.x, kDim);
  problem_->AddResidualBlock(new MotionFactor(dt, noise), nullptr, prev.x, st.x);
  for (std::size_t c = 0; c < slots; ++c) {
    if (c < prev.has_isb.size() && prev.has_isb[c]) {
      addIsb(st, c, prev.isb[c], false);
      problem_->AddResidualBlock(new IsbWalkFactor(dt), nullptr, &prev.isb[c], &st.isb[c]);
    } else if (hasMeasurementOf(epoch, static_cast<int>(c))) {
      const double guess = isbGuess(epoch, static_cast<int>(c), x.segment<3>(cv_state::kPosition),
                                    x[cv_state::kClock], correction);
      addIsb(st, c, guess, true);
    }
  }
  if (!addPseudoranges(epoch, st, correction, why)) {
    dropNewest();
    return false;
  }
  clock_correction_ = correction;
  return true;
}

void CeresWindow::marginalizeOldest() {
  State& old = window_.front();
  std::vector<double*> dropped{old.x};
  for (std::size_t c = 0; c < old.has_isb.size(); ++c)
    if (old.has_isb[c]) dropped.push_back(&old.isb[c]);

  // Every residual block on a dropped variable (each once).
  std::vector<ceres::ResidualBlockId> blocks, on_block;
  for (double* d : dropped) {
    problem_->GetResidualBlocksForParameterBlock(d, &on_block);
    blocks.insert(blocks.end(), on_block.begin(), on_block.end());
  }
  std::sort(blocks.begin(), blocks.end());
  blocks.erase(std::unique(blocks.begin(), blocks.end()), blocks.end());

  // Layout: dropped variables first, then the separator.
  std::unordered_map<const double*, int> offset;
  std::vector<double*> separator;
  int dm = 0;
  for (double* d : dropped) {
    offset[d] = dm;
    dm += problem_->ParameterBlockSize(d);
  }
  int dim = dm;
  std::vector<std::vector<double*>> params(blocks.size());
  for (std::size_t i = 0; i < blocks.size(); ++i) {
    problem_->GetParameterBlocksForResidualBlock(blocks[i], &params[i]);
    for (double* p : params[i])
      if (offset.emplace(p, dim).second) {
        separator.push_back(p);
        dim += problem_->ParameterBlockSize(p);
      }
  }

  // H = Σ J̃ᵀJ̃, g = Σ J̃ᵀr̃ with the loss applied as Ceres applies it in its
  // own solve (EvaluateResidualBlock with apply_loss_function: for Huber and
  // Cauchy ρ'' ≤ 0, so that is the IRLS scaling √ρ'(s) of r and J).
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(dim, dim);
  Eigen::VectorXd g = Eigen::VectorXd::Zero(dim);
  for (std::size_t i = 0; i < blocks.size(); ++i) {
    const int nr = problem_->GetCostFunctionForResidualBlock(blocks[i])->num_residuals();
    Eigen::VectorXd r(nr);
    std::vector<RowJacobian> J(params[i].size());
    std::vector<double*> jac(params[i].size());
    for (std::size_t k = 0; k < params[i].size(); ++k) {
      J[k].resize(nr, problem_->ParameterBlockSize(params[i][k]));
      jac[k] = J[k].data();
    }
    double cost = 0;
    if (!problem_->EvaluateResidualBlock(blocks[i], true, &cost, r.data(), jac.data())) continue;
    for (std::size_t a = 0; a < params[i].size(); ++a) {
      const int oa = offset[params[i][a]];
      g.segment(oa, J[a].cols()) += J[a].transpose() * r;
      for (std::size_t b = 0; b < params[i].size(); ++b)
        H.block(oa, offset[params[i][b]], J[a].cols(), J[b].cols()) += J[a].transpose() * J[b];
    }
  }

  const int ds = dim - dm;
  if (ds > 0) {
    // Schur complement onto the separator (pseudo-inverse of the dropped
    // block, as fixlag's batch smoother does), then a square root of it.
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> em(H.topLeftCorner(dm, dm));
    const Eigen::VectorXd lm = em.eigenvalues();
    const double tol_m = 1e-12 * std::max(lm.cwiseAbs().maxCoeff(), 1e-300);
    const Eigen::VectorXd inv_m = lm.unaryExpr([&](double l) { return l > tol_m ? 1.0 / l : 0.0; });
    const Eigen::MatrixXd Hmm_inv = em.eigenvectors() * inv_m.asDiagonal() * em.eigenvectors().transpose();
    const Eigen::MatrixXd Hsm = H.bottomLeftCorner(ds, dm);
    Eigen::MatrixXd Hs = H.bottomRightCorner(ds, ds) - Hsm * Hmm_inv * Hsm.transpose();
    Hs = 0.5 * (Hs + Hs.transpose());
    const Eigen::VectorXd gs = g.tail(ds) - Hsm * Hmm_inv * g.head(dm);

    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(Hs);
    const Eigen::VectorXd ls = es.eigenvalues();
    const double tol_s = 1e-12 * std::max(ls.cwiseAbs().maxCoeff(), 1e-300);
    std::vector<int> keep;
    for (int i = 0; i < ds; ++i)
      if (ls[i] > tol_s) keep.push_back(i);
    RowJacobian J0(static_cast<int>(keep.size()), ds);
    Eigen::VectorXd r0(static_cast<int>(keep.size()));
    for (std::size_t i = 0; i < keep.size(); ++i) {
      const double l = ls[keep[i]];
      const Eigen::VectorXd v = es.eigenvectors().col(keep[i]);
      J0.row(static_cast<int>(i)) = std::sqrt(l) * v.transpose();
      r0[static_cast<int>(i)] = v.dot(gs) / std::sqrt(l);  // J0ᵀr0 = gs on the kept subspace
    }
    std::vector<int> sizes;
    Eigen::VectorXd x0(ds);
    int off = 0;
    for (double* p : separator) {
      const int n = problem_->ParameterBlockSize(p);
      sizes.push_back(n);
      x0.segment(off, n) = Eigen::Map<const Eigen::VectorXd>(p, n);
      off += n;
    }
    for (double* d : dropped) problem_->RemoveParameterBlock(d);  // and every residual block on it
    if (!keep.empty())
      problem_->AddResidualBlock(new MarginalPrior(std::move(sizes), std::move(x0), std::move(J0), std::move(r0)),
                                 nullptr, separator);
  } else {
    for (double* d : dropped) problem_->RemoveParameterBlock(d);
  }
  window_.pop_front();
}

CeresEpoch CeresWindow::addEpoch(const Epoch& epoch) {
  const auto start = std::chrono::steady_clock::now();
  CeresEpoch out;
  out.time = epoch.time;
  registerConstellations(epoch);
  std::string why;
  const bool added = window_.empty() ? addFirst(epoch, why) : addNext(epoch, why);
  if (!added) {
    out.failure = why;
    out.latency_us = microseconds(std::chrono::steady_clock::now() - start);
    out.window_epochs = static_cast<int>(window_.size());
    return out;
  }
  ceres::Solver::Summary summary;
  ceres::Solve(solver_options_, problem_.get(), &summary);
  out.iterations = static_cast<int>(summary.iterations.size());
  const State& newest = window_.back();
  out.filtered = Eigen::Map<const Eigen::Vector3d>(newest.x + cv_state::kPosition);
  out.solved = summary.IsSolutionUsable() && out.filtered.allFinite();
  if (!out.solved) out.failure = "ceres: " + summary.message;
  while (window_.size() > 1 && window_.front().time < epoch.time - options_.lag) marginalizeOldest();
  out.latency_us = microseconds(std::chrono::steady_clock::now() - start);
  out.window_epochs = static_cast<int>(window_.size());
  return out;
}

}  // namespace fixlag::bench
