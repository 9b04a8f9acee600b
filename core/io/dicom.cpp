#include "core/io/dicom.hpp"

// DCMTK wants its configuration header before any of its other headers.
#include <dcmtk/config/osconfig.h>
#include <dcmtk/dcmdata/dcdeftag.h>
#include <dcmtk/dcmdata/dcdict.h>
#include <dcmtk/dcmdata/dcfilefo.h>
#include <dcmtk/dcmdata/dcmetinf.h>
#include <dcmtk/dcmdata/dcrledrg.h>
#include <dcmtk/dcmdata/dcuid.h>
#include <dcmtk/dcmdata/dcvrda.h>
#include <dcmtk/dcmdata/dcvrtm.h>
#include <dcmtk/dcmdata/dcxfer.h>
#include <dcmtk/dcmjpeg/djdecode.h>
#include <dcmtk/dcmjpls/djdecode.h>
#include <dcmtk/oflog/oflog.h>
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <map>
#include <mutex>
#include <new>
#include <numbers>
#include <numeric>
#include <optional>
#include <random>
#include <span>

#include "core/common/atomic_file.hpp"
#include "core/common/errors.hpp"
#include "core/io/derived_instance.hpp"

namespace colonflat {
namespace fs = std::filesystem;

namespace {

// ---------------------------------------------------------------- shared helpers

/// "PixelData (7FE0,0010)": the attribute's name and its tag in the standard's notation.
std::string tag_label(const DcmTagKey& key) {
  DcmTag tag(key);
  std::string text = std::string(tag.getTagName()) + " " + key.toString().c_str();
  std::transform(text.end() - 11, text.end(), text.end() - 11,
                 [](unsigned char c) { return static_cast<char>(std::toupper(c)); });
  return text;
}

std::string number_text(double v, int precision = 6) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.*g", precision, v);
  return buf;
}

std::string mm_text(double v) { return number_text(v, 8) + " mm"; }

/// Registers the decoders once per process (DCMTK's registries are global and not idempotent
/// under concurrent first use) and checks that the data dictionary, needed to parse implicit-VR
/// files, was found.
void ensure_dcmtk_ready() {
  static std::once_flag once;
  std::call_once(once, [] {
    // Every problem reaches the caller as an exception naming the file; DCMTK's own stderr lines
    // would only repeat it without context.
    OFLog::getLogger("dcmtk").setLogLevel(OFLogger::FATAL_LOG_LEVEL);
    DJDecoderRegistration::registerCodecs();
    DJLSDecoderRegistration::registerCodecs();
    DcmRLEDecoderRegistration::registerCodecs();
  });
  if (!dcmDataDict.isDictionaryLoaded())
    throw IoError("DCMTK data dictionary is not loaded (set DCMDICTPATH to the path of dicom.dic)");
}

/// Turns every non-colonflat failure (allocation, filesystem, library) into an IoError so that
/// callers see only the documented exception types.
template <typename Fn>
auto with_translated_errors(const std::string& what, Fn&& fn) {
  try {
    return fn();
  } catch (const Error&) {
    throw;
  } catch (const std::bad_alloc&) {
    throw IoError(what + ": out of memory");
  } catch (const std::exception& e) {
    throw IoError(what + ": " + e.what());
  }
}

// ---------------------------------------------------------------- reader: per-file headers

struct PixelFormat {
  int bits_allocated = 16;
  int bits_stored = 16;
  int high_bit = 15;
  bool is_signed = false;
  double slope = 1.0;
  double intercept = 0.0;
};

/// What one file contributes to a series, read without its pixel data.
struct SliceHeader {
  fs::path file;
  std::string series_uid;
  std::string modality;
  std::string problem;  ///< first reason this file cannot be a slice; empty if none
  int rows = 0;
  int cols = 0;
  Eigen::Vector3d ipp = Eigen::Vector3d::Zero();
  // IOP[0..2], the direction of increasing column index, and IOP[3..5], of increasing row.
  Eigen::Vector3d row_dir = Eigen::Vector3d::UnitX();
  Eigen::Vector3d col_dir = Eigen::Vector3d::UnitY();
  // PixelSpacing is (between rows, between columns): the spacing along j, then along i.
  double row_spacing = 1.0;
  double col_spacing = 1.0;
  double slice_thickness = 0.0;
  double gantry_tilt = 0.0;
  PixelFormat format;
  double position = 0.0;  ///< along the slice normal, set when the stack is sorted
};

/// Reads attributes of one dataset and remembers the first required one that is missing or
/// malformed. Problems are recorded rather than thrown, so a file can still be grouped by series:
/// a broken file only matters if its series is the one chosen.
class AttributeReader {
 public:
  explicit AttributeReader(DcmItem& item) : item_(item) {}

  [[nodiscard]] std::string text(const DcmTagKey& key) const {
    OFString value;
    if (item_.findAndGetOFStringArray(key, value).bad()) return {};
    return value.c_str();
  }

  bool numbers(const DcmTagKey& key, std::span<double> out) {
    DcmElement* e = element(key, out.size());
    if (!e) return false;
    for (size_t n = 0; n < out.size(); ++n) {
      Float64 v = 0.0;
      if (e->getFloat64(v, static_cast<unsigned long>(n)).bad() || !std::isfinite(v))
        return fail(key, "has a value that is not a finite number");
      out[n] = v;
    }
    return true;
  }

  bool integer(const DcmTagKey& key, int& out) {
    DcmElement* e = element(key, 1);
    if (!e) return false;
    Uint16 v = 0;
    if (e->getUint16(v).bad()) return fail(key, "is not an unsigned 16-bit integer");
    out = v;
    return true;
  }

