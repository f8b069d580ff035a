// Fault injection: the requested fraction and σ on the real Berlin file,
// reproducibility, the file copy against the in-memory version, and the
// `_faults.txt` list format (round trip, the shared data's own lists).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <tuple>

#include "fixlag/io/load.hpp"
#include "fixlag/eval/fault_injection.hpp"

namespace fs = std::filesystem;
using namespace fixlag;
using fixlag::eval::FaultOptions;
using fixlag::eval::InjectedFault;

namespace {

const std::string kBerlin = std::string(FIXLAG_REPO_DATA_DIR) + "/Berlin_Potsdamer_Platz_Input.txt";

std::vector<Epoch> loadBerlin() {
  auto loaded = io::loadFile(kBerlin);
  if (!loaded.ok()) {
    ADD_FAILURE() << loaded.status().message();
    return {};
  }
  return std::move(loaded->epochs);
}

long countPseudoranges(const std::vector<Epoch>& epochs) {
  long n = 0;
  for (const auto& e : epochs) n += static_cast<long>(e.pseudoranges.size());
  return n;
}

fs::path scratchDir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("fixlag_test_fault_injection_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

bool sameFaults(const std::vector<InjectedFault>& a, const std::vector<InjectedFault>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (a[i].time != b[i].time || a[i].satellite_id != b[i].satellite_id || a[i].system != b[i].system ||
        a[i].fault_m != b[i].fault_m)
      return false;
  return true;
}

using Key = std::tuple<double, int, int>;  // t, satellite, system

std::map<Key, double> byMeasurement(const std::vector<InjectedFault>& faults) {
  std::map<Key, double> m;
  for (const auto& f : faults) m[{f.time, f.satellite_id, f.system}] = f.fault_m;
  return m;
}

// injectFaults() with options that must be accepted.
std::vector<InjectedFault> inject(std::vector<Epoch>& epochs, const FaultOptions& options) {
  Result<std::vector<InjectedFault>> r = eval::injectFaults(epochs, options);
  EXPECT_TRUE(r.ok()) << r.status().message();
  return r.ok() ? std::move(r).value() : std::vector<InjectedFault>{};
}

}  // namespace

TEST(FaultInjection, HitsTheRequestedFractionOnBerlin) {
  const auto clean = loadBerlin();
  const long n = countPseudoranges(clean);
  ASSERT_EQ(n, 20038);  // the bundled file's pseudorange3 lines
  for (double f : {0.1, 0.2, 0.3, 0.4, 0.49}) {
    auto epochs = clean;
    const auto faults = inject(epochs, {f, 50.0, 7});
    const double got = double(faults.size()) / double(n);
    EXPECT_NEAR(got, f, 0.02) << "f = " << f;
    // Binomial: 5 standard deviations is far beyond chance.
    EXPECT_NEAR(got, f, 5.0 * std::sqrt(f * (1 - f) / double(n))) << "f = " << f;
  }
  auto epochs = clean;
  EXPECT_TRUE(inject(epochs, {0.0, 50.0, 7}).empty());
  epochs = clean;
  EXPECT_EQ(long(inject(epochs, {1.0, 50.0, 7}).size()), n);
}

TEST(FaultInjection, MagnitudesAreNormalWithTheRequestedSigma) {
  const auto clean = loadBerlin();
  for (double sigma : {50.0, 10.0}) {
    auto epochs = clean;
    const auto faults = inject(epochs, {0.49, sigma, 11});
    ASSERT_GT(faults.size(), 9000u);
    double sum = 0, sum2 = 0;
    long within1 = 0, within2 = 0;
    for (const auto& f : faults) {
      sum += f.fault_m;
      sum2 += f.fault_m * f.fault_m;
      within1 += std::abs(f.fault_m) < sigma;
      within2 += std::abs(f.fault_m) < 2 * sigma;
    }
    const double m = double(faults.size());
    const double mean = sum / m;
    const double sd = std::sqrt(sum2 / m - mean * mean);
    EXPECT_NEAR(sd / sigma, 1.0, 0.03) << "sigma " << sigma;
    EXPECT_NEAR(mean / sigma, 0.0, 5.0 / std::sqrt(m));
    // Shape of a normal: P(|z| < 1) = 0.6827, P(|z| < 2) = 0.9545.
    EXPECT_NEAR(double(within1) / m, 0.6827, 0.02);
    EXPECT_NEAR(double(within2) / m, 0.9545, 0.01);
  }
}

TEST(FaultInjection, ReproducibleForTheSeedAndNestedAcrossLevels) {
  const auto clean = loadBerlin();
  auto a = clean, b = clean, c = clean, low = clean;
  const auto fa = inject(a, {0.3, 50.0, 7});
  const auto fb = inject(b, {0.3, 50.0, 7});
  const auto fc = inject(c, {0.3, 50.0, 8});
  EXPECT_TRUE(sameFaults(fa, fb));
  EXPECT_FALSE(sameFaults(fa, fc));
  // Another seed picks mostly other measurements.
  const auto ma = byMeasurement(fa);
  long common = 0;
  for (const auto& f : fc) common += ma.count({f.time, f.satellite_id, f.system});
  EXPECT_LT(double(common) / double(fc.size()), 0.4);  // 0.3 expected by chance

  // The faults of f = 0.1 are among those of f = 0.3, same magnitudes.
  const auto fl = inject(low, {0.1, 50.0, 7});
  ASSERT_LT(fl.size(), fa.size());
  for (const auto& f : fl) {
    const auto it = ma.find({f.time, f.satellite_id, f.system});
    ASSERT_NE(it, ma.end());
    EXPECT_EQ(it->second, f.fault_m);
  }
}

TEST(FaultInjection, FaultedFileMatchesTheListAndTheInMemoryVersion) {
  const auto dir = scratchDir("file");
  const auto data = (dir / "faulted_Input.txt").string();
  const auto list = (dir / "faulted_faults.txt").string();
  const FaultOptions options{0.2, 50.0, 3};
  const auto r = eval::writeFaultedFile(kBerlin, data, list, options);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->pseudoranges, 20038);

