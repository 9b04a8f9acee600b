// Mesh files in and out. Every format is first read into a triangle soup; one builder then
// validates, orients and links it, so all formats share the same checks and messages.
#include <OpenMesh/Core/IO/MeshIO.hh>  // OpenMesh wants its IO before any mesh kernel header

#include "core/surface/mesh_io.hpp"

#include <OpenMesh/Core/IO/importer/BaseImporter.hh>

#include <algorithm>
#include <bit>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <span>
#include <sstream>

#include "core/common/atomic_file.hpp"
#include "core/common/errors.hpp"

namespace colonflat {
namespace fs = std::filesystem;
using OpenMesh::Vec3d;
using Triangle = std::array<int, 3>;

namespace {

struct RawTriangles {
  std::vector<Vec3d> points;
  std::vector<Triangle> triangles;
};

std::string lowercase(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// Fan triangulation: mesh files hold convex (or nearly convex) polygons.
void add_polygon(RawTriangles& soup, std::span<const int> polygon) {
  for (size_t i = 1; i + 1 < polygon.size(); ++i)
    soup.triangles.push_back({polygon[0], polygon[i], polygon[i + 1]});
}

// Strips alternate orientation: every odd triangle is flipped back so that all agree.
void add_strip(RawTriangles& soup, std::span<const int> strip) {
  for (size_t i = 0; i + 2 < strip.size(); ++i) {
    if (i % 2 == 0)
      soup.triangles.push_back({strip[i], strip[i + 1], strip[i + 2]});
    else
      soup.triangles.push_back({strip[i + 1], strip[i], strip[i + 2]});
  }
}

// ---------------------------------------------------------------------------------------------
// Soup → mesh

// Drops triangles with a repeated index and points no triangle uses, keeping the order of the
// others (so that vertex i of a file without unused points is vertex i of the mesh); checks
// indices and coordinates.
RawTriangles clean_soup(const RawTriangles& soup, const std::string& source) {
  const auto n = static_cast<int64_t>(soup.points.size());
  RawTriangles out;
  std::vector<int> remap(soup.points.size(), -1);
  for (size_t t = 0; t < soup.triangles.size(); ++t) {
    const Triangle& tri = soup.triangles[t];
    for (int v : tri)
      if (v < 0 || v >= n)
        throw InvalidInputError(source + ": triangle " + std::to_string(t) + " uses point " +
                                std::to_string(v) + " but there are " + std::to_string(n) +
                                " points");
    if (tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2]) continue;
    for (int v : tri) remap[static_cast<size_t>(v)] = 0;
    out.triangles.push_back(tri);
  }
  if (out.triangles.empty()) throw InvalidInputError(source + ": the mesh has no faces");
  for (size_t i = 0; i < remap.size(); ++i) {
    if (remap[i] < 0) continue;
    const Vec3d& p = soup.points[i];
    if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2]))
      throw InvalidInputError(source + ": point " + std::to_string(i) +
                              " has a non-finite coordinate");
    remap[i] = static_cast<int>(out.points.size());
    out.points.push_back(p);
  }
  for (Triangle& t : out.triangles)
    for (int& v : t) v = remap[static_cast<size_t>(v)];
  return out;
}

struct EdgeUse {
  uint64_t key;  // (min vertex, max vertex)
  int face;
  int corner;  // the edge runs from corner to corner + 1
};

// For each (face, corner) the (face, corner) across that edge, or {-1, -1} on a boundary.
std::vector<std::array<int, 2>> edge_neighbours(const std::vector<Triangle>& tris,
                                                const std::string& source) {
  std::vector<EdgeUse> uses;
  uses.reserve(tris.size() * 3);
  for (size_t f = 0; f < tris.size(); ++f)
    for (int c = 0; c < 3; ++c) {
      const auto a = static_cast<uint64_t>(tris[f][static_cast<size_t>(c)]);
      const auto b = static_cast<uint64_t>(tris[f][static_cast<size_t>((c + 1) % 3)]);
      uses.push_back({std::min(a, b) << 32 | std::max(a, b), static_cast<int>(f), c});
    }
  std::sort(uses.begin(), uses.end(), [](const EdgeUse& x, const EdgeUse& y) {
    return x.key < y.key || (x.key == y.key && x.face < y.face);
  });
  std::vector<std::array<int, 2>> across(tris.size() * 3, {-1, -1});
  for (size_t i = 0; i < uses.size();) {
    size_t j = i;
    while (j < uses.size() && uses[j].key == uses[i].key) ++j;
    if (j - i > 2)
      throw InvalidInputError(source + ": non-manifold edge between points " +
                              std::to_string(uses[i].key >> 32) + " and " +
                              std::to_string(uses[i].key & 0xffffffffu) + ": shared by " +
                              std::to_string(j - i) + " triangles");
    if (j - i == 2) {
      across[static_cast<size_t>(uses[i].face * 3 + uses[i].corner)] = {uses[i + 1].face,
                                                                        uses[i + 1].corner};
      across[static_cast<size_t>(uses[i + 1].face * 3 + uses[i + 1].corner)] = {uses[i].face,
                                                                                uses[i].corner};
    }
    i = j;
  }
  return across;
}

