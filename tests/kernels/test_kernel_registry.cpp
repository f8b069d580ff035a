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
  Result<KernelSpec> s = parseKernelSpec("cauchy");
  ASSERT_TRUE(s) << s.status().message();
  EXPECT_EQ(s->name, "cauchy");
  EXPECT_TRUE(s->parameters.empty());

  s = parseKernelSpec("maxmix:w=0.9,0.1:s=1,10");
  ASSERT_TRUE(s) << s.status().message();
  EXPECT_EQ(s->name, "maxmix");
  ASSERT_EQ(s->parameters.size(), 2u);
  EXPECT_EQ(s->parameters[0].first, "w");
  EXPECT_EQ(s->parameters[0].second, (std::vector<double>{0.9, 0.1}));
  EXPECT_EQ(s->parameters[1].second, (std::vector<double>{1, 10}));

  s = parseKernelSpec("adaptive:alpha=-inf");
  ASSERT_TRUE(s) << s.status().message();
  EXPECT_TRUE(std::isinf(s->parameters[0].second[0]));
}

TEST(KernelSpec, SyntaxErrorsSayWhatIsWrong) {
  for (const auto& [spec, why] : {std::pair{"", "no kernel name"},
                                  std::pair{"huber:k", "'k' is not of the form name=value"},
                                  std::pair{"huber:k=abc", "parameter 'k': 'abc' is not a number"},
                                  std::pair{"huber:k=", "is not a number"},
                                  std::pair{"huber:k=1:k=2", "parameter 'k' given twice"}}) {
    const Result<KernelSpec> s = parseKernelSpec(spec);
    ASSERT_FALSE(s) << spec;
    EXPECT_EQ(s.status().code(), StatusCode::kInvalidArgument) << spec;
    EXPECT_EQ(s.status().message().rfind(std::string("kernel spec '") + spec + "': ", 0), 0u) << s.status().message();
    EXPECT_NE(s.status().message().find(why), std::string::npos) << s.status().message();
  }
}

TEST(KernelParams, AMissingParameterReadsAsNoValue) {
  KernelParams p;
  p.set("w", {0.9, 0.1});
  EXPECT_EQ(p.scalar("w"), 0.9);
  EXPECT_TRUE(std::isnan(p.scalar("k")));
  EXPECT_TRUE(p.list("k").empty());
  p.set("e", {});
  EXPECT_TRUE(std::isnan(p.scalar("e")));
}

