#include "server/http/problem.hpp"

#include <iostream>
#include <nlohmann/json.hpp>

#include "core/common/errors.hpp"
#include "server/dicomweb/dicomweb_client.hpp"
#include "server/http/iiif.hpp"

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

void send_problem(httplib::Response& res, int status, const std::string& detail) {
  res.status = status;
  const nlohmann::json body = {
      {"type", "about:blank"}, {"title", title(status)}, {"status", status}, {"detail", detail}};
  res.set_content(body.dump(), "application/problem+json");
}

void send_problem_for(httplib::Response& res, std::exception_ptr error) {
  try {
    std::rethrow_exception(error);
  } catch (const HttpError& e) {
    send_problem(res, e.status(), e.what());
    if (e.retry_after_s() > 0) res.set_header("Retry-After", std::to_string(e.retry_after_s()));
  } catch (const IiifError& e) {
    send_problem(res, e.status(), e.what());
  } catch (const DicomWebError& e) {
    // The PACS failed, not the client: 502, with the PACS's own status (null if unreachable).
    send_problem(res, 502, e.what());
    nlohmann::json body = nlohmann::json::parse(res.body);
    body["pacs_status"] = e.status() > 0 ? nlohmann::json(e.status()) : nlohmann::json();
    res.set_content(body.dump(), "application/problem+json");
  } catch (const InvalidInputError& e) {
    send_problem(res, 400, e.what());
  } catch (const TopologyError& e) {
    send_problem(res, 422, e.what());
  } catch (const SolverError& e) {
    send_problem(res, 422, e.what());
  } catch (const std::bad_alloc&) {
    send_problem(res, 503, "out of memory; try a smaller request");
  } catch (const std::exception& e) {
    std::cerr << "colonflat serve: internal error: " << e.what() << "\n";
    send_problem(res, 500, "internal error");
  }
}

}  // namespace colonflat::server