// Flips faces so that each edge is used once in each direction; returns the faces in
// breadth-first order, which is also a good order to link them (each touches an earlier one).
std::vector<int> orient_faces(std::vector<Triangle>& tris, const std::string& source) {
  const auto across = edge_neighbours(tris, source);
  std::vector<int8_t> flip(tris.size(), -1);
  std::vector<int> order;
  order.reserve(tris.size());
  for (size_t seed = 0; seed < tris.size(); ++seed) {
    if (flip[seed] >= 0) continue;
    flip[seed] = 0;
    order.push_back(static_cast<int>(seed));
    for (size_t head = order.size() - 1; head < order.size(); ++head) {
      const int f = order[head];
      for (int c = 0; c < 3; ++c) {
        const auto [g, gc] = across[static_cast<size_t>(f * 3 + c)];
        if (g < 0) continue;
        // Same stored direction on both sides means exactly one of them must be flipped.
        const bool same = tris[static_cast<size_t>(f)][static_cast<size_t>(c)] ==
                          tris[static_cast<size_t>(g)][static_cast<size_t>(gc)];
        const auto want = static_cast<int8_t>(flip[static_cast<size_t>(f)] ^ (same ? 1 : 0));
        if (flip[static_cast<size_t>(g)] < 0) {
          flip[static_cast<size_t>(g)] = want;
          order.push_back(g);
        } else if (flip[static_cast<size_t>(g)] != want) {
          throw InvalidInputError(source + ": the surface is not orientable (a Moebius-like " +
                                  "band around triangle " + std::to_string(g) + ")");
        }
      }
    }
  }
  for (size_t f = 0; f < tris.size(); ++f)
    if (flip[f]) std::swap(tris[f][1], tris[f][2]);
  return order;
}

// OpenMesh links two open fans that share only a vertex; a manifold has one fan per vertex,
// so a vertex with two boundary gaps is a pinch.
void require_manifold_vertices(const SurfaceMesh& mesh, const std::string& source) {
  std::vector<int> boundary_out(mesh.n_vertices(), 0);
  for (auto h : mesh.halfedges()) {
    if (!mesh.is_boundary(h)) continue;
    const auto v = mesh.from_vertex_handle(h);
    if (++boundary_out[static_cast<size_t>(v.idx())] > 1) {
      const Vec3d& p = mesh.point(v);
      std::ostringstream where;
      where << "(" << p[0] << ", " << p[1] << ", " << p[2] << ")";
      throw InvalidInputError(source + ": non-manifold vertex at " + where.str() +
                              ": two surface sheets touch in a single point");
    }
  }
}

SurfaceMesh build_mesh(const RawTriangles& raw, const std::string& source) {
  RawTriangles soup = clean_soup(raw, source);
  const std::vector<int> order = orient_faces(soup.triangles, source);
  SurfaceMesh mesh;
  mesh.reserve(soup.points.size(), soup.triangles.size() * 3 / 2, soup.triangles.size());
  std::vector<SurfaceMesh::VertexHandle> vh;
  vh.reserve(soup.points.size());
  for (const Vec3d& p : soup.points) vh.push_back(mesh.add_vertex(p));
  for (int f : order) {
    const Triangle& t = soup.triangles[static_cast<size_t>(f)];
    if (!mesh.add_face(vh[static_cast<size_t>(t[0])], vh[static_cast<size_t>(t[1])],
                       vh[static_cast<size_t>(t[2])])
             .is_valid())
      throw InvalidInputError(source + ": triangle " + std::to_string(f) +
                              " cannot be linked: it makes a non-manifold vertex");
  }
  require_manifold_vertices(mesh, source);
  return mesh;
}

// ---------------------------------------------------------------------------------------------
// A cursor over a whole file: header lines and tokens, ASCII or binary numbers, and errors
// that say where (line in text, byte in binary data).

struct Scalar {
  int bytes;
  bool real;
  bool is_signed;
};

constexpr int64_t kMaxCount = std::numeric_limits<int32_t>::max();

class Cursor {
 public:
  Cursor(std::string source, std::string data)
      : source_(std::move(source)), data_(std::move(data)) {}

  void set_binary(bool binary, bool big_endian) {
    binary_ = binary;
    big_endian_ = big_endian;
  }
  [[nodiscard]] bool binary() const { return binary_; }
  [[nodiscard]] const std::string& source() const { return source_; }
  [[nodiscard]] size_t remaining() const { return data_.size() - std::min(pos_, data_.size()); }

  [[noreturn]] void fail(const std::string& what) const {
    const size_t at = std::min(pos_, data_.size());
    const auto line =
        1 + std::count(data_.begin(), data_.begin() + static_cast<ptrdiff_t>(at), '\n');
    const std::string where =
        binary_ ? "byte " + std::to_string(at) : "line " + std::to_string(line);
    throw InvalidInputError(source_ + ": " + where + ": " + what);
  }

