#pragma once
// The faces of a tube meshed as a grid of `rows` rings of cols + 1 vertices (the seam column
// duplicated, vertex r · (cols + 1) + c): two triangles per cell. Shared by the render tests'
// cylinder and the render benchmark's synthetic tube.
#include "core/render/render_scene.hpp"

namespace colonflat::testing {

inline render::Faces grid_faces(int rows, int cols) {
  render::Faces faces(2 * cols * (rows - 1), 3);
  int f = 0;
  for (int r = 0; r + 1 < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      const int a = r * (cols + 1) + c, b = a + 1, d = a + cols + 1, e = d + 1;
      faces.row(f++) << a, b, e;
      faces.row(f++) << a, e, d;
    }
  return faces;
}

}  // namespace colonflat::testing
