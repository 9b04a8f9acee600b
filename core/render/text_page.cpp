#include "core/render/text_page.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <map>

#include "core/common/errors.hpp"

namespace colonflat::render {

namespace {

constexpr int kGlyphW = 5, kGlyphH = 7, kCellW = 6, kCellH = 9;
using Glyph = std::array<const char*, kGlyphH>;

// Rows of '#' (ink) and '.', top to bottom. Capitals only: lower case is drawn as upper case.
const std::map<char, Glyph>& font() {
  static const std::map<char, Glyph> glyphs = {
      {' ', {".....", ".....", ".....", ".....", ".....", ".....", "....."}},
      {'A', {".###.", "#...#", "#...#", "#####", "#...#", "#...#", "#...#"}},
      {'B', {"####.", "#...#", "#...#", "####.", "#...#", "#...#", "####."}},
      {'C', {".###.", "#...#", "#....", "#....", "#....", "#...#", ".###."}},
      {'D', {"####.", "#...#", "#...#", "#...#", "#...#", "#...#", "####."}},
      {'E', {"#####", "#....", "#....", "####.", "#....", "#....", "#####"}},
      {'F', {"#####", "#....", "#....", "####.", "#....", "#....", "#...."}},
      {'G', {".###.", "#...#", "#....", "#.###", "#...#", "#...#", ".####"}},
      {'H', {"#...#", "#...#", "#...#", "#####", "#...#", "#...#", "#...#"}},
      {'I', {".###.", "..#..", "..#..", "..#..", "..#..", "..#..", ".###."}},
      {'J', {"..###", "...#.", "...#.", "...#.", "...#.", "#..#.", ".##.."}},
      {'K', {"#...#", "#..#.", "#.#..", "##...", "#.#..", "#..#.", "#...#"}},
      {'L', {"#....", "#....", "#....", "#....", "#....", "#....", "#####"}},
      {'M', {"#...#", "##.##", "#.#.#", "#.#.#", "#...#", "#...#", "#...#"}},
      {'N', {"#...#", "#...#", "##..#", "#.#.#", "#..##", "#...#", "#...#"}},
      {'O', {".###.", "#...#", "#...#", "#...#", "#...#", "#...#", ".###."}},
      {'P', {"####.", "#...#", "#...#", "####.", "#....", "#....", "#...."}},
      {'Q', {".###.", "#...#", "#...#", "#...#", "#.#.#", "#..#.", ".##.#"}},
      {'R', {"####.", "#...#", "#...#", "####.", "#.#..", "#..#.", "#...#"}},
      {'S', {".####", "#....", "#....", ".###.", "....#", "....#", "####."}},
      {'T', {"#####", "..#..", "..#..", "..#..", "..#..", "..#..", "..#.."}},
      {'U', {"#...#", "#...#", "#...#", "#...#", "#...#", "#...#", ".###."}},
      {'V', {"#...#", "#...#", "#...#", "#...#", "#...#", ".#.#.", "..#.."}},
      {'W', {"#...#", "#...#", "#...#", "#.#.#", "#.#.#", "#.#.#", ".#.#."}},
      {'X', {"#...#", "#...#", ".#.#.", "..#..", ".#.#.", "#...#", "#...#"}},
      {'Y', {"#...#", "#...#", ".#.#.", "..#..", "..#..", "..#..", "..#.."}},
      {'Z', {"#####", "....#", "...#.", "..#..", ".#...", "#....", "#####"}},
      {'0', {".###.", "#...#", "#..##", "#.#.#", "##..#", "#...#", ".###."}},
      {'1', {"..#..", ".##..", "..#..", "..#..", "..#..", "..#..", ".###."}},
      {'2', {".###.", "#...#", "....#", "...#.", "..#..", ".#...", "#####"}},
      {'3', {"#####", "...#.", "..#..", "...#.", "....#", "#...#", ".###."}},
      {'4', {"...#.", "..##.", ".#.#.", "#..#.", "#####", "...#.", "...#."}},
      {'5', {"#####", "#....", "####.", "....#", "....#", "#...#", ".###."}},
      {'6', {"..##.", ".#...", "#....", "####.", "#...#", "#...#", ".###."}},
      {'7', {"#####", "....#", "...#.", "..#..", ".#...", ".#...", ".#..."}},
      {'8', {".###.", "#...#", "#...#", ".###.", "#...#", "#...#", ".###."}},
      {'9', {".###.", "#...#", "#...#", ".####", "....#", "...#.", ".##.."}},
      {'.', {".....", ".....", ".....", ".....", ".....", ".##..", ".##.."}},
      {',', {".....", ".....", ".....", ".....", ".##..", "..#..", ".#..."}},
      {':', {".....", ".##..", ".##..", ".....", ".##..", ".##..", "....."}},
      {';', {".....", ".##..", ".##..", ".....", ".##..", "..#..", ".#..."}},
      {'-', {".....", ".....", ".....", "#####", ".....", ".....", "....."}},
      {'+', {".....", "..#..", "..#..", "#####", "..#..", "..#..", "....."}},
      {'=', {".....", ".....", "#####", ".....", "#####", ".....", "....."}},
      {'(', {"...#.", "..#..", ".#...", ".#...", ".#...", "..#..", "...#."}},
      {')', {".#...", "..#..", "...#.", "...#.", "...#.", "..#..", ".#..."}},
      {'[', {".###.", ".#...", ".#...", ".#...", ".#...", ".#...", ".###."}},
      {']', {".###.", "...#.", "...#.", "...#.", "...#.", "...#.", ".###."}},
      {'<', {"...#.", "..#..", ".#...", "#....", ".#...", "..#..", "...#."}},
      {'>', {".#...", "..#..", "...#.", "....#", "...#.", "..#..", ".#..."}},
      {'/', {".....", "....#", "...#.", "..#..", ".#...", "#....", "....."}},
      {'%', {"##...", "##..#", "...#.", "..#..", ".#...", "#..##", "...##"}},
      {'#', {".#.#.", ".#.#.", "#####", ".#.#.", "#####", ".#.#.", ".#.#."}},
      {'_', {".....", ".....", ".....", ".....", ".....", ".....", "#####"}},
      {'\'', {"..#..", "..#..", ".#...", ".....", ".....", ".....", "....."}},
      {'"', {".#.#.", ".#.#.", ".....", ".....", ".....", ".....", "....."}},
      {'!', {"..#..", "..#..", "..#..", "..#..", "..#..", ".....", "..#.."}},
      {'?', {".###.", "#...#", "....#", "...#.", "..#..", ".....", "..#.."}},
      {'*', {".....", "..#..", "#.#.#", ".###.", "#.#.#", "..#..", "....."}},
      {'&', {".##..", "#..#.", "#.#..", ".#...", "#.#.#", "#..#.", ".##.#"}},
      {'@', {".###.", "#...#", "#.###", "#.#.#", "#.###", "#....", ".####"}},
  };
  return glyphs;
}

// The characters to draw: capitals, and one '?' per character the font lacks (a UTF-8
// sequence counts as one character).
std::string drawable(const std::string& text) {
  std::string out;
  for (size_t i = 0; i < text.size(); ++i) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c >= 0x80) {
      while (i + 1 < text.size() && (static_cast<unsigned char>(text[i + 1]) & 0xC0) == 0x80) ++i;
      out += '?';
      continue;
    }
    const char upper = char(std::toupper(c));
    out += font().count(upper) ? upper : '?';
  }
  return out;
}