  /// The next line without its line break and trailing blanks.
  std::string_view next_line() {
    if (pos_ >= data_.size()) fail("unexpected end of file in the header");
    const size_t end = std::min(data_.find('\n', pos_), data_.size());
    std::string_view line(data_.data() + pos_, end - pos_);
    pos_ = std::min(end + 1, data_.size());  // a last line without newline ends at the end
    while (!line.empty() && std::isspace(static_cast<unsigned char>(line.back())))
      line.remove_suffix(1);
    return line;
  }
  [[nodiscard]] bool at_end() const { return pos_ >= data_.size(); }

  /// The next blank-separated token, empty at the end of the file.
  std::string_view next_token() {
    while (pos_ < data_.size() && std::isspace(static_cast<unsigned char>(data_[pos_]))) ++pos_;
    const size_t start = pos_;
    while (pos_ < data_.size() && !std::isspace(static_cast<unsigned char>(data_[pos_]))) ++pos_;
    return {data_.data() + start, pos_ - start};
  }

  std::string expect_token(const std::string& what) {
    const std::string_view t = next_token();
    if (t.empty()) fail("the file ends where " + what + " was expected (truncated?)");
    return std::string(t);
  }

  /// True (and consumed) if the next token is `word` in any case; otherwise nothing moves.
  bool accept_token(std::string_view word) {
    const size_t saved = pos_;
    if (lowercase(std::string(next_token())) == word) return true;
    pos_ = saved;
    return false;
  }

  int64_t read_count(const std::string& what) { return parse_count(expect_token(what), what); }

  int64_t parse_count(const std::string& t, const std::string& what) const {
    int64_t v = 0;
    const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
    if (ec != std::errc() || end != t.data() + t.size() || v < 0 || v > kMaxCount)
      fail(what + " must be a count between 0 and " + std::to_string(kMaxCount) + ", not '" + t +
           "'");
    return v;
  }

  /// Binary data start right after the newline that ends a keyword line.
  void skip_to_next_line() {
    while (pos_ < data_.size() && data_[pos_] != '\n') {
      if (!std::isspace(static_cast<unsigned char>(data_[pos_])))
        fail("unexpected text before binary data");
      ++pos_;
    }
    if (pos_ >= data_.size()) fail("the file ends before the binary data (truncated?)");
    ++pos_;
  }

  /// Fails unless `count` values of `type` (at least) can still follow.
  void require(size_t count, const Scalar& type, const std::string& what) const {
    const size_t bytes = binary_ ? static_cast<size_t>(type.bytes) : 2;  // ASCII: digit + blank
    if (count > (remaining() + (binary_ ? 0 : 1)) / bytes)
      fail(what + ": " + std::to_string(count) +
           " values do not fit in the rest of the file (truncated?)");
  }

  /// One value: `i` of `n` in the section `what`, for messages.
  double value(const Scalar& type, const std::string& what, size_t i, size_t n) {
    if (binary_) {
      if (static_cast<size_t>(type.bytes) > remaining())
        fail(what + ": expected " + std::to_string(n) + " values, the file ends after " +
             std::to_string(i) + " (truncated?)");
      return decode(type);
    }
    return parse_ascii(type, what, i, n);
  }

  /// An integer value that must be a valid count or index.
  int64_t index(const Scalar& type, const std::string& what, size_t i, size_t n) {
    const double v = value(type, what, i, n);
    if (!(v >= 0 && v <= static_cast<double>(kMaxCount)) || v != std::floor(v))
      fail(what + ": value " + std::to_string(i) + " (" + std::to_string(v) +
           ") is not a valid count or index");
    return static_cast<int64_t>(v);
  }

 private:
  double decode(const Scalar& type) {
    uint64_t bits = 0;
    for (int k = 0; k < type.bytes; ++k) {
      const auto byte = static_cast<uint64_t>(static_cast<unsigned char>(data_[pos_++]));
      bits = big_endian_ ? bits << 8 | byte : bits | byte << (8 * k);
    }
    if (type.real)
      return type.bytes == 4 ? std::bit_cast<float>(static_cast<uint32_t>(bits))
                             : std::bit_cast<double>(bits);
    if (!type.is_signed) return static_cast<double>(bits);
    const int shift = 64 - 8 * type.bytes;  // sign-extend
    return static_cast<double>(static_cast<int64_t>(bits << shift) >> shift);
  }

  double parse_ascii(const Scalar& type, const std::string& what, size_t i, size_t n) {
    const std::string_view t = next_token();
    if (t.empty())
      fail(what + ": expected " + std::to_string(n) + " values, the file ends after " +
           std::to_string(i) + " (truncated?)");
    const std::string_view digits = t.front() == '+' ? t.substr(1) : t;  // from_chars rejects '+'
    double v = 0;
    const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), v);
    if (ec != std::errc() && std::isalpha(static_cast<unsigned char>(t.front())))
      fail(what + ": expected " + std::to_string(n) + " values, found only " + std::to_string(i) +
           " before '" + std::string(t) + "' (a wrong count, or a truncated section)");
    if (ec != std::errc() || end != digits.data() + digits.size() ||
        (!type.real && v != std::floor(v)))
      fail(what + ": value " + std::to_string(i) + " is '" + std::string(t) + "', not " +
           (type.real ? "a number" : "an integer"));
    return v;
  }

  std::string source_;
  std::string data_;
  size_t pos_ = 0;
  bool binary_ = false;
  bool big_endian_ = true;
};