  /// An optional DS or IS value; `fallback` when absent or empty.
  double optional_number(const DcmTagKey& key, double fallback) {
    DcmElement* e = nullptr;
    if (item_.findAndGetElement(key, e).bad() || !e || e->getVM() == 0) return fallback;
    Float64 f = 0.0;
    Sint32 s = 0;
    if (e->getFloat64(f).good() && std::isfinite(f)) return f;
    if (e->getSint32(s).good()) return s;
    fail(key, "has a value that is not a finite number");
    return fallback;
  }

  /// An optional US value; `fallback` when absent.
  int optional_integer(const DcmTagKey& key, int fallback) {
    if (!item_.tagExistsWithValue(key)) return fallback;
    int v = fallback;
    integer(key, v);
    return v;
  }

  bool require_present(const DcmTagKey& key) {
    return item_.tagExistsWithValue(key) || fail(key, "is missing or empty");
  }

  bool fail(const DcmTagKey& key, const std::string& why) {
    return fail(tag_label(key) + " " + why);
  }
  bool fail(const std::string& problem) {
    if (problem_.empty()) problem_ = problem;
    return false;
  }
  [[nodiscard]] const std::string& problem() const { return problem_; }

 private:
  DcmElement* element(const DcmTagKey& key, size_t min_values) {
    DcmElement* e = nullptr;
    if (item_.findAndGetElement(key, e).bad() || !e || e->getVM() == 0) {
      fail(key, "is missing or empty");
      return nullptr;
    }
    if (e->getVM() < min_values) {
      fail(key,
           "has " + std::to_string(e->getVM()) + " values, expected " + std::to_string(min_values));
      return nullptr;
    }
    return e;
  }

