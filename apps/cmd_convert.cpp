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
#include "rinex_options.hpp"
#include "fixlag/gnss/rinex_epoch_source.hpp"

namespace fixlag::cli {
namespace {

struct ConvertArgs {
  gnss::RinexInput input;
  std::string output;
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

void runConvert(const ConvertArgs& a) {
  Result<std::unique_ptr<gnss::RinexEpochSource>> opened = gnss::RinexEpochSource::open(a.input);
  if (!opened.ok()) fail(opened.status().message());
  gnss::RinexEpochSource& source = **opened;
  for (const auto& w : source.fileWarnings()) std::cerr << "fixlag: warning: " << w << '\n';
  std::ofstream file;
  if (!a.output.empty()) {
    file.open(a.output);
    if (!file) fail(a.output + ": cannot open the file for writing");
  }
  std::ostream& out = a.output.empty() ? std::cout : file;
  Epoch epoch;
  io::ReadStatus st;
  while ((st = source.next(epoch)) == io::ReadStatus::kOk)
    for (const auto& r : epoch.pseudoranges) writeRecord(out, r);
  for (const auto& i : source.issues()) std::cerr << "fixlag: warning: " << i.toString() << '\n';
  if (st == io::ReadStatus::kError) fail(source.status().message());
  out.flush();
  if (!out) fail((a.output.empty() ? std::string("stdout") : a.output) + ": write error");
  std::cerr << "fixlag: " << conversionSummary(source) << '\n';
}

}  // namespace

void addConvertCommand(CLI::App& app) {
  auto a = std::make_shared<ConvertArgs>();
  CLI::App* cmd = app.add_subcommand("convert", "Convert RINEX observations to the text format (pseudorange3 lines)");
  cmd->add_option("--obs", a->input.obs, "RINEX observation file (2.10/2.11, 3.02-3.05)")->required()->check(CLI::ExistingFile);
  cmd->add_option("--nav", a->input.nav, "RINEX navigation file; repeatable (GPS, GLONASS, mixed ...)")
      ->check(CLI::ExistingFile)
      ->take_all();
  cmd->add_option("-o,--output", a->output, "Write here instead of stdout");
  addRinexModelOptions(cmd, a->input);
  cmd->add_flag("--strict", a->input.strict, "Stop at the first bad line of the observation file");
  cmd->callback([a] { runConvert(*a); });
}

}  // namespace fixlag::cli
