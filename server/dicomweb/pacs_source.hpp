#pragma once
// A study whose input is a series on a PACS: the request's source, kept as input/source.json so
// that a job re-run after a restart retrieves it again, and the job's "retrieving" stage.
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "core/common/progress.hpp"
#include "server/dicomweb/dicomweb_client.hpp"

namespace colonflat::server {

struct DicomWebSource {
  std::string server;         ///< the configured endpoint's name
  std::string study, series;  ///< StudyInstanceUID, SeriesInstanceUID
};

/// The request's `{"server": NAME, "study": UID, "series": UID}`. Throws InvalidInputError if a
/// field is missing or not a string, a UID is malformed, or no endpoint has that name.
DicomWebSource parse_dicomweb_source(const nlohmann::json& request,
                                     const std::map<std::string, DicomWebEndpoint>& endpoints);

/// A study on a PACS whose every CT series is imported (an exam's supine, prone, decubitus).
struct DicomWebStudy {
  std::string server;  ///< the configured endpoint's name
  std::string study;   ///< StudyInstanceUID
};

/// The request's `{"server": NAME, "study": UID}`. Throws InvalidInputError as
/// parse_dicomweb_source does.
DicomWebStudy parse_dicomweb_study(const nlohmann::json& request,
                                   const std::map<std::string, DicomWebEndpoint>& endpoints);

/// input_dir/source.json: written before the job is queued; read by the job.
void write_dicomweb_source(const std::filesystem::path& input_dir, const DicomWebSource& source);
/// Nothing if the study's input did not come from a PACS. Throws IoError if it is unreadable.
std::optional<DicomWebSource> read_dicomweb_source(const std::filesystem::path& input_dir);

/// The name under input_dir that the retrieved series is published as (what the precompute reads).
inline const char* kDicomWebInputName = "dicom";

/// Retrieves the series by WADO-RS into input_dir/dicom (complete or not at all: staged in a
/// sibling and renamed), then checks it is a readable, complete CT series with
/// read_dicom_series. Already retrieved (input_dir/dicom exists): nothing to do. Reports stage
/// "retrieving" through `progress`. Throws DicomWebError (PACS unreachable, HTTP errors, 404 for
/// an unknown series), InvalidInputError naming the series and the reader's reason (not CT,
/// missing slices, …), IoError.
void retrieve_dicomweb_source(const DicomWebEndpoint& endpoint, const DicomWebSource& source,
                              const std::filesystem::path& input_dir, const ProgressFn& progress);

}  // namespace colonflat::server
