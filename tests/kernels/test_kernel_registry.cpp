// The registry: spec parsing, error texts, registration rules and the
// conformance check refusing broken kernels.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "fixlag/kernels/conformance.hpp"
#include "fixlag/kernels/kernel_registry.hpp"

namespace fixlag {
namespace {

TEST(KernelSpec, ParsesNamesAndParameters) {
  std::string error;
  auto s = parseKernelSpec("cauchy", &error);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->name, "cauchy");
  EXPECT_TRUE(s->parameters.empty());

  s = parseKernelSpec("maxmix:w=0.9,0.1:s=1,10", &error);
  ASSERT_TRUE(s) << error;
  EXPECT_EQ(s->name, "maxmix");
  ASSERT_EQ(s->parameters.size(), 2u);
  EXPECT_EQ(s->parameters[0].first, "w");
  EXPECT_EQ(s->parameters[0].second, (std::vector<double>{0.9, 0.1}));
  EXPECT_EQ(s->parameters[1].second, (std::vector<double>{1, 10}));

  s = parseKernelSpec("adaptive:alpha=-inf", &error);
  ASSERT_TRUE(s) << error;
  EXPECT_TRUE(std::isinf(s->parameters[0].second[0]));
}

TEST(KernelSpec, SyntaxErrorsSayWhatIsWrong) {
  std::string error;
  EXPECT_FALSE(parseKernelSpec("", &error));
  EXPECT_NE(error.find("no kernel name"), std::string::npos) << error;
  EXPECT_FALSE(parseKernelSpec("huber:k", &error));
  EXPECT_NE(error.find("'k' is not of the form name=value"), std::string::npos) << error;
  EXPECT_FALSE(parseKernelSpec("huber:k=abc", &error));
  EXPECT_NE(error.find("'abc' is not a number"), std::string::npos) << error;
  EXPECT_FALSE(parseKernelSpec("huber:k=", &error));
  EXPECT_NE(error.find("is not a number"), std::string::npos) << error;
  EXPECT_FALSE(parseKernelSpec("huber:k=1:k=2", &error));
  EXPECT_NE(error.find("given twice"), std::string::npos) << error;
}

TEST(KernelRegistry, BuiltinsAreListedSorted) {
  const KernelRegistry r = KernelRegistry::withBuiltins();
  EXPECT_EQ(r.names(), (std::vector<std::string>{"cauchy", "dcs", "geman-mcclure", "huber", "l2", "skew",
                                                 "switch", "tukey", "welsch"}));
  for (const auto& d : r.descriptors()) {
    EXPECT_FALSE(d->description.empty()) << d->name;
    EXPECT_EQ(d->origin, "built-in");
  }
  EXPECT_EQ(r.find("huber")->parameters.at(0).name, "k");
  EXPECT_EQ(r.find("huber")->parameters.at(0).default_value, std::vector<double>{1.345});
  EXPECT_EQ(r.find("cauchy")->parameters.at(0).default_value, std::vector<double>{2.3849});
  EXPECT_EQ(r.find("dcs")->parameters.at(0).default_value, std::vector<double>{1.0});
}

TEST(KernelRegistry, CreatesWithParameters) {
  const KernelRegistry r = KernelRegistry::withBuiltins();
  const KernelResult huber = r.tryCreate("huber:k=2.0");
  ASSERT_TRUE(huber.ok()) << huber.error;
  EXPECT_EQ(huber.instance->params.scalar("k"), 2.0);
  EXPECT_DOUBLE_EQ(huber.instance->kernel->rho(3.0), 2.0 * (3.0 - 1.0));
  EXPECT_EQ(huber.instance->name(), "huber");
  EXPECT_FALSE(huber.instance->needsSwitchVariable());

  const KernelResult def = r.tryCreate("cauchy");
  ASSERT_TRUE(def.ok());
  EXPECT_EQ(def.instance->params.scalar("k"), 2.3849);
}

TEST(KernelRegistry, UnknownNameListsTheKnownOnes) {
  const KernelRegistry r = KernelRegistry::withBuiltins();
  const KernelResult res = r.tryCreate("cauhcy");
  EXPECT_FALSE(res.ok());
  EXPECT_EQ(res.error, "unknown kernel 'cauhcy'; known: cauchy, dcs, geman-mcclure, huber, l2, skew, switch, tukey, welsch");
  EXPECT_THROW(r.create("cauhcy"), std::invalid_argument);
}

TEST(KernelRegistry, BadParametersSayWhatTheKernelTakes) {
  const KernelRegistry r = KernelRegistry::withBuiltins();
  EXPECT_EQ(r.tryCreate("huber:q=1").error, "huber: parameter 'q' unknown; huber takes k (default 1.345)");
  EXPECT_EQ(r.tryCreate("l2:k=1").error, "l2: parameter 'k' unknown; l2 takes no parameters");
  EXPECT_EQ(r.tryCreate("switch:tau=1").error,
            "switch: parameter 'tau' unknown; switch takes gamma (default 1), sigma (default 1)");
  EXPECT_EQ(r.tryCreate("huber:k=1,2").error, "huber: parameter 'k' takes 1 value(s), got 2");
  EXPECT_EQ(r.tryCreate("huber:k=-1").error, "huber: k must be a positive finite number");
  EXPECT_EQ(r.tryCreate("switch:sigma=0").error, "switch: sigma must be a positive finite number");
  EXPECT_NE(r.tryCreate("huber:k=nan").error.find("NaN"), std::string::npos);
}

TEST(KernelRegistry, SwitchNeedsASwitchVariable) {
  const KernelRegistry r = KernelRegistry::withBuiltins();
  const KernelInstance sw = r.create("switch:gamma=0.9:sigma=0.5");
  EXPECT_TRUE(sw.needsSwitchVariable());
  EXPECT_TRUE(sw.descriptor->needsSwitchVariable());
  EXPECT_EQ(sw.descriptor->family, KernelFamily::kSwitchable);
  EXPECT_FALSE(sw.kernel);
  EXPECT_EQ(sw.switch_parameters.gamma, 0.9);
  EXPECT_EQ(sw.switch_parameters.sigma, 0.5);
}

// Broken kernels the conformance check must refuse.
class OffsetKernel final : public RobustKernel {  // ρ(0) = 1
 public:
  double rho(double e) const override { return 1 + e * e / 2; }
  double derivative(double e) const override { return e; }
  double weight(double) const override { return 1; }
  std::string name() const override { return "offset"; }
};
class WrongDerivativeKernel final : public RobustKernel {  // ρ' twice too large
 public:
  double rho(double e) const override { return e * e / 2; }
  double derivative(double e) const override { return 2 * e; }
  double weight(double) const override { return 1; }
  std::string name() const override { return "wrong-derivative"; }
};
class WrongWeightKernel final : public RobustKernel {  // w ≠ ρ'/e beyond 1
 public:
  double rho(double e) const override { return e * e / 2; }
  double derivative(double e) const override { return e; }
  double weight(double e) const override { return std::abs(e) > 1 ? 0.5 : 1; }
  std::string name() const override { return "wrong-weight"; }
};
class OverflowKernel final : public RobustKernel {  // NaN for large e
 public:
  double rho(double e) const override { return std::abs(e) > 1e5 ? std::nan("") : e * e / 2; }
  double derivative(double e) const override { return e; }
  double weight(double) const override { return 1; }
  std::string name() const override { return "overflow"; }
};
class AsymmetricKernel final : public RobustKernel {  // ρ(e) ≠ ρ(−e)
 public:
  double rho(double e) const override { return e > 0 ? e * e / 2 : e * e / 4 + 0 * e; }
  double derivative(double e) const override { return e > 0 ? e : e / 2; }
  double weight(double e) const override { return e > 0 ? 1 : (e == 0 ? 1 : 0.5); }
  std::string name() const override { return "asymmetric"; }
  bool isSigned() const override { return true; }
};
// Asymmetric formulas but told the norm: its e < 0 branch could never be reached.
class NormOnlyAsymmetricKernel final : public RobustKernel {
 public:
  double rho(double e) const override { return e > 0 ? e * e / 2 : e * e / 4; }
  double derivative(double e) const override { return e > 0 ? e : e / 2; }
  double weight(double e) const override { return e >= 0 ? 1 : 0.5; }
  std::string name() const override { return "norm-only"; }
};
class ThrowingKernel final : public RobustKernel {
 public:
  double rho(double e) const override {
    if (e > 10) throw std::runtime_error("boom");
    return e * e / 2;
  }
  double derivative(double e) const override { return e; }
  double weight(double) const override { return 1; }
  std::string name() const override { return "throwing"; }
};

template <class K>
KernelStatus addKernel(KernelRegistry& r, const std::string& name, KernelFlags flags = {}) {
  KernelDescriptor d;
  d.name = name;
  d.description = "test kernel";
  d.flags = flags;
  d.origin = "test";
  return r.add(d, [](const KernelParams&) { return KernelCreation{std::make_shared<const K>(), {}}; });
}

TEST(KernelConformance, RefusesBrokenKernelsWithTheReason) {
  KernelRegistry r = KernelRegistry::withBuiltins();
  const auto before = r.names();
  auto expectRefused = [&](const KernelStatus& s, const std::string& reason) {
    EXPECT_FALSE(s.ok);
    EXPECT_NE(s.message.find("refused by the conformance check"), std::string::npos) << s.message;
    EXPECT_NE(s.message.find(reason), std::string::npos) << s.message;
  };
  expectRefused(addKernel<OffsetKernel>(r, "offset"), "rho(0) = 1, expected 0");
  expectRefused(addKernel<WrongDerivativeKernel>(r, "wrong-derivative"), "disagrees with finite differences");
  expectRefused(addKernel<WrongWeightKernel>(r, "wrong-weight"), "but derivative(e)/e");
  expectRefused(addKernel<OverflowKernel>(r, "overflow"), "is not finite");
  expectRefused(addKernel<AsymmetricKernel>(r, "asymmetric"), "declared symmetric");
  expectRefused(addKernel<ThrowingKernel>(r, "throwing"), "exception");
  expectRefused(addKernel<NormOnlyAsymmetricKernel>(r, "norm-only", {false, false, false}),
                "takes the residual's norm");
  EXPECT_EQ(r.names(), before);  // nothing half-registered

  // Declared asymmetric, it conforms.
  EXPECT_TRUE(addKernel<AsymmetricKernel>(r, "asymmetric", {false, false, false}).ok);
}

TEST(KernelRegistry, RefusesDuplicatesAndBadNames) {
  KernelRegistry r = KernelRegistry::withBuiltins();
  const KernelStatus dup = addKernel<QuadraticKernel>(r, "huber");
  EXPECT_FALSE(dup.ok);
  EXPECT_NE(dup.message.find("a kernel named 'huber' is already registered (from built-in)"), std::string::npos)
      << dup.message;
  EXPECT_FALSE(addKernel<QuadraticKernel>(r, "Bad Name").ok);
  EXPECT_FALSE(addKernel<QuadraticKernel>(r, "").ok);
  EXPECT_TRUE(addKernel<QuadraticKernel>(r, "my-l2").ok);
  EXPECT_TRUE(r.contains("my-l2"));
}

TEST(KernelConformance, EveryBuiltinConforms) {
  const KernelRegistry r = KernelRegistry::withBuiltins();
  for (const auto& d : r.descriptors()) {
    if (d->needsSwitchVariable()) continue;
    EXPECT_EQ(checkKernelConformance(*r.create(d->name).kernel, d->flags), std::nullopt) << d->name;
  }
  const auto e = conformanceResiduals();
  EXPECT_EQ(*std::max_element(e.begin(), e.end()), 1e6);
  EXPECT_EQ(*std::min_element(e.begin(), e.end()), -1e6);
}

}  // namespace
}  // namespace fixlag
