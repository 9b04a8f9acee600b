// Times the surface stage on a phantom: the segment's field, marching cubes, the OpenMesh
// mesh, isotropic remeshing and the manifold check, with throughput, CPU time and peak memory.
// The lumen and cleansed CT come from the phantom's truth labels (as in the surface tests).
//   build/bench/bench_surface [small|clinical] [target_edge_mm] [strands]
#include <sys/resource.h>

#include "bench/bench_support.hpp"

#include <chrono>
#include <cstdio>
#include <ctime>
#include <functional>
#include <string>
#include <thread>

#include "core/phantom/phantom.hpp"
#include "core/surface/isosurface.hpp"
#include "core/surface/lumen_surface.hpp"
#include "core/surface/manifold_check.hpp"
#include "core/surface/remesh.hpp"
#include "tests/core/surface/phantom_lumen.hpp"

namespace {
using namespace colonflat;

using colonflat::bench::peak_rss_mb;

// Wall and process CPU seconds of `work` (CPU over all threads: on a shared machine the wall
// time alone says little).
std::pair<double, double> timed(const std::function<void()>& work) {
  const auto start = std::chrono::steady_clock::now();
  const std::clock_t cpu = std::clock();
  work();
  return {std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(),
          double(std::clock() - cpu) / CLOCKS_PER_SEC};
}

void row(const char* stage, std::pair<double, double> t, const std::string& note) {
  std::printf("%-26s %7.2f s wall %7.2f s cpu %8.0f MB peak  %s\n", stage, t.first, t.second,
              peak_rss_mb(), note.c_str());
}

}  // namespace

int main(int argc, char** argv) {
  phantom::PhantomOptions options;
  options.size = phantom::parse_phantom_size(argc > 1 ? argv[1] : "clinical");
  SurfaceOptions surface;
  if (argc > 2) surface.target_edge_mm = std::stod(argv[2]);
  if (argc > 3) options.strands = std::stoi(argv[3]);
  std::printf(
      "surface benchmark: %s phantom, %d strands, target edge %.2f mm, %u hardware threads\n",
      phantom::to_string(options.size).c_str(), options.strands, surface.target_edge_mm,
      std::thread::hardware_concurrency());
  phantom::Phantom p;
  row("generate phantom", timed([&] { p = phantom::generate_phantom(options); }), "");
  testing::PhantomLumen in;
  row("lumen from labels", timed([&] { in = testing::lumen_from_labels(p.ct, p.labels); }), "");
  p = {};
  const double voxels = double(in.cleansed.geometry().voxel_count());

  std::unique_ptr<SegmentField> field;
  TriangleSoup soup;
  const auto t_field =
      timed([&] { field = std::make_unique<SegmentField>(in.cleansed, in.lumen, 1); });
  const auto t_mc = timed([&] { soup = extract_isosurface(*field, surface.iso_hu); });
  const auto& d = field->dims();
  const double box = double(d[0]) * double(d[1]) * double(d[2]);
  row("segment field", t_field,
      std::to_string(d[0]) + "x" + std::to_string(d[1]) + "x" + std::to_string(d[2]) + " box");
  row("marching cubes", t_mc, std::to_string(soup.triangles.size()) + " triangles");
  const double extract_wall = t_field.first + t_mc.first,
               extract_cpu = t_field.second + t_mc.second;
  std::printf(
      "%-26s %7.0f Mvoxel/s of the volume (%.0f per CPU second), %.0f Mvoxel/s of the box\n",
      "  extraction throughput", voxels / extract_wall / 1e6, voxels / extract_cpu / 1e6,
      box / extract_wall / 1e6);
  SurfaceMesh mesh;
  const auto t_mesh = timed([&] {
    keep_largest_component(soup);
    mesh = to_surface_mesh(soup);
    soup = {};
  });
  row("component + OpenMesh", t_mesh, "");
  RemeshStats stats;
  RemeshOptions remesh;
  remesh.target_edge_mm = surface.target_edge_mm;
  remesh.max_deviation_mm = surface.max_deviation_mm;
  const auto t_remesh =
      timed([&] { stats = remesh_isotropic(mesh, IsoProjector(*field, surface.iso_hu), remesh); });
  char note[256];
  std::snprintf(note, sizeof note,
                "%zu -> %zu faces; split %.2f collapse %.2f flip %.2f relax %.2f repair %.2f s",
                stats.faces_before, stats.faces_after, stats.split_s, stats.collapse_s,
                stats.flip_s, stats.relax_s, stats.repair_s);
  row("remesh", t_remesh, note);
  ManifoldReport report;
  row("manifold check", timed([&] { report = check_manifold(mesh); }), "");
  std::printf("mesh: %s\n", report.summary().c_str());
  std::printf("min angle %.1f°, %.3f%% of faces below %.0f°, worst vertex off the level %.1e mm\n",
              stats.min_angle_deg, 100 * stats.below_min_angle_fraction, remesh.min_angle_deg,
              stats.max_vertex_deviation_mm);
  std::printf("extract + mesh + remesh: %.2f s wall, %.2f s cpu\n",
              extract_wall + t_mesh.first + t_remesh.first,
              extract_cpu + t_mesh.second + t_remesh.second);
  return 0;
}
