#pragma once
// The coverage tests' procedural wall: a straight tube of radius kRadius along +z from 0 to
// kLength (rings every millimetre, kAround vertices each), optionally with a ring fold at
// z = kFold reaching kFoldHeight into the lumen, and its axis as the centerline.
#include <array>
#include <cmath>
#include <numbers>
#include <vector>

#include "core/centerline/centerline.hpp"
#include "core/coverage/triangle_grid.hpp"

namespace colonflat::coverage::testing {
using Eigen::Vector3d;
using Eigen::Vector3f;
constexpr double kPi = std::numbers::pi;
constexpr double kRadius = 20, kLength = 300, kFold = 150, kFoldHeight = 8;
constexpr int kAround = 96;

// The tube's wall (rings every millimetre) and, optionally, a ring fold at z = kFold reaching
// from the wall kFoldHeight into the lumen.
struct TubeMesh {
  std::vector<Vector3f> p;
  std::vector<std::array<int32_t, 3>> t;
};

inline TubeMesh tube_mesh(bool fold) {
  TubeMesh mesh;
  auto& [p, t] = mesh;
  auto ring = [&](double z, double r) {
    for (int j = 0; j < kAround; ++j)
      p.emplace_back(float(r * std::cos(2 * kPi * j / kAround)),
                     float(r * std::sin(2 * kPi * j / kAround)), float(z));
    return int32_t(p.size()) - kAround;
  };
  auto band = [&](int32_t a, int32_t b) {  // quads between two rings
    for (int j = 0; j < kAround; ++j) {
      const int32_t k = (j + 1) % kAround;
      t.push_back({a + j, a + k, b + k});
      t.push_back({a + j, b + k, b + j});
    }
  };
  int32_t previous = ring(0, kRadius);
  for (int z = 1; z <= int(kLength); ++z) {
    const int32_t next = ring(z, kRadius);
    band(previous, next);
    previous = next;
  }
  if (fold) band(ring(kFold, kRadius), ring(kFold, kRadius - kFoldHeight));
  return mesh;
}

inline TriangleGrid tube(bool fold) {
  const TubeMesh mesh = tube_mesh(fold);
  return TriangleGrid(mesh.p, mesh.t, 3.0);
}

inline Centerline axis() {
  std::vector<Vector3d> points;
  for (int z = 0; z <= int(kLength); ++z) points.emplace_back(0, 0, z);
  return Centerline(points, std::vector<double>(points.size(), kRadius));
}

}  // namespace colonflat::coverage::testing
