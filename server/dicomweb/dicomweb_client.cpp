#include "server/dicomweb/dicomweb_client.hpp"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <exception>
#include <fstream>

#include "core/common/atomic_file.hpp"
#include "core/io/dicom.hpp"
#include "server/dicomweb/multipart.hpp"

// After every Eigen header: httplib.h brings <resolv.h>, whose _res macro breaks Eigen.
#include <httplib.h>

namespace colonflat::server {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// A whole series in memory: bounded so that a runaway PACS answer cannot exhaust it.
constexpr size_t kMaxSeriesBytes = size_t(4) << 30;
constexpr size_t kProgressBytes = size_t(8) << 20;  // each report is a durable store write
constexpr const char* kDicomType = "application/dicom";

bool valid_name(const std::string& name) {
  return !name.empty() && name.size() <= 64 &&
         std::all_of(name.begin(), name.end(), [](unsigned char c) {
           return std::isalnum(c) || c == '_' || c == '-' || c == '.';
         });
}

std::string url_encode(const std::string& text) {
  std::string out;
  for (unsigned char c : text) {
    if (std::isalnum(c) || c == '-' || c == '_' || c == '.' || c == '~') {
      out += char(c);
    } else {
      char buf[4];
      std::snprintf(buf, sizeof buf, "%%%02X", c);
      out += buf;
    }
  }
  return out;
}

httplib::Client connect(const DicomWebEndpoint& e) {
  httplib::Client c(e.origin);
  c.set_connection_timeout(5, 0);
  c.set_read_timeout(300, 0);  // a PACS may take minutes to assemble a large series
  c.set_write_timeout(300, 0);
  if (!e.user.empty()) c.set_basic_auth(e.user, e.password);
  return c;
}

void check_uid(const std::string& uid, const char* what) {
  if (!valid_dicom_uid(uid))
    throw InvalidInputError(std::string(what) + " '" + uid.substr(0, 80) +
                            "' is not a valid DICOM UID");
}

// The PACS's own explanation, shortened: it goes into a study's error and a problem's detail.
std::string reply_excerpt(const std::string& body) {
  std::string text = body.substr(0, 200);
  for (char& c : text)
    if (static_cast<unsigned char>(c) < 0x20) c = ' ';
  return text.empty() ? "" : ": " + text;
}

void write_instance(const fs::path& file, std::string_view bytes) {
  std::ofstream out(file, std::ios::binary);
  out.write(bytes.data(), std::streamsize(bytes.size()));
  out.close();
  if (!out) throw IoError("cannot write " + file.string());
}

}  // namespace

DicomWebEndpoint parse_dicomweb_endpoint(const std::string& spec) {
  const size_t eq = spec.find('=');
  if (eq == std::string::npos) throw InvalidInputError("--dicomweb '" + spec + "' is not NAME=URL");
  DicomWebEndpoint e;
  e.name = spec.substr(0, eq);
  const std::string url = spec.substr(eq + 1);
  if (!valid_name(e.name))
    throw InvalidInputError("--dicomweb: the name '" + e.name +
                            "' must be 1-64 letters, digits, '_', '-' or '.'");
  const size_t scheme_end = url.find("://");
  const std::string scheme = scheme_end == std::string::npos ? "" : url.substr(0, scheme_end);
  if (scheme != "http" && scheme != "https")
    throw InvalidInputError("--dicomweb " + e.name +
                            ": the URL must start with http:// or https://");
  const size_t path_start = std::min(url.find('/', scheme_end + 3), url.size());
  const std::string authority = url.substr(scheme_end + 3, path_start - scheme_end - 3);
  if (authority.find('@') != std::string::npos)
    throw InvalidInputError("--dicomweb " + e.name +
                            ": credentials do not belong in the URL; use --dicomweb-auth " +
                            e.name + "=USER:PASSWORD (or the config file)");
  if (authority.empty()) throw InvalidInputError("--dicomweb " + e.name + ": the URL has no host");
  e.origin = scheme + "://" + authority;
  e.root = url.substr(path_start);
  while (!e.root.empty() && e.root.back() == '/') e.root.pop_back();
  if (e.root.find_first_of("?# ") != std::string::npos)
    throw InvalidInputError("--dicomweb " + e.name + ": the URL must not have a query or spaces");
  return e;
}

void apply_dicomweb_auth(std::vector<DicomWebEndpoint>& endpoints, const std::string& spec) {
  const size_t eq = spec.find('='), colon = spec.find(':', eq == std::string::npos ? 0 : eq);
  if (eq == std::string::npos || colon == std::string::npos || colon == eq + 1)
    throw InvalidInputError("--dicomweb-auth must be NAME=USER:PASSWORD");
  const std::string name = spec.substr(0, eq);
  for (auto& e : endpoints)
    if (e.name == name) {
      e.user = spec.substr(eq + 1, colon - eq - 1);
      e.password = spec.substr(colon + 1);
      return;
    }
  throw InvalidInputError("--dicomweb-auth names '" + name + "', which no --dicomweb defines");
}

