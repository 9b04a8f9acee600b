// The triangle grid against the brute force: every face tested for every segment.
#include "core/coverage/triangle_grid.hpp"

#include <gtest/gtest.h>

#include <random>

#include "core/common/errors.hpp"

namespace colonflat::coverage {
namespace {
using Eigen::Vector3d;
using Eigen::Vector3f;

// Does the segment cross face (a, b, c) strictly before `t_max` (of its length, 0 … 1)? The
// plane's crossing, then the barycentric test: no shared code with the grid's Möller–Trumbore.
bool crosses(const Vector3d& from, const Vector3d& to, const Vector3d& a, const Vector3d& b,
             const Vector3d& c, double t_max) {
  const Vector3d n = (b - a).cross(c - a);
  const double denom = n.dot(to - from);
  if (std::abs(denom) < 1e-14) return false;
  const double t = n.dot(a - from) / denom;
  if (t <= 1e-9 || t >= t_max) return false;
  const Vector3d p = from + t * (to - from);
  const double area = n.squaredNorm();
  const double wa = (c - b).cross(p - b).dot(n) / area, wb = (a - c).cross(p - c).dot(n) / area;
  return wa >= 0 && wb >= 0 && 1 - wa - wb >= 0;
}

TEST(TriangleGrid, AgreesWithEveryFaceTestedOneByOne) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> box(-40, 40), small(-4, 4);
  std::vector<Vector3f> positions;
  std::vector<std::array<int32_t, 3>> triangles;
  for (int f = 0; f < 400; ++f) {  // small scattered faces, some large ones across cells
    const Vector3f centre(box(rng), box(rng), box(rng));
    const float scale = f % 10 == 0 ? 5.0f : 1.0f;
    for (int k = 0; k < 3; ++k)
      positions.push_back(centre + scale * Vector3f(small(rng), small(rng), small(rng)));
    triangles.push_back({3 * f, 3 * f + 1, 3 * f + 2});
  }
  const TriangleGrid grid(positions, triangles, 3.0);
  int blocked = 0;
  for (int s = 0; s < 3000; ++s) {
    const Vector3d from(box(rng), box(rng), box(rng)), to(box(rng), box(rng), box(rng));
    const double clearance = s % 2 ? 0.5 : 0.0, length = (to - from).norm();
    bool expected = false;
    for (const auto& t : triangles)
      expected = expected ||
                 crosses(from, to, positions[t[0]].cast<double>(), positions[t[1]].cast<double>(),
                         positions[t[2]].cast<double>(), (length - clearance) / length);
    ASSERT_EQ(grid.blocked(from, to, clearance), expected) << "segment " << s;
    blocked += expected;
  }
  EXPECT_GT(blocked, 300);  // both answers were exercised
  EXPECT_LT(blocked, 2700);
}

TEST(TriangleGrid, TheFacesAtTheEndDoNotHideIt) {
  const std::vector<Vector3f> positions = {{0, 0, 10}, {5, 0, 10}, {0, 5, 10}};
  const TriangleGrid grid(positions, {{0, 1, 2}}, 2.0);
  EXPECT_TRUE(grid.blocked({1, 1, 0}, {1, 1, 20}, 0.5));
  EXPECT_FALSE(grid.blocked({1, 1, 0}, {1, 1, 10}, 0.5));    // the point on the face
  EXPECT_FALSE(grid.blocked({1, 1, 0}, {1, 1, 10.3}, 0.5));  // within the clearance
  EXPECT_FALSE(grid.blocked({4, 4, 0}, {4, 4, 20}, 0.5));    // beside the face
  EXPECT_FALSE(grid.blocked({-50, 1, 0}, {-40, 1, 20}, 0));  // never near the grid
}

TEST(TriangleGrid, RefusesWhatIsNoMesh) {
  const std::vector<Vector3f> positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  EXPECT_THROW(TriangleGrid(positions, {}, 1), InvalidInputError);
  EXPECT_THROW(TriangleGrid(positions, {{0, 1, 3}}, 1), InvalidInputError);
  EXPECT_THROW(TriangleGrid(positions, {{0, 1, 2}}, 0), InvalidInputError);
  EXPECT_THROW(TriangleGrid({{0, 0, 0}, {1, 0, 0}, {0, NAN, 0}}, {{0, 1, 2}}, 1),
               InvalidInputError);
}

}  // namespace
}  // namespace colonflat::coverage
