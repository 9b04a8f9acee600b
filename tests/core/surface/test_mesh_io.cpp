// Mesh files: every reader builds the same validated, consistently oriented mesh, and every
// malformed file is an InvalidInputError naming the file and the problem.
#include "core/surface/mesh_io.hpp"

#include <gtest/gtest.h>

#include <bit>
#include <chrono>
#include <fstream>

#include "core/common/errors.hpp"
#include "tests/support/temp_dir.hpp"

namespace colonflat {
namespace {
namespace fs = std::filesystem;
using colonflat::testing::TempDir;

void write_text(const fs::path& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

const std::string kTetraPoints = "POINTS 4 float\n0 0 0  1 0 0  0 1 0  0 0 1\n";
const std::string kTetraFaces = "POLYGONS 4 16\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";

std::string vtk(const std::string& body, const std::string& format = "ASCII") {
  return "# vtk DataFile Version 3.0\ntest mesh\n" + format + "\nDATASET POLYDATA\n" + body;
}

size_t boundary_halfedges(const SurfaceMesh& mesh) {
  size_t n = 0;
  for (auto h : mesh.halfedges()) n += mesh.is_boundary(h);
  return n;
}

long euler(const SurfaceMesh& mesh) {
  return static_cast<long>(mesh.n_vertices()) - static_cast<long>(mesh.n_edges()) +
         static_cast<long>(mesh.n_faces());
}

// Every face normal points away from the centroid: the mesh is consistently oriented outwards
// (for convex test solids whose first face is outward).
bool outward(const SurfaceMesh& mesh) {
  SurfaceMesh::Point c(0, 0, 0);
  for (auto v : mesh.vertices()) c += mesh.point(v) / static_cast<double>(mesh.n_vertices());
  for (auto f : mesh.faces()) {
    std::vector<SurfaceMesh::Point> p;
    for (auto v : mesh.fv_range(f)) p.push_back(mesh.point(v));
    const auto n = OpenMesh::cross(p[1] - p[0], p[2] - p[0]);
    if (OpenMesh::dot(n, p[0] - c) <= 0) return false;
  }
  return true;
}

void expect_invalid(const fs::path& path, const std::string& fragment) {
  try {
    read_mesh(path);
    ADD_FAILURE() << "no error for " << path.filename() << " (expected '" << fragment << "')";
  } catch (const InvalidInputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(path.string()), std::string::npos) << what;
    EXPECT_NE(what.find(fragment), std::string::npos) << what;
  }
}

// ---- VTK ASCII -------------------------------------------------------------------------------

TEST(ReadVtk, AsciiTetrahedronIsClosedAndExact) {
  TempDir dir;
  write_text(dir / "tet.vtk", vtk(kTetraPoints + kTetraFaces));
  const SurfaceMesh mesh = read_mesh(dir / "tet.vtk");
  EXPECT_EQ(mesh.n_vertices(), 4u);
  EXPECT_EQ(mesh.n_faces(), 4u);
  EXPECT_EQ(boundary_halfedges(mesh), 0u);
  EXPECT_EQ(euler(mesh), 2);
  EXPECT_EQ(mesh.point(SurfaceMesh::VertexHandle(3)), SurfaceMesh::Point(0, 0, 1));
  EXPECT_TRUE(outward(mesh));
}

TEST(ReadVtk, CubeOfQuadsIsTriangulated) {
  TempDir dir;
  write_text(
      dir / "cube.vtk",
      vtk("POINTS 8 double\n0 0 0 1 0 0 1 1 0 0 1 0 0 0 1 1 0 1 1 1 1 0 1 1\n"
          "POLYGONS 6 30\n4 0 3 2 1\n4 4 5 6 7\n4 0 1 5 4\n4 1 2 6 5\n4 2 3 7 6\n4 3 0 4 7\n"));
  const SurfaceMesh mesh = read_mesh(dir / "cube.vtk");
  EXPECT_EQ(mesh.n_vertices(), 8u);
  EXPECT_EQ(mesh.n_faces(), 12u);
  EXPECT_EQ(boundary_halfedges(mesh), 0u);
  EXPECT_EQ(euler(mesh), 2);
  EXPECT_TRUE(outward(mesh));
}

TEST(ReadVtk, MixedOrientationIsMadeConsistent) {
  TempDir dir;  // the last face is listed inside out
  write_text(dir / "tet.vtk",
             vtk(kTetraPoints + "POLYGONS 4 16\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 3 2\n"));
  const SurfaceMesh mesh = read_mesh(dir / "tet.vtk");
  EXPECT_EQ(boundary_halfedges(mesh), 0u);
  EXPECT_TRUE(outward(mesh));
}

TEST(ReadVtk, TriangleStripsWithStitchesGiveOneOrientedSheet) {
  TempDir dir;
  // A 2×3 grid as one strip, plus a degenerate stitch (repeated index) that must be dropped.
  write_text(dir / "strip.vtk",
             vtk("POINTS 8 float\n0 0 0 0 1 0 1 0 0 1 1 0 2 0 0 2 1 0 3 0 0 3 1 0\n"
                 "TRIANGLE_STRIPS 1 10\n9 0 1 2 3 4 5 6 7 7\n"));
  const SurfaceMesh mesh = read_mesh(dir / "strip.vtk");
  EXPECT_EQ(mesh.n_vertices(), 8u);
  EXPECT_EQ(mesh.n_faces(), 6u);
  for (auto f : mesh.faces()) {  // all normals on one side of the plane
    std::vector<SurfaceMesh::Point> p;
    for (auto v : mesh.fv_range(f)) p.push_back(mesh.point(v));
    EXPECT_LT(OpenMesh::cross(p[1] - p[0], p[2] - p[0])[2], 0);
  }
}

TEST(ReadVtk, IgnoresLinesVerticesFieldsMetadataAndAttributes) {
  TempDir dir;
  write_text(dir / "extras.vtk",
             vtk("FIELD FieldData 1\nTIME 1 1 double\n2.5\n" + kTetraPoints +
                 "METADATA\nINFORMATION 0\n\nVERTICES 1 2\n1 0\nLINES 1 3\n2 0 1\n" + kTetraFaces +
                 "CELL_DATA 4\nSCALARS s float 1\nLOOKUP_TABLE default\n1 2 3 4\n"));
  const SurfaceMesh mesh = read_mesh(dir / "extras.vtk");
  EXPECT_EQ(mesh.n_faces(), 4u);
}

TEST(ReadVtk, UnusedPointsAreDropped) {
  TempDir dir;
  write_text(dir / "extra.vtk",
             vtk("POINTS 5 float\n0 0 0  1 0 0  0 1 0  0 0 1  9 9 9\n" + kTetraFaces));
  EXPECT_EQ(read_mesh(dir / "extra.vtk").n_vertices(), 4u);
}

TEST(ReadVtk, Version5OffsetsAndConnectivity) {
  TempDir dir;
  write_text(dir / "v5.vtk",
             "# vtk DataFile Version 5.1\nv5\nASCII\nDATASET POLYDATA\n" + kTetraPoints +
                 "POLYGONS 5 12\nOFFSETS vtktypeint64\n0 3 6 9 12\nCONNECTIVITY vtktypeint64\n"
                 "0 2 1 0 1 3 0 3 2 1 2 3\n");
  const SurfaceMesh mesh = read_mesh(dir / "v5.vtk");
  EXPECT_EQ(mesh.n_faces(), 4u);
  EXPECT_EQ(boundary_halfedges(mesh), 0u);
}

// ---- VTK binary (big-endian) -------------------------------------------------------------------

template <class T>
void put_big_endian(std::string& out, T value) {
  auto bytes = std::bit_cast<std::array<char, sizeof(T)>>(value);
  if constexpr (std::endian::native == std::endian::little)
    std::reverse(bytes.begin(), bytes.end());
  out.append(bytes.data(), bytes.size());
}

std::string binary_tetrahedron(bool doubles, bool version5) {
  const double xyz[12] = {0.1, 0.2, 0.3, 1, 0, 0, 0, 1, 0, 0, 0, 1};
  const int32_t faces[4][3] = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  std::string s = "# vtk DataFile Version " + std::string(version5 ? "5.1" : "3.0") +
                  "\nbinary\nBINARY\nDATASET POLYDATA\nPOINTS 4 " + (doubles ? "double" : "float") +
                  "\n";
  for (double v : xyz) doubles ? put_big_endian(s, v) : put_big_endian(s, static_cast<float>(v));
  if (version5) {
    s += "\nPOLYGONS 5 12\nOFFSETS vtktypeint64\n";
    for (int64_t o : {0, 3, 6, 9, 12}) put_big_endian(s, o);
    s += "\nCONNECTIVITY vtktypeint64\n";
    for (const auto& f : faces)
      for (int32_t v : f) put_big_endian(s, static_cast<int64_t>(v));
  } else {
    s += "\nPOLYGONS 4 16\n";
    for (const auto& f : faces) {
      put_big_endian(s, int32_t{3});
      for (int32_t v : f) put_big_endian(s, v);
    }
  }
  return s + "\n";
}

TEST(ReadVtk, BinaryFloatDoubleAndVersion5) {
  TempDir dir;
  for (bool doubles : {false, true})
    for (bool v5 : {false, true}) {
      const fs::path path = dir / "bin.vtk";
      write_text(path, binary_tetrahedron(doubles, v5));
      const SurfaceMesh mesh = read_mesh(path);
      EXPECT_EQ(mesh.n_faces(), 4u);
      EXPECT_EQ(boundary_halfedges(mesh), 0u);
      const double x = mesh.point(SurfaceMesh::VertexHandle(0))[0];
      EXPECT_EQ(x, doubles ? 0.1 : static_cast<double>(0.1f));
    }
}

TEST(ReadVtk, TruncatedBinaryIsRefused) {
  TempDir dir;
  const std::string full = binary_tetrahedron(false, false);
  for (size_t cut : {size_t{80}, size_t{100}, full.size() - 10}) {
    write_text(dir / "cut.vtk", full.substr(0, cut));
    expect_invalid(dir / "cut.vtk", "truncated");
  }
}

// ---- malformed VTK -------------------------------------------------------------------------

struct Malformed {
  const char* name;
  std::string content;
  const char* fragment;
};

TEST(ReadVtk, MalformedFilesNameTheFileAndTheProblem) {
  const std::vector<Malformed> cases = {
      {"empty", "", "end of file"},
      {"magic", "hello\nworld\nASCII\nDATASET POLYDATA\n", "not a VTK legacy file"},
      {"format", "# vtk DataFile Version 3.0\nt\nTEXT\nDATASET POLYDATA\n", "ASCII or BINARY"},
      {"grid", "# vtk DataFile Version 3.0\nt\nASCII\nDATASET UNSTRUCTURED_GRID\n",
       "not supported"},
      {"no_points", vtk(kTetraFaces), "no POINTS"},
      {"few_coordinates", vtk("POINTS 4 float\n0 0 0 1 0 0 0 1 0 0 0\n" + kTetraFaces),
       "found only 11 before 'POLYGONS'"},
      {"cut_points", vtk("POINTS 4 float\n0 0 0 1 0 0 0 1 0 0 0"), "truncated"},
      {"garbage_number", vtk("POINTS 4 float\n0 0 0 1 0 x 0 1 0 0 0 1\n" + kTetraFaces), "'x'"},
      {"huge_count", vtk("POINTS 2000000000 float\n0 0 0\n"), "truncated"},
      {"negative_count", vtk("POINTS -4 float\n"), "count"},
      {"bad_type", vtk("POINTS 4 quaternion\n"), "unsupported data type"},
      {"size_mismatch", vtk(kTetraPoints + "POLYGONS 4 17\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3 0\n"),
       "does not match"},
      {"cell_overrun", vtk(kTetraPoints + "POLYGONS 2 8\n3 0 2 1\n9 0 1 3\n"), "claims 9 points"},
      {"few_cells", vtk(kTetraPoints + "POLYGONS 5 16\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n"),
       "too small"},
      {"index_range", vtk(kTetraPoints + "POLYGONS 1 4\n3 0 1 7\n"), "uses point 7"},
      {"two_points", vtk(kTetraPoints + "POLYGONS 1 3\n2 0 1\n"), "at least 3"},
      {"fractional_index", vtk(kTetraPoints + "POLYGONS 1 4\n3 0 1.5 2\n"), "not an integer"},
      {"nan", vtk("POINTS 4 float\n0 0 0 1 0 0 0 1 0 0 0 nan\n" + kTetraFaces), "non-finite"},
      {"no_faces", vtk(kTetraPoints), "no faces"},
      {"only_degenerate", vtk(kTetraPoints + "POLYGONS 1 4\n3 0 0 1\n"), "no faces"},
      {"keyword", vtk(kTetraPoints + "POLYGON 1 4\n3 0 1 2\n"), "unexpected keyword"},
      {"three_on_an_edge",
       vtk("POINTS 5 float\n0 0 0 1 0 0 0 1 0 0 -1 0 0 0 1\n"
           "POLYGONS 3 12\n3 0 1 2\n3 0 1 3\n3 0 1 4\n"),
       "non-manifold edge"},
      {"moebius",
       vtk("POINTS 6 float\n0 0 0 1 0 0 2 0 0 0 1 0 1 1 0 2 1 0\n"
           "POLYGONS 6 24\n3 0 1 4\n3 0 4 3\n3 1 2 5\n3 1 5 4\n3 2 3 0\n3 2 0 5\n"),
       "not orientable"},
      {"bowtie",
       vtk("POINTS 5 float\n0 0 0 1 0 0 0 1 0 -1 0 0 0 -1 0\n"
           "POLYGONS 2 8\n3 0 1 2\n3 0 3 4\n"),
       "non-manifold vertex"},
  };
  TempDir dir;
  for (const Malformed& c : cases) {
    SCOPED_TRACE(c.name);
    const fs::path path = dir / (std::string(c.name) + ".vtk");
    write_text(path, c.content);
    expect_invalid(path, c.fragment);
  }
}

TEST(ReadMesh, MissingFileIsAnIoErrorAndUnknownExtensionInvalid) {
  TempDir dir;
  EXPECT_THROW(read_mesh(dir / "nothing.vtk"), IoError);
  EXPECT_THROW(read_mesh(dir / "nothing.ply"), IoError);
  write_text(dir / "mesh.xyz", "1 2 3\n");
  expect_invalid(dir / "mesh.xyz", "unsupported mesh format");
}

// ---- PLY, OBJ, STL, OFF --------------------------------------------------------------------

TEST(WritePly, RoundTripKeepsDoublesExactly) {
  TempDir dir;
  write_text(
      dir / "tet.vtk",
      vtk("POINTS 4 double\n0.1 0.2 0.3  1e-7 0 0  0 1 0  0 0 123456.789012345\n" + kTetraFaces));
  const SurfaceMesh mesh = read_mesh(dir / "tet.vtk");
  write_ply(mesh, dir / "tet.ply");
  std::ifstream in(dir / "tet.ply", std::ios::binary);
  std::string header;
  std::getline(in, header);
  std::getline(in, header);
  EXPECT_EQ(header, "format binary_little_endian 1.0");
  const SurfaceMesh back = read_mesh(dir / "tet.ply");
  ASSERT_EQ(back.n_vertices(), mesh.n_vertices());
  ASSERT_EQ(back.n_faces(), mesh.n_faces());
  for (auto v : mesh.vertices()) EXPECT_EQ(back.point(v), mesh.point(v));
  EXPECT_EQ(boundary_halfedges(back), 0u);
  for (auto f : mesh.faces()) {  // same faces, same orientation
    std::vector<int> a, b;
    for (auto v : mesh.fv_range(f)) a.push_back(v.idx());
    for (auto v : back.fv_range(SurfaceMesh::FaceHandle(f.idx()))) b.push_back(v.idx());
    std::rotate(b.begin(), std::find(b.begin(), b.end(), a[0]), b.end());
    EXPECT_EQ(a, b);
  }
  // Atomic: no temporary file is left beside it, and an unwritable target is an IoError.
  size_t files = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir.path())) ++files;
  EXPECT_EQ(files, 2u);
  EXPECT_THROW(write_ply(mesh, dir / "no" / "such" / "dir.ply"), IoError);
}

