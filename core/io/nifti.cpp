#include "core/io/nifti.hpp"

#include <zlib.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <fstream>
#include <memory>
#include <optional>

#include "core/common/atomic_file.hpp"
#include "core/common/errors.hpp"

namespace colonflat {
namespace fs = std::filesystem;

namespace {

// The NIfTI-1 header; every field sits at its natural alignment, so no packing is needed.
struct Nifti1Header {
  int32_t sizeof_hdr;
  char data_type[10];
  char db_name[18];
  int32_t extents;
  int16_t session_error;
  char regular;
  char dim_info;
  int16_t dim[8];
  float intent_p1, intent_p2, intent_p3;
  int16_t intent_code, datatype, bitpix, slice_start;
  float pixdim[8];
  float vox_offset, scl_slope, scl_inter;
  int16_t slice_end;
  char slice_code, xyzt_units;
  float cal_max, cal_min, slice_duration, toffset;
  int32_t glmax, glmin;
  char descrip[80], aux_file[24];
  int16_t qform_code, sform_code;
  float quatern_b, quatern_c, quatern_d, qoffset_x, qoffset_y, qoffset_z;
  float srow_x[4], srow_y[4], srow_z[4];
  char intent_name[16];
  char magic[4];
};
static_assert(sizeof(Nifti1Header) == 348, "NIfTI-1 header must be 348 bytes");

constexpr double kMinVoxOffset = 352.0;  // header plus the 4-byte extension flag

template <typename T>
void swap_bytes(T& value) {
  auto* p = reinterpret_cast<unsigned char*>(&value);
  std::reverse(p, p + sizeof(T));
}

void swap_header(Nifti1Header& h) {
  swap_bytes(h.sizeof_hdr);
  swap_bytes(h.extents);
  swap_bytes(h.session_error);
  for (auto& d : h.dim) swap_bytes(d);
  for (float* f : {&h.intent_p1, &h.intent_p2, &h.intent_p3}) swap_bytes(*f);
  for (int16_t* s : {&h.intent_code, &h.datatype, &h.bitpix, &h.slice_start, &h.slice_end,
                     &h.qform_code, &h.sform_code})
    swap_bytes(*s);
  for (auto& p : h.pixdim) swap_bytes(p);
  for (float* f : {&h.vox_offset, &h.scl_slope, &h.scl_inter, &h.cal_max, &h.cal_min,
                   &h.slice_duration, &h.toffset, &h.quatern_b, &h.quatern_c, &h.quatern_d,
                   &h.qoffset_x, &h.qoffset_y, &h.qoffset_z})
    swap_bytes(*f);
  swap_bytes(h.glmax);
  swap_bytes(h.glmin);
  for (float* row : {h.srow_x, h.srow_y, h.srow_z})
    for (int c = 0; c < 4; ++c) swap_bytes(row[c]);
}

struct ElementType {
  int bytes;
  const char* name;
};

ElementType element_type(int16_t datatype, const std::string& where) {
  switch (datatype) {
    case 2:
      return {1, "uint8"};
    case 4:
      return {2, "int16"};
    case 8:
      return {4, "int32"};
    case 16:
      return {4, "float32"};
    case 64:
      return {8, "float64"};
    case 256:
      return {1, "int8"};
    case 512:
      return {2, "uint16"};
    case 768:
      return {4, "uint32"};
    default:
      throw InvalidInputError(where + ": NIfTI datatype " + std::to_string(datatype) +
                              " is not supported (expected an integer or float scalar type)");
  }
}

bool ends_with_gz(const fs::path& path) {
  std::string ext = path.extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext == ".gz";
}

// Byte source over either a plain or a gzip file, so the parser is written once.
class ByteReader {
 public:
  ByteReader(const fs::path& path) : where_(path.string()), gz_(ends_with_gz(path)) {
    if (gz_) {
      gz_file_ = gzopen(path.c_str(), "rb");
      if (!gz_file_) throw IoError(where_ + ": cannot open: " + std::strerror(errno));
      gzbuffer(gz_file_, 1 << 20);
    } else {
      file_.open(path, std::ios::binary);
      if (!file_) throw IoError(where_ + ": cannot open: " + std::strerror(errno));
      std::error_code ec;
      file_size_ = fs::file_size(path, ec);
    }
  }
  ~ByteReader() {
    if (gz_file_) gzclose(gz_file_);
  }
  ByteReader(const ByteReader&) = delete;
  ByteReader& operator=(const ByteReader&) = delete;

