// Writes seed corpora for the libFuzzer targets with the library's writers:
//   fuzz_seeds nifti DIR       a few .nii and .nii.gz files
//   fuzz_seeds metaimage DIR   .mha (plain, compressed) and a .mhd header naming data.raw
//   fuzz_seeds vtk DIR         ASCII and binary POLYDATA (4.x cells, 5.x OFFSETS, strips) and a
//                              copy of a Gut Cell Atlas tube from tests/data/gca
//   fuzz_seeds ply DIR         write_ply's binary layout and an ASCII PLY with extra elements
//   fuzz_seeds flat_mesh DIR   write_flat_mesh's flat-<id>.ply layout
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "core/common/atomic_file.hpp"
#include "core/common/errors.hpp"
#include "core/io/metaimage.hpp"
#include "core/io/nifti.hpp"
#include "core/study/flat_mesh_file.hpp"
#include "core/surface/mesh_io.hpp"

namespace {

namespace fs = std::filesystem;
using colonflat::Volume;

// A small oblique volume with distinct voxels (mirrors tests/support/volumes.hpp, without gtest).
Volume seed_volume(int64_t ni, int64_t nj, int64_t nk) {
  colonflat::VolumeGeometry g;
  g.dims = {ni, nj, nk};
  g.spacing = {0.7, 0.8, 1.25};
  g.origin = {-120.5, -88.25, 310.0};
  g.direction = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  Volume v(g, int16_t{0});
  for (size_t n = 0; n < v.voxels().size(); ++n)
    v.voxels()[n] = static_cast<int16_t>(-1000 + 37 * static_cast<int64_t>(n));
  return v;
}

void write_nifti_seeds(const fs::path& dir) {
  colonflat::write_nifti(seed_volume(4, 3, 2), dir / "small.nii");
  colonflat::write_nifti(seed_volume(4, 3, 2), dir / "small.nii.gz");
  colonflat::write_nifti(seed_volume(9, 7, 5), dir / "medium.nii.gz");
}

void write_metaimage_seeds(const fs::path& dir) {
  colonflat::write_metaimage(seed_volume(4, 3, 2), dir / "small.mha");
  colonflat::write_metaimage(seed_volume(9, 7, 5), dir / "medium_z.mha", true);
  // A detached header: the target keeps a data.raw beside its input file.
  const fs::path tmp = dir / "tmp-header";
  fs::create_directories(tmp);
  colonflat::write_metaimage(seed_volume(8, 8, 8), tmp / "data.mhd");
  fs::copy_file(tmp / "data.mhd", dir / "detached.mhd", fs::copy_options::overwrite_existing);
  fs::remove_all(tmp);
}

void write_text(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
  out.close();
  if (!out) throw colonflat::IoError(path.string() + ": cannot write a seed");
}

// A closed tetrahedron and an open tube of `around` x `along` quads (two triangles each).
colonflat::SurfaceMesh seed_tetrahedron() {
  return colonflat::mesh_from_triangles({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}},
                                        {{{0, 2, 1}}, {{0, 1, 3}}, {{0, 3, 2}}, {{1, 2, 3}}},
                                        "tetrahedron");
}

colonflat::SurfaceMesh seed_tube(int around, int along) {
  std::vector<OpenMesh::Vec3d> points;
  std::vector<std::array<int, 3>> triangles;
  for (int j = 0; j <= along; ++j)
    for (int i = 0; i < around; ++i) {
      const double a = 2 * M_PI * i / around;
      points.emplace_back(10 * std::cos(a), 10 * std::sin(a), 2.5 * j);
    }
  for (int j = 0; j < along; ++j)
    for (int i = 0; i < around; ++i) {
      const int a = j * around + i, b = j * around + (i + 1) % around;
      triangles.push_back({a, b, a + around});
      triangles.push_back({b, b + around, a + around});
    }
  return colonflat::mesh_from_triangles(points, triangles, "tube");
}

// The 4 bytes of a float or int32, most significant first (VTK binary, PLY big-endian).
template <class T>
std::string big_endian(T value) {
  static_assert(sizeof(T) == 4);
  auto bits = std::bit_cast<uint32_t>(value);
  std::string out(4, '\0');
  for (int k = 3; k >= 0; --k, bits >>= 8) out[static_cast<size_t>(k)] = static_cast<char>(bits);
  return out;
}

