// addPseudorange, the front door for one pseudorange with a kernel by name:
// what it adds must equal a request built by hand the way the switchable
// constraints are defined (switchable_factor.hpp), and bad input must leave
// the request untouched with a message.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "fixlag/core/key.hpp"
#include "fixlag/factors/pseudorange_model.hpp"
#include "fixlag/gnss/backsubstitution.hpp"
#include "fixlag/gnss/relinearization.hpp"
#include "fixlag/gnss/robust_pseudorange.hpp"
#include "fixlag/kernels/kernel_registry.hpp"
#include "fixlag/kernels/m_estimators.hpp"
#include "fixlag/kernels/switchable_factor.hpp"

namespace fixlag::gnss {
namespace {

const Eigen::Vector3d kSat(15.6e6, 1.2e6, 21.3e6);
constexpr double kRho = 2.2e7;
constexpr double kVar = 9.0;

// A state of the gnss-cv layout with one in-state ISB, near Berlin.
Eigen::VectorXd state() {
  Eigen::VectorXd x(cv_state::dim(1));
  x << 3783000.0, 899000.0, 5038000.0, 1, 2, 3, 100.0, 0.1, 25.0;
  return x;
}

Eigen::VectorXd evalFactor(const Factor& f, const std::vector<Eigen::VectorXd>& x) {
  std::vector<const double*> p;
  for (const auto& v : x) p.push_back(v.data());
  Eigen::VectorXd r(f.residualDim());
  EXPECT_TRUE(f.evaluate(p, r, {}));
  Eigen::VectorXd e = r;
  f.noise().whiten(e);
  return e;
}

PseudorangeTarget cvTarget(int isb_index = -1) {
  PseudorangeTarget t;
  t.state = symbol('x', 4);
  t.layout = GnssStateLayout::constantVelocity(1);
  t.isb_index = isb_index;
  t.time = 12.5;
  return t;
}

TEST(RobustPseudorange, KernelObjectGoesOnTheFactorAsBuiltByHand) {
  const auto cauchy = std::make_shared<const CauchyKernel>(2.3849);
  for (int isb : {-1, 0}) {
    UpdateRequest request;
    request.addFactor(nullptr);  // something already there: the index counts from it
    const PseudorangeTarget t = cvTarget(isb);
    const auto added = addPseudorange(request, t, kSat, kRho, kVar, cauchy);
    ASSERT_TRUE(added.ok()) << added.status().message();
    ASSERT_EQ(request.factors.size(), 2u);
    EXPECT_TRUE(request.variables.empty());
    EXPECT_EQ(added->request_index, 1u);
    EXPECT_EQ(added->switch_key, 0u);
    EXPECT_EQ(request.factors[1].get(), added->factor.get());

    const PseudorangeFactor hand(t.state, t.layout, kSat, kRho, kVar, isb, cauchy);
    EXPECT_EQ(added->factor->keys(), hand.keys());
    EXPECT_EQ(added->factor->kernel(), cauchy.get());
    EXPECT_EQ(std::dynamic_pointer_cast<const PseudorangeFactor>(added->factor)->isbIndex(), isb);
    const Eigen::VectorXd e = evalFactor(*added->factor, {state()});
    EXPECT_EQ(e[0], evalFactor(hand, {state()})[0]);
    // Whitened by σ = 3: (range + clock + isb − ρ) / 3, the ISB only for isb_index 0.
    const double isb_m = isb >= 0 ? 25.0 : 0.0;
    EXPECT_NEAR(e[0], (predictPseudorange(kSat, state().head<3>(), 100.0, isb_m) - kRho) / 3.0, 1e-9);
  }
}

TEST(RobustPseudorange, StaticIsbVariableGivesTheTwoKeyFactor) {
  UpdateRequest request;
  PseudorangeTarget t;
  t.state = symbol('x', 1);
  t.layout = GnssStateLayout::odometry(2);
  t.isb_index = 1;
  t.isb_key = symbol('b', 0);
  const auto added = addPseudorange(request, t, kSat, kRho, kVar, nullptr);
  ASSERT_TRUE(added.ok()) << added.status().message();
  EXPECT_EQ(added->factor->keys(), (std::vector<Key>{t.state, t.isb_key}));
  EXPECT_EQ(added->factor->kernel(), nullptr);
  const PseudorangeFactor hand(t.state, t.isb_key, t.layout, kSat, kRho, kVar, 1);
  Eigen::VectorXd x(odo_state::kDim);
  x << 3783000.0, 899000.0, 5038000.0, 0.3, 100.0, 0.1;
  const Eigen::Vector2d isbs(7.0, -40.0);
  EXPECT_EQ(evalFactor(*added->factor, {x, isbs})[0], evalFactor(hand, {x, isbs})[0]);
  // Component 1 of the ISB variable is the one read: changing component 0 does nothing.
  EXPECT_EQ(evalFactor(*added->factor, {x, Eigen::Vector2d(1e3, -40.0)})[0], evalFactor(hand, {x, isbs})[0]);
}

TEST(RobustPseudorange, KernelInstanceWithoutSwitchUsesItsKernel) {
  const KernelRegistry registry = KernelRegistry::withBuiltins();
  const auto huber = registry.create("huber:k=2.0");
  ASSERT_TRUE(huber.ok()) << huber.status().message();
  UpdateRequest request;
  const auto added = addPseudorange(request, cvTarget(), kSat, kRho, kVar, *huber, symbol('s', 3));
  ASSERT_TRUE(added.ok()) << added.status().message();
  EXPECT_EQ(request.factors.size(), 1u);
  EXPECT_TRUE(request.variables.empty());
  EXPECT_EQ(added->switch_key, 0u);  // the key offered is not used
  EXPECT_EQ(added->factor->kernel(), huber->kernel.get());
}

TEST(RobustPseudorange, SwitchKernelAddsVariableSwitchableFactorAndPrior) {
  const KernelRegistry registry = KernelRegistry::withBuiltins();
  const auto sw = registry.create("switch");
  ASSERT_TRUE(sw.ok()) << sw.status().message();
  ASSERT_TRUE(sw->needsSwitchVariable());
  KernelInstance k = *sw;
  k.switch_parameters.gamma = 0.9;
  k.switch_parameters.sigma = 0.5;
  const Key s = symbol('s', 17);
  const PseudorangeTarget t = cvTarget(0);

  UpdateRequest request;
  const auto added = addPseudorange(request, t, kSat, kRho, kVar, k, s);
  ASSERT_TRUE(added.ok()) << added.status().message();

  // The request as switchable_factor.hpp defines it, built by hand.
  UpdateRequest hand;
  const auto inner = std::make_shared<const PseudorangeFactor>(t.state, t.layout, kSat, kRho, kVar, 0);
  hand.addVector(s, Eigen::VectorXd::Constant(1, 0.9), t.time);
  hand.addFactor(std::make_shared<SwitchableFactor>(inner, s));
  hand.addFactor(std::make_shared<SwitchPriorFactor>(s, k.switch_parameters));

  ASSERT_EQ(request.variables.size(), 1u);
  ASSERT_EQ(request.factors.size(), 2u);
  const NewVariable& v = request.variables[0];
  EXPECT_EQ(v.key, s);
  EXPECT_EQ(v.time, t.time);
  EXPECT_FALSE(v.is_static);
  EXPECT_EQ(v.type.dim, 1);
  EXPECT_EQ(v.initial, hand.variables[0].initial);
  EXPECT_EQ(v.relinearize_threshold, Eigen::VectorXd::Constant(1, relinearization::kSwitch));
  EXPECT_EQ(v.wildfire_threshold, Eigen::VectorXd::Constant(1, backsubstitution::kSwitch));

  EXPECT_EQ(added->switch_key, s);
  EXPECT_EQ(added->request_index, 0u);
  EXPECT_EQ(added->factor->kernel(), nullptr);  // the switch is the robustness
  const auto* wrapper = dynamic_cast<const SwitchableFactor*>(request.factors[0].get());
  ASSERT_NE(wrapper, nullptr);
  EXPECT_EQ(&wrapper->inner(), added->factor.get());
  EXPECT_EQ(wrapper->keys(), hand.factors[0]->keys());
  ASSERT_NE(dynamic_cast<const SwitchPriorFactor*>(request.factors[1].get()), nullptr);
  EXPECT_EQ(request.factors[1]->keys(), std::vector<Key>{s});

  // Same residuals as the hand-built pair, at a switch half-way off.
  const Eigen::VectorXd sv = Eigen::VectorXd::Constant(1, 0.4);
  EXPECT_EQ(evalFactor(*request.factors[0], {state(), sv})[0], evalFactor(*hand.factors[0], {state(), sv})[0]);
  EXPECT_EQ(evalFactor(*request.factors[1], {sv})[0], evalFactor(*hand.factors[1], {sv})[0]);
  // The prior pulls towards γ with σ_Ξ: (0.4 − 0.9) / 0.5.
  EXPECT_NEAR(evalFactor(*request.factors[1], {sv})[0], -1.0, 1e-12);
}

// Each bad input: the request stays as it was and the message names what to fix.
TEST(RobustPseudorange, InvalidInputLeavesTheRequestUnchanged) {
  const KernelRegistry registry = KernelRegistry::withBuiltins();
  const KernelInstance sw = *registry.create("switch");
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  struct Case {
    const char* what;
    PseudorangeTarget target;
    Eigen::Vector3d sat;
    double rho, var;
    bool use_switch;
    Key switch_key;
    const char* message_part;
  };
  PseudorangeTarget bad_layout = cvTarget();
  bad_layout.layout.clock = 40;
  PseudorangeTarget isb_outside = cvTarget(1);  // n_isb = 1
  PseudorangeTarget isb_no_state = cvTarget(0);
  isb_no_state.layout = GnssStateLayout::odometry(1);
  PseudorangeTarget same_keys = cvTarget(0);
  same_keys.layout = GnssStateLayout::odometry(1);
  same_keys.isb_key = same_keys.state;
  PseudorangeTarget nan_time = cvTarget();
  nan_time.time = kNaN;
  const Case cases[] = {
      {"zero variance", cvTarget(), kSat, kRho, 0.0, false, 0, "variance"},
      {"negative variance", cvTarget(), kSat, kRho, -4.0, true, symbol('s', 1), "variance"},
      {"nan variance", cvTarget(), kSat, kRho, kNaN, false, 0, "variance"},
      {"nan pseudorange", cvTarget(), kSat, kNaN, kVar, false, 0, "pseudorange must be finite"},
      {"infinite satellite", cvTarget(), Eigen::Vector3d(1, INFINITY, 0), kRho, kVar, false, 0, "satellite"},
      {"invalid layout", bad_layout, kSat, kRho, kVar, false, 0, "layout"},
      {"isb index outside", isb_outside, kSat, kRho, kVar, false, 0, "isb_index 1"},
      {"isb not in state", isb_no_state, kSat, kRho, kVar, false, 0, "isb_index 0"},
      {"isb key = state", same_keys, kSat, kRho, kVar, false, 0, "isb_key"},
      {"no switch key", cvTarget(), kSat, kRho, kVar, true, 0, "switch_key"},
      {"switch key = state", cvTarget(), kSat, kRho, kVar, true, symbol('x', 4), "switch_key"},
      {"nan time", nan_time, kSat, kRho, kVar, true, symbol('s', 1), "time"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    UpdateRequest request;
    request.addVector(symbol('z', 0), Eigen::VectorXd::Zero(2), 1.0);
    request.addFactor(nullptr);
    const auto added = c.use_switch ? addPseudorange(request, c.target, c.sat, c.rho, c.var, sw, c.switch_key)
                                    : addPseudorange(request, c.target, c.sat, c.rho, c.var, nullptr);
    ASSERT_FALSE(added.ok());
    EXPECT_EQ(added.status().code(), StatusCode::kInvalidArgument);
    EXPECT_NE(added.status().message().find(c.message_part), std::string::npos) << added.status().message();
    EXPECT_EQ(request.variables.size(), 1u);
    EXPECT_EQ(request.factors.size(), 1u);
  }
}

TEST(RobustPseudorange, BadSwitchParametersAreRefused) {
  KernelInstance sw = *KernelRegistry::withBuiltins().create("switch");
  sw.switch_parameters.sigma = 0;
  UpdateRequest request;
  const auto added = addPseudorange(request, cvTarget(), kSat, kRho, kVar, sw, symbol('s', 0));
  ASSERT_FALSE(added.ok());
  EXPECT_NE(added.status().message().find("sigma"), std::string::npos);
  EXPECT_TRUE(request.variables.empty());
  EXPECT_TRUE(request.factors.empty());
}

}  // namespace
}  // namespace fixlag::gnss
