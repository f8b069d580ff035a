// `fixlag convert`: RINEX observations (with broadcast navigation, or SP3
// orbits and clocks) to the text format of ../shared/data/README.md, so that
// a receiver's own files feed every other command. The ranges come out with
// the satellite clock, group delay and a priori atmosphere removed, the
// satellite at transmission (gnss/rinex_pseudoranges.hpp).
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "fixlag/gnss/rinex_pseudoranges.hpp"
#include "fixlag/io/code_bias.hpp"
#include "fixlag/io/rinex_nav.hpp"
#include "fixlag/io/rinex_obs.hpp"
#include "fixlag/io/sp3.hpp"

namespace fixlag::cli {
namespace {

struct ConvertArgs {
  std::string obs;
  std::vector<std::string> nav;
  std::string sp3;
  std::string dcb;
  std::string output;
  gnss::PseudorangeModelOptions model;
  bool strict = false;
};

// Shortest decimal that reads back as the same double.
std::string number(double v) {
  char buf[40];
  for (int digits = 6; digits <= 17; ++digits) {
    std::snprintf(buf, sizeof buf, "%.*g", digits, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}

void writeRecord(std::ostream& out, const PseudorangeRecord& r) {
  out << "pseudorange3 " << number(r.time) << ' ' << number(r.pseudorange) << ' ' << number(r.variance) << ' '
      << number(r.satellite[0]) << ' ' << number(r.satellite[1]) << ' ' << number(r.satellite[2]) << ' '
      << r.satellite_id << ' ' << static_cast<int>(r.system) << ' ' << number(r.elevation_deg) << ' '
      << number(r.cn0_dbhz) << '\n';
}

void runConvert(ConvertArgs a) {
  io::CodeBiasFile biases;
  if (!a.dcb.empty()) {
    Result<io::CodeBiasFile> loaded = io::loadCodeBiases(a.dcb);
    if (!loaded.ok()) fail(loaded.status().message());
    for (const auto& i : loaded->issues) std::cerr << "fixlag: warning: " << i.toString() << '\n';
    biases = std::move(*loaded);
    a.model.p1_c1 = &biases;
  }
  if (const Status s = a.model.validate(); !s.ok()) fail((a.dcb.empty() ? "" : a.dcb + ": ") + s.message());
  if (a.nav.empty() && a.sp3.empty()) fail("convert needs --nav FILE (broadcast) or --sp3 FILE (precise orbits)");
  gnss::BroadcastEphemerides broadcast;
  const io::IonosphereCoefficients* ionosphere = nullptr;
  std::vector<io::NavFile> navs;
  for (const auto& path : a.nav) {
    Result<io::NavFile> nav = io::loadRinexNav(path);
    if (!nav.ok()) fail(nav.status().message());
    for (const auto& i : nav->issues) std::cerr << "fixlag: warning: " << i.toString() << '\n';
    broadcast.add(*nav);
  }
  ionosphere = broadcast.ionosphere("GPS");
  std::unique_ptr<gnss::PreciseEphemerides> precise;
  if (!a.sp3.empty()) {
    Result<io::Sp3File> sp3 = io::loadSp3(a.sp3);
    if (!sp3.ok()) fail(sp3.status().message());
    for (const auto& i : sp3->issues) std::cerr << "fixlag: warning: " << i.toString() << '\n';
    precise = std::make_unique<gnss::PreciseEphemerides>(*sp3);
  }
  io::RinexObsReader reader(a.obs, {.strict = a.strict});
  if (!reader.ok()) fail(reader.status().message());
  std::ofstream file;
  if (!a.output.empty()) {
    file.open(a.output);
    if (!file) fail(a.output + ": cannot open the file for writing");
  }
  std::ostream& out = a.output.empty() ? std::cout : file;
  const gnss::SatelliteEphemerides& source =
      precise ? static_cast<const gnss::SatelliteEphemerides&>(*precise) : broadcast;
  gnss::RinexPseudoranges converter(source, reader.header(), a.model, a.model.ionosphere ? ionosphere : nullptr,
                                    &broadcast);
  io::ObservationEpoch epoch;
  io::ReadStatus st;
  while ((st = reader.next(epoch)) == io::ReadStatus::kOk)
    for (const auto& r : converter.convert(epoch).pseudoranges) writeRecord(out, r);
  for (const auto& i : reader.issues()) std::cerr << "fixlag: warning: " << i.toString() << '\n';
  if (st == io::ReadStatus::kError) fail(reader.status().message());
  out.flush();
  if (!out) fail((a.output.empty() ? std::string("stdout") : a.output) + ": write error");
  const gnss::ConversionStats& s = converter.stats();
  std::cerr << "fixlag: converted " << s.ranges << " ranges in " << s.epochs << " epochs";
  if (a.model.ionosphere && !ionosphere) std::cerr << " (no ionosphere coefficients in the navigation files: none removed)";
  std::cerr << "; left out: " << s.no_ephemeris << " without ephemeris, " << s.no_code << " without a code, "
            << s.below_mask << " below the mask, " << s.other_system << " of other systems; " << s.no_fix
            << " epochs without a position fix, " << s.event_epochs << " event epochs";
  if (a.model.p1_c1)
    std::cerr << "; P1-C1 applied to " << s.code_bias_applied << " ranges, missing for " << s.code_bias_missing;
  std::cerr << '\n';
}

}  // namespace

void addConvertCommand(CLI::App& app) {
  auto a = std::make_shared<ConvertArgs>();
  CLI::App* cmd = app.add_subcommand("convert", "Convert RINEX observations to the text format (pseudorange3 lines)");
  cmd->add_option("--obs", a->obs, "RINEX observation file (2.10/2.11, 3.02-3.05)")->required()->check(CLI::ExistingFile);
  cmd->add_option("--nav", a->nav, "RINEX navigation file; repeatable (GPS, GLONASS, mixed ...)")
      ->check(CLI::ExistingFile)
      ->take_all();
  cmd->add_option("--sp3", a->sp3, "SP3 precise orbits and clocks (used instead of the broadcast ones)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--dcb", a->dcb, "CODE P1-C1 code-bias file (.DCB), added to the GPS C/A ranges")
      ->check(CLI::ExistingFile);
  cmd->add_option("-o,--output", a->output, "Write here instead of stdout");
  cmd->add_option("--systems", a->model.systems, "Systems to convert, letters of G R E C J")->capture_default_str();
  cmd->add_option("--elevation-mask", a->model.elevation_mask_deg, "Leave out ranges below, degrees")
      ->capture_default_str();
  cmd->add_option("--variance", a->model.variance_m2, "Variance written with every range, m^2")->capture_default_str();
  addTwoWordOption(cmd, "--ionosphere", a->model.ionosphere, "klobuchar", "none",
                   "Remove the broadcast ionosphere (single-frequency)");
  cmd->add_flag("--ionosphere-free", a->model.ionosphere_free,
                "Write the ionosphere-free combination of two frequencies (GPS L1/L2, GLONASS G1/G2, Galileo E1/E5a)");
  addTwoWordOption(cmd, "--troposphere", a->model.troposphere, "saastamoinen", "none", "Remove the a priori troposphere");
  cmd->add_flag("--strict", a->strict, "Stop at the first bad line of the observation file");
  cmd->callback([a] { runConvert(*a); });
}

}  // namespace fixlag::cli
