#include "server/dicomweb/pacs_source.hpp"

#include "core/common/atomic_file.hpp"
#include "core/common/errors.hpp"
#include "core/io/dicom.hpp"

namespace colonflat::server {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr const char* kSourceFile = "source.json";

std::string required_string(const json& request, const char* key) {
  if (!request.contains(key) || !request[key].is_string())
    throw InvalidInputError(std::string("source.dicomweb needs a string '") + key + "'");
  return request[key].get<std::string>();
}

std::string required_uid(const json& request, const char* key) {
  std::string uid = required_string(request, key);
  if (!valid_dicom_uid(uid))
    throw InvalidInputError(std::string("source.dicomweb.") + key + " '" + uid.substr(0, 80) +
                            "' is not a valid DICOM UID");
  return uid;
}

}  // namespace

DicomWebStudy parse_dicomweb_study(const json& request,
                                   const std::map<std::string, DicomWebEndpoint>& endpoints) {
  if (!request.is_object())
    throw InvalidInputError("source.dicomweb must be {\"server\", \"study\"[, \"series\"]}");
  DicomWebStudy s{required_string(request, "server"), required_uid(request, "study")};
  if (!endpoints.count(s.server))
    throw InvalidInputError("no DICOMweb server '" + s.server.substr(0, 80) +
                            "' is configured (colonflat serve --dicomweb NAME=URL)");
  return s;
}

DicomWebSource parse_dicomweb_source(const json& request,
                                     const std::map<std::string, DicomWebEndpoint>& endpoints) {
  const DicomWebStudy study = parse_dicomweb_study(request, endpoints);
  return {study.server, study.study, required_uid(request, "series")};
}

void write_dicomweb_source(const fs::path& input_dir, const DicomWebSource& source) {
  const json j = {
      {"dicomweb",
       {{"server", source.server}, {"study", source.study}, {"series", source.series}}}};
  write_file_atomically(input_dir / kSourceFile, j.dump(2));
}

std::optional<DicomWebSource> read_dicomweb_source(const fs::path& input_dir) {
  std::error_code ec;
  if (!fs::exists(input_dir / kSourceFile, ec)) return std::nullopt;
  const json j = json::parse(read_file_bytes(input_dir / kSourceFile), nullptr, false);
  if (j.is_discarded() || !j.contains("dicomweb") || !j["dicomweb"].is_object())
    throw IoError((input_dir / kSourceFile).string() + ": not a DICOMweb source");
  const json& d = j["dicomweb"];
  return DicomWebSource{d.value("server", ""), d.value("study", ""), d.value("series", "")};
}

void retrieve_dicomweb_source(const DicomWebEndpoint& endpoint, const DicomWebSource& source,
                              const fs::path& input_dir, const ProgressFn& progress) {
  const fs::path target = input_dir / kDicomWebInputName;
  std::error_code ec;
  if (fs::exists(target, ec)) return;  // retrieved by an earlier attempt
  report_progress(progress, "retrieving", 0);
  const fs::path staging = temporary_sibling(target);
  try {
    DicomWebClient client(endpoint);
    const size_t count = client.retrieve_series(source.study, source.series, staging, [&](size_t) {
      report_progress(progress, "retrieving", 0.5);
    });
    report_progress(progress, "retrieving", 0.9);
    try {
      (void)read_dicom_series(staging);  // not CT, missing slices, …: the reader says which
    } catch (const InvalidInputError& e) {
      throw InvalidInputError("series " + source.series + " from PACS '" + endpoint.name + "' (" +
                              std::to_string(count) + " instances) is not usable: " + e.what());
    }
    fs::rename(staging, target);
  } catch (...) {
    fs::remove_all(staging, ec);
    throw;
  }
  report_progress(progress, "retrieving", 1);
}

}  // namespace colonflat::server
