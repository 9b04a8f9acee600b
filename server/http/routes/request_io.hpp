#pragma once
// Reading requests and writing responses, shared by the route files.
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>

#include "core/render/image_encoding.hpp"

// After every Eigen header: httplib.h brings <resolv.h>, whose _res macro breaks Eigen.
#include <httplib.h>

namespace colonflat::server {

/// The query parameter `name` as a finite number; InvalidInputError when missing or malformed.
double number_param(const httplib::Request& req, const char* name);
/// The query parameter `name` as a whole number in [min, max]; InvalidInputError when missing,
/// malformed or out of range.
int integer_param(const httplib::Request& req, const char* name, int min, int max);
/// The query parameter `name`; InvalidInputError when missing or empty.
std::string text_param(const httplib::Request& req, const char* name);
/// number_param, or `fallback` when the parameter is absent.
double number_param_or(const httplib::Request& req, const char* name, double fallback);
/// The query parameter `name`, or `fallback` when absent.
std::string text_param_or(const httplib::Request& req, const char* name,
                          const std::string& fallback);
/// The body as JSON; InvalidInputError when it is not.
nlohmann::json request_json(const httplib::Request& req);

void send_json(httplib::Response& res, const nlohmann::json& body, int status = 200);
void send_image(httplib::Response& res, const render::RgbaImage& image, render::ImageFormat format);
/// The scheme and host a client reached us by (a TLS proxy says so in X-Forwarded-Proto);
/// `tls`: whether this server speaks HTTPS itself.
std::string public_origin(const httplib::Request& req, bool tls);
/// A text/event-stream of `record()` (a JSON document with a "status", null once gone): an event
/// named after the status whenever the document changes, until `finished(document)`; between
/// reads it waits with `wait(v)` until the change counter `version()` passes v (or a timeout).
void send_event_stream(httplib::Response& res, std::function<nlohmann::json()> record,
                       std::function<bool(const nlohmann::json&)> finished,
                       std::function<uint64_t()> version, std::function<void(uint64_t since)> wait);

}  // namespace colonflat::server
