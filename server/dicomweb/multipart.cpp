#include "server/dicomweb/multipart.hpp"

#include <algorithm>
#include <cctype>
#include <random>

#include "core/common/errors.hpp"

namespace colonflat::server {

namespace {

std::string lower(std::string_view text) {
  std::string out(text);
  std::transform(out.begin(), out.end(), out.begin(),
                 [](unsigned char c) { return char(std::tolower(c)); });
  return out;
}

std::string_view trim(std::string_view text) {
  while (!text.empty() && (text.front() == ' ' || text.front() == '\t')) text.remove_prefix(1);
  while (!text.empty() && (text.back() == ' ' || text.back() == '\t' || text.back() == '\r'))
    text.remove_suffix(1);
  return text;
}

// A parameter value at `pos` (just after '='): a quoted string with backslash escapes, or a
// token up to the next ';'. Advances `pos` past it.
std::string parameter_value(std::string_view text, size_t& pos) {
  while (pos < text.size() && text[pos] == ' ') ++pos;
  std::string value;
  if (pos < text.size() && text[pos] == '"') {
    for (++pos; pos < text.size() && text[pos] != '"'; ++pos) {
      if (text[pos] == '\\' && pos + 1 < text.size()) ++pos;
      value += text[pos];
    }
    if (pos >= text.size()) throw InvalidInputError("Content-Type: unterminated quoted parameter");
    ++pos;
    return value;
  }
  const size_t end = std::min(text.find(';', pos), text.size());
  value = std::string(trim(text.substr(pos, end - pos)));
  pos = end;
  return value;
}

// Position just after the line that starts at `pos` (its LF), or npos.
size_t next_line(std::string_view body, size_t pos) {
  const size_t lf = body.find('\n', pos);
  return lf == std::string_view::npos ? lf : lf + 1;
}

// The next delimiter line ("--boundary" at a line start) at or after `from`; npos if none.
size_t find_delimiter(std::string_view body, const std::string& dash_boundary, size_t from) {
  for (size_t at = body.find(dash_boundary, from); at != std::string_view::npos;
       at = body.find(dash_boundary, at + 1))
    if (at == 0 || body[at - 1] == '\n') {
      // Only "--", padding or the line end may follow: a longer boundary is another delimiter.
      const size_t after = at + dash_boundary.size();
      if (after == body.size() ||
          std::string_view("- \t\r\n").find(body[after]) != std::string_view::npos)
        return at;
    }
  return std::string_view::npos;
}

std::map<std::string, std::string> parse_headers(std::string_view block) {
  std::map<std::string, std::string> headers;
  size_t pos = 0;
  while (pos < block.size()) {
    size_t end = block.find('\n', pos);
    if (end == std::string_view::npos) end = block.size();
    const std::string_view line = trim(block.substr(pos, end - pos));
    pos = end + 1;
    const size_t colon = line.find(':');
    if (colon == std::string_view::npos) continue;  // not a header: ignored, like folded lines
    headers[lower(trim(line.substr(0, colon)))] = std::string(trim(line.substr(colon + 1)));
  }
  return headers;
}

// The end of a part's headers: the first empty line (CRLF CRLF or LF LF) at or after `from`.
// Returns the offset of the body and sets `headers_end`; npos if there is none.
size_t body_start(std::string_view body, size_t from, size_t limit, size_t& headers_end) {
  if (limit - from >= 2 && body.substr(from, 2) == "\r\n") return headers_end = from, from + 2;
  if (limit - from >= 1 && body[from] == '\n') return headers_end = from, from + 1;
  for (size_t lf = body.find('\n', from); lf != std::string_view::npos && lf < limit;
       lf = body.find('\n', lf + 1)) {
    if (lf + 1 < limit && body[lf + 1] == '\n') return headers_end = lf + 1, lf + 2;
    if (lf + 2 < limit && body[lf + 1] == '\r' && body[lf + 2] == '\n')
      return headers_end = lf + 1, lf + 3;
  }
  return std::string_view::npos;
}

}  // namespace

std::string multipart_boundary(std::string_view content_type) {
  const size_t semicolon = std::min(content_type.find(';'), content_type.size());
  const std::string type = lower(trim(content_type.substr(0, semicolon)));
  if (type.rfind("multipart/", 0) != 0)
    throw InvalidInputError("Content-Type '" + type + "' is not multipart");
  std::string boundary;
  bool found = false;
  size_t pos = semicolon;
  while (pos < content_type.size()) {
    ++pos;  // the ';'
    const size_t eq = content_type.find('=', pos);
    if (eq == std::string_view::npos) break;
    const std::string name = lower(trim(content_type.substr(pos, eq - pos)));
    pos = eq + 1;
    std::string value = parameter_value(content_type, pos);
    if (name == "boundary") boundary = std::move(value), found = true;
    pos = std::min(content_type.find(';', pos), content_type.size());
  }
  if (!found || boundary.empty())
    throw InvalidInputError("Content-Type '" + type + "' has no boundary parameter");
  if (boundary.size() > 70)
    throw InvalidInputError("the multipart boundary is longer than 70 characters");
  return boundary;
}

std::vector<MultipartPart> parse_multipart(std::string_view body, std::string_view boundary) {
  if (boundary.empty()) throw InvalidInputError("multipart: empty boundary");
  const std::string dash = "--" + std::string(boundary);
  size_t at = find_delimiter(body, dash, 0);
  if (at == std::string_view::npos)
    throw InvalidInputError("multipart: the body has no delimiter --" + std::string(boundary));
  std::vector<MultipartPart> parts;
  for (;;) {
    const size_t after = at + dash.size();
    if (body.substr(after, 2) == "--") return parts;  // the closing delimiter
    const size_t headers = next_line(body, after);    // transport padding up to the line end
    const size_t next =
        headers == std::string_view::npos ? headers : find_delimiter(body, dash, headers);
    const std::string part = "part " + std::to_string(parts.size() + 1);
    if (next == std::string_view::npos)
      throw InvalidInputError("multipart: " + part +
                              " has no closing delimiter (the body is truncated)");
    size_t headers_end = 0;
    const size_t start = body_start(body, headers, next, headers_end);
    if (start == std::string_view::npos)
      throw InvalidInputError("multipart: " + part + " has no empty line after its headers");
    // The CRLF (or LF) before the next delimiter belongs to the delimiter.
    size_t end = next;
    if (end > start && body[end - 1] == '\n') --end;
    if (end > start && body[end - 1] == '\r') --end;
    parts.push_back({parse_headers(body.substr(headers, headers_end - headers)),
                     body.substr(start, end - start)});
    at = next;
  }
}

std::string build_multipart(const std::vector<std::string_view>& parts, std::string_view part_type,
                            std::string_view boundary) {
  const std::string dash = "--" + std::string(boundary);
  size_t size = dash.size() + 4;
  for (const auto& p : parts) {
    if (p.find(dash) != std::string_view::npos)
      throw InvalidInputError("multipart: the boundary occurs inside a part");
    size += p.size() + dash.size() + part_type.size() + 24;
  }
  std::string out;
  out.reserve(size);
  for (const auto& p : parts) {
    out.append(dash).append("\r\nContent-Type: ").append(part_type).append("\r\n\r\n");
    out.append(p).append("\r\n");
  }
  out.append(dash).append("--\r\n");
  return out;
}

std::string make_boundary() {
  static thread_local std::mt19937_64 rng{std::random_device{}()};
  static const char* digits = "0123456789abcdef";
  std::string b = "colonflat-";
  for (int i = 0; i < 32; ++i) b += digits[rng() % 16];
  return b;
}

}  // namespace colonflat::server
