#include "fixlag/gnss/start_window.hpp"

#include <cmath>
#include <string>

#include "fixlag/gnss/lock_in_guard.hpp"
#include "fixlag/kernels/skewed_kernel.hpp"
#include "option_checks.hpp"

namespace fixlag::gnss {

Status StartWindowOptions::validate() const {
  if (!std::isfinite(duration_s) || duration_s < 0)
    return Status::invalidArgument("start window duration_s must be finite and >= 0 (0: no window); got " +
                                   detail::number(duration_s));
  return Status::success();
}

StartWindow::StartWindow(const StartWindowOptions& options, const KernelInstance& kernel,
                         bool nlos_aware_initial_fix)
    : options_(options) {
  const bool skew = kernel.kernel && kernel.descriptor && kernel.descriptor->name == "skew";
  applies_ = nlos_aware_initial_fix && options_.duration_s > 0 && mayLockIn(kernel) && !skew;
}

bool StartWindow::open(double time) const {
  if (!applies_) return false;
  return !start_time_ || time - *start_time_ < options_.duration_s;
}

void StartWindow::accept(double time, bool had_pseudoranges) {
  if (!start_time_ && had_pseudoranges) start_time_ = time;
}

RobustKernelPtr StartWindow::proposal(double time) {
  if (!open(time)) return nullptr;
  if (!kernel_) kernel_ = makeSkewKernel();
  return kernel_;
}

}  // namespace fixlag::gnss
