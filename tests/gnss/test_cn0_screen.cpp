// Cn0Screen against C/N0 drawn from a known model: direct signals at
// c(el) = 38 + 10 sin(el) dB-Hz plus a per-satellite offset and white noise,
// reflected ones (NLOS) U(6, 14) dB weaker. The learned template must sit at
// the model's quantile of the direct signal, the reflected lines must be
// down-weighted and the direct ones hardly, also where an elevation band
// holds nothing but reflected lines (a street canyon).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "fixlag/gnss/cn0_screen.hpp"

namespace fixlag::gnss {
namespace {

constexpr double kOffsetHalfWidth = 1.0;  // dB, per satellite, uniform
constexpr double kNoiseSigma = 0.7;       // dB, per epoch

double directLevel(double el_deg) { return 38.0 + 10.0 * std::sin(el_deg * M_PI / 180.0); }

struct Sky {
  std::mt19937_64 rng{7};
  struct Sat {
    double elevation, offset;
    bool reflected;
  };
  std::vector<Sat> sats;
  // Satellites spread over 10-85°; those below `canyon_deg` are all
  // reflected, above it a `nlos_share` of them.
  Sky(int n, double nlos_share, double canyon_deg) {
    std::uniform_real_distribution<double> el(10.0, 85.0), off(-kOffsetHalfWidth, kOffsetHalfWidth), u(0.0, 1.0);
    for (int i = 0; i < n; ++i) {
      const double e = el(rng);
      sats.push_back({e, off(rng), e < canyon_deg || u(rng) < nlos_share});
    }
  }
  std::vector<PseudorangeRecord> epoch(std::vector<bool>& reflected) {
    std::normal_distribution<double> noise(0.0, kNoiseSigma);
    std::uniform_real_distribution<double> drop(6.0, 14.0);
    std::vector<PseudorangeRecord> lines;
    reflected.clear();
    for (const Sat& s : sats) {
      PseudorangeRecord m;
      m.elevation_deg = s.elevation;
      m.variance = 1.0;
      m.cn0_dbhz = std::round(directLevel(s.elevation) + s.offset + noise(rng) - (s.reflected ? drop(rng) : 0.0));
      lines.push_back(m);
      reflected.push_back(s.reflected);
    }
    return lines;
  }
};

// Shares of the lines below `below_deg` whose variance factor is at least
// 8 (a deficit of 3 dB at the default gain): most reflected lines, and only
// the few direct ones more than 3 dB under the template (2.5σ of their
// scatter below its 71 % quantile).
struct Shares {
  double direct_above_8 = 0, reflected_above_8 = 0;
};

Shares screen(Cn0Screen& c, Sky& sky, int epochs, int skip, double below_deg = 90.0) {
  long direct = 0, direct_hit = 0, reflected = 0, reflected_hit = 0;
  std::vector<bool> flags;
  for (int k = 0; k < epochs; ++k) {
    const std::vector<PseudorangeRecord> lines = sky.epoch(flags);
    const std::vector<double>& f = c.update(lines);
    EXPECT_EQ(f.size(), lines.size());
    if (k < skip) continue;
    for (std::size_t i = 0; i < f.size(); ++i) {
      EXPECT_GE(f[i], 1.0);
      if (lines[i].elevation_deg >= below_deg) continue;
      if (flags[i]) {
        ++reflected;
        reflected_hit += f[i] >= 8.0;
      } else {
        ++direct;
        direct_hit += f[i] >= 8.0;
      }
    }
  }
  return {double(direct_hit) / double(std::max(1L, direct)), double(reflected_hit) / double(std::max(1L, reflected))};
}

TEST(Cn0Screen, TemplateIsTheDirectSignalsQuantile) {
  Sky sky(60, 0.3, 0.0);
  Cn0Screen c;
  std::vector<bool> flags;
  for (int k = 0; k < 400; ++k) c.update(sky.epoch(flags));
  // The 80 % quantile of a bin's lines: with 30 % of them reflected (all
  // below the direct ones) it is the 1 − 0.2/0.7 = 71 % quantile of the
  // direct lines, i.e. the level at the bin's satellites plus about
  // +0.6σ of the (offset + noise) scatter, rounding to whole dB included.
  for (double el = 12.5; el < 85; el += 5) {
    const double t = c.expected(el);
    ASSERT_TRUE(std::isfinite(t)) << el;
    EXPECT_NEAR(t, directLevel(el), 1.6) << el;
  }
  EXPECT_FALSE(std::isfinite(Cn0Screen().expected(45.0))) << "nothing learned, no template";
}

TEST(Cn0Screen, ReflectedLinesAreDownWeightedDirectOnesHardly) {
  Sky sky(40, 0.4, 0.0);
  Cn0Screen c;
  const Shares s = screen(c, sky, 600, 100);
  EXPECT_GT(s.reflected_above_8, 0.9);
  EXPECT_LT(s.direct_above_8, 0.03);
  EXPECT_GT(c.screenedLines(), 0);
}

TEST(Cn0Screen, ABandOfOnlyReflectedLinesTakesItsTemplateFromAbove) {
  // Below 40° every line is reflected: the bins there learn the reflected
  // level as their own quantile, and only the bound from the bins above
  // (largest fall 0.15 dB/°, the model falls 0.13 dB/° at 40°) finds them weak.
  Sky sky(40, 0.2, 40.0);
  Cn0Screen c;
  const Shares with_bound = screen(c, sky, 600, 100, 40.0);
  EXPECT_GT(with_bound.reflected_above_8, 0.75);
  EXPECT_LT(screen(c, sky, 100, 0).direct_above_8, 0.03);

  Sky same(40, 0.2, 40.0);
  Cn0ScreenOptions o;
  o.max_falloff_db_per_deg = 10.0;  // no bound worth the name
  o.rising = false;
  Cn0Screen unbounded(o);
  const Shares without = screen(unbounded, same, 600, 100, 40.0);
  EXPECT_LT(without.reflected_above_8, 0.5 * with_bound.reflected_above_8);
}

TEST(Cn0Screen, LinesWithoutCn0OrElevationAreLeftAlone) {
  Cn0Screen c;
  std::vector<PseudorangeRecord> lines(3);
  for (auto& m : lines) {
    m.elevation_deg = 60;
    m.cn0_dbhz = 48;
  }
  for (int k = 0; k < 100; ++k) c.update(lines);
  lines[0].cn0_dbhz = 0;       // no C/N0 in the data
  lines[1].elevation_deg = 0;  // no elevation
  lines[2].cn0_dbhz = 38;      // 10 dB weak: 10^(3·10/10) = 1000
  const std::vector<double>& f = c.update(lines);
  EXPECT_EQ(f[0], 1.0);
  EXPECT_EQ(f[1], 1.0);
  EXPECT_NEAR(f[2], 1000.0, 1e-6);

  // Out-of-range figures are binned at the ends, not cast out of range.
  lines[0].cn0_dbhz = 1e300;
  lines[1].elevation_deg = 1e300;
  EXPECT_EQ(c.update(lines).size(), 3u);
  EXPECT_TRUE(std::isfinite(c.expected(60.0)));
  EXPECT_FALSE(std::isfinite(c.expected(1e300))) << "the top bin: nothing learned there, no template";

  Cn0ScreenOptions off;
  off.enabled = false;
  Cn0Screen none(off);
  EXPECT_EQ(none.update(lines)[2], 1.0);
}

TEST(Cn0Screen, OptionsAreValidated) {
  EXPECT_TRUE(Cn0ScreenOptions().validate().ok());
  auto refused = [](auto edit) {
    Cn0ScreenOptions o;
    edit(o);
    return !o.validate().ok();
  };
  EXPECT_TRUE(refused([](Cn0ScreenOptions& o) { o.bin_deg = 0; }));
  EXPECT_TRUE(refused([](Cn0ScreenOptions& o) { o.quantile = 0.4; }));
  EXPECT_TRUE(refused([](Cn0ScreenOptions& o) { o.min_lines = 0; }));
  EXPECT_TRUE(refused([](Cn0ScreenOptions& o) { o.max_falloff_db_per_deg = -1; }));
  EXPECT_TRUE(refused([](Cn0ScreenOptions& o) { o.gain_db_per_db = 0; }));
  EXPECT_TRUE(refused([](Cn0ScreenOptions& o) { o.max_scale = 0.5; }));
  EXPECT_TRUE(refused([](Cn0ScreenOptions& o) { o.free_db = NAN; }));
}

}  // namespace
}  // namespace fixlag::gnss
