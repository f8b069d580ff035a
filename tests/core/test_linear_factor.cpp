// LinearFactor: its residual must reproduce the quadratic ½δᵀHδ − gᵀδ it was
// built from, its Jacobian JᵀJ = H, on vector and SO3 keys, H singular or not.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <string>
#include <vector>

#include "fixlag/core/linear_factor.hpp"
#include "fixlag/core/manifold.hpp"

namespace fixlag {
namespace {

struct Problem {
  std::vector<Key> keys{symbol('x', 0), symbol('r', 0)};
  std::vector<VariableType> types{VariableType::vector(2), VariableType::so3()};
  std::vector<Eigen::VectorXd> lin;
  Eigen::MatrixXd H;
  Eigen::VectorXd g;
};

Eigen::VectorXd quatOf(const Eigen::Vector3d& w) {
  Eigen::VectorXd q(4);
  manifold::matrixToQuaternion(manifold::expSO3(w), q.data());
  return q;
}

Problem makeSetup(bool singular) {
  Problem s;
  s.lin.push_back((Eigen::VectorXd(2) << 1.0, -2.0).finished());
  s.lin.push_back(quatOf(Eigen::Vector3d(0.3, -0.4, 0.2)));
  Eigen::MatrixXd A(singular ? 3 : 5, 5);
  A.setRandom();
  s.H = A.transpose() * A;  // rank 3 when singular
  s.g = Eigen::VectorXd::LinSpaced(5, -1.0, 1.0);
  if (singular) s.g = s.H * Eigen::VectorXd::LinSpaced(5, 0.5, -0.5);  // g in the range of H
  return s;
}

// The values at tangent offset δ from the linearization point.
std::vector<Eigen::VectorXd> at(const Problem& s, const Eigen::VectorXd& delta) {
  std::vector<Eigen::VectorXd> v;
  int off = 0;
  for (std::size_t i = 0; i < s.types.size(); ++i) {
    Eigen::VectorXd y(s.types[i].ambientDim());
    manifold::retract(s.types[i], s.lin[i].data(), delta.data() + off, y.data());
    v.push_back(y);
    off += s.types[i].dim;
  }
  return v;
}

double halfSquaredResidual(const LinearFactor& f, const std::vector<Eigen::VectorXd>& v) {
  std::vector<const double*> x{v[0].data(), v[1].data()};
  Eigen::VectorXd r(f.residualDim());
  EXPECT_TRUE(f.evaluate(x, r, {}));
  return 0.5 * r.squaredNorm();
}

class LinearFactorTest : public ::testing::TestWithParam<bool> {};

TEST_P(LinearFactorTest, ResidualReproducesTheQuadratic) {
  const Problem s = makeSetup(GetParam());
  LinearFactor f(s.keys, s.types, s.lin, s.H, s.g);
  const double c0 = halfSquaredResidual(f, s.lin);
  for (int trial = 0; trial < 5; ++trial) {
    Eigen::VectorXd d = 0.2 * Eigen::VectorXd::Random(5);
    const double expected = 0.5 * d.dot(s.H * d) - s.g.dot(d);
    const double got = halfSquaredResidual(f, at(s, d)) - c0;
    EXPECT_NEAR(got, expected, 1e-10 * (1 + std::abs(expected)));
    // δ recovered from the values.
    const auto v = at(s, d);
    std::vector<const double*> x{v[0].data(), v[1].data()};
    EXPECT_TRUE(f.delta(x).isApprox(d, 1e-10));
  }
}

TEST_P(LinearFactorTest, JacobianGivesHAndMatchesFiniteDifferences) {
  const Problem s = makeSetup(GetParam());
  LinearFactor f(s.keys, s.types, s.lin, s.H, s.g);
  // At the linearization point and away from it (on SO3 the Jacobian carries Jr⁻¹).
  for (double scale : {0.0, 0.3}) {
    const Eigen::VectorXd d0 = scale * Eigen::VectorXd::LinSpaced(5, 1.0, -1.0);
    const auto v = at(s, d0);
    std::vector<const double*> x{v[0].data(), v[1].data()};
    const int m = f.residualDim();
    std::vector<Eigen::MatrixXd> J{Eigen::MatrixXd(m, 2), Eigen::MatrixXd(m, 3)};
    Eigen::VectorXd r(m);
    ASSERT_TRUE(f.evaluate(x, r, J));
    Eigen::MatrixXd Jfull(m, 5);
    Jfull << J[0], J[1];
    if (scale == 0.0) {
      EXPECT_TRUE((Jfull.transpose() * Jfull).isApprox(s.H, 1e-10));
    }
    // Central differences in each key's tangent space at the current values.
    for (std::size_t k = 0; k < 2; ++k) {
      for (int j = 0; j < s.types[k].dim; ++j) {
        const double h = 1e-6;
        Eigen::VectorXd rp(m), rm(m);
        std::vector<Eigen::VectorXd> vp = v, vm = v;
        Eigen::VectorXd e = Eigen::VectorXd::Zero(s.types[k].dim);
        e[j] = h;
        manifold::retract(s.types[k], v[k].data(), e.data(), vp[k].data());
        e[j] = -h;
        manifold::retract(s.types[k], v[k].data(), e.data(), vm[k].data());
        std::vector<const double*> xp{vp[0].data(), vp[1].data()}, xm{vm[0].data(), vm[1].data()};
        ASSERT_TRUE(f.evaluate(xp, rp, {}));
        ASSERT_TRUE(f.evaluate(xm, rm, {}));
        const Eigen::VectorXd fd = (rp - rm) / (2 * h);
        EXPECT_TRUE(fd.isApprox(J[k].col(j), 1e-6) || (fd - J[k].col(j)).norm() < 1e-7)
            << "key " << k << " col " << j;
      }
    }
  }
}

TEST_P(LinearFactorTest, GradientAtLinearizationPointIsMinusG) {
  // ∇(½|r|²) at δ = 0 is Jᵀr = −g.
  const Problem s = makeSetup(GetParam());
  LinearFactor f(s.keys, s.types, s.lin, s.H, s.g);
  std::vector<const double*> x{s.lin[0].data(), s.lin[1].data()};
  const int m = f.residualDim();
  std::vector<Eigen::MatrixXd> J{Eigen::MatrixXd(m, 2), Eigen::MatrixXd(m, 3)};
  Eigen::VectorXd r(m);
  ASSERT_TRUE(f.evaluate(x, r, J));
  Eigen::MatrixXd Jfull(m, 5);
  Jfull << J[0], J[1];
  EXPECT_TRUE((Jfull.transpose() * r).isApprox(-s.g, 1e-9));
  EXPECT_TRUE(f.isLinear());
  EXPECT_EQ(f.totalDim(), 5);
  EXPECT_EQ(f.offsets(), (std::vector<int>{0, 2}));
}

INSTANTIATE_TEST_SUITE_P(FullAndSingular, LinearFactorTest, ::testing::Values(false, true),
                         [](const auto& info) { return info.param ? "SingularH" : "FullRankH"; });

TEST(LinearFactor, RejectsMismatchedSizes) {
  const Problem s = makeSetup(false);
  // H of 4 for keys of 2 + 3 tangent dimensions: invalid, with the sizes.
  const LinearFactor small(s.keys, s.types, s.lin, Eigen::MatrixXd::Identity(4, 4), s.g);
  EXPECT_EQ(small.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(small.status().message().find("H is 4 x 4 and g has 5 entries; give both the keys' "
                                          "stacked tangent dimension (5)"),
            std::string::npos)
      << small.status().message();
  std::vector<const double*> x;
  for (const auto& v : s.lin) x.push_back(v.data());
  Eigen::VectorXd r = Eigen::VectorXd::Zero(small.residualDim());
  EXPECT_FALSE(small.evaluate(x, r, {}));
  // One type short.
  const LinearFactor short_types(s.keys, {s.types[0]}, s.lin, s.H, s.g);
  EXPECT_NE(short_types.status().message().find("2 keys but 1 types"), std::string::npos)
      << short_types.status().message();
  EXPECT_FALSE(short_types.evaluate(x, r, {}));
  EXPECT_TRUE(LinearFactor(s.keys, s.types, s.lin, s.H, s.g).status().ok());
}

}  // namespace
}  // namespace fixlag