struct NamedScalar {
  std::string_view name;
  Scalar type;
};

const Scalar* find_scalar(std::span<const NamedScalar> table, const std::string& name) {
  for (const NamedScalar& t : table)
    if (t.name == name) return &t.type;
  return nullptr;
}

// ---------------------------------------------------------------------------------------------
// VTK legacy POLYDATA (ASCII or big-endian binary; 4.x cell lists and 5.x OFFSETS/CONNECTIVITY)

constexpr NamedScalar kVtkTypes[] = {
    {"unsigned_char", {1, false, false}},
    {"char", {1, false, true}},
    {"unsigned_short", {2, false, false}},
    {"short", {2, false, true}},
    {"unsigned_int", {4, false, false}},
    {"int", {4, false, true}},
    {"unsigned_long", {8, false, false}},
    {"long", {8, false, true}},
    {"float", {4, true, true}},
    {"double", {8, true, true}},
    {"vtktypeint8", {1, false, true}},
    {"vtktypeuint8", {1, false, false}},
    {"vtktypeint16", {2, false, true}},
    {"vtktypeuint16", {2, false, false}},
    {"vtktypeint32", {4, false, true}},
    {"vtktypeuint32", {4, false, false}},
    {"vtktypeint64", {8, false, true}},
    {"vtktypeuint64", {8, false, false}},
    {"vtkidtype", {8, false, true}},
};

struct CellArray {
  std::vector<int64_t> offsets{0};  // cell c is connectivity[offsets[c] .. offsets[c + 1])
  std::vector<int64_t> connectivity;
  [[nodiscard]] size_t cells() const { return offsets.size() - 1; }
};

class VtkReader {
 public:
  VtkReader(std::string source, std::string data) : in_(std::move(source), std::move(data)) {}

  RawTriangles read() {
    read_header();
    RawTriangles soup;
    bool have_points = false;
    for (std::string_view key = in_.next_token(); !key.empty(); key = in_.next_token()) {
      const std::string k = lowercase(std::string(key));
      if (k == "points") {
        if (have_points) in_.fail("a second POINTS section");
        read_points(soup);
        have_points = true;
      } else if (k == "vertices" || k == "lines") {
        read_cells(k);  // not surface: read to stay in step, then drop
      } else if (k == "polygons" || k == "triangle_strips") {
        add_cells(soup, read_cells(std::string(key)), k == "polygons");
      } else if (k == "point_data" || k == "cell_data") {
        break;  // attributes follow; the geometry is complete
      } else if (k == "field") {
        skip_field();
      } else if (k == "metadata") {
        skip_metadata();
      } else {
        in_.fail("unexpected keyword '" + std::string(key) + "'");
      }
    }
    if (!have_points) in_.fail("no POINTS section");
    return soup;
  }

 private:
  Cursor in_;

  const Scalar& read_type(const std::string& what) {
    const std::string t = lowercase(in_.expect_token(what + " data type"));
    if (const Scalar* s = find_scalar(kVtkTypes, t)) return *s;
    in_.fail(what + ": unsupported data type '" + t + "'");
  }

  // Before binary data the rest of the keyword line is skipped; ASCII needs nothing.
  void start_data() {
    if (in_.binary()) in_.skip_to_next_line();
  }

  void read_header() {
    const std::string first = lowercase(std::string(in_.next_line()));
    if (first.rfind("# vtk datafile version", 0) != 0)
      in_.fail("not a VTK legacy file (the first line must be '# vtk DataFile Version x.y')");
    in_.next_line();  // title
    const std::string format = lowercase(std::string(in_.next_line()));
    if (format != "ascii" && format != "binary")
      in_.fail("the third line must be ASCII or BINARY, not '" + format + "'");
    in_.set_binary(format == "binary", true);
    if (lowercase(in_.expect_token("DATASET")) != "dataset") in_.fail("expected DATASET");
    const std::string type = in_.expect_token("the dataset type");
    if (lowercase(type) != "polydata")
      in_.fail("dataset type " + type + " is not supported (only POLYDATA)");
  }

  std::vector<double> read_values(int64_t count, const Scalar& type, const std::string& what) {
    const auto n = static_cast<size_t>(count);
    in_.require(n, type, what);
    std::vector<double> out(n);
    for (size_t i = 0; i < n; ++i) out[i] = in_.value(type, what, i, n);
    return out;
  }

  std::vector<int64_t> read_indices(int64_t count, const Scalar& type, const std::string& what) {
    const auto n = static_cast<size_t>(count);
    in_.require(n, type, what);
    std::vector<int64_t> out(n);
    for (size_t i = 0; i < n; ++i) out[i] = in_.index(type, what, i, n);
    return out;
  }

