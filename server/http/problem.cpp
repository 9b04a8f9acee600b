#include "server/http/problem.hpp"

#include <iostream>
#include <nlohmann/json.hpp>

#include "core/common/errors.hpp"
#include "server/dicomweb/dicomweb_client.hpp"
#include "server/http/iiif.hpp"

// After every Eigen header: httplib.h brings <resolv.h>, whose _res macro breaks Eigen.
#include <httplib.h>

namespace colonflat::server {

namespace {

const char* title(int status) {
  switch (status) {
    case 400:
      return "Bad Request";
    case 401:
      return "Unauthorized";
    case 403:
      return "Forbidden";
    case 404:
      return "Not Found";
    case 405:
      return "Method Not Allowed";
    case 409:
      return "Conflict";
    case 413:
      return "Content Too Large";
    case 422:
      return "Unprocessable Content";
    case 501:
      return "Not Implemented";
    case 502:
      return "Bad Gateway";
    case 503:
      return "Service Unavailable";
    default:
      return status >= 500 ? "Internal Server Error" : "Error";
  }
}

}  // namespace

nlohmann::json problem_json(int status, const std::string& detail) {
  return {
      {"type", "about:blank"}, {"title", title(status)}, {"status", status}, {"detail", detail}};
}

void send_problem(httplib::Response& res, int status, const std::string& detail) {
  res.status = status;
  res.set_content(problem_json(status, detail).dump(), "application/problem+json");
}

Problem problem_for(std::exception_ptr error) {
  try {
    std::rethrow_exception(error);
  } catch (const HttpError& e) {
    return {problem_json(e.status(), e.what()), e.retry_after_s()};
  } catch (const IiifError& e) {
    return {problem_json(e.status(), e.what())};
  } catch (const DicomWebError& e) {
    // The PACS failed, not the client: 502, with the PACS's own status (null if unreachable).
    nlohmann::json body = problem_json(502, e.what());
    body["pacs_status"] = e.status() > 0 ? nlohmann::json(e.status()) : nlohmann::json();
    return {body};
  } catch (const InvalidInputError& e) {
    return {problem_json(400, e.what())};
  } catch (const TopologyError& e) {
    return {problem_json(422, e.what())};
  } catch (const SolverError& e) {
    return {problem_json(422, e.what())};
  } catch (const std::bad_alloc&) {
    return {problem_json(503, "out of memory; try a smaller request")};
  } catch (const std::exception& e) {
    std::cerr << "colonflat serve: internal error: " << e.what() << "\n";
    return {problem_json(500, "internal error")};
  }
}

void send_problem_for(httplib::Response& res, std::exception_ptr error) {
  const Problem p = problem_for(error);
  res.status = p.body["status"].get<int>();
  res.set_content(p.body.dump(), "application/problem+json");
  if (p.retry_after_s > 0) res.set_header("Retry-After", std::to_string(p.retry_after_s));
}

}  // namespace colonflat::server
