#pragma once
// Terminal progress: a redrawn bar with the stage name on a TTY, one line per stage and
// quarter otherwise (logs and CI stay readable). Counted work (tiles) also shows how many are
// done, the rate and the time left.
#include <chrono>
#include <cstdint>
#include <mutex>
#include <string>

#include "core/common/progress.hpp"

namespace colonflat::cli {

class ProgressBar {
 public:
  ProgressBar();
  ~ProgressBar();
  ProgressBar(const ProgressBar&) = delete;
  ProgressBar& operator=(const ProgressBar&) = delete;

  /// A callback for core/ stages that draws into this bar.
  ProgressFn callback();
  void update(std::string_view stage, double fraction);
  /// done of total items (e.g. "tiles"): the bar, "done/total unit", unit/s and ETA.
  void update_count(std::string_view stage, int64_t done, int64_t total, std::string_view unit);
  /// Ends the current line so that later output starts clean.
  void finish();

 private:
  // What follows the bar: "" or the count, rate and ETA of update_count.
  void draw(std::string_view stage, double fraction, const std::string& detail, bool timed);
  [[nodiscard]] double elapsed_s(std::chrono::steady_clock::time_point now) const;

  std::mutex mutex_;
  bool tty_;
  std::string stage_;
  int last_quarter_ = -1;
  int last_width_ = -1;
  std::chrono::steady_clock::time_point stage_start_, last_draw_;
  bool open_line_ = false;
};

}  // namespace colonflat::cli