  void read_points(RawTriangles& soup) {
    const int64_t n = in_.read_count("the POINTS count");
    const Scalar& type = read_type("POINTS");
    start_data();
    const std::vector<double> xyz = read_values(3 * n, type, "POINTS");
    soup.points.resize(static_cast<size_t>(n));
    for (size_t i = 0; i < soup.points.size(); ++i)
      soup.points[i] = Vec3d(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
  }

  CellArray read_cells(const std::string& section) {
    const int64_t first = in_.read_count(section + " count");
    const int64_t second = in_.read_count(section + " size");
    if (in_.accept_token("offsets")) return read_cells_v5(section, first, second);
    static constexpr Scalar kInt32{4, false, true};
    start_data();
    return split_cells(section, first, read_indices(second, kInt32, section));
  }

  // 4.x layout: per cell its point count, then the point indices.
  CellArray split_cells(const std::string& section, int64_t cells, const std::vector<int64_t>& v) {
    CellArray out;
    size_t i = 0;
    for (int64_t c = 0; c < cells; ++c) {
      if (i >= v.size())
        in_.fail(section + ": size " + std::to_string(v.size()) + " is too small for " +
                 std::to_string(cells) + " cells (cell " + std::to_string(c) + " is missing)");
      const auto count = static_cast<size_t>(v[i]);
      if (count > v.size() - i - 1)
        in_.fail(section + ": cell " + std::to_string(c) + " claims " + std::to_string(count) +
                 " points but only " + std::to_string(v.size() - i - 1) + " values remain");
      out.connectivity.insert(out.connectivity.end(), v.begin() + static_cast<ptrdiff_t>(i + 1),
                              v.begin() + static_cast<ptrdiff_t>(i + 1 + count));
      out.offsets.push_back(static_cast<int64_t>(out.connectivity.size()));
      i += count + 1;
    }
    if (i != v.size())
      in_.fail(section + ": size " + std::to_string(v.size()) + " does not match its " +
               std::to_string(cells) + " cells, which use " + std::to_string(i) + " values");
    return out;
  }

  // 5.x layout: OFFSETS (cells + 1 values) then CONNECTIVITY.
  CellArray read_cells_v5(const std::string& section, int64_t n_offsets, int64_t n_connectivity) {
    const Scalar& offset_type = read_type(section + " OFFSETS");
    start_data();
    CellArray out;
    out.offsets = read_indices(n_offsets, offset_type, section + " OFFSETS");
    if (!in_.accept_token("connectivity"))
      in_.fail(section + ": expected CONNECTIVITY after OFFSETS");
    const Scalar& conn_type = read_type(section + " CONNECTIVITY");
    start_data();
    out.connectivity = read_indices(n_connectivity, conn_type, section + " CONNECTIVITY");
    if (out.offsets.empty()) out.offsets.push_back(0);
    if (out.offsets.front() != 0 || out.offsets.back() != n_connectivity ||
        !std::is_sorted(out.offsets.begin(), out.offsets.end()))
      in_.fail(section + ": OFFSETS must rise from 0 to the CONNECTIVITY size " +
               std::to_string(n_connectivity));
    return out;
  }

  void add_cells(RawTriangles& soup, const CellArray& cells, bool polygons) {
    std::vector<int> cell;
    for (size_t c = 0; c < cells.cells(); ++c) {
      cell.assign(cells.connectivity.begin() + cells.offsets[c],
                  cells.connectivity.begin() + cells.offsets[c + 1]);
      if (cell.size() < 3)
        in_.fail(std::string(polygons ? "POLYGONS" : "TRIANGLE_STRIPS") + ": cell " +
                 std::to_string(c) + " has " + std::to_string(cell.size()) +
                 " points; a face needs at least 3");
      if (polygons)
        add_polygon(soup, cell);
      else
        add_strip(soup, cell);
    }
  }

  void skip_field() {
    in_.expect_token("the FIELD name");
    const int64_t arrays = in_.read_count("the FIELD array count");
    for (int64_t a = 0; a < arrays; ++a) {
      const std::string name = in_.expect_token("a FIELD array name");
      const int64_t components = in_.read_count("FIELD array " + name + " components");
      const int64_t tuples = in_.read_count("FIELD array " + name + " tuples");
      const Scalar& type = read_type("FIELD array " + name);
      start_data();
      read_values(components * tuples, type, "FIELD array " + name);
      if (in_.accept_token("metadata")) skip_metadata();
    }
  }

  void skip_metadata() {  // the rest of the METADATA line, then lines up to an empty one
    in_.next_line();
    while (!in_.at_end() && !in_.next_line().empty()) {
    }
  }
};

// ---------------------------------------------------------------------------------------------
// PLY (ASCII and binary of either byte order). OpenMesh's reader narrows coordinates to float,
// which would break the round trip of write_ply's doubles.

constexpr NamedScalar kPlyTypes[] = {
    {"char", {1, false, true}},    {"int8", {1, false, true}},    {"uchar", {1, false, false}},
    {"uint8", {1, false, false}},  {"short", {2, false, true}},   {"int16", {2, false, true}},
    {"ushort", {2, false, false}}, {"uint16", {2, false, false}}, {"int", {4, false, true}},
    {"int32", {4, false, true}},   {"uint", {4, false, false}},   {"uint32", {4, false, false}},
    {"float", {4, true, true}},    {"float32", {4, true, true}},  {"double", {8, true, true}},
    {"float64", {8, true, true}},
};

struct PlyProperty {
  std::string name;
  Scalar type{};
  bool list = false;
  Scalar count_type{};
};

struct PlyElement {
  std::string name;
  int64_t count = 0;
  std::vector<PlyProperty> properties;
};

class PlyReader {
 public:
  PlyReader(std::string source, std::string data) : in_(std::move(source), std::move(data)) {}