  auto memory = loadBerlin();
  const auto clean = memory;
  EXPECT_TRUE(sameFaults(inject(memory, options), r->faults));

  const auto faulted = io::loadFile(data);
  ASSERT_TRUE(faulted.ok()) << faulted.status().message();
  ASSERT_TRUE(faulted->issues.empty());
  ASSERT_EQ(faulted->epochs.size(), clean.size());
  const auto expected = byMeasurement(r->faults);
  long changed = 0;
  for (std::size_t k = 0; k < clean.size(); ++k) {
    const auto& ce = clean[k];
    const auto& fe = faulted->epochs[k];
    ASSERT_EQ(ce.pseudoranges.size(), fe.pseudoranges.size());
    ASSERT_EQ(ce.odometry.size(), fe.odometry.size());
    for (std::size_t j = 0; j < ce.odometry.size(); ++j)
      EXPECT_EQ(ce.odometry[j].velocity, fe.odometry[j].velocity);
    for (std::size_t j = 0; j < ce.pseudoranges.size(); ++j) {
      const auto& c = ce.pseudoranges[j];
      const auto& f = fe.pseudoranges[j];
      ASSERT_EQ(c.satellite_id, f.satellite_id);
      EXPECT_EQ(c.satellite, f.satellite);
      EXPECT_EQ(c.variance, f.variance);
      const auto it = expected.find({c.time, c.satellite_id, static_cast<int>(c.system)});
      const double fault = it == expected.end() ? 0.0 : it->second;
      changed += it != expected.end();
      EXPECT_NEAR(f.pseudorange - c.pseudorange, fault, 1e-6);
    }
  }
  EXPECT_EQ(changed, long(r->faults.size()));

  const auto back = eval::readFaultList(list);
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_TRUE(sameFaults(*back, r->faults));  // exact: 0.1 mm values, shortest times
  fs::remove_all(dir);
}

TEST(FaultInjection, ReadsTheSharedFaultLists) {
  const fs::path shared = fs::path(FIXLAG_SHARED_DIR) / "data" / "faults";
  const auto list = shared / "Berlin_Potsdamer_Platz_f0.10_s7_faults.txt";
  const auto input = shared / "Berlin_Potsdamer_Platz_f0.10_s7_Input.txt";
  if (!fs::exists(list) || !fs::exists(input)) GTEST_SKIP() << "no shared data at " << shared;
  const auto r = eval::readFaultList(list.string());
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->size(), 1965u);  // 1966 lines, one header
  // The list describes the shared faulted file: its pseudoranges minus the clean ones.
  const auto clean = loadBerlin();
  const auto faulted = io::loadFile(input.string());
  ASSERT_TRUE(faulted.ok()) << faulted.status().message();
  std::map<Key, double> diff;
  for (std::size_t k = 0; k < clean.size(); ++k)
    for (std::size_t j = 0; j < clean[k].pseudoranges.size(); ++j) {
      const auto& c = clean[k].pseudoranges[j];
      const double d = faulted->epochs[k].pseudoranges[j].pseudorange - c.pseudorange;
      if (d != 0.0) diff[{c.time, c.satellite_id, static_cast<int>(c.system)}] = d;
    }
  EXPECT_EQ(diff.size(), r->size());
  for (const auto& f : *r) {
    const auto it = diff.find({f.time, f.satellite_id, f.system});
    ASSERT_NE(it, diff.end()) << f.time << " " << f.satellite_id;
    EXPECT_NEAR(it->second, f.fault_m, 1e-3);
  }
}