  /// Reads up to `n` bytes; returns the count actually read.
  size_t read(void* dst, size_t n) {
    if (!gz_) {
      file_.read(static_cast<char*>(dst), static_cast<std::streamsize>(n));
      return static_cast<size_t>(file_.gcount());
    }
    size_t done = 0;
    auto* out = static_cast<unsigned char*>(dst);
    while (done < n) {
      const unsigned chunk = static_cast<unsigned>(std::min<size_t>(n - done, 1u << 30));
      const int got = gzread(gz_file_, out + done, chunk);
      if (got < 0) {
        int code = 0;
        throw InvalidInputError(where_ + ": corrupt gzip stream: " + gzerror(gz_file_, &code));
      }
      if (got == 0) break;
      done += static_cast<size_t>(got);
    }
    return done;
  }

  void skip(size_t n) {
    std::vector<unsigned char> sink(std::min<size_t>(n, 1 << 16));
    while (n > 0) {
      const size_t want = std::min(n, sink.size());
      if (read(sink.data(), want) != want) throw truncated("the header extensions");
      n -= want;
    }
  }

  /// For uncompressed files, the bytes known to be available; compressed files cannot tell.
  [[nodiscard]] std::optional<uint64_t> known_size() const {
    if (gz_) return std::nullopt;
    return file_size_;
  }

  [[nodiscard]] InvalidInputError truncated(const std::string& what) const {
    return InvalidInputError(where_ + ": file is truncated (ends inside " + what + ")");
  }

