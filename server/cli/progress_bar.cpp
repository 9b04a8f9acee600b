#include "server/cli/progress_bar.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace colonflat::cli {

ProgressBar::ProgressBar() : tty_(::isatty(STDERR_FILENO) == 1) {}

ProgressBar::~ProgressBar() { finish(); }

ProgressFn ProgressBar::callback() {
  return [this](std::string_view stage, double fraction) { update(stage, fraction); };
}

void ProgressBar::update(std::string_view stage, double fraction) {
  std::lock_guard lock(mutex_);
  fraction = std::clamp(fraction, 0.0, 1.0);
  const auto now = std::chrono::steady_clock::now();
  if (stage != stage_) {
    if (open_line_) std::fputc('\n', stderr);
    open_line_ = false;
    stage_ = stage;
    stage_start_ = now;
    last_quarter_ = -1;
    last_width_ = -1;
  }
  const double elapsed = std::chrono::duration<double>(now - stage_start_).count();
  if (tty_) {
    constexpr int kWidth = 30;
    const int filled = static_cast<int>(std::lround(fraction * kWidth));
    if (filled == last_width_ && fraction < 1.0) return;
    last_width_ = filled;
    std::fprintf(stderr, "\r%-28s [%s%s] %3d%% %5.1fs", stage_.c_str(),
                 std::string(filled, '#').c_str(), std::string(kWidth - filled, '.').c_str(),
                 static_cast<int>(fraction * 100), elapsed);
    open_line_ = true;
  } else {
    const int quarter = static_cast<int>(fraction * 4);
    if (quarter == last_quarter_) return;
    last_quarter_ = quarter;
    std::fprintf(stderr, "%s: %3d%% (%.1fs)\n", stage_.c_str(), quarter * 25, elapsed);
  }
  std::fflush(stderr);
}

void ProgressBar::finish() {
  std::lock_guard lock(mutex_);
  if (open_line_) std::fputc('\n', stderr);
  open_line_ = false;
}

}  // namespace colonflat::cli