TEST(FaultInjection, RejectsBadListsAndOptions) {
  const auto dir = scratchDir("bad");
  auto write = [&](const std::string& text) {
    const auto p = (dir / "list.txt").string();
    std::ofstream(p) << text;
    return p;
  };
  EXPECT_TRUE(eval::readFaultList(write("# t satid sys fault_m\n\n1.5 12 1 -3.25\n")).ok());
  // A malformed line is a parse error at its file and line, saying what is wrong.
  auto expectParseError = [&](const std::string& text, const std::string& says) {
    const auto r = eval::readFaultList(write(text));
    ASSERT_FALSE(r.ok()) << text;
    EXPECT_EQ(r.status().code(), StatusCode::kParseError);
    EXPECT_NE(r.status().message().find(says), std::string::npos) << r.status().message();
  };
  const std::string list = (dir / "list.txt").string();
  expectParseError("1.5 12 1\n", list + ":1: expected 4 fields (t satid sys fault_m), got 3");
  expectParseError("1.5 12 1 3.0 9\n", list + ":1: expected 4 fields (t satid sys fault_m), got 5");
  expectParseError("1.5 12x 1 3.0\n", list + ":1: bad satellite id '12x'");
  expectParseError("1.5 12 3 3.0\n", list + ":1: bad system '3'");  // 3 is no constellation
  expectParseError("0 1 1 2\nnan 1 1 2\n", list + ":2: bad time 'nan'");
  const auto missing = eval::readFaultList((dir / "missing.txt").string());
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.status().code(), StatusCode::kIoError);
  EXPECT_EQ(missing.status().message(), "cannot open '" + (dir / "missing.txt").string() + "'");

  // Options out of range: a failed Result naming the option, the epochs untouched.
  auto epochs = loadBerlin();
  const auto clean = epochs;
  const auto fraction = eval::injectFaults(epochs, {1.5, 50.0, 7});
  ASSERT_FALSE(fraction.ok());
  EXPECT_EQ(fraction.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(fraction.status().message().find("fault fraction must be in [0, 1]"), std::string::npos)
      << fraction.status().message();
  const auto sigma = eval::injectFaults(epochs, {0.1, -1.0, 7});
  ASSERT_FALSE(sigma.ok());
  EXPECT_EQ(sigma.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(sigma.status().message().find("fault sigma must be finite and >= 0"), std::string::npos)
      << sigma.status().message();
  EXPECT_EQ(eval::checkFaultOptions({1.5, 50.0, 7}).message(), fraction.status().message());
  EXPECT_TRUE(eval::checkFaultOptions({1.0, 0.0, 7}).ok());  // both ends of the ranges are allowed
  ASSERT_EQ(epochs.size(), clean.size());
  for (std::size_t k = 0; k < epochs.size(); ++k)
    for (std::size_t j = 0; j < epochs[k].pseudoranges.size(); ++j)
      ASSERT_EQ(epochs[k].pseudoranges[j].pseudorange, clean[k].pseudoranges[j].pseudorange);

  const auto out = (dir / "o.txt").string();
  const auto r = eval::writeFaultedFile((dir / "missing.txt").string(), out, "", {0.1, 50.0, 7});
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kIoError);
  EXPECT_EQ(r.status().message(), "cannot open '" + (dir / "missing.txt").string() + "'");
  const auto bad_options = eval::writeFaultedFile(kBerlin, out, "", {0.1, -1.0, 7});
  ASSERT_FALSE(bad_options.ok());
  EXPECT_EQ(bad_options.status().code(), StatusCode::kInvalidArgument);
  EXPECT_FALSE(fs::exists(out));  // refused before anything was written
  fs::remove_all(dir);
}

TEST(FaultInjection, NamesFollowTheSharedData) {
  EXPECT_EQ(eval::faultedInputName("Berlin_Potsdamer_Platz", 0.1, 7), "Berlin_Potsdamer_Platz_f0.10_s7_Input.txt");
  EXPECT_EQ(eval::faultListName("Berlin_Potsdamer_Platz", 0.49, 7), "Berlin_Potsdamer_Platz_f0.49_s7_faults.txt");
  EXPECT_EQ(eval::dataStem("/a/b/Berlin_Potsdamer_Platz_Input.txt"), "Berlin_Potsdamer_Platz");
  EXPECT_EQ(eval::dataStem("suburban_s1_consumer_Input.txt"), "suburban_s1_consumer");
  EXPECT_EQ(eval::dataStem("x/plain.txt"), "plain");
}