 private:
  std::string where_;
  bool gz_;
  gzFile gz_file_ = nullptr;
  std::ifstream file_;
  uint64_t file_size_ = 0;
};

Nifti1Header read_header(ByteReader& in, const std::string& where, bool& swapped) {
  Nifti1Header h{};
  if (in.read(&h, sizeof h) != sizeof h) throw in.truncated("the 348-byte NIfTI header");
  swapped = false;
  if (h.sizeof_hdr != 348) {
    Nifti1Header s = h;
    swap_header(s);
    if (s.sizeof_hdr == 348) {
      h = s;
      swapped = true;
    } else if (h.sizeof_hdr == 540 || s.sizeof_hdr == 540) {
      throw InvalidInputError(where + ": NIfTI-2 files are not supported (convert to NIfTI-1)");
    } else {
      throw InvalidInputError(where + ": not a NIfTI-1 file (sizeof_hdr is " +
                              std::to_string(h.sizeof_hdr) + ", expected 348)");
    }
  }
  if (std::memcmp(h.magic, "ni1", 4) == 0)
    throw InvalidInputError(where + ": two-file NIfTI (.hdr/.img) is not supported; use .nii");
  if (std::memcmp(h.magic, "n+1", 4) != 0)
    throw InvalidInputError(where + ": bad NIfTI magic (expected \"n+1\")");
  return h;
}

std::array<int64_t, 3> read_dims(const Nifti1Header& h, const std::string& where) {
  const int ndim = h.dim[0];
  if (ndim < 1 || ndim > 7)
    throw InvalidInputError(where + ": dim[0] is " + std::to_string(ndim) + " (must be 1..7)");
  for (int a = 4; a <= ndim; ++a)
    if (h.dim[a] != 1)
      throw InvalidInputError(where + ": dimension " + std::to_string(a) + " has size " +
                              std::to_string(h.dim[a]) + "; only 3D volumes are supported");
  std::array<int64_t, 3> dims{1, 1, 1};
  for (int a = 0; a < std::min(ndim, 3); ++a) {
    dims[a] = h.dim[a + 1];
    if (dims[a] <= 0)
      throw InvalidInputError(where + ": dim[" + std::to_string(a + 1) + "] is " +
                              std::to_string(dims[a]) + " (must be at least 1)");
  }
  return dims;
}

Eigen::Matrix3d quaternion_rotation(const Nifti1Header& h, const std::string& where) {
  const double b = h.quatern_b, c = h.quatern_c, d = h.quatern_d;
  if (!std::isfinite(b) || !std::isfinite(c) || !std::isfinite(d))
    throw InvalidInputError(where + ": qform quaternion is not finite");
  const double aa = 1.0 - (b * b + c * c + d * d);
  if (aa < -1e-4) throw InvalidInputError(where + ": qform quaternion has norm above 1");
  const double a = aa > 0 ? std::sqrt(aa) : 0.0;
  return Eigen::Quaterniond(a, b, c, d).normalized().toRotationMatrix();
}

// The voxel-to-RAS affine the header describes (NIfTI method 3, then 2, then 1).
Eigen::Matrix4d ras_affine(const Nifti1Header& h, const std::string& where) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  if (h.sform_code > 0) {
    const float* rows[3] = {h.srow_x, h.srow_y, h.srow_z};
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) m(r, c) = rows[r][c];
  } else if (h.qform_code > 0) {
    const double qfac = h.pixdim[0] < 0 ? -1.0 : 1.0;
    const Eigen::Vector3d scale(h.pixdim[1], h.pixdim[2], qfac * h.pixdim[3]);
    m.topLeftCorner<3, 3>() = quaternion_rotation(h, where) * scale.asDiagonal();
    m.topRightCorner<3, 1>() = Eigen::Vector3d(h.qoffset_x, h.qoffset_y, h.qoffset_z);
  } else {
    m.topLeftCorner<3, 3>() = Eigen::Vector3d(h.pixdim[1], h.pixdim[2], h.pixdim[3]).asDiagonal();
  }
  if (!m.allFinite())
    throw InvalidInputError(where + ": the voxel-to-world transform is not finite");
  return m;
}

VolumeGeometry geometry_from_header(const Nifti1Header& h, const std::string& where) {
  VolumeGeometry g;
  g.dims = read_dims(h, where);
  Eigen::Matrix4d lps = ras_affine(h, where);
  lps.row(0) *= -1.0;  // RAS -> LPS
  lps.row(1) *= -1.0;
  const Eigen::Matrix3d axes = lps.topLeftCorner<3, 3>();
  for (int a = 0; a < 3; ++a) {
    g.spacing[a] = axes.col(a).norm();
    if (!(g.spacing[a] > 0))
      throw InvalidInputError(where + ": voxel size along axis " + std::to_string(a) + " is zero");
    g.direction.col(a) = axes.col(a) / g.spacing[a];
  }
  const Eigen::Matrix3d gram = g.direction.transpose() * g.direction;
  if (!gram.isApprox(Eigen::Matrix3d::Identity(), 1e-3))
    throw InvalidInputError(where + ": the sform has shear (axes not orthogonal); not supported");
  // Re-orthonormalise the float32-rounded axes so downstream inverses are exact.
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(g.direction, Eigen::ComputeFullU | Eigen::ComputeFullV);
  g.direction = svd.matrixU() * svd.matrixV().transpose();
  g.origin = lps.topRightCorner<3, 1>();
  return g;
}

template <typename T>
void convert_samples(const unsigned char* src, size_t count, bool swapped, double slope,
                     double inter, int16_t* dst) {
  for (size_t n = 0; n < count; ++n) {
    T value;
    std::memcpy(&value, src + n * sizeof(T), sizeof(T));
    if (swapped) swap_bytes(value);
    dst[n] = clamp_to_int16(static_cast<double>(value) * slope + inter);
  }
}