TEST(WritePly, SkipsDeletedElements) {
  TempDir dir;
  write_text(
      dir / "cube.vtk",
      vtk("POINTS 8 float\n0 0 0 1 0 0 1 1 0 0 1 0 0 0 1 1 0 1 1 1 1 0 1 1\n"
          "POLYGONS 6 30\n4 0 3 2 1\n4 4 5 6 7\n4 0 1 5 4\n4 1 2 6 5\n4 2 3 7 6\n4 3 0 4 7\n"));
  SurfaceMesh mesh = read_mesh(dir / "cube.vtk");
  mesh.delete_face(*mesh.faces().begin(), true);
  write_ply(mesh, dir / "open.ply");
  const SurfaceMesh back = read_mesh(dir / "open.ply");
  EXPECT_EQ(back.n_faces(), 11u);
  EXPECT_EQ(boundary_halfedges(back), 3u);
}

TEST(ReadMesh, PlyAsciiWithExtraPropertiesAndElements) {
  TempDir dir;
  write_text(dir / "cube.ply",
             "ply\nformat ascii 1.0\ncomment made by hand\nelement vertex 8\nproperty float x\n"
             "property float y\nproperty float z\nproperty uchar red\nelement face 6\n"
             "property uchar flags\nproperty list uchar int vertex_indices\nelement edge 1\n"
             "property int vertex1\nproperty int vertex2\nend_header\n"
             "0 0 0 1\n1 0 0 2\n1 1 0 3\n0 1 0 4\n0 0 1 5\n1 0 1 6\n1 1 1 7\n0 1 1 8\n"
             "0 4 0 3 2 1\n0 4 4 5 6 7\n0 4 0 1 5 4\n0 4 1 2 6 5\n0 4 2 3 7 6\n0 4 3 0 4 7\n0 1\n");
  const SurfaceMesh mesh = read_mesh(dir / "cube.ply");
  EXPECT_EQ(mesh.n_faces(), 12u);
  EXPECT_EQ(boundary_halfedges(mesh), 0u);
  EXPECT_TRUE(outward(mesh));
}

