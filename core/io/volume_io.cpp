#include "core/io/volume_io.hpp"

#include "core/common/errors.hpp"
#include "core/io/dicom.hpp"
#include "core/io/metaimage.hpp"
#include "core/io/nifti.hpp"

namespace colonflat {
namespace fs = std::filesystem;

namespace {
bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}
}  // namespace

VolumeFormat detect_volume_format(const fs::path& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InvalidInputError(path.string() + ": no such file or directory");
  if (fs::is_directory(path, ec)) return VolumeFormat::kDicomSeries;
  std::string name = path.filename().string();
  for (char& c : name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (ends_with(name, ".nii") || ends_with(name, ".nii.gz")) return VolumeFormat::kNifti;
  if (ends_with(name, ".mhd") || ends_with(name, ".mha")) return VolumeFormat::kMetaImage;
  throw InvalidInputError(
      path.string() +
      ": unknown volume format (expected .nii, .nii.gz, .mhd, .mha or a DICOM directory)");
}

std::string to_string(VolumeFormat format) {
  switch (format) {
    case VolumeFormat::kNifti:
      return "nifti";
    case VolumeFormat::kMetaImage:
      return "metaimage";
    case VolumeFormat::kDicomSeries:
      return "dicom";
  }
  return "unknown";
}

Volume read_volume(const fs::path& path, const VolumeLimits& limits) {
  switch (detect_volume_format(path)) {
    case VolumeFormat::kNifti:
      return read_nifti(path, limits);
    case VolumeFormat::kMetaImage:
      return read_metaimage(path, limits);
    case VolumeFormat::kDicomSeries:
      return read_dicom_series(path, limits);
  }
  throw InvalidInputError(path.string() + ": unsupported format");
}

}  // namespace colonflat
