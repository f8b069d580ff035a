// A one-line progress bar for long runs. It draws on stderr only when stderr
// is a terminal, so logs, pipes and CI output stay clean.
#pragma once

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstddef>
#include <cstdio>
#include <ostream>
#include <string>

namespace fixlag::cli {

class ProgressBar {
 public:
  /// Draws to `out` if `enabled`; redraws at most every `interval`.
  ProgressBar(std::ostream& out, bool enabled, std::string label, std::size_t total,
              std::chrono::milliseconds interval = std::chrono::milliseconds(100))
      : out_(out), enabled_(enabled), label_(std::move(label)), total_(total), interval_(interval) {}

  /// The usual one: on std::cerr when stderr is a terminal.
  static bool stderrIsTerminal() { return ::isatty(STDERR_FILENO) == 1; }

  bool enabled() const { return enabled_; }

  void update(std::size_t done) {
    if (!enabled_) return;
    const auto now = std::chrono::steady_clock::now();
    if (drawn_ && done < total_ && now - last_ < interval_) return;
    last_ = now;
    drawn_ = true;
    out_ << '\r' << render(done) << std::flush;
  }

  /// Ends the line (call once at the end).
  void finish() {
    if (!enabled_ || !drawn_) return;
    out_ << '\r' << render(total_) << '\n' << std::flush;
    drawn_ = false;
  }

  ~ProgressBar() { finish(); }

  /// "label [#####.....]  50% 5/10"
  std::string render(std::size_t done) const {
    constexpr int kWidth = 30;
    const double frac = total_ == 0 ? 1.0 : std::min(1.0, double(done) / double(total_));
    const int filled = static_cast<int>(frac * kWidth + 0.5);
    std::string bar = label_ + " [" + std::string(filled, '#') + std::string(kWidth - filled, '.') + "] ";
    char tail[64];
    std::snprintf(tail, sizeof tail, "%3d%% %zu/%zu", static_cast<int>(frac * 100 + 0.5), done, total_);
    return bar + tail;
  }

 private:
  std::ostream& out_;
  bool enabled_;
  std::string label_;
  std::size_t total_;
  std::chrono::milliseconds interval_;
  std::chrono::steady_clock::time_point last_{};
  bool drawn_ = false;
};

}  // namespace fixlag::cli
