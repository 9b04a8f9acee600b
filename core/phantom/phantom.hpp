#pragma once
// A synthetic CT colonography study with known ground truth: the product's demo study
// and the test suite's reference. Deterministic for a given seed and options.
#include <cstdint>
#include <filesystem>

#include "core/common/progress.hpp"
#include "core/io/volume.hpp"
#include "core/phantom/phantom_truth.hpp"
#include "core/phantom/position_change.hpp"

namespace colonflat::phantom {

enum class PhantomSize {
  kSmall,    ///< 256×256×230 at 1.4×1.4×2.0 mm: generates in seconds, for tests
  kClinical  ///< 512×512×460 at 0.7×0.7×1.0 mm: the size of a real study, for benchmarks
};

/// Parses "small" or "clinical". Throws InvalidInputError otherwise.
PhantomSize parse_phantom_size(const std::string& name);
std::string to_string(PhantomSize size);

struct PhantomOptions {
  PhantomSize size = PhantomSize::kSmall;
  uint32_t seed = 1;
  int strands = 4;         ///< tissue strands across the lumen, each one handle (0..16)
  bool collapsed = false;  ///< cut a collapsed gap into the sigmoid: two colon segments
  double noise_hu = 20.0;  ///< standard deviation of the added Gaussian noise
  /// The scan of the patient: supine, or prone (the same colon moved; position_change.hpp).
  PatientPosition position = PatientPosition::kSupine;
};

struct Phantom {
  Volume ct;           ///< HU, blurred and noisy, clipped to [-1024, 3071]
  Volume labels;       ///< tissue class per voxel (phantom::Label), before blur and noise
  PhantomTruth truth;  ///< everything in LPS mm
};

/// The voxel grid of a phantom of this size (axial slices, identity direction, LPS).
VolumeGeometry phantom_geometry(PhantomSize size);

/// Builds the phantom. Throws InvalidInputError for options out of range.
Phantom generate_phantom(const PhantomOptions& options, const ProgressFn& progress = {});

/// Writes DIR/ct.nii.gz, DIR/labels.nii.gz, DIR/dicom/ (unsigned pixels, RescaleIntercept −1024,
/// file names not in slice order) and DIR/truth.json. Each file is written atomically.
void write_phantom(const Phantom& phantom, const std::filesystem::path& dir,
                   const ProgressFn& progress = {});

}  // namespace colonflat::phantom
