#pragma once
// Terminal progress: a redrawn bar with the stage name on a TTY, one line per stage and
// quarter otherwise (logs and CI stay readable).
#include <chrono>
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
  /// Ends the current line so that later output starts clean.
  void finish();

 private:
  std::mutex mutex_;
  bool tty_;
  std::string stage_;
  int last_quarter_ = -1;
  int last_width_ = -1;
  std::chrono::steady_clock::time_point stage_start_;
  bool open_line_ = false;
};

}  // namespace colonflat::cli
