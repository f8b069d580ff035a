// The RINEX front-end's options, shared by `fixlag convert` and `fixlag run
// --obs` so that both model the ranges alike (gnss/rinex_epoch_source.hpp).
#pragma once

#include <CLI/CLI.hpp>
#include <string>

#include "fixlag/gnss/rinex_epoch_source.hpp"

namespace fixlag::cli {

/// --sp3, --dcb and the modelling options (--systems, --elevation-mask,
/// --variance, --ionosphere, --ionosphere-free, --troposphere); --obs and
/// --nav are the command's own (required in convert, alternatives to --data in run).
void addRinexModelOptions(CLI::App* cmd, gnss::RinexInput& input);

/// "converted N ranges in M epochs; left out: ..." for the end of a command.
std::string conversionSummary(const gnss::RinexEpochSource& source);

}  // namespace fixlag::cli