  DcmItem& item_;
  std::string problem_;
};

void read_pixel_format(AttributeReader& attrs, PixelFormat& f) {
  int representation = 0;
  attrs.integer(DCM_BitsAllocated, f.bits_allocated);
  attrs.integer(DCM_PixelRepresentation, representation);
  f.bits_stored = attrs.optional_integer(DCM_BitsStored, f.bits_allocated);
  f.high_bit = attrs.optional_integer(DCM_HighBit, f.bits_stored - 1);
  f.is_signed = representation == 1;
  f.slope = attrs.optional_number(DCM_RescaleSlope, 1.0);
  f.intercept = attrs.optional_number(DCM_RescaleIntercept, 0.0);
  if (f.bits_allocated != 8 && f.bits_allocated != 16)
    attrs.fail(DCM_BitsAllocated,
               "is " + std::to_string(f.bits_allocated) + " (only 8 and 16 are supported)");
  if (representation != 0 && representation != 1)
    attrs.fail(DCM_PixelRepresentation,
               "is " + std::to_string(representation) + " (must be 0 or 1)");
  if (f.bits_stored < 1 || f.bits_stored > f.bits_allocated)
    attrs.fail(DCM_BitsStored, "is " + std::to_string(f.bits_stored) + " with BitsAllocated " +
                                   std::to_string(f.bits_allocated));
  if (f.high_bit < f.bits_stored - 1 || f.high_bit >= f.bits_allocated)
    attrs.fail(DCM_HighBit, "is " + std::to_string(f.high_bit) + " with BitsStored " +
                                std::to_string(f.bits_stored));
}

void read_image_plane(AttributeReader& attrs, SliceHeader& h) {
  double ipp[3] = {0, 0, 0}, iop[6] = {1, 0, 0, 0, 1, 0}, spacing[2] = {1, 1};
  attrs.numbers(DCM_ImagePositionPatient, ipp);
  attrs.numbers(DCM_ImageOrientationPatient, iop);
  attrs.numbers(DCM_PixelSpacing, spacing);
  h.ipp = {ipp[0], ipp[1], ipp[2]};
  h.row_dir = {iop[0], iop[1], iop[2]};
  h.col_dir = {iop[3], iop[4], iop[5]};
  h.row_spacing = spacing[0];
  h.col_spacing = spacing[1];
  h.slice_thickness = attrs.optional_number(DCM_SliceThickness, 0.0);
  h.gantry_tilt = attrs.optional_number(DCM_GantryDetectorTilt, 0.0);
  if (h.ipp.cwiseAbs().maxCoeff() > 1e6)  // a kilometre: garbage, and it would swamp the spacing
    attrs.fail(DCM_ImagePositionPatient, "is implausibly far from the origin");
  // Tolerances allow for DS values rounded to 16 characters, not for genuinely skewed grids.
  constexpr double kUnitTolerance = 1e-3;
  if (std::abs(h.row_dir.norm() - 1.0) > kUnitTolerance ||
      std::abs(h.col_dir.norm() - 1.0) > kUnitTolerance ||
      std::abs(h.row_dir.dot(h.col_dir)) > kUnitTolerance)
    attrs.fail(DCM_ImageOrientationPatient, "is not a pair of orthogonal unit vectors");
  if (!(spacing[0] > 0.0 && spacing[1] > 0.0))
    attrs.fail(DCM_PixelSpacing, "must be positive (is " + number_text(spacing[0]) + "\\" +
                                     number_text(spacing[1]) + ")");
}

void read_image_pixel(AttributeReader& attrs, SliceHeader& h) {
  attrs.integer(DCM_Rows, h.rows);
  attrs.integer(DCM_Columns, h.cols);
  read_pixel_format(attrs, h.format);
  attrs.require_present(DCM_PixelData);
  if (h.rows <= 0 || h.cols <= 0)
    attrs.fail("Rows x Columns is " + std::to_string(h.rows) + "x" + std::to_string(h.cols));
  const int samples = attrs.optional_integer(DCM_SamplesPerPixel, 1);
  if (samples != 1)
    attrs.fail(DCM_SamplesPerPixel,
               "is " + std::to_string(samples) + " (only grey-scale CT, 1, is supported)");
  const double frames = attrs.optional_number(DCM_NumberOfFrames, 1.0);
  if (frames != 1.0)
    attrs.fail(DCM_NumberOfFrames,
               "is " + number_text(frames) + " (multi-frame images are not supported)");
  if (!std::isfinite(h.format.slope) || !std::isfinite(h.format.intercept))
    attrs.fail("RescaleSlope/RescaleIntercept are not finite");
}

bool has_dicm_magic(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  char head[132] = {};
  in.read(head, sizeof head);
  return in.gcount() == static_cast<std::streamsize>(sizeof head) &&
         std::memcmp(head + 128, "DICM", 4) == 0;
}

/// Header of `file`, or nullopt if it is not DICOM at all. A DICOM file that belongs to no
/// series (e.g. a DICOMDIR) comes back with an empty series_uid.
std::optional<SliceHeader> load_header(const fs::path& file) {
  DcmFileFormat ff;
  // DCMTK's default keeps values above 4 KiB (the pixel data) on disk until asked for.
  const OFCondition status = ff.loadFile(file.c_str());
  const bool magic = has_dicm_magic(file);
  AttributeReader attrs(*ff.getDataset());
  SliceHeader h;
  h.file = file;
  h.series_uid = attrs.text(DCM_SeriesInstanceUID);
  std::string sop_class = attrs.text(DCM_SOPClassUID);
  if (sop_class.empty())
    sop_class = AttributeReader(*ff.getMetaInfo()).text(DCM_MediaStorageSOPClassUID);
  // Without the preamble DCMTK parses almost anything, so only identifying attributes count.
  if (!magic && h.series_uid.empty() && sop_class.empty()) return std::nullopt;
  if (h.series_uid.empty()) {
    // A truncated image can lose its SeriesInstanceUID; it might be a slice of the chosen series.
    if (status.bad() || dcmIsImageStorageSOPClassUID(sop_class.c_str()))
      throw InvalidInputError(file.string() + ": damaged DICOM file (" +
                              (status.bad() ? status.text() : "image without SeriesInstanceUID") +
                              "); cannot tell which series it belongs to");
    return h;  // e.g. a DICOMDIR
  }
  h.modality = attrs.text(DCM_Modality);
  read_image_plane(attrs, h);
  read_image_pixel(attrs, h);
  h.problem = status.bad() ? "damaged or truncated DICOM file (" + std::string(status.text()) + ")"
                           : attrs.problem();
  return h;
}

std::vector<fs::path> list_files(const fs::path& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw IoError(dir.string() + ": not a readable directory");
  std::vector<fs::path> files;
  fs::recursive_directory_iterator it(dir, fs::directory_options::skip_permission_denied, ec), end;
  for (; !ec && it != end; it.increment(ec)) {
    std::error_code type_ec;
    if (it->is_regular_file(type_ec)) files.push_back(it->path());
  }
  if (ec) throw IoError(dir.string() + ": cannot list directory: " + ec.message());
  std::sort(files.begin(), files.end());  // deterministic choices and error messages
  return files;
}

// ---------------------------------------------------------------- reader: choosing a series

using SeriesMap = std::map<std::string, std::vector<SliceHeader>>;

SeriesMap group_series(const fs::path& dir) {
  SeriesMap series;
  size_t dicom_files = 0;
  for (const fs::path& file : list_files(dir)) {
    std::optional<SliceHeader> h = load_header(file);
    if (!h) continue;
    ++dicom_files;
    if (!h->series_uid.empty()) series[h->series_uid].push_back(std::move(*h));
  }
  if (dicom_files == 0) throw InvalidInputError("no DICOM files in " + dir.string());
  if (series.empty())
    throw InvalidInputError(
        dir.string() + ": " + std::to_string(dicom_files) +
        " DICOM file(s) but none belongs to an image series (no SeriesInstanceUID)");
  return series;
}

std::string describe_series(const std::string& uid, const std::vector<SliceHeader>& files) {
  const std::string& modality = files.front().modality;
  return "series " + uid + " (" + (modality.empty() ? "no Modality" : modality) + ", " +
         std::to_string(files.size()) + " file(s))";
}

/// The CT series with most files. Warnings name UIDs and counts only: never patient data.
std::vector<SliceHeader> choose_series(SeriesMap series, const fs::path& dir,
                                       std::vector<std::string>& warnings) {
  auto best = series.end();
  for (auto it = series.begin(); it != series.end(); ++it)
    if (it->second.front().modality == "CT" &&
        (best == series.end() || it->second.size() > best->second.size()))
      best = it;
  if (best == series.end()) {
    std::string found;
    for (const auto& [uid, files] : series) {
      const std::string& m = files.front().modality;
      if (!found.empty()) found += "; ";
      found += "series " + uid + " has " + (m.empty() ? "no Modality" : "modality " + m);
    }
    throw InvalidInputError(dir.string() + ": no CT series: " + found + "; only CT is supported");
  }
  if (series.size() > 1) {
    std::string others;
    for (const auto& [uid, files] : series) {
      if (uid == best->first) continue;
      if (!others.empty()) others += ", ";
      others += describe_series(uid, files);
    }
    warnings.push_back(std::to_string(series.size()) + " series found; using CT series " +
                       best->first + " (" + std::to_string(best->second.size()) +
                       " slices); ignored: " + others);
  }
  return std::move(best->second);
}

// ---------------------------------------------------------------- reader: checking the stack

/// The slice that agrees with most others under `same`, so an odd file is named as the odd one.
template <typename Same>
const SliceHeader& majority(const std::vector<SliceHeader>& slices, Same same) {
  const SliceHeader* best = &slices.front();
  size_t best_votes = 0;
  for (size_t c = 0; c < std::min<size_t>(3, slices.size()); ++c) {
    const size_t votes = std::count_if(slices.begin(), slices.end(),
                                       [&](const SliceHeader& s) { return same(slices[c], s); });
    if (votes > best_votes) {
      best = &slices[c];
      best_votes = votes;
    }
  }
  return *best;
}

template <typename Same>
void require_consistent(const std::vector<SliceHeader>& slices, const char* what, Same same,
                        const std::function<std::string(const SliceHeader&)>& describe) {
  const SliceHeader& ref = majority(slices, same);
  for (const SliceHeader& s : slices)
    if (!same(ref, s))
      throw InvalidInputError(s.file.string() + ": " + what + " " + describe(s) +
                              " differs from the other slices of the series (" + describe(ref) +
                              ", e.g. " + ref.file.filename().string() + ")");
}

bool within(double a, double b, double tolerance) { return std::abs(a - b) <= tolerance; }

void check_slices(const std::vector<SliceHeader>& slices) {
  for (const SliceHeader& s : slices)
    if (!s.problem.empty()) throw InvalidInputError(s.file.string() + ": " + s.problem);
  require_consistent(
      slices, "Rows x Columns",
      [](auto& a, auto& b) { return a.rows == b.rows && a.cols == b.cols; },
      [](const SliceHeader& s) { return std::to_string(s.rows) + "x" + std::to_string(s.cols); });
  require_consistent(
      slices, "PixelSpacing",
      [](auto& a, auto& b) {
        return within(a.row_spacing, b.row_spacing, 1e-4 * a.row_spacing) &&
               within(a.col_spacing, b.col_spacing, 1e-4 * a.col_spacing);
      },
      [](const SliceHeader& s) {
        return number_text(s.row_spacing) + "\\" + number_text(s.col_spacing);
      });
  require_consistent(
      slices, "ImageOrientationPatient",
      [](auto& a, auto& b) {
        return (a.row_dir - b.row_dir).cwiseAbs().maxCoeff() <= 1e-3 &&
               (a.col_dir - b.col_dir).cwiseAbs().maxCoeff() <= 1e-3;
      },
      [](const SliceHeader& s) {
        std::string t;
        for (int a = 0; a < 3; ++a) t += number_text(s.row_dir[a]) + "\\";
        for (int a = 0; a < 3; ++a) t += number_text(s.col_dir[a]) + (a < 2 ? "\\" : "");
        return t;
      });
}

std::string z_text(double z) { return "z=" + number_text(z, 8); }

void check_duplicates(const std::vector<SliceHeader>& sorted, double tolerance) {
  for (size_t k = 1; k < sorted.size(); ++k)
    if (sorted[k].position - sorted[k - 1].position <= tolerance)
      throw InvalidInputError("duplicated slice position " + z_text(sorted[k].position) +
                              " mm along the slice normal: " + sorted[k - 1].file.string() +
                              " and " + sorted[k].file.string());
}

/// Rejects stacks whose positions do not advance along the slice normal: gantry tilt (a sheared
/// grid that VolumeGeometry cannot represent) or slices shifted within their plane.
void check_tilt(const std::vector<SliceHeader>& sorted, const Eigen::Vector3d& normal,
                double pixel) {
  for (const SliceHeader& s : sorted)
    if (std::abs(s.gantry_tilt) > 1e-3)
      throw InvalidInputError(s.file.string() + ": gantry-tilted series (" +
                              number_text(s.gantry_tilt) +
                              " degrees, GantryDetectorTilt) is not supported");
  const Eigen::Vector3d d = sorted.back().ipp - sorted.front().ipp;
  const double along = d.dot(normal);
  const double angle =
      std::atan2((d - along * normal).norm(), std::abs(along)) * 180.0 / std::numbers::pi;
  double worst = 0.0;
  for (const SliceHeader& s : sorted) {
    const Eigen::Vector3d e = s.ipp - sorted.front().ipp;
    worst = std::max(worst, (e - e.dot(normal) * normal).norm());
  }
  // Half a pixel of drift would misplace voxels visibly; 0.5 degrees is the usual tilt cut-off.
  if (angle > 0.5 || (worst > 0.5 * pixel && angle > 0.05))
    throw InvalidInputError("gantry-tilted series (" + number_text(angle, 3) +
                            " degrees) is not supported: ImagePositionPatient moves " +
                            mm_text(worst) + " across the image plane from first to last slice");
  if (worst > 0.5 * pixel)
    throw InvalidInputError("slices are shifted within the image plane by up to " + mm_text(worst) +
                            " (ImagePositionPatient does not advance along the slice normal)");
}

double median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

/// Returns the uniform slice spacing or names the gap that breaks it.
double check_spacing(const std::vector<SliceHeader>& sorted) {
  std::vector<double> gaps;
  for (size_t k = 1; k < sorted.size(); ++k)
    gaps.push_back(sorted[k].position - sorted[k - 1].position);
  const double typical = median(gaps);
  const double tolerance = std::max(0.01 * typical, 0.01);
  for (size_t k = 0; k < gaps.size(); ++k) {
    if (std::abs(gaps[k] - typical) <= tolerance) continue;
    const std::string where = "between " + z_text(sorted[k].position) + " and " +
                              z_text(sorted[k + 1].position) + " mm (" +
                              sorted[k].file.filename().string() + " and " +
                              sorted[k + 1].file.filename().string() + " in " +
                              sorted[k].file.parent_path().string() + ")";
    const double multiple = std::round(gaps[k] / typical);
    if (multiple >= 2 && std::abs(gaps[k] - multiple * typical) <= 0.1 * typical)
      throw InvalidInputError("missing slice(s) " + where + ": the gap of " + mm_text(gaps[k]) +
                              " is " + number_text(multiple) + " times the slice spacing of " +
                              mm_text(typical) + " (" + number_text(multiple - 1) +
                              " slice(s) missing)");
    throw InvalidInputError("non-uniform slice spacing " + where + ": gap of " + mm_text(gaps[k]) +
                            " where the series' typical spacing is " + mm_text(typical));
  }
  return (sorted.back().position - sorted.front().position) / static_cast<double>(gaps.size());
}

/// Sorts `slices` along the normal and returns the grid they form (throws if they form none).
VolumeGeometry build_geometry(std::vector<SliceHeader>& slices) {
  const SliceHeader& ref = slices.front();
  const Eigen::Vector3d row = ref.row_dir.normalized();
  const Eigen::Vector3d col = ref.col_dir.normalized();
  const Eigen::Vector3d normal = row.cross(col).normalized();
  for (SliceHeader& s : slices) s.position = s.ipp.dot(normal);
  std::stable_sort(slices.begin(), slices.end(), [](const SliceHeader& a, const SliceHeader& b) {
    return a.position < b.position;
  });
  const double pixel = std::min(ref.row_spacing, ref.col_spacing);
  VolumeGeometry g;
  g.dims = {ref.cols, ref.rows, static_cast<int64_t>(slices.size())};
  g.direction.col(0) = row;
  g.direction.col(1) = col;
  g.direction.col(2) = normal;
  g.origin = slices.front().ipp;
  g.spacing = {ref.col_spacing, ref.row_spacing, ref.slice_thickness};
  if (slices.size() == 1) {
    if (!(ref.slice_thickness > 0.0))
      throw InvalidInputError(ref.file.string() +
                              ": single-slice series without a positive SliceThickness: the slice "
                              "spacing cannot be determined");
    return g;
  }
  check_duplicates(slices, 1e-3 * pixel);
  check_tilt(slices, normal, pixel);
  g.spacing[2] = check_spacing(slices);
  return g;
}

// ---------------------------------------------------------------- reader: pixels

/// HU for every stored value of one slice: masking, sign extension and rescale done once per
/// value instead of once per voxel.
std::vector<int16_t> make_lut(const PixelFormat& f) {
  const uint32_t levels = 1u << f.bits_stored;
  const uint32_t sign = levels >> 1;
  std::vector<int16_t> lut(levels);
  for (uint32_t v = 0; v < levels; ++v) {
    const int32_t stored = f.is_signed ? static_cast<int32_t>(v ^ sign) - static_cast<int32_t>(sign)
                                       : static_cast<int32_t>(v);
    lut[v] = clamp_to_int16(f.slope * stored + f.intercept);
  }
  return lut;
}

template <typename Raw>
void convert_pixels(const Raw* raw, size_t count, const PixelFormat& f, int16_t* out) {
  const std::vector<int16_t> lut = make_lut(f);
  const unsigned shift = static_cast<unsigned>(f.high_bit + 1 - f.bits_stored);
  const uint32_t mask = static_cast<uint32_t>(lut.size() - 1);
  for (size_t n = 0; n < count; ++n) out[n] = lut[(static_cast<uint32_t>(raw[n]) >> shift) & mask];
}

void decompress(DcmDataset& ds, const fs::path& file) {
  const DcmXfer xfer(ds.getOriginalXfer());
  if (!xfer.isEncapsulated()) return;
  const OFCondition status = ds.chooseRepresentation(EXS_LittleEndianExplicit, nullptr);
  if (status.bad() || !ds.canWriteXfer(EXS_LittleEndianExplicit))
    throw InvalidInputError(file.string() + ": cannot decode pixel data in transfer syntax " +
                            xfer.getXferName() + " (" + status.text() + ")");
}

std::string pixel_error(const fs::path& file, const std::string& why) {
  return file.string() + ": " + tag_label(DCM_PixelData) + " " + why;
}

/// Raw pixel bytes of a loaded, uncompressed dataset; at least `needed` of them.
const void* pixel_bytes(DcmDataset& ds, const SliceHeader& h, size_t needed) {
  DcmElement* pixel = nullptr;
  if (ds.findAndGetElement(DCM_PixelData, pixel).bad() || !pixel)
    throw InvalidInputError(pixel_error(h.file, "is missing"));
  const Uint32 length = pixel->getLength();
  std::error_code ec;
  const uintmax_t file_size = fs::file_size(h.file, ec);
  if (length < needed)
    throw InvalidInputError(
        pixel_error(h.file, "has " + std::to_string(length) + " bytes, fewer than the " +
                                std::to_string(needed) + " needed for " + std::to_string(h.rows) +
                                "x" + std::to_string(h.cols) + " pixels of " +
                                std::to_string(h.format.bits_allocated) + " bits"));
  // Checked before DCMTK allocates `length` bytes for a value that cannot be in the file.
  if (DcmXfer(ds.getOriginalXfer()).isNotEncapsulated() && !ec && length > file_size)
    throw InvalidInputError(
        pixel_error(h.file, "claims " + std::to_string(length) + " bytes but the file has " +
                                std::to_string(file_size) + " (truncated file?)"));
  OFCondition status;
  const void* data = nullptr;
  if (h.format.bits_allocated == 16) {
    Uint16* words = nullptr;
    status = pixel->getUint16Array(words);
    data = words;
  } else {
    Uint8* bytes = nullptr;
    status = pixel->getUint8Array(bytes);
    data = bytes;
  }
  if (status.bad() || !data)
    throw InvalidInputError(pixel_error(
        h.file, std::string("cannot be read (") + status.text() + "; truncated file?)"));
  return data;
}

StudyMetadata read_metadata(DcmDataset& ds) {
  ds.convertToUTF8();  // best effort: leaves the bytes as they are if conversion is unavailable
  AttributeReader attrs(ds);
  StudyMetadata m;
  m.patient_id = attrs.text(DCM_PatientID);
  m.patient_name = attrs.text(DCM_PatientName);
  m.study_instance_uid = attrs.text(DCM_StudyInstanceUID);
  m.series_instance_uid = attrs.text(DCM_SeriesInstanceUID);
  m.frame_of_reference_uid = attrs.text(DCM_FrameOfReferenceUID);
  m.modality = attrs.text(DCM_Modality);
  m.study_description = attrs.text(DCM_StudyDescription);
  m.series_description = attrs.text(DCM_SeriesDescription);
  m.patient_position = attrs.text(DCM_PatientPosition);
  return m;
}

/// Decodes one slice into `out` (rows × cols HU values); fills `metadata` if given.
void read_slice(const SliceHeader& h, int16_t* out, StudyMetadata* metadata) {
  DcmFileFormat ff;
  const OFCondition status = ff.loadFile(h.file.c_str());
  if (status.bad())
    throw InvalidInputError(h.file.string() + ": cannot be read (" + status.text() + ")");
  DcmDataset& ds = *ff.getDataset();
  decompress(ds, h.file);
  const size_t count = static_cast<size_t>(h.rows) * static_cast<size_t>(h.cols);
  const void* data = pixel_bytes(ds, h, count * static_cast<size_t>(h.format.bits_allocated / 8));
  if (h.format.bits_allocated == 16)
    convert_pixels(static_cast<const uint16_t*>(data), count, h.format, out);
  else
    convert_pixels(static_cast<const uint8_t*>(data), count, h.format, out);
  if (metadata) *metadata = read_metadata(ds);
}

Volume read_series(const fs::path& dir, const VolumeLimits& limits) {
  ensure_dcmtk_ready();
  std::vector<std::string> warnings;
  std::vector<SliceHeader> slices = choose_series(group_series(dir), dir, warnings);
  check_slices(slices);
  const VolumeGeometry g = build_geometry(slices);
  validate_geometry(g, dir.string(), limits);  // before the voxel buffer exists
  std::vector<int16_t> voxels(g.voxel_count());
  const size_t per_slice = static_cast<size_t>(g.dims[0] * g.dims[1]);
  StudyMetadata metadata;
  for (size_t k = 0; k < slices.size(); ++k)
    read_slice(slices[k], voxels.data() + k * per_slice, k == 0 ? &metadata : nullptr);
  Volume volume(g, std::move(voxels), std::move(metadata));
  volume.warnings = std::move(warnings);
  return volume;
}

// ---------------------------------------------------------------- writer

/// A DS value in at most 16 characters (the VR's limit), with as many digits as fit.
std::string ds_text(double v) {
  if (std::abs(v) < 1e-12) v = 0.0;  // no "-0" or "1e-17" from rounding in direction cosines
  char buf[48];
  for (int precision = 15; precision > 0; --precision) {
    std::snprintf(buf, sizeof buf, "%.*g", precision, v);
    if (std::strlen(buf) <= 16) break;
  }
  return buf;
}

template <typename Vec>
std::string ds_list(const Vec& values) {
  std::string text;
  for (double v : values) {
    if (!text.empty()) text += '\\';
    text += ds_text(v);
  }
  return text;
}

bool valid_uid(std::string_view uid) {
  if (uid.empty() || uid.size() > 64 || uid.front() == '.' || uid.back() == '.') return false;
  for (size_t n = 0; n < uid.size(); ++n) {
    const char c = uid[n];
    if (c == '.') {
      if (uid[n - 1] == '.') return false;
    } else if (c < '0' || c > '9') {
      return false;
    } else if (c == '0' && (n == 0 || uid[n - 1] == '.') && n + 1 < uid.size() &&
               uid[n + 1] != '.') {
      return false;  // components have no leading zeros
    }
  }
  return true;
}

}  // namespace