// Found by tests/fuzz (fuzz_ply): rows of an element without properties hold no bytes, so a huge
// count is nothing to read, not two billion empty rows to step through (a libFuzzer timeout).
TEST(ReadMesh, PlyElementWithoutPropertiesCostsNothing) {
  TempDir dir;
  write_text(dir / "empty_rows.ply",
             "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
             "property float z\nelement junk 2147483647\nelement face 1\n"
             "property list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  const auto start = std::chrono::steady_clock::now();
  const SurfaceMesh mesh = read_mesh(dir / "empty_rows.ply");
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(5));
  EXPECT_EQ(mesh.n_faces(), 1u);
}

TEST(ReadMesh, PlyBigEndianBinary) {
  TempDir dir;
  std::string ply =
      "ply\nformat binary_big_endian 1.0\nelement vertex 4\nproperty double x\nproperty double y\n"
      "property double z\nelement face 4\nproperty list uchar uint vertex_indices\nend_header\n";
  for (double v : {0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0})
    put_big_endian(ply, v);
  for (const auto& f : {std::array<uint32_t, 3>{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}}) {
    ply.push_back(3);
    for (uint32_t v : f) put_big_endian(ply, v);
  }
  write_text(dir / "tet.ply", ply);
  const SurfaceMesh mesh = read_mesh(dir / "tet.ply");
  EXPECT_EQ(mesh.n_faces(), 4u);
  EXPECT_TRUE(outward(mesh));
}