// Greedy wrapping at spaces; a word longer than a line is cut.
std::vector<std::string> wrap(const std::string& line, size_t columns) {
  std::vector<std::string> out;
  std::string rest = line;
  while (rest.size() > columns) {
    size_t cut = rest.rfind(' ', columns);
    if (cut == std::string::npos || cut == 0) cut = columns;
    out.push_back(rest.substr(0, cut));
    rest = rest.substr(cut + (rest[cut] == ' ' ? 1 : 0));
  }
  out.push_back(rest);
  return out;
}

void fill(RgbaImage& image, int x0, int y0, int w, int h, uint8_t value) {
  for (int y = y0; y < y0 + h && y < image.height; ++y)
    for (int x = x0; x < x0 + w && x < image.width; ++x) {
      uint8_t* p = image.at(x, y);
      p[0] = p[1] = p[2] = value;
      p[3] = 255;
    }
}

void draw_glyph(RgbaImage& image, char c, int x0, int y0, int scale) {
  const Glyph& g = font().at(c);
  for (int row = 0; row < kGlyphH; ++row)
    for (int col = 0; col < kGlyphW; ++col)
      if (g[size_t(row)][col] == '#')
        fill(image, x0 + col * scale, y0 + row * scale, scale, scale, 0);
}

}  // namespace

RgbaImage render_text_page(const std::vector<std::string>& lines, const TextPageOptions& o) {
  const int scale = std::max(1, o.scale);
  const int columns = (o.width - 2 * o.margin) / (kCellW * scale);
  if (columns < 1)
    throw InvalidInputError("render_text_page: a width of " + std::to_string(o.width) +
                            " pixels leaves no room for text");
  std::vector<std::string> rows;
  for (const std::string& line : lines)
    for (std::string& row : wrap(drawable(line), size_t(columns))) rows.push_back(std::move(row));
  const int64_t height =
      std::max<int64_t>(o.min_height, int64_t(rows.size()) * kCellH * scale + 2 * o.margin);
  if (height > 65535)
    throw InvalidInputError("render_text_page: " + std::to_string(rows.size()) +
                            " lines do not fit a page of at most 65535 pixels");
  RgbaImage page(o.width, int(height));
  fill(page, 0, 0, page.width, page.height, 255);
  for (size_t r = 0; r < rows.size(); ++r) {
    const int y = o.margin + int(r) * kCellH * scale;
    for (size_t i = 0; i < rows[r].size(); ++i)
      draw_glyph(page, rows[r][i], o.margin + int(i) * kCellW * scale, y, scale);
  }
  if (!rows.empty() && !lines.empty())  // the title's rule, under its last wrapped row
    fill(page, o.margin,
         o.margin + int(wrap(drawable(lines[0]), size_t(columns)).size()) * kCellH * scale - scale,
         page.width - 2 * o.margin, scale, 0);
  return page;
}

}  // namespace colonflat::render