bool valid_dicom_uid(std::string_view uid) { return valid_uid(uid); }

std::string new_dicom_uid() {
  char buf[100];
  return dcmGenerateUniqueIdentifier(buf, SITE_INSTANCE_UID_ROOT);
}

namespace {

std::string uid_or_new(const std::string& uid, const char* field) {
  if (uid.empty()) return new_dicom_uid();
  if (!valid_uid(uid))
    throw InvalidInputError("write_dicom_series: metadata " + std::string(field) + " '" + uid +
                            "' is not a valid DICOM UID");
  return uid;
}

/// Identity values must be stored exactly or not at all: a wrong patient ID is worse than none.
void require_text(const std::string& value, const char* field, size_t max_chars) {
  for (unsigned char c : value)
    if (c == '\\' || (c < 0x20 && c != 0x1b) || c == 0x7f)
      throw InvalidInputError(std::string("write_dicom_series: metadata ") + field +
                              " contains a control character or backslash");
  if (value.size() > max_chars)
    throw InvalidInputError(std::string("write_dicom_series: metadata ") + field +
                            " is longer than " + std::to_string(max_chars) + " characters");
}

struct SeriesAttributes {
  StudyMetadata ids;  ///< UIDs resolved, texts checked
  std::string date;
  std::string time;
  bool utf8 = false;
};

SeriesAttributes resolve_series(const StudyMetadata& m) {
  SeriesAttributes s;
  s.ids = m;
  s.ids.study_instance_uid = uid_or_new(m.study_instance_uid, "study_instance_uid");
  s.ids.series_instance_uid = uid_or_new(m.series_instance_uid, "series_instance_uid");
  s.ids.frame_of_reference_uid = uid_or_new(m.frame_of_reference_uid, "frame_of_reference_uid");
  require_text(m.patient_id, "patient_id", 64);
  require_text(m.patient_name, "patient_name", 3 * 64 + 2);
  s.ids.study_description = fit_lo(m.study_description);
  s.ids.series_description = fit_lo(m.series_description);
  const std::array<const std::string*, 4> texts{
      &m.patient_id, &m.patient_name, &s.ids.study_description, &s.ids.series_description};
  for (const std::string* t : texts)
    for (unsigned char c : *t) s.utf8 |= c >= 0x80;
  OFString date, time;
  DcmDate::getCurrentDate(date);
  DcmTime::getCurrentTime(time);
  s.date = date.c_str();
  s.time = time.c_str();
  return s;
}

void put(DcmItem& item, const DcmTagKey& key, const std::string& value) {
  if (item.putAndInsertString(key, value.c_str()).bad())
    throw IoError("write_dicom_series: cannot set " + tag_label(key));
}

void put(DcmItem& item, const DcmTagKey& key, Uint16 value) {
  if (item.putAndInsertUint16(key, value).bad())
    throw IoError("write_dicom_series: cannot set " + tag_label(key));
}

void put_series(DcmItem& ds, const SeriesAttributes& s) {
  if (s.utf8) put(ds, DCM_SpecificCharacterSet, "ISO_IR 192");
  put(ds, DCM_SOPClassUID, UID_CTImageStorage);
  put(ds, DCM_StudyInstanceUID, s.ids.study_instance_uid);
  put(ds, DCM_SeriesInstanceUID, s.ids.series_instance_uid);
  put(ds, DCM_FrameOfReferenceUID, s.ids.frame_of_reference_uid);
  put(ds, DCM_Modality, "CT");
  put(ds, DCM_PatientName, s.ids.patient_name);
  put(ds, DCM_PatientID, s.ids.patient_id);
  put(ds, DCM_PatientBirthDate, "");
  put(ds, DCM_PatientSex, "");
  put(ds, DCM_StudyDate, s.date);
  put(ds, DCM_StudyTime, s.time);
  put(ds, DCM_ContentDate, s.date);
  put(ds, DCM_ContentTime, s.time);
  put(ds, DCM_ReferringPhysicianName, "");
  put(ds, DCM_StudyID, "");
  put(ds, DCM_AccessionNumber, "");
  put(ds, DCM_StudyDescription, s.ids.study_description);
  put(ds, DCM_SeriesDescription, s.ids.series_description);
  put(ds, DCM_SeriesNumber, "1");
  put(ds, DCM_AcquisitionNumber, "1");
  put(ds, DCM_Manufacturer, "colonflat");
  put(ds, DCM_PatientPosition, s.ids.patient_position);
  put(ds, DCM_PositionReferenceIndicator, "");
  put(ds, DCM_ImageType, "ORIGINAL\\PRIMARY\\AXIAL");
  put(ds, DCM_KVP, "");
  put(ds, DCM_RescaleType, "HU");
  // The wide window radiologists use for 2D colonography reading (air/wall/fat contrast).
  put(ds, DCM_WindowCenter, "-250");
  put(ds, DCM_WindowWidth, "1500");
}

void put_pixel_module(DcmItem& ds, const VolumeGeometry& g, const DicomWriteOptions& o) {
  put(ds, DCM_Rows, static_cast<Uint16>(g.dims[1]));
  put(ds, DCM_Columns, static_cast<Uint16>(g.dims[0]));
  put(ds, DCM_SamplesPerPixel, Uint16{1});
  put(ds, DCM_PhotometricInterpretation, "MONOCHROME2");
  put(ds, DCM_BitsAllocated, Uint16{16});
  put(ds, DCM_BitsStored, Uint16{16});
  put(ds, DCM_HighBit, Uint16{15});
  put(ds, DCM_PixelRepresentation, static_cast<Uint16>(o.unsigned_pixels ? 0 : 1));
  put(ds, DCM_RescaleIntercept, ds_text(o.unsigned_pixels ? o.unsigned_intercept : 0.0));
  put(ds, DCM_RescaleSlope, "1");
  put(ds, DCM_PixelSpacing, ds_list(std::array{g.spacing[1], g.spacing[0]}));
  put(ds, DCM_SliceThickness, ds_text(g.spacing[2]));
  put(ds, DCM_SpacingBetweenSlices, ds_text(g.spacing[2]));
  const Eigen::Vector3d r = g.direction.col(0), c = g.direction.col(1);
  put(ds, DCM_ImageOrientationPatient, ds_list(std::array{r[0], r[1], r[2], c[0], c[1], c[2]}));
}

void put_slice(DcmItem& ds, const VolumeGeometry& g, int64_t k, int64_t instance) {
  char uid[100];
  put(ds, DCM_SOPInstanceUID, dcmGenerateUniqueIdentifier(uid, SITE_INSTANCE_UID_ROOT));
  put(ds, DCM_InstanceNumber, std::to_string(instance));
  const Eigen::Vector3d ipp = g.index_to_lps(Eigen::Vector3d(0.0, 0.0, static_cast<double>(k)));
  put(ds, DCM_ImagePositionPatient, ds_list(ipp));
  const Eigen::Vector3d normal = g.direction.col(0).cross(g.direction.col(1));
  put(ds, DCM_SliceLocation, ds_text(ipp.dot(normal)));
}

/// The integer subtracted from HU to store unsigned pixels (0 for signed ones), after checking
/// that every voxel fits, so nothing is written for a volume that cannot be stored.
int32_t checked_offset(const Volume& v, const DicomWriteOptions& o) {
  if (!o.unsigned_pixels) return 0;
  const double intercept = o.unsigned_intercept;
  if (!std::isfinite(intercept) || intercept != std::round(intercept) ||
      std::abs(intercept) > 65535)
    throw InvalidInputError("write_dicom_series: unsigned_intercept " + number_text(intercept) +
                            " must be an integer within +-65535");
  const auto offset = static_cast<int32_t>(intercept);
  const std::span<const int16_t> hu = v.voxels();
  for (size_t n = 0; n < hu.size(); ++n) {
    const int32_t value = hu[n] - offset;
    if (value >= 0 && value <= 65535) continue;
    const auto ni = static_cast<size_t>(v.dims()[0]), nj = static_cast<size_t>(v.dims()[1]);
    throw InvalidInputError("write_dicom_series: voxel (" + std::to_string(n % ni) + ", " +
                            std::to_string(n / ni % nj) + ", " + std::to_string(n / ni / nj) +
                            ") holds " + std::to_string(hu[n]) +
                            " HU, which unsigned pixels with RescaleIntercept " +
                            std::to_string(offset) + " cannot store");
  }
  return offset;
}

/// Slice k in stored form: HU − offset as uint16, or (offset 0, signed) the int16 bit patterns.
void encode_slice(const Volume& v, int64_t k, int32_t offset, std::vector<Uint16>& out) {
  const auto per_slice = static_cast<size_t>(v.dims()[0] * v.dims()[1]);
  const int16_t* hu = v.voxels().data() + static_cast<size_t>(k) * per_slice;
  out.resize(per_slice);
  for (size_t n = 0; n < per_slice; ++n) out[n] = static_cast<Uint16>(hu[n] - offset);
}

/// File number of each slice: identity, or a seeded permutation that is never the identity.
std::vector<int64_t> file_numbers(int64_t slices, uint32_t seed) {
  std::vector<int64_t> numbers(static_cast<size_t>(slices));
  std::iota(numbers.begin(), numbers.end(), int64_t{1});
  if (seed == 0 || slices < 2) return numbers;
  std::mt19937 rng(seed);
  std::shuffle(numbers.begin(), numbers.end(), rng);
  if (std::is_sorted(numbers.begin(), numbers.end())) std::reverse(numbers.begin(), numbers.end());
  return numbers;
}

/// Refuses to replace anything but an earlier series: a mistyped path must not wipe a folder.
void check_target(const fs::path& dir) {
  std::error_code ec;
  if (!fs::exists(dir, ec)) return;
  if (!fs::is_directory(dir, ec))
    throw InvalidInputError(dir.string() + ": exists and is not a directory");
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec))
    if (!it->is_regular_file(ec) || it->path().extension() != ".dcm")
      throw InvalidInputError(dir.string() + ": already exists and holds " +
                              it->path().filename().string() +
                              "; only a directory of .dcm files is replaced");
  if (ec) throw IoError(dir.string() + ": cannot list directory: " + ec.message());
}