  RawTriangles read() {
    const std::vector<PlyElement> elements = read_header();
    RawTriangles soup;
    for (const PlyElement& e : elements) {
      if (e.name == "vertex")
        read_vertices(e, soup);
      else if (e.name == "face")
        read_faces(e, soup);
      else if (!e.properties.empty())  // rows without properties hold no bytes: nothing to skip
        for (int64_t i = 0; i < e.count; ++i)
          read_row(
              e, i, [](size_t, double) {}, [](size_t, size_t) {});
    }
    return soup;
  }

 private:
  Cursor in_;

  const Scalar& type(const std::string& name) {
    if (const Scalar* s = find_scalar(kPlyTypes, lowercase(name))) return *s;
    in_.fail("unsupported PLY property type '" + name + "'");
  }

  std::vector<PlyElement> read_header() {
    if (in_.next_line() != "ply") in_.fail("not a PLY file (the first line must be 'ply')");
    std::vector<PlyElement> elements;
    for (std::string_view line = in_.next_line(); line != "end_header"; line = in_.next_line()) {
      std::istringstream words{std::string(line)};
      std::string key, a, b, c, d;
      words >> key >> a >> b >> c >> d;
      if (key == "format") {
        if (a != "ascii" && a != "binary_little_endian" && a != "binary_big_endian")
          in_.fail("unknown PLY format '" + a + "'");
        in_.set_binary(a != "ascii", a == "binary_big_endian");
      } else if (key == "element") {
        elements.push_back({a, in_.parse_count(b, "element " + a + " count"), {}});
      } else if (key == "property") {
        if (elements.empty()) in_.fail("a property before any element");
        if (a == "list")
          elements.back().properties.push_back({d, type(c), true, type(b)});
        else
          elements.back().properties.push_back({b, type(a), false, {}});
      } else if (key != "comment" && key != "obj_info" && !key.empty()) {
        in_.fail("unexpected PLY header line '" + std::string(line) + "'");
      }
    }
    return elements;
  }

  // Reads one row of `e`: scalar(property, value) for each scalar, list(property, length) then
  // scalar(property, value) for each item of a list.
  template <class OnScalar, class OnList>
  void read_row(const PlyElement& e, int64_t row, OnScalar&& on_scalar, OnList&& on_list) {
    const std::string what = e.name + " " + std::to_string(row);
    for (size_t p = 0; p < e.properties.size(); ++p) {
      const PlyProperty& prop = e.properties[p];
      if (!prop.list) {
        on_scalar(p, in_.value(prop.type, what, p, e.properties.size()));
        continue;
      }
      const auto length =
          static_cast<size_t>(in_.index(prop.count_type, what + " list length", 0, 1));
      in_.require(length, prop.type, what);
      on_list(p, length);
      for (size_t k = 0; k < length; ++k) on_scalar(p, in_.value(prop.type, what, k, length));
    }
  }

  static int find_property(const PlyElement& e, std::initializer_list<std::string_view> names) {
    for (size_t p = 0; p < e.properties.size(); ++p)
      for (std::string_view n : names)
        if (e.properties[p].name == n) return static_cast<int>(p);
    return -1;
  }

  void read_vertices(const PlyElement& e, RawTriangles& soup) {
    const int axis[3] = {find_property(e, {"x"}), find_property(e, {"y"}), find_property(e, {"z"})};
    if (axis[0] < 0 || axis[1] < 0 || axis[2] < 0) in_.fail("the vertex element lacks x, y or z");
    in_.require(static_cast<size_t>(e.count) * e.properties.size(), {1, false, false}, "vertex");
    soup.points.resize(static_cast<size_t>(e.count));
    for (int64_t i = 0; i < e.count; ++i) {
      Vec3d& p = soup.points[static_cast<size_t>(i)];
      read_row(
          e, i,
          [&](size_t prop, double v) {
            for (int c = 0; c < 3; ++c)
              if (static_cast<int>(prop) == axis[c]) p[c] = v;
          },
          [](size_t, size_t) {});
    }
  }

