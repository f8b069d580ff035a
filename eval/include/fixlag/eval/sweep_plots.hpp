// Plots of a sweep with gnuplot: error against fault fraction, and the
// East-North tracks of every kernel at one fault level. The data and the
// gnuplot scripts are written as files into the output directory (so a plot
// can be restyled and redrawn by hand), then gnuplot is run on each script.
// gnuplot is optional: without it the scripts are still written and a
// warning says so. This is the one place of fixlag that starts another
// program (tests/layering checks that).
#pragma once

#include <string>
#include <vector>

#include "fixlag/eval/sweep.hpp"

namespace fixlag::eval {

struct SweepPlots {
  bool gnuplot_found = false;
  std::vector<std::string> images;    ///< png/svg files made
  std::vector<std::string> scripts;   ///< .gp and .dat files written
  std::vector<std::string> warnings;  ///< what could not be drawn, and why
};

/// True when a `gnuplot` executable is on PATH.
bool gnuplotOnPath();

/// Writes `dir/error_vs_faults.{gp,dat}` and `dir/tracks_f<level>.{gp,dat}`
/// (level: options.track_level or the highest), and when gnuplot is on PATH
/// the matching .png and .svg. Never throws.
SweepPlots writeSweepPlots(const SweepResult& result, const std::string& dir);

}  // namespace fixlag::eval
