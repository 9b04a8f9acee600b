// The fly-through's coverage of the phantom's flattened wall (issue 17): per seed, the supine
// scan generated and flattened as the service does, then every flat-mesh vertex's visibility
// from the antegrade and the retrograde flight timed (the triangle grid included), the seen
// fractions (by wall area) printed per field of view, and how much of the polyps the generator
// placed behind folds each flight sees, beside the other polyps.
//   build/bench/bench_coverage [small|clinical] [seed ...]      (default: small 1 2 3)
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "bench/bench_support.hpp"
#include "core/coverage/flythrough_visibility.hpp"
#include "core/study/study_scene.hpp"

namespace {
namespace fs = std::filesystem;
using namespace colonflat;

struct Seen {
  double antegrade = 0, two_way = 0, total = 0;
  void add(uint8_t v, double weight) {
    antegrade += (v & coverage::kSeenAntegrade) ? weight : 0;
    two_way += v ? weight : 0;
    total += weight;
  }
  [[nodiscard]] double antegrade_fraction() const { return total > 0 ? antegrade / total : 0; }
  [[nodiscard]] double two_way_fraction() const { return total > 0 ? two_way / total : 0; }
};

}  // namespace

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  const phantom::PhantomSize size = phantom::parse_phantom_size(argc > 1 ? argv[1] : "small");
  std::vector<uint32_t> seeds;
  for (int k = 2; k < argc; ++k) seeds.push_back(uint32_t(std::stoul(argv[k])));
  if (seeds.empty()) seeds = {1, 2, 3};
  const fs::path dir =
      fs::temp_directory_path() / ("colonflat-bench-coverage-" + std::to_string(::getpid()));
  std::printf("coverage benchmark: %s phantom, %u hardware threads\n",
              phantom::to_string(size).c_str(), std::thread::hardware_concurrency());
  for (uint32_t seed : seeds) {
    phantom::PhantomTruth truth;
    const fs::path study = bench::flattened_scan(dir / std::to_string(seed), size, seed,
                                                 phantom::PatientPosition::kSupine, truth);
    const StudyWall wall = read_study_wall(study);
    for (const StudyWall::Segment& segment : wall.segments) {
      const FlatMeshFile& flat = segment.flat;
      const std::vector<double> area = coverage::vertex_areas(flat.position_lps, flat.triangles);
      for (double fov : {120.0, 90.0}) {
        const auto start = std::chrono::steady_clock::now();
        const coverage::TriangleGrid grid(flat.position_lps, flat.triangles, 3.0);
        const double grid_s = bench::seconds_since(start);
        const auto seen =
            coverage::flythrough_visibility(flat.position_lps, flat.arclength_mm, grid,
                                            segment.centerline, {.field_of_view_deg = fov});
        const double total_s = bench::seconds_since(start);
        Seen wall_seen, behind, others;
        for (size_t i = 0; i < seen.size(); ++i) {
          wall_seen.add(seen[i], area[i]);
          for (const auto& p : truth.polyps)
            if ((flat.position_lps[i].cast<double>() - p.center_lps).norm() <= p.radius_mm + 0.5)
              (p.behind_fold ? behind : others).add(seen[i], area[i]);
        }
        std::printf(
            "seed %u segment %d, %.0f° field of view: wall seen antegrade %.1f %%, two-way "
            "%.1f %%; polyps behind folds %.1f %% / %.1f %%, other polyps %.1f %% / %.1f %%; "
            "%zu vertices in %.2f s (grid %.2f s)\n",
            seed, segment.id, fov, 100 * wall_seen.antegrade_fraction(),
            100 * wall_seen.two_way_fraction(), 100 * behind.antegrade_fraction(),
            100 * behind.two_way_fraction(), 100 * others.antegrade_fraction(),
            100 * others.two_way_fraction(), seen.size(), total_s, grid_s);
      }
    }
    fs::remove_all(dir / std::to_string(seed));
  }
  std::printf("peak memory %.0f MB\n", bench::peak_rss_mb());
  fs::remove_all(dir);
  return 0;
}
