// Times the topology stage on a long tube (radius 15 mm, 200 mm) crossed by thin strands
// (radius 2 mm), about a million triangles: genus, one pass of the loop search in detail, the
// whole handle removal, opening the ends, and a PLY round trip of the result.
//   build/bench/bench_topology [handles=10] [lattice_mm=0.46]
#include <sys/resource.h>

#include "bench/bench_support.hpp"

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <string>

#include "core/surface/mesh_io.hpp"
#include "core/topology/handles.hpp"
#include "core/topology/homology.hpp"
#include "core/topology/mesh_graph.hpp"
#include "core/topology/nonseparating_loop.hpp"
#include "tests/core/topology/procedural_meshes.hpp"

namespace {
namespace fs = std::filesystem;
using namespace colonflat;

using colonflat::bench::peak_rss_mb;

double cpu_seconds() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return double(usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) +
         1e-6 * double(usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
}

// Wall and CPU time: the machine is shared, and CPU time is the steadier of the two there.
void timed(const char* stage, const std::function<void()>& work) {
  const auto start = std::chrono::steady_clock::now();
  const double cpu = cpu_seconds();
  work();
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("%-34s %8.3f s wall %8.3f s cpu %7.0f MB peak\n", stage, s, cpu_seconds() - cpu,
              peak_rss_mb());
}

}  // namespace

int main(int argc, char** argv) {
  const int handles = argc > 1 ? std::atoi(argv[1]) : 10;
  const double lattice = argc > 2 ? std::atof(argv[2]) : 0.46;
  testing::StrandTube tube;
  timed("mesh the tube (marching tets)",
        [&] { tube = testing::tube_with_strands(handles, lattice); });
  std::printf("%zu vertices, %zu triangles, %d strands\n", tube.mesh.n_vertices(),
              tube.mesh.n_faces(), handles);
  int g = 0;
  timed("genus", [&] { g = genus(tube.mesh); });
  std::printf("genus %d\n", g);

  // One pass of the loop search, stage by stage.
  topology::MeshGraph graph;
  topology::HomologyBasis basis;
  topology::LoopSearchStats stats;
  std::vector<topology::Loop> loops;
  timed("  pass: graph", [&] { graph = topology::build_mesh_graph(tube.mesh); });
  timed("  pass: tree-cotree + annotations", [&] { basis = topology::compute_homology(graph); });
  timed("  pass: tighten + search + select",
        [&] { loops = topology::loops_to_cut(graph, basis, {}, &stats); });
  std::printf(
      "  %zu generators, %zu base runs settling %zu vertices, tightening settled %zu; "
      "%zu loops certified in this pass\n",
      stats.generators, stats.base_runs, stats.settled, stats.tightening_settled, loops.size());

  SurfaceMesh mesh = tube.mesh;
  std::vector<RemovedHandle> removed;
  timed("remove_handles (all)", [&] { removed = remove_handles(mesh); });
  double shortest = 1e9, longest = 0;
  for (const auto& h : removed) {
    shortest = std::min(shortest, h.loop_length_mm);
    longest = std::max(longest, h.loop_length_mm);
  }
  std::printf(
      "%zu handles removed, loops %.2f .. %.2f mm (strand circumference %.2f), genus now %d\n",
      removed.size(), shortest, longest, 2 * 3.14159265358979 * 2, genus(mesh));

  timed("open_tube_ends (r = 10 mm)", [&] {
    open_tube_ends(mesh, {0, 0, -15}, {0, 0, tube.length + 15}, 10.0);
  });
  const fs::path ply = fs::temp_directory_path() /
                       ("colonflat-bench-topology-" + std::to_string(::getpid()) + ".ply");
  timed("write_ply", [&] { write_ply(mesh, ply); });
  timed("read_mesh (ply)", [&] { mesh = read_mesh(ply); });
  fs::remove(ply);
  return 0;
}
