#include "fixlag/core/linear_factor.hpp"

#include <Eigen/Eigenvalues>
#include <string>

namespace fixlag {

Result<NoiseModelPtr> LinearFactor::unitNoise(const Eigen::MatrixXd& H) {
  return NoiseModel::isotropic(static_cast<int>(std::max<Eigen::Index>(H.rows(), 1)), 1.0);
}

LinearFactor::LinearFactor(std::vector<Key> keys, std::vector<VariableType> types,
                           std::vector<Eigen::VectorXd> linearization_point, Eigen::MatrixXd H,
                           Eigen::VectorXd g)
    : Factor(keys, unitNoise(H)),
      types_(std::move(types)),
      lin_(std::move(linearization_point)),
      H_(std::move(H)),
      g_(std::move(g)) {
  if (types_.size() != keys.size() || lin_.size() != keys.size()) {
    invalidate("LinearFactor: " + std::to_string(keys.size()) + " keys but " +
               std::to_string(types_.size()) + " types and " + std::to_string(lin_.size()) +
               " linearization values; give one type and one linearization value per key");
    return;
  }
  computeOffsets();
}

void LinearFactor::computeOffsets() {
  offsets_.clear();
  int n = 0;
  for (const auto& t : types_) {
    offsets_.push_back(n);
    n += t.dim;
  }
  if (H_.rows() != n || H_.cols() != n || g_.size() != n)
    invalidate("LinearFactor: H is " + std::to_string(H_.rows()) + " x " +
               std::to_string(H_.cols()) + " and g has " + std::to_string(g_.size()) +
               " entries; give both the keys' stacked tangent dimension (" + std::to_string(n) + ")");
}

void LinearFactor::refill(std::span<const Key> keys, std::span<const VariableType> types,
                          std::span<const double* const> linearization_point,
                          const Eigen::Ref<const Eigen::MatrixXd>& H, const Eigen::Ref<const Eigen::VectorXd>& g) {
  assignKeys(keys);
  if (noise().dim() != std::max<Eigen::Index>(H.rows(), 1)) {
    Result<NoiseModelPtr> noise = unitNoise(H);
    if (noise.ok()) assignNoise(std::move(noise).value());
  }
  types_.assign(types.begin(), types.end());
  if (types.size() != keys.size() || linearization_point.size() != keys.size()) {
    invalidate("LinearFactor: " + std::to_string(keys.size()) + " keys but " + std::to_string(types.size()) +
               " types and " + std::to_string(linearization_point.size()) +
               " linearization values; give one type and one linearization value per key");
    return;
  }
  lin_.resize(types_.size());
  for (std::size_t i = 0; i < types_.size(); ++i)
    lin_[i] = Eigen::Map<const Eigen::VectorXd>(linearization_point[i], types_[i].ambientDim());
  H_ = H;
  g_ = g;
  {
    std::lock_guard<std::mutex> lock(sqrt_mutex_);
    sqrt_ready_ = false;
  }
  computeOffsets();
}

void LinearFactor::computeSquareRoot() const {
  // A = Λ^½ Vᵀ and b = Λ^-½ Vᵀ g: AᵀA = H, Aᵀb = g on the range of H.
  const int n = static_cast<int>(H_.rows());
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(0.5 * (H_ + H_.transpose()));
  const Eigen::VectorXd lambda = es.eigenvalues();
  const double tol = 1e-12 * std::max(1.0, lambda.cwiseAbs().maxCoeff());
  A_ = Eigen::MatrixXd::Zero(n, n);
  b_ = Eigen::VectorXd::Zero(n);
  for (int i = 0; i < n; ++i) {
    if (lambda[i] <= tol) continue;
    const double s = std::sqrt(lambda[i]);
    A_.row(i) = s * es.eigenvectors().col(i).transpose();
    b_[i] = es.eigenvectors().col(i).dot(g_) / s;
  }
}

Eigen::VectorXd LinearFactor::delta(std::span<const double* const> x) const {
  Eigen::VectorXd d(H_.rows());
  deltaInto(x, d);
  return d;
}

void LinearFactor::deltaInto(std::span<const double* const> x, Eigen::Ref<Eigen::VectorXd> out) const {
  for (std::size_t i = 0; i < types_.size(); ++i)
    manifold::local(types_[i], lin_[i].data(), x[i], out.data() + offsets_[i]);
}

bool LinearFactor::evaluate(std::span<const double* const> x, Eigen::Ref<Eigen::VectorXd> residual,
                            std::span<Eigen::MatrixXd> jacobians) const {
  if (!status().ok() || x.size() != types_.size()) return false;
  {
    std::lock_guard<std::mutex> lock(sqrt_mutex_);
    if (!sqrt_ready_) computeSquareRoot();
    sqrt_ready_ = true;
  }
  residual = A_ * delta(x) - b_;
  if (!jacobians.empty()) {
    for (std::size_t i = 0; i < types_.size(); ++i) {
      const int d = types_[i].dim;
      jacobians[i] = A_.middleCols(offsets_[i], d) *
                     manifold::localJacobianWrtY(types_[i], lin_[i].data(), x[i]);
    }
  }
  return residual.allFinite();
}

}  // namespace fixlag
