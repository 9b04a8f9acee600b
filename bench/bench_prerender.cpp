// Times `colonflat prerender` on a study: the whole pyramid of the flattened colon (every level
// down to full resolution), then the same call again, which finds every tile and renders none
// (the cost of resuming a complete pyramid). Prints tiles, wall time and tiles/s.
//   build/bench/bench_prerender STUDY_DIR [iiif|dzi] [threads] [auto|gpu|cpu] [jpg|png]
// STUDY_DIR is what `colonflat flatten` writes, e.g. of `colonflat phantom --size small` or
// `--size clinical`. The pyramid goes to a temporary directory that is removed afterwards.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>

#include "bench/bench_support.hpp"
#include "core/study/tile_pyramid.hpp"

namespace {
using namespace colonflat;
namespace fs = std::filesystem;

render::Backend backend_named(const std::string& name) {
  if (name == "gpu") return render::Backend::kGpu;
  if (name == "cpu") return render::Backend::kCpu;
  return render::Backend::kAuto;
}

uintmax_t directory_bytes(const fs::path& dir) {
  uintmax_t bytes = 0;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) bytes += e.file_size();
  return bytes;
}

void print_run(const char* what, const PyramidResult& r, double wall_s) {
  std::printf("%-26s %8lld tiles %8lld rendered %9.2f s %9.1f tiles/s (tiles only: %.2f s)\n", what,
              static_cast<long long>(r.plan.tiles), static_cast<long long>(r.rendered), wall_s,
              r.seconds > 0 ? double(r.rendered) / r.seconds : 0.0, r.seconds);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr,
                 "usage: bench_prerender STUDY_DIR [iiif|dzi] [threads] [auto|gpu|cpu] "
                 "[jpg|png]\n");
    return 2;
  }
  PyramidOptions options;
  options.format = parse_pyramid_format(argc > 2 ? argv[2] : "iiif");
  options.threads = argc > 3 ? std::stoi(argv[3]) : 2;
  options.backend = backend_named(argc > 4 ? argv[4] : "auto");
  options.tile_format = argc > 5 ? argv[5] : "jpg";
  const fs::path out =
      fs::temp_directory_path() / ("colonflat-bench-prerender-" + std::to_string(::getpid()));
  const auto timed = [&] {
    const auto start = std::chrono::steady_clock::now();
    // The first segment's pyramid (the phantom has one): the rates are per segment.
    PyramidResult r = prerender_pyramid(argv[1], out, options).segments.front();
    return std::pair(
        r, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  };
  const auto [full, full_s] = timed();
  std::printf("study %s: %lld x %lld px, %s, %zu levels, %d encode threads, %s\n", argv[1],
              static_cast<long long>(full.plan.full.width),
              static_cast<long long>(full.plan.full.height), argc > 2 ? argv[2] : "iiif",
              full.plan.levels.size(), options.threads, full.device.c_str());
  print_run("whole pyramid", full, full_s);
  const auto [again, again_s] = timed();
  print_run("again (all tiles exist)", again, again_s);
  std::printf("pyramid size %.1f MB, peak RSS %.0f MB\n", double(directory_bytes(out)) / 1e6,
              bench::peak_rss_mb());
  fs::remove_all(out);
  return 0;
}