TEST(KernelRegistry, BuiltinsAreListedSorted) {
  const KernelRegistry r = KernelRegistry::withBuiltins();
  EXPECT_EQ(r.names(), (std::vector<std::string>{"auto", "cauchy", "dcs", "geman-mcclure", "huber", "l2", "skew",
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
  const Result<KernelInstance> huber = r.create("huber:k=2.0");
  ASSERT_TRUE(huber.ok()) << huber.status().message();
  EXPECT_EQ(huber->params.scalar("k"), 2.0);
  EXPECT_DOUBLE_EQ(huber->kernel->rho(3.0), 2.0 * (3.0 - 1.0));
  EXPECT_EQ(huber->name(), "huber");
  EXPECT_FALSE(huber->needsSwitchVariable());

  const Result<KernelInstance> def = r.create("cauchy");
  ASSERT_TRUE(def.ok());
  EXPECT_EQ(def->params.scalar("k"), 2.3849);
}

TEST(KernelRegistry, UnknownNameListsTheKnownOnes) {
  const KernelRegistry r = KernelRegistry::withBuiltins();
  const Result<KernelInstance> res = r.create("cauhcy");
  EXPECT_FALSE(res.ok());
  EXPECT_EQ(res.status().code(), StatusCode::kNotFound);
  EXPECT_EQ(res.status().message(),
            "unknown kernel 'cauhcy'; known: auto, cauchy, dcs, geman-mcclure, huber, l2, skew, switch, tukey, welsch");
}

TEST(KernelRegistry, BadParametersSayWhatTheKernelTakes) {
  const KernelRegistry r = KernelRegistry::withBuiltins();
  EXPECT_EQ(r.create("huber:q=1").status().message(), "huber: parameter 'q' unknown; huber takes k (default 1.345)");
  EXPECT_EQ(r.create("l2:k=1").status().message(), "l2: parameter 'k' unknown; l2 takes no parameters");
  EXPECT_EQ(r.create("switch:tau=1").status().message(),
            "switch: parameter 'tau' unknown; switch takes gamma (default 1), sigma (default 1)");
  EXPECT_EQ(r.create("huber:k=1,2").status().message(), "huber: parameter 'k' takes 1 value(s), got 2");
  EXPECT_EQ(r.create("huber:k=-1").status().message(), "huber: k must be a positive finite number");
  EXPECT_EQ(r.create("switch:sigma=0").status().message(), "switch: sigma must be a positive finite number");
  EXPECT_NE(r.create("huber:k=nan").status().message().find("NaN"), std::string::npos);
}

TEST(KernelRegistry, SwitchNeedsASwitchVariable) {
  const KernelRegistry r = KernelRegistry::withBuiltins();
  const Result<KernelInstance> created = r.create("switch:gamma=0.9:sigma=0.5");
  ASSERT_TRUE(created.ok()) << created.status().message();
  const KernelInstance& sw = *created;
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
Status addKernel(KernelRegistry& r, const std::string& name, KernelFlags flags = {}) {
  KernelDescriptor d;
  d.name = name;
  d.description = "test kernel";
  d.flags = flags;
  d.origin = "test";
  return r.add(d, [](const KernelParams&) -> Result<RobustKernelPtr> { return RobustKernelPtr(std::make_shared<const K>()); });
}

TEST(KernelConformance, RefusesBrokenKernelsWithTheReason) {
  KernelRegistry r = KernelRegistry::withBuiltins();
  const auto before = r.names();
  auto expectRefused = [&](const Status& s, const std::string& reason) {
    EXPECT_FALSE(s.ok());
    EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
    EXPECT_EQ(s.message().rfind("kernel '", 0), 0u) << s.message();  // names the kernel first
    EXPECT_NE(s.message().find("refused by the conformance check"), std::string::npos) << s.message();
    EXPECT_NE(s.message().find(reason), std::string::npos) << s.message();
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
  EXPECT_TRUE(addKernel<AsymmetricKernel>(r, "asymmetric", {false, false, false}).ok());
}

TEST(KernelRegistry, RefusesDuplicatesAndBadNames) {
  KernelRegistry r = KernelRegistry::withBuiltins();
  const Status dup = addKernel<QuadraticKernel>(r, "huber");
  EXPECT_FALSE(dup.ok());
  EXPECT_NE(dup.message().find("a kernel named 'huber' is already registered (from built-in)"), std::string::npos)
      << dup.message();
  EXPECT_FALSE(addKernel<QuadraticKernel>(r, "Bad Name").ok());
  EXPECT_FALSE(addKernel<QuadraticKernel>(r, "").ok());
  EXPECT_TRUE(addKernel<QuadraticKernel>(r, "my-l2").ok());
  EXPECT_TRUE(r.contains("my-l2"));
}

TEST(KernelRegistry, ARefusedBuiltinIsAnInternalErrorAndTheRestAreStillAdded) {
  // "huber" taken already: adding the built-ins then refuses that one only.
  KernelRegistry r;
  ASSERT_TRUE(addKernel<QuadraticKernel>(r, "huber").ok());
  const Status s = r.addBuiltins();
  EXPECT_EQ(s.code(), StatusCode::kInternal);
  EXPECT_NE(s.message().find("built-in kernel 'huber' (built-in): a kernel named 'huber' is already registered (from test)"),
            std::string::npos)
      << s.message();
  EXPECT_EQ(r.names(), KernelRegistry::withBuiltins().names());
  EXPECT_EQ(r.find("huber")->origin, "test");
}

TEST(KernelConformance, EveryBuiltinConforms) {
  const KernelRegistry r = KernelRegistry::withBuiltins();
  for (const auto& d : r.descriptors()) {
    if (d->needsSwitchVariable()) continue;
    const Status conforms = checkKernelConformance(*r.create(d->name)->kernel, d->flags);
    EXPECT_TRUE(conforms.ok()) << d->name << ": " << conforms.message();
  }
  const auto e = conformanceResiduals();
  EXPECT_EQ(*std::max_element(e.begin(), e.end()), 1e6);
  EXPECT_EQ(*std::min_element(e.begin(), e.end()), -1e6);
}

}  // namespace
}  // namespace fixlag
