// Throughput of the RINEX front-end: reading a 24 h, 30 s observation file
// (IGS ZIMM, 2021-01-01, 10 types, ~28 k satellite records) and its
// broadcast navigation, and modelling every range (satellite at
// transmission, clock, group delay, Klobuchar, Saastamoinen, a robust fix
// per epoch for the elevations). Target (issue 17): under 2 s for reading
// and modelling; and the same through RinexEpochSource, ionosphere-free,
// with the P1-C1 estimation's extra pass over the file. Prints the best of `--repeat` runs (default 3) per stage.
//   bench_rinex_throughput [OBS NAV] [--repeat N]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>

#include "fixlag/gnss/rinex_epoch_source.hpp"
#include "fixlag/gnss/rinex_pseudoranges.hpp"

namespace {

using Clock = std::chrono::steady_clock;
double seconds(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }

}  // namespace

int main(int argc, char** argv) {
  using namespace fixlag;
  std::string obs = std::string(FIXLAG_SHARED_DIR) + "/data/rinex/igs_zimm_20210101/zimm0010.21o";
  std::string nav = std::string(FIXLAG_SHARED_DIR) + "/data/rinex/igs_zimm_20210101/brdc0010.21n";
  int repeat = 3;
  int positional = 0;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--repeat") == 0 && i + 1 < argc) repeat = std::max(1, std::atoi(argv[++i]));
    else if (positional == 0) obs = argv[i], ++positional;
    else nav = argv[i], ++positional;
  }
  double best_read = 1e9, best_total = 1e9, best_nav = 1e9, best_estimated = 1e9;
  long epochs = 0, ranges = 0, satellites = 0;
  for (int r = 0; r < repeat; ++r) {
    const auto t0 = Clock::now();
    const auto loaded = io::loadRinexNav(nav);
    if (!loaded.ok()) {
      std::fprintf(stderr, "%s\n", loaded.status().message().c_str());
      return 1;
    }
    gnss::BroadcastEphemerides eph;
    eph.add(*loaded);
    const auto t1 = Clock::now();
    // Reading only.
    {
      io::RinexObsReader reader(obs);
      if (!reader.ok()) {
        std::fprintf(stderr, "%s\n", reader.status().message().c_str());
        return 1;
      }
      io::ObservationEpoch e;
      satellites = 0;
      while (reader.next(e) == io::ReadStatus::kOk) satellites += static_cast<long>(e.satellites.size());
    }
    const auto t2 = Clock::now();
    // Reading and modelling.
    io::RinexObsReader reader(obs);
    gnss::PseudorangeModelOptions options;
    options.elevation_mask_deg = 5;
    gnss::RinexPseudoranges converter(eph, reader.header(), options, eph.ionosphere("GPS"));
    io::ObservationEpoch e;
    ranges = 0;
    while (reader.next(e) == io::ReadStatus::kOk) ranges += static_cast<long>(converter.convert(e).pseudoranges.size());
    const auto t3 = Clock::now();
    epochs = converter.stats().epochs;
    best_nav = std::min(best_nav, seconds(t0, t1));
    best_read = std::min(best_read, seconds(t1, t2));
    best_total = std::min(best_total, seconds(t0, t1) + seconds(t2, t3));
    // The whole RINEX path, ionosphere-free, P1-C1 estimated first.
    gnss::RinexInput input;
    input.obs = obs;
    input.nav = {nav};
    input.model.ionosphere_free = true;
    input.model.elevation_mask_deg = 5;
    input.estimate_p1_c1 = true;
    auto source = gnss::RinexEpochSource::open(input);
    if (!source.ok()) {
      std::fprintf(stderr, "%s\n", source.status().message().c_str());
      return 1;
    }
    Epoch out;
    while ((*source)->next(out) == io::ReadStatus::kOk) {
    }
    best_estimated = std::min(best_estimated, seconds(t3, Clock::now()));
  }
  std::printf("file: %s\n", obs.c_str());
  std::printf("epochs %ld, satellite records %ld, modelled ranges %ld\n", epochs, satellites, ranges);
  std::printf("navigation file read and indexed: %.3f s\n", best_nav);
  std::error_code ec;
  const double megabytes = static_cast<double>(std::filesystem::file_size(obs, ec)) / 1e6;
  std::printf("observations read only:           %.3f s (%.1f MB/s)\n", best_read, ec ? 0.0 : megabytes / best_read);
  std::printf("navigation + observations read and modelled: %.3f s (target < 2 s)\n", best_total);
  std::printf("the same, ionosphere-free, P1-C1 estimated first (two passes): %.3f s\n", best_estimated);
  return 0;
}
