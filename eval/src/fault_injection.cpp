#include "fixlag/eval/fault_injection.hpp"

#include <charconv>
#include <cassert>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string_view>
#include <variant>

#include "fixlag/io/line_parser.hpp"

namespace fixlag::eval {
namespace {

// Shortest text that reads back as exactly the same double.
std::string shortest(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

std::vector<std::string_view> splitWords(std::string_view line) {
  std::vector<std::string_view> words;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
    const std::size_t start = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t' && line[i] != '\r') ++i;
    if (i > start) words.push_back(line.substr(start, i - start));
  }
  return words;
}

std::string stripTrailingBlanks(const std::string& line) {
  std::size_t end = line.size();
  while (end > 0 && (line[end - 1] == ' ' || line[end - 1] == '\t' || line[end - 1] == '\r')) --end;
  return line.substr(0, end);
}

std::string formatFault(double fault_m) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.4f", fault_m);
  return buf;
}

}  // namespace

Status checkFaultOptions(const FaultOptions& o) {
  if (!(o.fraction >= 0.0 && o.fraction <= 1.0))
    return Status::invalidArgument("fault fraction must be in [0, 1], got " + std::to_string(o.fraction));
  if (!(o.sigma_m >= 0.0) || !std::isfinite(o.sigma_m))
    return Status::invalidArgument("fault sigma must be finite and >= 0, got " + std::to_string(o.sigma_m));
  return Status::success();
}

FaultGenerator::FaultGenerator(const FaultOptions& options) : options_(options), engine_(options.seed) {
  assert(checkFaultOptions(options).ok() && "FaultGenerator needs options that pass checkFaultOptions()");
}

double FaultGenerator::toUniform(std::uint64_t bits) {
  return static_cast<double>(bits >> 11) * 0x1.0p-53;
}

std::optional<double> FaultGenerator::next() {
  // Three draws always, so that the stream position does not depend on f.
  const double u_select = toUniform(engine_());
  const double u1 = toUniform(engine_());
  const double u2 = toUniform(engine_());
  if (!(u_select < options_.fraction)) return std::nullopt;
  const double z = std::sqrt(-2.0 * std::log(1.0 - u1)) * std::cos(2.0 * std::numbers::pi * u2);
  // Rounded to 0.1 mm so that the list written with 4 decimals is exact.
  return std::round(options_.sigma_m * z * 1e4) / 1e4;
}

Result<std::vector<InjectedFault>> injectFaults(std::vector<Epoch>& epochs, const FaultOptions& options) {
  if (Status valid = checkFaultOptions(options); !valid) return valid;
  FaultGenerator gen(options);
  std::vector<InjectedFault> faults;
  for (auto& epoch : epochs) {
    for (auto& pr : epoch.pseudoranges) {
      if (const auto f = gen.next()) {
        pr.pseudorange += *f;
        faults.push_back({pr.time, pr.satellite_id, static_cast<int>(pr.system), *f});
      }
    }
  }
  return faults;
}

Result<FaultedFile> writeFaultedFile(const std::string& input, const std::string& output,
                                     const std::string& faults_output, const FaultOptions& options) {
  if (Status valid = checkFaultOptions(options); !valid) return valid;
  FaultGenerator gen(options);
  std::ifstream in(input);
  if (!in) return Status::ioError("cannot open '" + input + "'");
  std::ofstream out(output);
  if (!out) return Status::ioError("cannot write '" + output + "'");
  FaultedFile result;
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    line = stripTrailingBlanks(line);
    const io::ParsedLine parsed = io::parseLine(line, input, number);
    const auto* pr = parsed.kind == io::ParsedLine::Kind::kRecord
                         ? std::get_if<PseudorangeRecord>(&parsed.record)
                         : nullptr;
    if (pr == nullptr) {
      out << line << '\n';
      continue;
    }
    ++result.pseudoranges;
    const auto fault = gen.next();
    if (!fault) {
      out << line << '\n';
      continue;
    }
    // Replace word 3 (the pseudorange), keep every other word as written.
    const auto words = splitWords(line);
    std::string rewritten;
    for (std::size_t i = 0; i < words.size(); ++i) {
      if (i) rewritten += ' ';
      rewritten += i == 2 ? shortest(pr->pseudorange + *fault) : std::string(words[i]);
    }
    out << rewritten << '\n';
    result.faults.push_back({pr->time, pr->satellite_id, static_cast<int>(pr->system), *fault});
  }
  if (in.bad()) return Status::ioError("error reading '" + input + "'");
  out.flush();
  if (!out) return Status::ioError("error writing '" + output + "'");
  if (!faults_output.empty())
    if (Status written = writeFaultList(faults_output, result.faults); !written) return written;
  return result;
}

