// Writes seed corpora for the libFuzzer targets with the library's writers:
//   fuzz_seeds nifti DIR       a few .nii and .nii.gz files
//   fuzz_seeds metaimage DIR   .mha (plain, compressed) and a .mhd header naming data.raw
#include <cstdio>
#include <filesystem>
#include <string>

#include "core/common/atomic_file.hpp"
#include "core/io/metaimage.hpp"
#include "core/io/nifti.hpp"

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

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s nifti|metaimage DIR\n", argv[0]);
    return 2;
  }
  const std::string kind = argv[1];
  const fs::path dir = argv[2];
  fs::create_directories(dir);
  if (kind == "nifti") {
    write_nifti_seeds(dir);
  } else if (kind == "metaimage") {
    write_metaimage_seeds(dir);
  } else {
    std::fprintf(stderr, "unknown corpus '%s'\n", kind.c_str());
    return 2;
  }
  return 0;
}
