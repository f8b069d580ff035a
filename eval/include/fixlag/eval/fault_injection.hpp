// Artificial pseudorange faults, as in the experiment of Watson and Gross
// (docs/sweep.md): each pseudorange, independently with probability f, gets a
// draw from N(0, σ²) added. Faulted copies of a data
// file (or of epochs in memory), the `_faults.txt` list of what was faulted,
// and a reader for such lists.
//
// Reproducibility: the random numbers come from std::mt19937_64 (whose output
// sequence the standard fixes) turned into uniforms and normals by code here,
// not by std::uniform_real_distribution / std::normal_distribution (whose
// algorithms are implementation-defined). For every pseudorange, in file
// order, exactly three uniforms are drawn — u_select, u1, u2 — whether or not
// it is faulted; it is faulted when u_select < f, by σ·sqrt(-2 ln(1-u1))·cos(2π u2)
// (Box-Muller). Consequences: the same seed gives the same faults on every
// run and machine (up to the last bit of libm's log/cos), and for one seed
// the faults at a level f are a subset of those at any higher level, with the
// same magnitudes (common random numbers: differences between fault levels are
// not blurred by different draws).
#pragma once

#include <cstdint>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "fixlag/common/records.hpp"
#include "fixlag/common/status.hpp"

namespace fixlag::eval {

/// What to inject.
struct FaultOptions {
  double fraction = 0.0;   ///< probability f that a pseudorange is faulted, in [0, 1]
  double sigma_m = 50.0;   ///< standard deviation of the fault, m
  std::uint64_t seed = 7;  ///< seed of the std::mt19937_64 stream
};

/// One faulted measurement, as a line of a `_faults.txt` file.
struct InjectedFault {
  double time = 0;         ///< s, the pseudorange's timestamp
  int satellite_id = 0;
  int system = 0;          ///< constellation code of the format (1 GPS, 4 GLONASS, ...)
  double fault_m = 0;      ///< added to the pseudorange, m (rounded to 0.1 mm)
};

/// Success, or an invalid argument naming the option out of range: f outside
/// [0, 1], σ negative or not finite.
Status checkFaultOptions(const FaultOptions& options);

/// The random stream described at the top of this file.
class FaultGenerator {
 public:
  /// `options` must pass checkFaultOptions() (asserted): every function here
  /// that takes FaultOptions checks them first and fails instead.
  explicit FaultGenerator(const FaultOptions& options);
  /// The fault for the next pseudorange, or nullopt if it stays clean.
  /// Always consumes three 64-bit draws.
  std::optional<double> next();

  /// Uniform in [0, 1) with 53 random bits.
  static double toUniform(std::uint64_t bits);

 private:
  FaultOptions options_;
  std::mt19937_64 engine_;
};

/// Faults `epochs` in place (pseudoranges in epoch order, then order within
/// the epoch — file order for epochs from io::loadFile) and returns the list.
/// Fails (checkFaultOptions(), epochs untouched) for f outside [0, 1] or σ < 0.
Result<std::vector<InjectedFault>> injectFaults(std::vector<Epoch>& epochs, const FaultOptions& options);

/// What faulting a file did.
struct FaultedFile {
  std::vector<InjectedFault> faults;
  long pseudoranges = 0;               ///< valid pseudorange3 lines seen
};

/// Copies the data file `input` to `output`, adding faults to the pseudorange
/// (column 3) of every valid `pseudorange3` line as FaultGenerator decides;
/// every other line is copied unchanged (trailing blanks dropped). Lines the
/// io parser rejects are copied and draw nothing, so the faults equal those of
/// injectFaults() on io::loadFile(input). If `faults_output` is not empty the
/// list is written there too. Fails with invalid options (checkFaultOptions())
/// or when a file cannot be opened, read or written (message names the file).
Result<FaultedFile> writeFaultedFile(const std::string& input, const std::string& output,
                                 const std::string& faults_output, const FaultOptions& options);

/// Writes a `_faults.txt` list: a `# t satid sys fault_m` header, then one
/// line per fault. Fails (an I/O error naming the file) if it cannot be written.
Status writeFaultList(const std::string& path, const std::vector<InjectedFault>& faults);

/// Reads a `_faults.txt` list (comments `#` and blank lines skipped). A line
/// with fewer than four numbers, or trailing garbage, is a parse error
/// ("file:line: ..."); a file that cannot be opened or read an I/O error.
Result<std::vector<InjectedFault>> readFaultList(const std::string& path);

/// The names of faulted copies, made by the sweep or read from a directory of
/// them (SweepOptions::faulted_dir): `<stem>_f0.10_s7_Input.txt` and
/// `<stem>_f0.10_s7_faults.txt`, with f to two decimals.
std::string faultedInputName(const std::string& stem, double fraction, std::uint64_t seed);
std::string faultListName(const std::string& stem, double fraction, std::uint64_t seed);

/// The stem of a data file name: the file name without directory, without
/// `.txt` and without a trailing `_Input` (`.../Berlin_X_Input.txt` -> `Berlin_X`).
std::string dataStem(const std::string& path);

}  // namespace fixlag::eval