std::string DicomWebClient::where() const {
  return "PACS '" + endpoint_.name + "' (" + endpoint_.url() + ")";
}

size_t DicomWebClient::retrieve_series(const std::string& study, const std::string& series,
                                       const fs::path& dir, const TransferProgress& progress) {
  check_uid(study, "study");
  check_uid(series, "series");
  const std::string path = endpoint_.root + "/studies/" + study + "/series/" + series;
  const std::string what = "series " + series + " of study " + study;
  httplib::Client c = connect(endpoint_);
  std::string body, content_type;
  int status = 0;
  std::exception_ptr stopped;  // thrown by `progress`: rethrown here, not through httplib
  size_t reported = 0;
  const auto res = c.Get(
      path, {{"Accept", "multipart/related; type=\"application/dicom\""}},
      [&](const httplib::Response& r) {
        status = r.status;
        content_type = r.get_header_value("Content-Type");
        return true;
      },
      [&](const char* data, size_t length) {
        if (body.size() + length > kMaxSeriesBytes) return false;
        body.append(data, length);
        if (!progress || status != 200 || body.size() < reported + kProgressBytes) return true;
        reported = body.size();
        try {
          progress(body.size());
        } catch (...) {
          stopped = std::current_exception();
          return false;
        }
        return true;
      });
  if (stopped) std::rethrow_exception(stopped);
  if (!res && status == 0)
    throw DicomWebError(0, where() + " is unreachable (" + httplib::to_string(res.error()) + ")");
  if (status == 404) throw DicomWebError(404, where() + " has no " + what + reply_excerpt(body));
  if (status != 200)
    throw DicomWebError(status, where() + " answered HTTP " + std::to_string(status) + " for " +
                                    what + reply_excerpt(body));
  if (!res)
    throw DicomWebError(0, where() + ": the transfer of " + what + " broke off (" +
                               (body.size() >= kMaxSeriesBytes ? std::string("over 4 GiB")
                                                               : httplib::to_string(res.error())) +
                               ")");
  std::vector<MultipartPart> parts;
  try {
    parts = parse_multipart(body, multipart_boundary(content_type));
  } catch (const InvalidInputError& e) {
    throw DicomWebError(
        0, where() + ": the answer for " + what + " is not valid multipart (" + e.what() + ")");
  }
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw IoError("cannot create " + dir.string() + ": " + ec.message());
  size_t count = 0;
  for (const MultipartPart& part : parts) {
    const auto type = part.headers.find("content-type");
    if (type != part.headers.end() && type->second.rfind(kDicomType, 0) != 0) continue;
    char name[32];
    std::snprintf(name, sizeof name, "%06zu.dcm", ++count);
    write_instance(dir / name, part.body);
  }
  if (count == 0) throw DicomWebError(404, where() + " returned no DICOM instance for " + what);
  return count;
}

json DicomWebClient::store(const std::vector<fs::path>& files) {
  std::vector<std::string> contents;
  for (const auto& f : files) contents.push_back(read_file_bytes(f));
  const std::vector<std::string_view> parts(contents.begin(), contents.end());
  const std::string boundary = make_boundary();
  const std::string body = build_multipart(parts, kDicomType, boundary);
  httplib::Client c = connect(endpoint_);
  const auto res = c.Post(endpoint_.root + "/studies", {{"Accept", "application/dicom+json"}}, body,
                          "multipart/related; type=\"application/dicom\"; boundary=" + boundary);
  if (!res)
    throw DicomWebError(0, where() + " is unreachable (" + httplib::to_string(res.error()) + ")");
  if (res->status != 200 && res->status != 202)
    throw DicomWebError(res->status, where() + " refused the STOW-RS request (HTTP " +
                                         std::to_string(res->status) + ")" +
                                         reply_excerpt(res->body));
  json reply = json::parse(res->body, nullptr, false);
  if (reply.is_discarded() || !reply.is_object())
    throw DicomWebError(res->status, where() + ": the STOW-RS reply is not a DICOM JSON object");
  return reply;
}

json DicomWebClient::search_series(const std::vector<std::pair<std::string, std::string>>& query) {
  std::string path = endpoint_.root + "/series";
  char separator = '?';
  for (const auto& [name, value] : query) {
    path += separator + url_encode(name) + "=" + url_encode(value);
    separator = '&';
  }
  httplib::Client c = connect(endpoint_);
  const auto res = c.Get(path, {{"Accept", "application/dicom+json"}});
  if (!res)
    throw DicomWebError(0, where() + " is unreachable (" + httplib::to_string(res.error()) + ")");
  if (res->status == 204) return json::array();
  if (res->status != 200)
    throw DicomWebError(res->status, where() + " answered HTTP " + std::to_string(res->status) +
                                         " to the series search" + reply_excerpt(res->body));
  json reply = json::parse(res->body, nullptr, false);
  if (reply.is_discarded() || !reply.is_array())
    throw DicomWebError(0, where() + ": the QIDO-RS reply is not a DICOM JSON array");
  return reply;
}

}  // namespace colonflat::server
