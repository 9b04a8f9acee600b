#pragma once
// A DICOMweb client (PS3.18) for the PACS endpoints configured with `colonflat serve --dicomweb
// NAME=URL`: WADO-RS to retrieve a series, STOW-RS to store our results, QIDO-RS to search.
// HTTP plumbing only: what the instances contain is core/io's business. Credentials come from
// the server's configuration only and never appear in a message.
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "core/common/errors.hpp"

namespace colonflat::server {

struct DicomWebEndpoint {
  std::string name;            ///< how requests refer to it
  std::string origin;          ///< scheme://host[:port]
  std::string root;            ///< the DICOMweb root path without a trailing slash, e.g. /dicom-web
  std::string user, password;  ///< HTTP basic authentication when user is not empty
  /// origin + root: what messages show (never credentials).
  [[nodiscard]] std::string url() const { return origin + root; }
};

/// Parses `NAME=URL` (NAME: 1-64 of [A-Za-z0-9_.-]; URL: http:// or https://host[:port][/path]).
/// A URL with credentials (user:password@) is refused so that they never sit on a command line
/// or in a message: they go in `--dicomweb-auth`. Throws InvalidInputError naming the problem.
DicomWebEndpoint parse_dicomweb_endpoint(const std::string& spec);

/// Applies `NAME=user:password` to the endpoint of that name in `endpoints`. Throws
/// InvalidInputError if the form is wrong or no endpoint has that name (the password is never
/// part of the message).
void apply_dicomweb_auth(std::vector<DicomWebEndpoint>& endpoints, const std::string& spec);

/// A PACS request that failed: `status` is the PACS's HTTP status, 0 if it could not be reached
/// or answered with something that is not DICOMweb.
class DicomWebError : public Error {
 public:
  DicomWebError(int status, const std::string& what) : Error(what), status_(status) {}
  [[nodiscard]] int status() const { return status_; }

 private:
  int status_;
};

/// Called with the bytes received so far (every few MiB); what it throws aborts the transfer and
/// leaves retrieve_series.
using TransferProgress = std::function<void(size_t bytes)>;

class DicomWebClient {
 public:
  explicit DicomWebClient(DicomWebEndpoint endpoint) : endpoint_(std::move(endpoint)) {}

  /// WADO-RS `GET {root}/studies/{study}/series/{series}` as multipart/related application/dicom,
  /// each instance written to `dir` (created) as 000001.dcm, 000002.dcm, … Returns the number of
  /// instances. Throws InvalidInputError for malformed UIDs, DicomWebError when the PACS cannot be
  /// reached, answers an error status (404: no such series) or an unparsable body, or has no
  /// instance for the series; IoError if a file cannot be written.
  size_t retrieve_series(const std::string& study, const std::string& series,
                         const std::filesystem::path& dir, const TransferProgress& progress = {});

  /// STOW-RS `POST {root}/studies` of the DICOM files; returns the PACS's reply (DICOM JSON with
  /// 00081199 ReferencedSOPSequence and 00081198 FailedSOPSequence). Throws DicomWebError for an
  /// unreachable PACS or a status other than 200 and 202 (202: some instances failed, see the
  /// reply), IoError if a file cannot be read.
  nlohmann::json store(const std::vector<std::filesystem::path>& files);

  /// QIDO-RS `GET {root}/series?…` with `query` (name, value) pairs, values URL-encoded here.
  /// Returns the DICOM JSON array (empty for 204). Throws DicomWebError.
  nlohmann::json search_series(const std::vector<std::pair<std::string, std::string>>& query);

  [[nodiscard]] const DicomWebEndpoint& endpoint() const { return endpoint_; }

 private:
  [[nodiscard]] std::string where() const;

  DicomWebEndpoint endpoint_;
};

}  // namespace colonflat::server