  void read_faces(const PlyElement& e, RawTriangles& soup) {
    const int list = find_property(e, {"vertex_indices", "vertex_index"});
    if (list < 0 || !e.properties[static_cast<size_t>(list)].list)
      in_.fail("the face element has no vertex_indices list");
    in_.require(static_cast<size_t>(e.count), {1, false, false}, "face");
    std::vector<int> polygon;
    for (int64_t i = 0; i < e.count; ++i) {
      polygon.clear();
      read_row(
          e, i,
          [&](size_t prop, double v) {
            if (static_cast<int>(prop) != list) return;
            if (v < 0 || v > static_cast<double>(kMaxCount) || v != std::floor(v))
              in_.fail("face " + std::to_string(i) + ": vertex index " + std::to_string(v) +
                       " is not valid");
            polygon.push_back(static_cast<int>(v));
          },
          [](size_t, size_t) {});
      if (polygon.size() < 3)
        in_.fail("face " + std::to_string(i) + " has " + std::to_string(polygon.size()) +
                 " vertices; a face needs at least 3");
      add_polygon(soup, polygon);
    }
  }
};

// ---------------------------------------------------------------------------------------------
// OBJ, STL, OFF through OpenMesh's readers, captured as a soup

// Records what a reader produces and nothing else: points and polygons. Everything else a reader
// may report (normals, colours, texture coordinates, status bits) is ignored, so no call can
// reach a mesh that does not exist. Face handles returned are polygon numbers.
class SoupImporter final : public OpenMesh::IO::BaseImporter {
 public:
  using VertexHandle = OpenMesh::VertexHandle;
  using HalfedgeHandle = OpenMesh::HalfedgeHandle;
  using EdgeHandle = OpenMesh::EdgeHandle;
  using FaceHandle = OpenMesh::FaceHandle;
  using Status = OpenMesh::Attributes::StatusInfo;
  using Vec2f = OpenMesh::Vec2f;
  using Vec3f = OpenMesh::Vec3f;
  using Vec3uc = OpenMesh::Vec3uc;
  using Vec4f = OpenMesh::Vec4f;
  using Vec4uc = OpenMesh::Vec4uc;

  explicit SoupImporter(RawTriangles& soup) : soup_(soup) {}

  VertexHandle add_vertex(const Vec3f& p) override {
    return add_vertex(OpenMesh::vector_cast<Vec3d>(p));
  }
  VertexHandle add_vertex(const Vec3d& p) override {
    soup_.points.push_back(p);
    return VertexHandle(static_cast<int>(soup_.points.size()) - 1);
  }
  VertexHandle add_vertex() override { return add_vertex(Vec3d(0, 0, 0)); }
  void set_point(VertexHandle v, const Vec3f& p) override {
    if (v.idx() >= 0 && static_cast<size_t>(v.idx()) < soup_.points.size())
      soup_.points[static_cast<size_t>(v.idx())] = OpenMesh::vector_cast<Vec3d>(p);
  }

  FaceHandle add_face(const VHandles& vertices) override {
    std::vector<int> polygon;
    for (VertexHandle v : vertices) {
      if (v.idx() < 0 || static_cast<size_t>(v.idx()) >= soup_.points.size()) {
        bad_index_ = true;
        return FaceHandle();
      }
      polygon.push_back(v.idx());
    }
    add_polygon(soup_, polygon);
    return FaceHandle(static_cast<int>(faces_++));
  }
  [[nodiscard]] size_t n_vertices() const override { return soup_.points.size(); }
  [[nodiscard]] size_t n_faces() const override { return faces_; }
  [[nodiscard]] size_t n_edges() const override { return 0; }
  [[nodiscard]] bool bad_index() const { return bad_index_; }

  // Connectivity is only built this way by the OM format, which is not offered.
  HalfedgeHandle add_edge(VertexHandle, VertexHandle) override { return HalfedgeHandle(); }
  FaceHandle add_face(HalfedgeHandle) override { return FaceHandle(); }
  void set_halfedge(VertexHandle, HalfedgeHandle) override {}
  void set_next(HalfedgeHandle, HalfedgeHandle) override {}
  void set_face(HalfedgeHandle, FaceHandle) override {}

  // Attributes: ignored.
  void add_face_texcoords(FaceHandle, VertexHandle, const std::vector<Vec2f>&) override {}
  void add_face_texcoords(FaceHandle, VertexHandle, const std::vector<Vec3f>&) override {}
  void set_face_texindex(FaceHandle, int) override {}
  void add_texture_information(int, std::string) override {}
  void request_face_texcoords2D() override {}
  void set_normal(VertexHandle, const Vec3f&) override {}
  void set_normal(VertexHandle, const Vec3d&) override {}
  void set_normal(FaceHandle, const Vec3f&) override {}
  void set_normal(FaceHandle, const Vec3d&) override {}
  void set_color(VertexHandle, const Vec3uc&) override {}
  void set_color(VertexHandle, const Vec4uc&) override {}
  void set_color(VertexHandle, const Vec3f&) override {}
  void set_color(VertexHandle, const Vec4f&) override {}
  void set_color(EdgeHandle, const Vec3uc&) override {}
  void set_color(EdgeHandle, const Vec4uc&) override {}
  void set_color(EdgeHandle, const Vec3f&) override {}
  void set_color(EdgeHandle, const Vec4f&) override {}
  void set_color(FaceHandle, const Vec3uc&) override {}
  void set_color(FaceHandle, const Vec4uc&) override {}
  void set_color(FaceHandle, const Vec3f&) override {}
  void set_color(FaceHandle, const Vec4f&) override {}
  void set_texcoord(VertexHandle, const Vec2f&) override {}
  void set_texcoord(VertexHandle, const Vec3f&) override {}
  void set_texcoord(HalfedgeHandle, const Vec2f&) override {}
  void set_texcoord(HalfedgeHandle, const Vec3f&) override {}
  void set_status(VertexHandle, const Status&) override {}
  void set_status(HalfedgeHandle, const Status&) override {}
  void set_status(EdgeHandle, const Status&) override {}
  void set_status(FaceHandle, const Status&) override {}