TEST(ReadMesh, MalformedPly) {
  TempDir dir;
  const std::string header =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n";
  const std::vector<Malformed> cases = {
      {"magic", "plx\n", "not a PLY file"},
      {"format", "ply\nformat binary_middle_endian 1.0\nend_header\n", "unknown PLY format"},
      {"no_z",
       header +
           "element face 0\nproperty list uchar int vertex_indices\nend_header\n0 0\n1 0\n0 1\n",
       "lacks x, y or z"},
      {"type", header + "property quad z\nend_header\n", "unsupported PLY property type"},
      {"no_end", header, "end of file"},
      {"bad_index",
       header + "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
                "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 5\n",
       "uses point 5"},
      {"short_face",
       header + "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
                "end_header\n0 0 0\n1 0 0\n0 1 0\n2 0 1\n",
       "at least 3"},
      {"truncated",
       header + "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
                "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1\n",
       "truncated"},
  };
  for (const Malformed& c : cases) {
    SCOPED_TRACE(c.name);
    const fs::path path = dir / (std::string(c.name) + ".ply");
    write_text(path, c.content);
    expect_invalid(path, c.fragment);
  }
}

TEST(ReadMesh, ObjWithQuadsAndTextureSyntax) {
  TempDir dir;
  write_text(dir / "cube.obj",
             "# cube\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n"
             "vt 0 0\nvn 0 0 1\nf 1/1/1 4/1/1 3/1/1 2/1/1\nf 5 6 7 8\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 "
             "8 7\nf 4 1 5 8\n");
  const SurfaceMesh mesh = read_mesh(dir / "cube.obj");
  EXPECT_EQ(mesh.n_vertices(), 8u);
  EXPECT_EQ(mesh.n_faces(), 12u);
  EXPECT_EQ(boundary_halfedges(mesh), 0u);
  EXPECT_TRUE(outward(mesh));
}

