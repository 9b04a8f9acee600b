#pragma once
// Text drawn into an image with a built-in 5x7 bitmap font: report pages that any DICOM viewer
// shows (a Secondary Capture), without a font file on the server.
#include <string>
#include <vector>

#include "core/render/render_request.hpp"

namespace colonflat::render {

struct TextPageOptions {
  int width = 1024;      ///< pixels; lines longer than fit are wrapped at spaces
  int min_height = 256;  ///< pixels; the page grows with the text
  int scale = 3;         ///< pixels per font dot: 3 gives 15x21-pixel glyphs, legible on a PACS
  int margin = 32;       ///< pixels around the text
};

/// Renders `lines` (the first is drawn as a title, underlined) black on white, one glyph cell of
/// 6x9 dots per character. ASCII letters are drawn as capitals; characters the font lacks
/// (non-ASCII, control) as '?'. Throws InvalidInputError if the width leaves no room for one
/// character or the page would exceed 65535 pixels in height.
RgbaImage render_text_page(const std::vector<std::string>& lines,
                           const TextPageOptions& options = {});

}  // namespace colonflat::render
