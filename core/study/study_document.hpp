#pragma once
// study.json as a typed document: read and validated once (read_study_document), written whole
// and atomically (write_study_document). Everything else in core reads and writes study.json
// through this type; nlohmann::json appears only at this edge (to_json), for the service's API.
//
// On disk: a JSON object tagged "format": "colonflat-study/<N>" and "schema_version": <N>, N the
// schema it was written in. Files of schema 1 written before the explicit "schema_version"
// field existed carry only the tag and read as schema 1. A reader refuses a schema newer than
// the one it knows, and ignores keys it does not model (a later writer may add fields to a
// schema; a change an older reader cannot ignore bumps the schema). The top-level summaries
// (colon_length_mm, rectangle, distortion, rectangle_segment_id, genus_before, genus_after,
// handles, vertices, faces) are derived from the segments when written and not read back.
#include <cstddef>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "core/conformal/conformal_map.hpp"
#include "core/coverage/flythrough_visibility.hpp"
#include "core/io/volume.hpp"
#include "core/io/volume_io.hpp"
#include "core/topology/handles.hpp"

namespace colonflat {

/// The newest study.json schema this build reads, and the one it writes.
inline constexpr int kStudySchemaVersion = 1;
/// The format tag's prefix; the schema number follows it ("colonflat-study/1").
inline constexpr const char* kStudyFormatPrefix = "colonflat-study/";
/// The coordinate frame every position in a study is in (study.json's "frame").
inline constexpr const char* kStudyFrame = "DICOM patient coordinates (LPS), mm";

/// A study made from a CT (run_precompute). Patient name and ID are never stored: the study
/// directory is served and logged; the UIDs link the study back to PACS.
struct StudyCtInput {
  VolumeFormat format = VolumeFormat::kNifti;  ///< "nifti", "metaimage" or "dicom" on disk
  VolumeGeometry volume;
  std::string modality = "CT";
  std::string study_description, series_description;
  std::string study_instance_uid, series_instance_uid, frame_of_reference_uid;
  /// DICOM PatientPosition (0018,5100), "HFS", "HFP", …: which scan of an exam this series is;
  /// "" when unknown (a NIfTI input, or a file written before the field existed): then the
  /// key is absent from study.json.
  std::string patient_position;
};

/// The posture a DICOM PatientPosition names, for readers: "supine" (HFS, FFS), "prone" (HFP,
/// FFP), "decubitus left" (HFDL, FFDL), "decubitus right" (HFDR, FFDR); "" for "" or any other
/// code (head or feet first does not change which wall is dependent, so it is not named).
[[nodiscard]] std::string patient_position_name(const std::string& dicom_position);

/// A study made from a lumen mesh of another tool (run_flatten_mesh): no CT. "format": "mesh".
struct StudyMeshInput {
  std::string file;                ///< the mesh's file name, without its directory
  size_t vertices = 0, faces = 0;  ///< of the mesh as read
};

/// Where the study came from: study.json's "input".
using StudyInput = std::variant<StudyCtInput, StudyMeshInput>;

/// The conformal map of a flattened segment (rectangle, distortion, conformal,
/// conformal_timings_s in the segment's record).
struct StudySegmentMap {
  double width_mm = 0, height_mm = 0;  ///< the rectangle (mm): u ∈ [0, W], v ∈ [0, H]
  DistortionReport distortion;
  ConformalStats conformal;                  ///< what the stage repaired, the factorization
  size_t flat_vertices = 0, flat_faces = 0;  ///< of flat-<id>.ply ("conformal" on disk)
  std::map<std::string, double> timings_s;   ///< per step of the map ("conformal_timings_s")
  /// What a virtual fly-through shows of the segment's wall ("flythrough"); absent in studies
  /// made before it was computed.
  std::optional<coverage::FlythroughCoverage> flythrough;
};

/// One colon segment of the study, flattened or only reported.
struct StudySegmentRecord {
  int id = 0;            ///< label in lumen.nii.gz
  double length_mm = 0;  ///< centerline length
  double volume_mm3 = 0;
  int genus_before = 0, genus_after = 0;
  std::vector<RemovedHandle> handles;
  size_t vertices = 0, faces = 0;  ///< of the denoised closed surface
  /// File names in the study directory ("annulus-<id>.ply", "flat-<id>.ply"); empty when the
  /// segment was not flattened.
  std::string annulus_file, flat_file;
  std::optional<StudySegmentMap> map;  ///< set exactly when the segment was flattened

  [[nodiscard]] bool flattened() const { return map.has_value(); }
};

/// The whole of study.json.
struct StudyDocument {
  /// The schema the document was read in (read_study_document), kStudySchemaVersion for one
  /// made in memory. to_json always writes kStudySchemaVersion's layout.
  int schema_version = kStudySchemaVersion;
  StudyInput input;
  /// Flattened segments rectum → cecum, then those only reported.
  std::vector<StudySegmentRecord> segments;
  std::map<std::string, double> timings_s;  ///< per stage (read, segmentation, …, write)
  std::vector<std::string> warnings;

  /// The CT input, or nullptr for a study made from a mesh.
  [[nodiscard]] const StudyCtInput* ct_input() const;
  /// The DICOM StudyInstanceUID of the source CT; "" for a mesh or a CT without one.
  [[nodiscard]] std::string study_instance_uid() const;
  /// The rectum-side flattened segment (the map of "rectangle" and "distortion" on disk), or
  /// nullptr if none is flattened.
  [[nodiscard]] const StudySegmentRecord* first_flattened() const;
  /// Segment `id`. Throws InvalidInputError if the study has none.
  [[nodiscard]] const StudySegmentRecord& segment(int id) const;
  /// Sum of the flattened segments' lengths (mm).
  [[nodiscard]] double colon_length_mm() const;
  /// Totals over every segment.
  [[nodiscard]] int genus_before() const;
  [[nodiscard]] int genus_after() const;
  [[nodiscard]] size_t vertices() const;
  [[nodiscard]] size_t faces() const;
  /// Every segment's removed handles, in segment order.
  [[nodiscard]] std::vector<RemovedHandle> handles() const;
};

/// Reads and validates `study_json` (a study directory's study.json) once. Unknown keys are
/// ignored; numbers written as null (JSON has no NaN) read as NaN. Throws InvalidInputError,
/// naming the file, when
///   - it does not exist ("not a colonflat study");
///   - it is not JSON (with the parser's line and column);
///   - it is JSON but not a study: not an object, no "format" tag or another one (the message
///     says what was found and that "colonflat-study/1" is expected);
///   - it was written in a newer schema ("written by a newer colonflat: schema N, this build
///     reads up to M"), or its tag and "schema_version" disagree;
///   - a required field is missing or of the wrong type, or a value is out of range (the
///     message names the JSON path, e.g. segments[1].rectangle.width).
/// Throws IoError if the file exists but cannot be read.
[[nodiscard]] StudyDocument read_study_document(const std::filesystem::path& study_json);

/// The document as study.json holds it, schema kStudySchemaVersion, summaries included.
/// Lossless for every field StudyDocument models: read_study_document of its dump gives `doc`
/// back (with schema_version kStudySchemaVersion).
[[nodiscard]] nlohmann::json to_json(const StudyDocument& doc);

/// Writes to_json(doc) to `path` atomically (temp + fsync + rename). Throws IoError.
void write_study_document(const std::filesystem::path& path, const StudyDocument& doc);

}  // namespace colonflat
