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
  draw(stage, fraction, "", false);
}

void ProgressBar::update_count(std::string_view stage, int64_t done, int64_t total,
                               std::string_view unit) {
  const double fraction = total > 0 ? double(done) / double(total) : 1.0;
  const auto now = std::chrono::steady_clock::now();
  double elapsed = 0;
  {
    std::lock_guard lock(mutex_);
    elapsed = stage == stage_ ? elapsed_s(now) : 0.0;
  }
  char detail[128];
  const double rate = elapsed > 0 ? double(done) / elapsed : 0.0;
  const double eta = rate > 0 ? double(total - done) / rate : 0.0;
  std::snprintf(detail, sizeof(detail), " %lld/%lld %.*s, %.1f %.*s/s, ETA %dm%02ds",
                static_cast<long long>(done), static_cast<long long>(total),
                static_cast<int>(unit.size()), unit.data(), rate, static_cast<int>(unit.size()),
                unit.data(), static_cast<int>(eta) / 60, static_cast<int>(eta) % 60);
  draw(stage, fraction, detail, true);
}

double ProgressBar::elapsed_s(std::chrono::steady_clock::time_point now) const {
  return std::chrono::duration<double>(now - stage_start_).count();
}

void ProgressBar::draw(std::string_view stage, double fraction, const std::string& detail,
                       bool timed) {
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
  const double elapsed = elapsed_s(now);
  if (tty_) {
    constexpr int kWidth = 30;
    const int filled = static_cast<int>(std::lround(fraction * kWidth));
    // A counted bar also redraws as time passes (its rate and ETA change), at most 5 times a
    // second.
    const bool stale = timed && now - last_draw_ > std::chrono::milliseconds(200);
    if (filled == last_width_ && fraction < 1.0 && !stale) return;
    last_width_ = filled;
    last_draw_ = now;
    std::fprintf(stderr, "\r%-28s [%s%s] %3d%% %5.1fs%s", stage_.c_str(),
                 std::string(filled, '#').c_str(), std::string(kWidth - filled, '.').c_str(),
                 static_cast<int>(fraction * 100), elapsed, detail.c_str());
    open_line_ = true;
  } else {
    const int quarter = static_cast<int>(fraction * 4);
    if (quarter == last_quarter_) return;
    last_quarter_ = quarter;
    std::fprintf(stderr, "%s: %3d%% (%.1fs)%s\n", stage_.c_str(), quarter * 25, elapsed,
                 detail.c_str());
  }
  std::fflush(stderr);
}

void ProgressBar::finish() {
  std::lock_guard lock(mutex_);
  if (open_line_) std::fputc('\n', stderr);
  open_line_ = false;
}

}  // namespace colonflat::cli