 private:
  RawTriangles& soup_;
  size_t faces_ = 0;
  bool bad_index_ = false;
};

// STL stores each triangle's corners separately: equal coordinates are one vertex.
void weld_equal_points(RawTriangles& soup) {
  std::map<std::array<double, 3>, int> index;
  std::vector<int> remap(soup.points.size());
  std::vector<Vec3d> points;
  for (size_t i = 0; i < soup.points.size(); ++i) {
    const Vec3d& p = soup.points[i];
    const auto [it, added] = index.try_emplace({p[0], p[1], p[2]}, static_cast<int>(points.size()));
    if (added) points.push_back(p);
    remap[i] = it->second;
  }
  for (Triangle& t : soup.triangles)
    for (int& v : t) v = remap[static_cast<size_t>(v)];
  soup.points = std::move(points);
}

RawTriangles read_with_openmesh(const fs::path& path, const std::string& ext) {
  std::ifstream probe(path, std::ios::binary);
  if (!probe) throw IoError(path.string() + ": cannot open: " + std::strerror(errno));
  probe.close();
  RawTriangles soup;
  SoupImporter importer(soup);
  OpenMesh::IO::Options options;
  if (!OpenMesh::IO::IOManager().read(path.string(), importer, options))
    throw InvalidInputError(path.string() + ": not a readable " + ext.substr(1) + " mesh file");
  if (importer.bad_index())
    throw InvalidInputError(path.string() + ": a face refers to a vertex that does not exist");
  if (ext == ".stl") weld_equal_points(soup);
  return soup;
}

template <class T>
void append_little_endian(std::string& out, T value) {
  auto bits = std::bit_cast<std::array<char, sizeof(T)>>(value);
  if constexpr (std::endian::native == std::endian::big) std::reverse(bits.begin(), bits.end());
  out.append(bits.data(), bits.size());
}

std::string ply_bytes(const SurfaceMesh& mesh) {
  std::vector<int32_t> index(mesh.n_vertices(), -1);
  int32_t n_vertices = 0;
  for (auto v : mesh.vertices()) index[static_cast<size_t>(v.idx())] = n_vertices++;
  size_t n_faces = 0;
  for ([[maybe_unused]] auto f : mesh.faces()) ++n_faces;
  std::string out =
      "ply\nformat binary_little_endian 1.0\ncomment colonflat surface, LPS mm\nelement vertex " +
      std::to_string(n_vertices) +
      "\nproperty double x\nproperty double y\nproperty double z\nelement face " +
      std::to_string(n_faces) + "\nproperty list uchar int vertex_indices\nend_header\n";
  out.reserve(out.size() + static_cast<size_t>(n_vertices) * 24 + n_faces * 13);
  for (auto v : mesh.vertices())
    for (int c = 0; c < 3; ++c) append_little_endian(out, mesh.point(v)[c]);
  for (auto f : mesh.faces()) {
    out.push_back(3);
    for (auto v : mesh.fv_range(f)) append_little_endian(out, index[static_cast<size_t>(v.idx())]);
  }
  return out;
}

}  // namespace

SurfaceMesh mesh_from_triangles(const std::vector<Vec3d>& points,
                                const std::vector<std::array<int, 3>>& triangles,
                                const std::string& source) {
  return build_mesh(RawTriangles{points, triangles}, source);
}

SurfaceMesh read_mesh(const fs::path& path) {
  const std::string ext = lowercase(path.extension().string());
  if (ext == ".vtk")
    return build_mesh(VtkReader(path.string(), read_file_bytes(path)).read(), path.string());
  if (ext == ".ply")
    return build_mesh(PlyReader(path.string(), read_file_bytes(path)).read(), path.string());
  if (ext == ".obj" || ext == ".stl" || ext == ".off")
    return build_mesh(read_with_openmesh(path, ext), path.string());
  throw InvalidInputError(path.string() + ": unsupported mesh format '" + ext +
                          "' (expected .vtk, .ply, .obj, .stl or .off)");
}

void write_ply(const SurfaceMesh& mesh, const fs::path& path) {
  const std::string bytes = ply_bytes(mesh);
  write_atomically_via(path, [&](const fs::path& tmp) {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw IoError(tmp.string() + ": cannot create: " + std::strerror(errno));
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.close();
    if (!out) throw IoError(tmp.string() + ": write failed (disk full?)");
  });
}

}  // namespace colonflat