void convert_chunk(int16_t datatype, const unsigned char* src, size_t count, bool swapped,
                   double slope, double inter, int16_t* dst) {
  switch (datatype) {
    case 2:
      return convert_samples<uint8_t>(src, count, swapped, slope, inter, dst);
    case 4:
      return convert_samples<int16_t>(src, count, swapped, slope, inter, dst);
    case 8:
      return convert_samples<int32_t>(src, count, swapped, slope, inter, dst);
    case 16:
      return convert_samples<float>(src, count, swapped, slope, inter, dst);
    case 64:
      return convert_samples<double>(src, count, swapped, slope, inter, dst);
    case 256:
      return convert_samples<int8_t>(src, count, swapped, slope, inter, dst);
    case 512:
      return convert_samples<uint16_t>(src, count, swapped, slope, inter, dst);
    case 768:
      return convert_samples<uint32_t>(src, count, swapped, slope, inter, dst);
  }
}

std::vector<int16_t> read_voxels(ByteReader& in, const Nifti1Header& h, bool swapped,
                                 uint64_t count, const std::string& where) {
  const ElementType type = element_type(h.datatype, where);
  if (h.bitpix != 8 * type.bytes)
    throw InvalidInputError(where + ": bitpix " + std::to_string(h.bitpix) +
                            " does not match datatype " + type.name);
  const uint64_t data_bytes = count * static_cast<uint64_t>(type.bytes);
  const auto offset = static_cast<uint64_t>(h.vox_offset);
  if (auto size = in.known_size(); size && *size < offset + data_bytes)
    throw InvalidInputError(where + ": file is truncated: " + std::to_string(*size) +
                            " bytes, the header needs " + std::to_string(offset + data_bytes));
  in.skip(offset - sizeof(Nifti1Header));

  const bool scaled = std::isfinite(h.scl_slope) && h.scl_slope != 0.0f;
  const double slope = scaled ? h.scl_slope : 1.0;
  const double inter = scaled && std::isfinite(h.scl_inter) ? h.scl_inter : 0.0;
  std::vector<int16_t> voxels(count);
  if (h.datatype == 4 && slope == 1.0 && inter == 0.0) {  // HU stored as is: no conversion needed
    if (in.read(voxels.data(), data_bytes) != data_bytes) throw in.truncated("the voxel data");
    if (swapped)
      for (int16_t& v : voxels) swap_bytes(v);
    return voxels;
  }
  const size_t chunk_voxels = size_t{1} << 20;
  std::vector<unsigned char> chunk(chunk_voxels * type.bytes);
  for (uint64_t done = 0; done < count;) {
    const size_t n = static_cast<size_t>(std::min<uint64_t>(chunk_voxels, count - done));
    if (in.read(chunk.data(), n * type.bytes) != n * type.bytes)
      throw in.truncated("the voxel data");
    convert_chunk(h.datatype, chunk.data(), n, swapped, slope, inter, voxels.data() + done);
    done += n;
  }
  return voxels;
}

Nifti1Header header_for(const Volume& volume) {
  const VolumeGeometry& g = volume.geometry();
  Nifti1Header h{};
  h.sizeof_hdr = 348;
  h.regular = 'r';
  h.dim[0] = 3;
  for (int a = 0; a < 3; ++a) {
    if (g.dims[a] > 32767) throw InvalidInputError("NIfTI-1 cannot store a dimension above 32767");
    h.dim[a + 1] = static_cast<int16_t>(g.dims[a]);
    h.pixdim[a + 1] = static_cast<float>(g.spacing[a]);
  }
  for (int a = 4; a < 8; ++a) h.dim[a] = 1;
  h.datatype = 4;
  h.bitpix = 16;
  h.vox_offset = static_cast<float>(kMinVoxOffset);
  h.scl_slope = 1.0f;
  h.xyzt_units = 2;  // millimetres
  std::strncpy(h.descrip, "colonflat CT (HU)", sizeof h.descrip - 1);
  std::memcpy(h.magic, "n+1", 4);

  Eigen::Matrix4d ras = g.index_to_lps_matrix();
  ras.row(0) *= -1.0;
  ras.row(1) *= -1.0;
  h.sform_code = h.qform_code = 1;
  float* rows[3] = {h.srow_x, h.srow_y, h.srow_z};
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) rows[r][c] = static_cast<float>(ras(r, c));

  Eigen::Matrix3d rotation = Eigen::Vector3d(-1, -1, 1).asDiagonal() * g.direction;
  h.pixdim[0] = 1.0f;
  if (rotation.determinant() < 0) {  // an improper frame: NIfTI stores the flip in qfac
    rotation.col(2) *= -1.0;
    h.pixdim[0] = -1.0f;
  }
  Eigen::Quaterniond q(rotation);
  if (q.w() < 0) q.coeffs() *= -1.0;
  h.quatern_b = static_cast<float>(q.x());
  h.quatern_c = static_cast<float>(q.y());
  h.quatern_d = static_cast<float>(q.z());
  h.qoffset_x = static_cast<float>(ras(0, 3));
  h.qoffset_y = static_cast<float>(ras(1, 3));
  h.qoffset_z = static_cast<float>(ras(2, 3));
  return h;
}

