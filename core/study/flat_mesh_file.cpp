#include "core/study/flat_mesh_file.hpp"

#include <bit>
#include <cmath>
#include <cstring>
#include <sstream>
#include <string>
#include <string_view>

#include "core/common/atomic_file.hpp"
#include "core/common/errors.hpp"

namespace colonflat {
namespace fs = std::filesystem;

namespace {

static_assert(std::endian::native == std::endian::little, "flat meshes are written natively");

constexpr const char* kVertexProperties[] = {"x", "y",         "z",  "u",
                                             "v", "arclength", "qc", "log_area"};
constexpr size_t kVertexFloats = std::size(kVertexProperties);
constexpr size_t kFaceBytes = 1 + 3 * sizeof(int32_t);

std::string header(const FlatMeshFile& m) {
  std::ostringstream h;
  h.precision(17);
  h << "ply\nformat binary_little_endian 1.0\ncomment colonflat-flat/1\ncomment rectangle "
    << m.width_mm << " " << m.height_mm << "\nelement vertex " << m.position_lps.size() << "\n";
  for (const char* p : kVertexProperties) h << "property float " << p << "\n";
  h << "element face " << m.triangles.size()
    << "\nproperty list uchar int vertex_indices\nend_header\n";
  return h.str();
}

void validate(const FlatMeshFile& m, const std::string& what) {
  const size_t n = m.position_lps.size();
  if (m.uv.size() != n || m.arclength_mm.size() != n || m.qc.size() != n || m.log_area.size() != n)
    throw InvalidInputError(what + ": per-vertex arrays of different sizes");
  if (!(m.width_mm > 0 && m.height_mm > 0 && std::isfinite(m.width_mm) &&
        std::isfinite(m.height_mm)))
    throw InvalidInputError(what + ": the rectangle must have a finite positive size");
  for (size_t v = 0; v < n; ++v)
    if (!m.position_lps[v].allFinite() || !m.uv[v].allFinite() ||
        !std::isfinite(m.arclength_mm[v]) || !std::isfinite(m.qc[v]) ||
        !std::isfinite(m.log_area[v]))
      throw InvalidInputError(what + ": vertex " + std::to_string(v) + " has a non-finite value");
  for (size_t f = 0; f < m.triangles.size(); ++f)
    for (int32_t i : m.triangles[f])
      if (i < 0 || size_t(i) >= n)
        throw InvalidInputError(what + ": face " + std::to_string(f) + " names vertex " +
                                std::to_string(i) + " of " + std::to_string(n));
}

template <class T>
void append(std::string& out, T value) {
  char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));
  out.append(bytes, sizeof(T));
}

template <class T>
T load(const char* at) {
  T value;
  std::memcpy(&value, at, sizeof(T));
  return value;
}

// The header's lines, checked against what write_flat_mesh writes; returns the counts.
struct Counts {
  size_t vertices = 0, faces = 0;
  double width = 0, height = 0;
  size_t body = 0;  ///< offset of the binary data
};

Counts parse_header(const std::string& bytes, const std::string& what) {
  const size_t end = bytes.find("end_header\n");
  if (bytes.rfind("ply\n", 0) != 0 || end == std::string::npos || end > 4096)
    throw InvalidInputError(what + ": not a PLY file with a header");
  std::istringstream lines(bytes.substr(0, end));
  std::string line;
  std::vector<std::string> expected_props;
  for (const char* p : kVertexProperties)
    expected_props.push_back(std::string("property float ") + p);
  Counts c;
  std::vector<std::string> props;
  bool flat = false;
  while (std::getline(lines, line)) {
    std::istringstream words(line);
    std::string key, a, b;
    words >> key >> a;
    if (line == "comment colonflat-flat/1") flat = true;
    if (key == "format" && line != "format binary_little_endian 1.0")
      throw InvalidInputError(what + ": '" + line + "': expected binary_little_endian 1.0");
    if (key == "comment" && a == "rectangle") words >> c.width >> c.height;
    if (key == "element") {
      long long count = -1;
      words >> count;
      if (count < 0) throw InvalidInputError(what + ": bad element count in '" + line + "'");
      (a == "vertex" ? c.vertices : c.faces) = size_t(count);
      if (a != "vertex" && a != "face")
        throw InvalidInputError(what + ": unexpected element '" + a + "'");
    }
    if (key == "property") props.push_back(line);
  }
  expected_props.push_back("property list uchar int vertex_indices");
  if (!flat) throw InvalidInputError(what + ": not a colonflat flat mesh (colonflat-flat/1)");
  if (props != expected_props)
    throw InvalidInputError(what + ": the vertex and face properties differ from colonflat-flat/1");
  c.body = end + std::strlen("end_header\n");
  const size_t need = c.vertices * kVertexFloats * sizeof(float);
  if (c.vertices > (bytes.size() - c.body) / (kVertexFloats * sizeof(float)) ||
      c.faces > (bytes.size() - c.body - need) / kFaceBytes ||
      bytes.size() - c.body != need + c.faces * kFaceBytes)
    throw InvalidInputError(what + ": " + std::to_string(bytes.size() - c.body) +
                            " bytes of data, not the size " + std::to_string(c.vertices) +
                            " vertices and " + std::to_string(c.faces) + " faces take");
  return c;
}

}  // namespace

void write_flat_mesh(const FlatMeshFile& m, const fs::path& path) {
  validate(m, path.string());
  std::string out = header(m);
  out.reserve(out.size() + m.position_lps.size() * kVertexFloats * 4 + m.triangles.size() * 13);
  for (size_t v = 0; v < m.position_lps.size(); ++v) {
    for (int k = 0; k < 3; ++k) append(out, m.position_lps[v][k]);
    append(out, m.uv[v].x());
    append(out, m.uv[v].y());
    append(out, m.arclength_mm[v]);
    append(out, m.qc[v]);
    append(out, m.log_area[v]);
  }
  for (const auto& t : m.triangles) {
    out.push_back(3);
    for (int32_t i : t) append(out, i);
  }
  write_file_atomically(path, out);
}

FlatMeshFile read_flat_mesh(const fs::path& path) {
  const std::string what = path.string();
  const std::string bytes = read_file_bytes(path);
  const Counts c = parse_header(bytes, what);
  FlatMeshFile m;
  m.width_mm = c.width;
  m.height_mm = c.height;
  m.position_lps.resize(c.vertices);
  m.uv.resize(c.vertices);
  m.arclength_mm.resize(c.vertices);
  m.qc.resize(c.vertices);
  m.log_area.resize(c.vertices);
  const char* at = bytes.data() + c.body;
  for (size_t v = 0; v < c.vertices; ++v, at += kVertexFloats * sizeof(float)) {
    float f[kVertexFloats];
    std::memcpy(f, at, sizeof(f));
    m.position_lps[v] = {f[0], f[1], f[2]};
    m.uv[v] = {f[3], f[4]};
    m.arclength_mm[v] = f[5];
    m.qc[v] = f[6];
    m.log_area[v] = f[7];
  }
  m.triangles.resize(c.faces);
  for (size_t t = 0; t < c.faces; ++t, at += kFaceBytes) {
    if (at[0] != 3)
      throw InvalidInputError(what + ": face " + std::to_string(t) + " is not a triangle");
    for (int k = 0; k < 3; ++k) m.triangles[t][size_t(k)] = load<int32_t>(at + 1 + 4 * k);
  }
  validate(m, what);
  return m;
}

}  // namespace colonflat
