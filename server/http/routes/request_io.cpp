#include "server/http/routes/request_io.hpp"

#include <cmath>

#include "core/common/errors.hpp"

namespace colonflat::server {
using nlohmann::json;

double number_param(const httplib::Request& req, const char* name) {
  if (!req.has_param(name))
    throw InvalidInputError(std::string("missing query parameter '") + name + "'");
  const std::string text = req.get_param_value(name);
  size_t used = 0;
  double v = 0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || !std::isfinite(v))
    throw InvalidInputError(std::string("query parameter '") + name + "' is not a number: '" +
                            text + "'");
  return v;
}

int integer_param(const httplib::Request& req, const char* name, int min, int max) {
  const double v = number_param(req, name);
  if (v != std::floor(v) || v < min || v > max)
    throw InvalidInputError(std::string("query parameter '") + name + "' must be a whole number " +
                            std::to_string(min) + " … " + std::to_string(max) + ", not '" +
                            req.get_param_value(name) + "'");
  return int(v);
}

std::string text_param(const httplib::Request& req, const char* name) {
  if (!req.has_param(name) || req.get_param_value(name).empty())
    throw InvalidInputError(std::string("missing query parameter '") + name + "'");
  return req.get_param_value(name);
}

double number_param_or(const httplib::Request& req, const char* name, double fallback) {
  return req.has_param(name) ? number_param(req, name) : fallback;
}

std::string text_param_or(const httplib::Request& req, const char* name,
                          const std::string& fallback) {
  return req.has_param(name) ? req.get_param_value(name) : fallback;
}

json request_json(const httplib::Request& req) {
  json in = json::parse(req.body, nullptr, false);
  if (in.is_discarded()) throw InvalidInputError("the body is not JSON");
  return in;
}

void send_json(httplib::Response& res, const json& body, int status) {
  res.status = status;
  res.set_content(body.dump(), "application/json");
}

void send_image(httplib::Response& res, const render::RgbaImage& image,
                render::ImageFormat format) {
  const std::vector<uint8_t> bytes = render::encode_image(image, format);
  res.set_content(std::string(bytes.begin(), bytes.end()), render::mime_type(format));
}

std::string public_origin(const httplib::Request& req, bool tls) {
  std::string scheme = req.get_header_value("X-Forwarded-Proto");
  if (scheme != "https" && scheme != "http") scheme = tls ? "https" : "http";
  return scheme + "://" + req.get_header_value("Host");
}

void send_event_stream(httplib::Response& res, std::function<json()> record,
                       std::function<bool(const json&)> finished, std::function<uint64_t()> version,
                       std::function<void(uint64_t since)> wait) {
  res.set_header("Cache-Control", "no-cache");
  res.set_chunked_content_provider(
      "text/event-stream",
      [record = std::move(record), finished = std::move(finished), version = std::move(version),
       wait = std::move(wait), seen = std::string()](size_t, httplib::DataSink& sink) mutable {
        const uint64_t before = version();  // read before the record: no change is missed
        const json r = record();
        if (r.is_null()) return false;
        const std::string data = r.dump();
        if (data != seen) {
          const std::string event =
              "event: " + r["status"].get<std::string>() + "\ndata: " + data + "\n\n";
          if (!sink.write(event.data(), event.size())) return false;
          seen = data;
        }
        if (finished(r)) {
          sink.done();
          return true;
        }
        wait(before);
        return true;
      });
}

}  // namespace colonflat::server