/// One flush for the whole directory instead of one fsync per slice file.
void flush_directory(const fs::path& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY);
  if (fd < 0) throw IoError(dir.string() + ": cannot open to flush: " + std::strerror(errno));
  const int rc = ::syncfs(fd);
  ::close(fd);
  if (rc != 0) throw IoError(dir.string() + ": cannot flush to disk: " + std::strerror(errno));
}

void write_slices(const Volume& v, const SeriesAttributes& series, int32_t offset,
                  const fs::path& tmp, const DicomWriteOptions& o) {
  const VolumeGeometry& g = v.geometry();
  const std::vector<int64_t> numbers = file_numbers(g.dims[2], o.shuffle_seed);
  std::vector<Uint16> pixels;
  for (int64_t k = 0; k < g.dims[2]; ++k) {
    DcmFileFormat ff;
    DcmDataset& ds = *ff.getDataset();
    put_series(ds, series);
    put_pixel_module(ds, g, o);
    put_slice(ds, g, k, numbers[static_cast<size_t>(k)]);
    encode_slice(v, k, offset, pixels);
    if (ds.putAndInsertUint16Array(DCM_PixelData, pixels.data(),
                                   static_cast<unsigned long>(pixels.size()))
            .bad())
      throw IoError("write_dicom_series: cannot set pixel data");
    char name[32];
    std::snprintf(name, sizeof name, "IM%05lld.dcm",
                  static_cast<long long>(numbers[static_cast<size_t>(k)]));
    const fs::path file = tmp / name;
    const OFCondition status =
        ff.saveFile(file.c_str(), EXS_LittleEndianExplicit, EET_ExplicitLength, EGL_withoutGL);
    if (status.bad()) throw IoError("cannot write " + file.string() + ": " + status.text());
  }
}