void write_bytes(const fs::path& tmp, bool gz, const Nifti1Header& h,
                 std::span<const int16_t> voxels) {
  const char extension_flag[4] = {0, 0, 0, 0};
  if (gz) {
    gzFile f = gzopen(tmp.c_str(), "wb1");  // fastest level: CT noise compresses poorly anyway
    if (!f) throw IoError(tmp.string() + ": cannot create: " + std::strerror(errno));
    gzbuffer(f, 1 << 20);
    bool ok = gzwrite(f, &h, sizeof h) == sizeof h && gzwrite(f, extension_flag, 4) == 4;
    const auto* bytes = reinterpret_cast<const unsigned char*>(voxels.data());
    const size_t total = voxels.size_bytes();
    for (size_t done = 0; ok && done < total;) {
      const unsigned n = static_cast<unsigned>(std::min<size_t>(total - done, 1u << 26));
      ok = gzwrite(f, bytes + done, n) == static_cast<int>(n);
      done += n;
    }
    if (gzclose(f) != Z_OK || !ok) throw IoError(tmp.string() + ": write failed (disk full?)");
    return;
  }
  std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
  if (!out) throw IoError(tmp.string() + ": cannot create: " + std::strerror(errno));
  out.write(reinterpret_cast<const char*>(&h), sizeof h);
  out.write(extension_flag, 4);
  out.write(reinterpret_cast<const char*>(voxels.data()),
            static_cast<std::streamsize>(voxels.size_bytes()));
  out.close();
  if (!out) throw IoError(tmp.string() + ": write failed (disk full?)");
}

}  // namespace

Volume read_nifti(const fs::path& path, const VolumeLimits& limits) {
  const std::string where = path.string();
  ByteReader in(path);
  bool swapped = false;
  const Nifti1Header h = read_header(in, where, swapped);
  VolumeGeometry g = geometry_from_header(h, where);
  validate_geometry(g, where, limits);
  if (!std::isfinite(h.vox_offset) || h.vox_offset < sizeof(Nifti1Header) ||
      h.vox_offset > (1u << 30))
    throw InvalidInputError(where + ": vox_offset " + std::to_string(h.vox_offset) + " is invalid");
  std::vector<int16_t> voxels = read_voxels(in, h, swapped, g.voxel_count(), where);
  StudyMetadata metadata;
  metadata.series_description = std::string(h.descrip, strnlen(h.descrip, sizeof h.descrip));
  return Volume(std::move(g), std::move(voxels), std::move(metadata));
}

void write_nifti(const Volume& volume, const fs::path& path) {
  if (std::endian::native != std::endian::little)
    throw IoError("write_nifti: big-endian hosts are not supported");
  const Nifti1Header h = header_for(volume);
  write_atomically_via(
      path, [&](const fs::path& tmp) { write_bytes(tmp, ends_with_gz(path), h, volume.voxels()); });
}

}  // namespace colonflat
