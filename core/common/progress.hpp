#pragma once
// Progress reporting for long work: stages call it, the CLI draws a bar, the
// server turns it into progress events.
#include <functional>
#include <string_view>

namespace colonflat {

/// Called with the stage name and the fraction of that stage done, in [0, 1].
using ProgressFn = std::function<void(std::string_view stage, double fraction)>;

/// Calls `fn` if it is set; the stages call this so that no callback is required.
inline void report_progress(const ProgressFn& fn, std::string_view stage, double fraction) {
  if (fn) fn(stage, fraction);
}

}  // namespace colonflat
