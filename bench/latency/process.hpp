// Starting a program and waiting for it: the only place of bench_latency that
// starts a process (tests/layering allows this file), for the simulator, the
// benchmark's own child runs and gnuplot.
#pragma once

#include <string>
#include <vector>

#include "fixlag/common/status.hpp"

namespace fixlag::bench {

/// Runs argv[0] with the arguments argv[1..] (no shell: arguments are passed
/// as they are) and waits for it. A program name without '/' is looked up on
/// PATH. With `output_path` set, the program's stdout and stderr go to that
/// file (truncated), else they are this process's. The result is the exit
/// code; it fails (not found / internal) when the program cannot be started
/// or is killed by a signal.
Result<int> runProcess(const std::vector<std::string>& argv, const std::string& output_path = {});

}  // namespace fixlag::bench