TEST(ReadMesh, OffCube) {
  TempDir dir;
  write_text(dir / "cube.off",
             "OFF\n8 6 12\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n0 0 1\n1 0 1\n1 1 1\n0 1 1\n"
             "4 0 3 2 1\n4 4 5 6 7\n4 0 1 5 4\n4 1 2 6 5\n4 2 3 7 6\n4 3 0 4 7\n");
  const SurfaceMesh mesh = read_mesh(dir / "cube.off");
  EXPECT_EQ(mesh.n_faces(), 12u);
  EXPECT_EQ(boundary_halfedges(mesh), 0u);
}

const float kTetra[4][3][3] = {{{0, 0, 0}, {0, 1, 0}, {1, 0, 0}},
                               {{0, 0, 0}, {1, 0, 0}, {0, 0, 1}},
                               {{0, 0, 0}, {0, 0, 1}, {0, 1, 0}},
                               {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}};

TEST(ReadMesh, AsciiStlCornersAreMerged) {
  TempDir dir;
  std::string stl = "solid tet\n";
  for (const auto& t : kTetra) {
    stl += "facet normal 0 0 0\nouter loop\n";
    for (const auto& p : t)
      stl += "vertex " + std::to_string(p[0]) + " " + std::to_string(p[1]) + " " +
             std::to_string(p[2]) + "\n";
    stl += "endloop\nendfacet\n";
  }
  write_text(dir / "tet.stl", stl + "endsolid tet\n");
  const SurfaceMesh mesh = read_mesh(dir / "tet.stl");
  EXPECT_EQ(mesh.n_vertices(), 4u);
  EXPECT_EQ(mesh.n_faces(), 4u);
  EXPECT_EQ(boundary_halfedges(mesh), 0u);
}