void write_series(const Volume& v, const fs::path& dir, const DicomWriteOptions& o) {
  ensure_dcmtk_ready();
  const VolumeGeometry& g = v.geometry();
  if (v.voxels().empty()) throw InvalidInputError("write_dicom_series: the volume is empty");
  if (g.dims[0] > 65535 || g.dims[1] > 65535)
    throw InvalidInputError("write_dicom_series: slices of " + std::to_string(g.dims[0]) + "x" +
                            std::to_string(g.dims[1]) + " exceed DICOM's 65535 rows/columns");
  check_target(dir);
  const SeriesAttributes series = resolve_series(v.metadata());
  const int32_t offset = checked_offset(v, o);
  std::error_code ec;
  if (dir.has_parent_path()) fs::create_directories(dir.parent_path(), ec);
  const fs::path tmp = temporary_sibling(dir);
  if (!fs::create_directory(tmp, ec) || ec)
    throw IoError("cannot create " + tmp.string() + ": " + (ec ? ec.message() : "already exists"));
  try {
    write_slices(v, series, offset, tmp, o);
    flush_directory(tmp);
    publish_directory(tmp, dir);
  } catch (...) {
    fs::remove_all(tmp, ec);
    throw;
  }
}

}  // namespace

Volume read_dicom_series(const fs::path& dir, const VolumeLimits& limits) {
  return with_translated_errors("reading DICOM series " + dir.string(),
                                [&] { return read_series(dir, limits); });
}

void write_dicom_series(const Volume& volume, const fs::path& dir,
                        const DicomWriteOptions& options) {
  with_translated_errors("writing DICOM series " + dir.string(),
                         [&] { write_series(volume, dir, options); });
}

}  // namespace colonflat
