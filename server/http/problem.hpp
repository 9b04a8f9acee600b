#pragma once
// Errors as RFC 9457 problem details (application/problem+json): the HTTP status says what kind,
// `detail` says what, where and why. core/ throws its typed errors; the service adds its own.
#include <exception>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>

namespace httplib {
struct Response;
}  // namespace httplib

namespace colonflat::server {

/// An error the service raises itself, with its HTTP status.
class HttpError : public std::runtime_error {
 public:
  HttpError(int status, const std::string& detail, int retry_after_s = 0)
      : std::runtime_error(detail), status_(status), retry_after_s_(retry_after_s) {}
  [[nodiscard]] int status() const { return status_; }
  /// Sent as Retry-After (seconds) when > 0.
  [[nodiscard]] int retry_after_s() const { return retry_after_s_; }

 private:
  int status_, retry_after_s_;
};

struct NotFound : HttpError {
  explicit NotFound(const std::string& d) : HttpError(404, d) {}
};
struct Conflict : HttpError {
  explicit Conflict(const std::string& d) : HttpError(409, d) {}
};
struct Forbidden : HttpError {
  explicit Forbidden(const std::string& d) : HttpError(403, d) {}
};
/// 503 with Retry-After: the service is busy, the same request may succeed shortly.
struct Overloaded : HttpError {
  Overloaded(const std::string& d, int retry_after_s) : HttpError(503, d, retry_after_s) {}
};

/// The problem document: type, title, status, detail.
nlohmann::json problem_json(int status, const std::string& detail);
/// Writes the problem for status and detail.
void send_problem(httplib::Response& res, int status, const std::string& detail);

struct Problem {
  nlohmann::json body;  ///< type, title, status, detail (and pacs_status for a PACS's failure)
  int retry_after_s = 0;
};

/// The problem for an exception: HttpError (with its Retry-After) and IiifError their status,
/// DicomWebError 502 with `pacs_status` (the PACS's HTTP status, null if unreachable),
/// InvalidInputError 400, TopologyError and SolverError 422, std::bad_alloc 503, IoError and
/// anything else 500 (the detail of an unexpected exception is logged, not sent).
Problem problem_for(std::exception_ptr error);
/// Sends problem_for(error), with its status and Retry-After.
void send_problem_for(httplib::Response& res, std::exception_ptr error);

}  // namespace colonflat::server