void write_vtk_seeds(const fs::path& dir) {
  const std::string head = "# vtk DataFile Version 3.0\ncolonflat fuzz seed\n";
  const std::string points = "POINTS 5 float\n0 0 0  1 0 0  0 1 0  0 0 1  1 1 1\n";
  write_text(dir / "tetra.vtk", head + "ASCII\nDATASET POLYDATA\n" + points +
                                    "POLYGONS 4 16\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n");
  write_text(dir / "quads_lines_fields.vtk",
             head + "ASCII\nDATASET POLYDATA\nFIELD FieldData 1\nTIME 1 1 double\n1.5\n" +
                 "POINTS 6 double\n0 0 0 1 0 0 2 0 0 0 1 0 1 1 0 2 1 0\n" +
                 "VERTICES 1 2\n1 5\nLINES 1 3\n2 0 5\n" + "POLYGONS 2 10\n4 0 1 4 3\n4 1 2 5 4\n" +
                 "POINT_DATA 6\nSCALARS s float 1\nLOOKUP_TABLE default\n0 1 2 3 4 5\n");
  write_text(dir / "strips.vtk", head + "ASCII\nDATASET POLYDATA\n" +
                                     "POINTS 6 float\n0 0 0 0 1 0 1 0 0 1 1 0 2 0 0 2 1 0\n" +
                                     "TRIANGLE_STRIPS 1 7\n6 0 1 2 3 4 5\n");
  write_text(dir / "version5.vtk",
             "# vtk DataFile Version 5.1\ncolonflat fuzz seed\nASCII\nDATASET POLYDATA\n" + points +
                 "POLYGONS 5 12\nOFFSETS vtktypeint64\n0 3 6 9 12\n" +
                 "CONNECTIVITY vtktypeint64\n0 2 1 0 1 3 0 3 2 1 2 3\n");
  // Binary (big-endian) 4.x: float points, int cells.
  std::string binary = head + "BINARY\nDATASET POLYDATA\nPOINTS 4 float\n";
  for (float v : {0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f})
    binary += big_endian(v);
  binary += "\nPOLYGONS 4 16\n";
  for (int32_t v : {3, 0, 2, 1, 3, 0, 1, 3, 3, 0, 3, 2, 3, 1, 2, 3}) binary += big_endian(v);
  binary += "\n";
  write_text(dir / "tetra_binary.vtk", binary);
  // A real surface: a small Gut Cell Atlas tube (56 KiB, under -max_len).
  const fs::path gca =
      fs::path(COLONFLAT_GCA_DATA) / "edin00020-hepatic-flexure-small-tube.vtk";
  if (!fs::exists(gca)) {
    std::fprintf(stderr, "fuzz_seeds: %s is missing (tests/data/gca)\n", gca.c_str());
    std::exit(3);
  }
  fs::copy_file(gca, dir / "gca-small-tube.vtk", fs::copy_options::overwrite_existing);
}

void write_ply_seeds(const fs::path& dir) {
  colonflat::write_ply(seed_tetrahedron(), dir / "tetra.ply");
  colonflat::write_ply(seed_tube(8, 3), dir / "tube.ply");
  write_text(dir / "ascii_extra.ply",
             "ply\nformat ascii 1.0\ncomment colonflat fuzz seed\nobj_info seed\n"
             "element vertex 5\nproperty float x\nproperty float y\nproperty float z\n"
             "property uchar red\nelement face 3\nproperty list uchar int vertex_indices\n"
             "property int flags\nelement edge 1\nproperty int vertex1\nproperty int vertex2\n"
             "end_header\n0 0 0 1\n1 0 0 2\n1 1 0 3\n0 1 0 4\n0 0 1 5\n"
             "4 0 1 2 3 7\n3 0 1 4 0\n3 1 2 4 0\n0 1\n");
  std::string be =
      "ply\nformat binary_big_endian 1.0\nelement vertex 4\nproperty float x\n"
      "property float y\nproperty float z\nelement face 4\n"
      "property list uchar int vertex_indices\nend_header\n";
  for (float v : {0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f}) be += big_endian(v);
  for (const std::array<int32_t, 3>& t :
       {std::array<int32_t, 3>{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}}) {
    be.push_back(3);
    for (int32_t i : t) be += big_endian(i);
  }
  write_text(dir / "tetra_big_endian.ply", be);
}

// A `nu` x `nv` grid of the rectangle, on a cylinder of the body.
colonflat::FlatMeshFile seed_flat_mesh(int nu, int nv) {
  colonflat::FlatMeshFile m;
  m.width_mm = 62.5;
  m.height_mm = 140.0;
  for (int j = 0; j < nv; ++j)
    for (int i = 0; i < nu; ++i) {
      const float u = static_cast<float>(m.width_mm * i / (nu - 1));
      const float v = static_cast<float>(m.height_mm * j / (nv - 1));
      const float a = u / 10.0f;
      m.position_lps.emplace_back(10 * std::cos(a), 10 * std::sin(a), v);
      m.uv.emplace_back(u, v);
      m.arclength_mm.push_back(v);
      m.qc.push_back(1.0f + 0.01f * static_cast<float>(i + j));
      m.log_area.push_back(-0.05f * static_cast<float>(i - j));
    }
  for (int j = 0; j + 1 < nv; ++j)
    for (int i = 0; i + 1 < nu; ++i) {
      const int32_t a = j * nu + i, b = a + 1, c = a + nu, d = c + 1;
      m.triangles.push_back({a, b, c});
      m.triangles.push_back({b, d, c});
    }
  return m;
}

void write_flat_mesh_seeds(const fs::path& dir) {
  colonflat::write_flat_mesh(seed_flat_mesh(2, 2), dir / "flat-1.ply");
  colonflat::write_flat_mesh(seed_flat_mesh(6, 9), dir / "flat-2.ply");
  colonflat::FlatMeshFile empty = seed_flat_mesh(2, 2);
  empty.triangles.clear();
  colonflat::write_flat_mesh(empty, dir / "flat-no-faces.ply");
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s nifti|metaimage|vtk|ply|flat_mesh DIR\n", argv[0]);
    return 2;
  }
  const std::string kind = argv[1];
  const fs::path dir = argv[2];
  fs::create_directories(dir);
  if (kind == "nifti") {
    write_nifti_seeds(dir);
  } else if (kind == "metaimage") {
    write_metaimage_seeds(dir);
  } else if (kind == "vtk") {
    write_vtk_seeds(dir);
  } else if (kind == "ply") {
    write_ply_seeds(dir);
  } else if (kind == "flat_mesh") {
    write_flat_mesh_seeds(dir);
  } else {
    std::fprintf(stderr, "unknown corpus '%s'\n", kind.c_str());
    return 2;
  }
  return 0;
}