TEST(ReadMesh, BinaryStlCornersAreMerged) {
  TempDir dir;
  std::string stl(80, ' ');
  const uint32_t count = 4;
  stl.append(reinterpret_cast<const char*>(&count), 4);  // little endian on every build host
  for (const auto& t : kTetra) {
    const float normal[3] = {0, 0, 0};
    stl.append(reinterpret_cast<const char*>(normal), 12);
    for (const auto& p : t) stl.append(reinterpret_cast<const char*>(p), 12);
    stl.append(2, '\0');
  }
  write_text(dir / "tet.stl", stl);
  const SurfaceMesh mesh = read_mesh(dir / "tet.stl");
  EXPECT_EQ(mesh.n_vertices(), 4u);
  EXPECT_EQ(boundary_halfedges(mesh), 0u);
}

TEST(ReadMesh, GarbageInOpenMeshFormatsIsInvalid) {
  TempDir dir;
  const std::string junk = "\x01\x02garbage\xff\xfe not a mesh at all\n";
  for (const char* name : {"junk.ply", "junk.obj", "junk.off", "junk.stl"}) {
    SCOPED_TRACE(name);
    write_text(dir / name, junk);
    EXPECT_THROW(read_mesh(dir / name), InvalidInputError);
  }
  write_text(dir / "cut.ply",
             "ply\nformat binary_little_endian 1.0\nelement vertex 1000\nproperty double x\n"
             "property double y\nproperty double z\nelement face 10\nproperty list uchar int "
             "vertex_indices\n"
             "end_header\n\x01\x02\x03");
  EXPECT_THROW(read_mesh(dir / "cut.ply"), InvalidInputError);
  write_text(dir / "bad_index.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n");
  EXPECT_THROW(read_mesh(dir / "bad_index.obj"), InvalidInputError);
}

TEST(ReadMesh, RealGutCellAtlasTube) {
  const fs::path path =
      fs::path(COLONFLAT_GCA_DATA) / "edin00020-hepatic-flexure-small-tube.vtk";
  ASSERT_TRUE(fs::exists(path)) << path << " is missing (tests/data/gca)";
  const SurfaceMesh mesh = read_mesh(path);
  EXPECT_EQ(mesh.n_vertices(), 1151u);
  EXPECT_EQ(mesh.n_faces(), 2071u);
  EXPECT_EQ(euler(mesh), 0);
}

}  // namespace
}  // namespace colonflat