Status writeFaultList(const std::string& path, const std::vector<InjectedFault>& faults) {
  std::ofstream out(path);
  if (!out) return Status::ioError("cannot write '" + path + "'");
  out << "# t satid sys fault_m\n";
  for (const auto& f : faults)
    out << shortest(f.time) << ' ' << f.satellite_id << ' ' << f.system << ' ' << formatFault(f.fault_m) << '\n';
  out.flush();
  if (!out) return Status::ioError("error writing '" + path + "'");
  return Status::success();
}

Result<std::vector<InjectedFault>> readFaultList(const std::string& path) {
  std::vector<InjectedFault> faults;
  std::ifstream in(path);
  if (!in) return Status::ioError("cannot open '" + path + "'");
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    const auto words = splitWords(line);
    if (words.empty() || words[0].front() == '#') continue;
    auto bad = [&](const std::string& what) {
      return Status::parseError(path + ":" + std::to_string(number) + ": " + what);
    };
    if (words.size() != 4) return bad("expected 4 fields (t satid sys fault_m), got " + std::to_string(words.size()));
    InjectedFault f;
    auto parseDouble = [](std::string_view w, double& v) {
      const auto r = std::from_chars(w.data(), w.data() + w.size(), v);
      return r.ec == std::errc() && r.ptr == w.data() + w.size() && std::isfinite(v);
    };
    auto parseInt = [](std::string_view w, int& v) {
      const auto r = std::from_chars(w.data(), w.data() + w.size(), v);
      return r.ec == std::errc() && r.ptr == w.data() + w.size();
    };
    if (!parseDouble(words[0], f.time)) return bad("bad time '" + std::string(words[0]) + "'");
    if (!parseInt(words[1], f.satellite_id)) return bad("bad satellite id '" + std::string(words[1]) + "'");
    if (!parseInt(words[2], f.system) || !io::isValidConstellationCode(f.system))
      return bad("bad system '" + std::string(words[2]) + "'");
    if (!parseDouble(words[3], f.fault_m)) return bad("bad fault '" + std::string(words[3]) + "'");
    faults.push_back(f);
  }
  if (in.bad()) return Status::ioError("error reading '" + path + "'");
  return faults;
}

namespace {
std::string levelSeedTag(double fraction, std::uint64_t seed) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "_f%.2f_s%llu", fraction, static_cast<unsigned long long>(seed));
  return buf;
}
}  // namespace

std::string faultedInputName(const std::string& stem, double fraction, std::uint64_t seed) {
  return stem + levelSeedTag(fraction, seed) + "_Input.txt";
}

std::string faultListName(const std::string& stem, double fraction, std::uint64_t seed) {
  return stem + levelSeedTag(fraction, seed) + "_faults.txt";
}

std::string dataStem(const std::string& path) {
  std::string name = path.substr(path.find_last_of('/') == std::string::npos ? 0 : path.find_last_of('/') + 1);
  auto dropSuffix = [&](std::string_view s) {
    if (name.size() >= s.size() && name.compare(name.size() - s.size(), s.size(), s) == 0)
      name.erase(name.size() - s.size());
  };
  dropSuffix(".txt");
  dropSuffix("_Input");
  return name;
}

}  // namespace fixlag::eval
