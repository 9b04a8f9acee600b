// The outside overview on procedural meshes (UV spheres, whose silhouettes, normals and depths
// are known): the fit, the orientation, occlusion, the marks, and the guards.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <functional>
#include <limits>

#include "core/common/errors.hpp"
#include "core/render/overview.hpp"
#include "tests/core/render/render_test_support.hpp"

namespace colonflat::testing {
namespace {

using render::Faces;
using render::OverviewRequest;
using render::Points3f;
using render::RgbaImage;

struct Mesh {
  Points3f vertices;
  Faces faces;
};

// A UV sphere: poles on ±z, `stacks` (even: an equator ring) × `slices` (a multiple of 4:
// meridians at ±x and ±y), so its silhouette from the axes is an inscribed polygon of radius r.
Mesh uv_sphere(const Eigen::Vector3d& c, double r, int stacks = 64, int slices = 128) {
  Mesh m;
  m.vertices.resize((stacks - 1) * slices + 2, 3);
  m.vertices.row(0) = (c + Eigen::Vector3d(0, 0, r)).cast<float>().transpose();
  for (int i = 1; i < stacks; ++i)
    for (int j = 0; j < slices; ++j) {
      const double t = kPi * i / stacks, p = 2 * kPi * j / slices;
      const Eigen::Vector3d d(std::sin(t) * std::cos(p), std::sin(t) * std::sin(p), std::cos(t));
      m.vertices.row(1 + (i - 1) * slices + j) = (c + r * d).cast<float>().transpose();
    }
  const int south = int(m.vertices.rows()) - 1;
  m.vertices.row(south) = (c - Eigen::Vector3d(0, 0, r)).cast<float>().transpose();
  std::vector<Eigen::Vector3i> f;
  auto ring = [&](int i, int j) { return 1 + (i - 1) * slices + (j % slices); };
  for (int j = 0; j < slices; ++j) {
    f.emplace_back(0, ring(1, j), ring(1, j + 1));
    f.emplace_back(south, ring(stacks - 1, j + 1), ring(stacks - 1, j));
    for (int i = 1; i + 1 < stacks; ++i) {
      f.emplace_back(ring(i, j), ring(i + 1, j), ring(i + 1, j + 1));
      f.emplace_back(ring(i, j), ring(i + 1, j + 1), ring(i, j + 1));
    }
  }
  m.faces.resize(Eigen::Index(f.size()), 3);
  for (size_t k = 0; k < f.size(); ++k) m.faces.row(Eigen::Index(k)) = f[k].transpose();
  return m;
}

Mesh join(const Mesh& a, const Mesh& b) {
  Mesh m;
  m.vertices.resize(a.vertices.rows() + b.vertices.rows(), 3);
  m.vertices << a.vertices, b.vertices;
  m.faces.resize(a.faces.rows() + b.faces.rows(), 3);
  m.faces << a.faces, (b.faces.array() + int32_t(a.vertices.rows())).matrix();
  return m;
}

OverviewRequest sized(int w, int h) {
  OverviewRequest r;
  r.width = w, r.height = h;
  return r;
}

RgbaImage draw(const Mesh& m, const OverviewRequest& r) {
  return render::render_overview(m.vertices, m.faces, r);
}

bool opaque(const RgbaImage& im, int x, int y) { return im.at(x, y)[3] == 255; }

bool is_rgb(const RgbaImage& im, int x, int y, int r, int g, int b) {
  const uint8_t* p = im.at(x, y);
  return p[0] == r && p[1] == g && p[2] == b && p[3] == 255;
}

// The pixel containing an LPS point's projection.
Eigen::Vector2i pixel_of(const Mesh& m, const OverviewRequest& r, const Eigen::Vector3d& p) {
  const Eigen::Vector2d px = render::overview_pixel(m.vertices, r, p);
  return {int(std::floor(px.x())), int(std::floor(px.y()))};
}

TEST(OverviewFit, SphereIsADiskOfTheFittedRadius) {
  const Eigen::Vector3d c(5, -3, 12);
  const Mesh sphere = uv_sphere(c, 20);
  const OverviewRequest r = sized(200, 300);
  const RgbaImage im = draw(sphere, r);
  dump_image("overview_sphere", im);
  // Margin 0.05 · 200 = 10 px: scale = min(180, 280) px / 40 mm = 4.5 px/mm, radius 90 px.
  const double radius = 90;
  EXPECT_NEAR((render::overview_pixel(sphere.vertices, r, c) - Eigen::Vector2d(100, 150)).norm(), 0,
              1e-4);
  double n = 0, sx = 0, sy = 0;
  for (int y = 0; y < im.height; ++y)
    for (int x = 0; x < im.width; ++x) {
      const double d = std::hypot(x + 0.5 - 100, y + 0.5 - 150);
      if (d < radius - 1) {
        ASSERT_TRUE(opaque(im, x, y)) << x << "," << y;
      }
      if (d > radius + 1) {
        ASSERT_EQ(im.at(x, y)[3], 0) << x << "," << y;
      }
      if (opaque(im, x, y)) ++n, sx += x + 0.5, sy += y + 0.5;
    }
  EXPECT_NEAR(n, kPi * radius * radius, 0.005 * kPi * radius * radius);
  EXPECT_NEAR(sx / n, 100, 0.1);
  EXPECT_NEAR(sy / n, 150, 0.1);
  // Headlight shading: the facet facing the viewer is brightest, the rim darkest.
  EXPECT_GT(luma(im, 100, 150), luma(im, 100, 150 - 85) + 50);
}

TEST(OverviewFit, OrientationFollowsViewAndUp) {
  // A body sphere (radius 20) with small ones (radius 5) 40 mm to the patient's left, anterior
  // and superior. Each small sphere must be drawn where overview_pixel puts it, and the gap
  // between it and the body (30 mm out) must stay empty: a mirrored image would put the body
  // there.
  Mesh m = uv_sphere({0, 0, 0}, 20);
  const Eigen::Vector3d left(40, 0, 0), anterior(0, -40, 0), superior(0, 0, 40);
  for (const Eigen::Vector3d& p : {left, anterior, superior}) m = join(m, uv_sphere(p, 5, 16, 32));
  auto shows = [&](const OverviewRequest& r, const Eigen::Vector3d& mark) {
    const RgbaImage im = draw(m, r);
    const Eigen::Vector2i on = pixel_of(m, r, mark), gap = pixel_of(m, r, 0.75 * mark);
    return opaque(im, on.x(), on.y()) && !opaque(im, gap.x(), gap.y());
  };
  auto px = [&](const OverviewRequest& r, const Eigen::Vector3d& p) {
    return render::overview_pixel(m.vertices, r, p);
  };
  const Eigen::Vector3d body(0, 0, 0);
  // From the front: the patient's left on the image right, superior up.
  const OverviewRequest front = sized(256, 256);
  EXPECT_GT(px(front, left).x(), px(front, body).x() + 50);
  EXPECT_NEAR(px(front, left).y(), px(front, body).y(), 1e-4);
  EXPECT_LT(px(front, superior).y(), px(front, body).y() - 50);
  EXPECT_TRUE(shows(front, left));
  EXPECT_TRUE(shows(front, superior));
  // From the patient's left: anterior on the image left.
  OverviewRequest side = front;
  side.view_from_lps = {3, 0, 0};  // any length
  EXPECT_LT(px(side, anterior).x(), px(side, body).x() - 50);
  EXPECT_TRUE(shows(side, anterior));
  EXPECT_TRUE(shows(side, superior));
  // An up hint that is not orthogonal to the view is made so.
  OverviewRequest tilted = front;
  tilted.up_lps = {0, -2, 1};
  EXPECT_NEAR((px(tilted, superior) - px(front, superior)).norm(), 0, 1e-6);
}

// Luma of the documented shading, tissue (0.87, 0.58, 0.50) · (0.3 + 0.7 · n·back).
double shaded_luma(double n_dot_back) {
  const double light = 0.3 + 0.7 * n_dot_back;
  const double r = std::lround(255 * float(0.87f * light)),
               g = std::lround(255 * float(0.58f * light)),
               b = std::lround(255 * float(0.50f * light));
  return 0.299 * r + 0.587 * g + 0.114 * b;
}

TEST(OverviewOcclusion, OnlyTheNearerSphereIsVisible) {
  // A (radius 10) in front of B (radius 20) on the line of sight; A' is A moved behind B. All
  // three meshes project to B's box, so they share one transform: 400² px, margin 20 px,
  // 9 px/mm: B's disk has radius 180 px, A's 90 px, both centred at (200, 200).
  const Mesh a = uv_sphere({0, -40, 0}, 10), b = uv_sphere({0, 0, 0}, 20);
  const Mesh a_behind = uv_sphere({0, 40, 0}, 10);
  const OverviewRequest r = sized(400, 400);
  const RgbaImage front = draw(join(a, b), r), back = draw(join(a_behind, b), r);
  const RgbaImage b_alone = draw(b, r);
  dump_image("overview_occlusion", front);
  EXPECT_EQ(back.pixels, b_alone.pixels);               // A' wholly hidden
  EXPECT_EQ(draw(join(b, a), r).pixels, front.pixels);  // not a matter of drawing order
  for (int y = 0; y < 400; ++y)
    for (int x = 0; x < 400; ++x)
      if (std::hypot(x + 0.5 - 200, y + 0.5 - 200) > 91) {
        ASSERT_EQ(std::memcmp(front.at(x, y), b_alone.at(x, y), 4), 0) << x << "," << y;
      }
  // Inside A's disk the shading is A's: at a fraction ρ of A's radius n·back = √(1 − ρ²), where
  // B would show √(1 − (ρ/2)²).
  for (const double rho : {0.3, 0.6, 0.75, 0.9})
    for (int k = 0; k < 8; ++k) {
      const double t = 2 * kPi * (k + 0.5) / 8;
      const int x = int(200 + rho * 90 * std::cos(t)), y = int(200 + rho * 90 * std::sin(t));
      const double at = std::hypot(x + 0.5 - 200, y + 0.5 - 200) / 90;  // the pixel centre's ρ
      EXPECT_NEAR(luma(front, x, y), shaded_luma(std::sqrt(1 - at * at)), 4) << rho << " " << k;
      EXPECT_NEAR(luma(b_alone, x, y), shaded_luma(std::sqrt(1 - at * at / 4)), 4);
    }
  // Seen from behind, B is the nearer and hides A.
  OverviewRequest from_back = r;
  from_back.view_from_lps = {0, 1, 0};
  EXPECT_EQ(draw(join(a, b), from_back).pixels, draw(b, from_back).pixels);
}

// A coarse mesh of a smooth surface shades smooth: on a sphere of only 12 × 24 facets (15° each,
// where one normal per face would be off by up to 7.5°: ~14 grey levels), the interpolated vertex
// normals give the sphere's own shading, n·back = √(1 − ρ²), to within 3 grey levels.
TEST(OverviewShading, CoarseFacetsShadeAsTheSmoothSurface) {
  const Mesh m = uv_sphere({0, 0, 0}, 20, 12, 24);
  const OverviewRequest r = sized(400, 400);
  const RgbaImage im = draw(m, r);
  dump_image("overview_coarse_sphere", im);
  double worst = 0;
  for (int y = 0; y < 400; y += 7)
    for (int x = 0; x < 400; x += 7) {
      const double rho = std::hypot(x + 0.5 - 200, y + 0.5 - 200) / 180;
      if (rho > 0.8) continue;  // near the rim the polygon's silhouette departs from the disk
      worst = std::max(worst, std::abs(luma(im, x, y) - shaded_luma(std::sqrt(1 - rho * rho))));
    }
  EXPECT_LT(worst, 3.0);
}

TEST(OverviewShading, TwoSidedAndIndependentOfFaceOrientation) {
  Mesh m = uv_sphere({1, 2, 3}, 15, 32, 64);
  const OverviewRequest r = sized(128, 160);
  const RgbaImage im = draw(m, r);
  m.faces.col(1).swap(m.faces.col(2));
  EXPECT_EQ(draw(m, r).pixels, im.pixels);
}

TEST(OverviewMarks, LocationDiskLandsAtItsPixel) {
  const Eigen::Vector3d c(0, 0, 0);
  const Mesh sphere = uv_sphere(c, 20);
  OverviewRequest r = sized(300, 300);
  // A point on the front, up and to the patient's left of the centre.
  const Eigen::Vector3d loc = c + 20 * Eigen::Vector3d(0.5, -0.7071, 0.5).normalized();
  r.location_lps = loc;
  const RgbaImage im = draw(sphere, r);
  const Eigen::Vector2d at = render::overview_pixel(sphere.vertices, r, loc);
  EXPECT_GT(at.x(), 150);
  EXPECT_LT(at.y(), 150);
  double n = 0, sx = 0, sy = 0;
  for (int y = 0; y < 300; ++y)
    for (int x = 0; x < 300; ++x)
      if (is_rgb(im, x, y, 255, 0, 0)) ++n, sx += x + 0.5, sy += y + 0.5;
  EXPECT_NEAR(n, kPi * 16, 12);  // radius 4 px
  EXPECT_NEAR(sx / n, at.x(), 0.5);
  EXPECT_NEAR(sy / n, at.y(), 0.5);
  EXPECT_TRUE(is_rgb(im, int(at.x()), int(at.y()), 255, 0, 0));
  EXPECT_TRUE(is_rgb(im, int(at.x() + 4.8), int(at.y()), 255, 255, 255));  // the rim
  // A marker off the image is simply not drawn.
  r.location_lps = Eigen::Vector3d(1e9, 0, 0);
  EXPECT_EQ(draw(sphere, r).pixels, draw(sphere, sized(300, 300)).pixels);
}

TEST(OverviewMarks, CutSolidWhereVisibleDashedWhereHidden) {
  const double radius = 20;
  const Mesh sphere = uv_sphere({0, 0, 0}, radius);
  // Two meridian arcs on the sphere: one on the front (facing the viewer), one on the back,
  // turned 30° from the line of sight so that its projection lies off the front one's.
  auto arc = [&](double azimuth_deg, bool front) {
    std::vector<Eigen::Vector3d> line;
    const double az = azimuth_deg * kPi / 180, side = front ? -1 : 1;
    for (int k = 0; k <= 60; ++k) {
      const double t = (-75 + 150.0 * k / 60) * kPi / 180;
      line.emplace_back(radius * std::cos(t) * std::sin(az),
                        side * radius * std::cos(t) * std::cos(az), radius * std::sin(t));
    }
    return line;
  };
  auto yellow_fraction = [&](const std::vector<Eigen::Vector3d>& cut) {
    OverviewRequest r = sized(300, 300);
    r.cut_lps = cut;
    const RgbaImage im = draw(sphere, r);
    dump_image(cut.front().y() < 0 ? "overview_cut_front" : "overview_cut_back", im);
    int yellow = 0, n = 0;
    for (size_t i = 0; i + 1 < cut.size(); ++i)
      for (int s = 0; s < 8; ++s) {  // samples along each segment
        const Eigen::Vector3d p = cut[i] + (cut[i + 1] - cut[i]) * (s / 8.0);
        const Eigen::Vector2i px = pixel_of(sphere, r, p);
        yellow += is_rgb(im, px.x(), px.y(), 255, 255, 0), ++n;
      }
    return double(yellow) / n;
  };
  EXPECT_EQ(yellow_fraction(arc(0, true)), 1.0);
  const double hidden = yellow_fraction(arc(30, false));
  EXPECT_GT(hidden, 0.35);  // dashes: 5 px on, 5 off (and the line's width)
  EXPECT_LT(hidden, 0.85);
  // Control: without a cut no pixel is yellow.
  const RgbaImage plain = draw(sphere, sized(300, 300));
  for (size_t i = 0; i < plain.pixels.size(); i += 4)
    ASSERT_FALSE(plain.pixels[i] == 255 && plain.pixels[i + 1] == 255 && plain.pixels[i + 2] == 0);
}

TEST(OverviewMarks, CenterlineDrawnThroughTheSurface) {
  const Mesh sphere = uv_sphere({0, 0, 0}, 20);
  OverviewRequest r = sized(300, 300);
  // Inside the sphere, so hidden everywhere, and drawn all the same.
  r.centerline_lps = {{-15, 0, -5}, {0, 0, 0}, {15, 0, 8}};
  const RgbaImage im = draw(sphere, r);
  auto cyan = [&](int x, int y) { return is_rgb(im, x, y, 0, 255, 255); };
  double length_px = 0;
  for (size_t i = 0; i + 1 < r.centerline_lps.size(); ++i) {
    const Eigen::Vector3d p = r.centerline_lps[i], q = r.centerline_lps[i + 1];
    length_px += (render::overview_pixel(sphere.vertices, r, q) -
                  render::overview_pixel(sphere.vertices, r, p))
                     .norm();
    for (int k = 0; k <= 10; ++k) {  // every point of the line has a cyan pixel next to it
      const Eigen::Vector2i px = pixel_of(sphere, r, p + (q - p) * (k / 10.0));
      bool near = false;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) near = near || cyan(px.x() + dx, px.y() + dy);
      EXPECT_TRUE(near) << i << " " << k;
    }
  }
  int n = 0;  // and the line is thin
  for (int y = 0; y < 300; ++y)
    for (int x = 0; x < 300; ++x) n += cyan(x, y);
  EXPECT_GT(n, 0.9 * length_px);
  EXPECT_LT(n, 1.6 * length_px);
}

TEST(OverviewRequests, RejectsBadInputs) {
  const Mesh good = uv_sphere({0, 0, 0}, 10, 8, 16);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::function<void(Mesh&, OverviewRequest&)> bad[] = {
      [](Mesh& m, OverviewRequest&) { m.vertices.resize(0, 3); },
      [](Mesh& m, OverviewRequest&) { m.faces.resize(0, 3); },
      [](Mesh& m, OverviewRequest&) { m.faces(3, 1) = -1; },
      [](Mesh& m, OverviewRequest&) { m.faces(5, 2) = int32_t(m.vertices.rows()); },
      [&](Mesh& m, OverviewRequest&) { m.vertices(2, 0) = float(nan); },
      [](Mesh&, OverviewRequest& r) { r.width = 0; },
      [](Mesh&, OverviewRequest& r) { r.height = 4097; },
      [](Mesh&, OverviewRequest& r) { r.view_from_lps.setZero(); },
      [](Mesh&, OverviewRequest& r) { r.up_lps.setZero(); },
      [&](Mesh&, OverviewRequest& r) { r.view_from_lps.x() = nan; },
      [](Mesh&, OverviewRequest& r) {
        r.up_lps = {0, -2, 0};
      },  // parallel to the view
      [](Mesh&, OverviewRequest& r) {
        r.up_lps = {0, 1, 0};
      },  // antiparallel
      [&](Mesh&, OverviewRequest& r) { r.location_lps = Eigen::Vector3d(0, nan, 0); },
      [&](Mesh&, OverviewRequest& r) {
        r.cut_lps = {{0, 0, 0}, {INFINITY, 0, 0}};
      },
      [&](Mesh&, OverviewRequest& r) {
        r.centerline_lps = {{nan, 0, 0}};
      },
  };
  for (size_t i = 0; i < std::size(bad); ++i) {
    Mesh m = good;
    OverviewRequest r = sized(64, 64);
    bad[i](m, r);
    EXPECT_THROW((void)draw(m, r), InvalidInputError) << i;
  }
  EXPECT_THROW((void)render::overview_pixel(good.vertices, sized(64, 64), {nan, 0, 0}),
               InvalidInputError);
  EXPECT_THROW((void)render::overview_pixel(Points3f(0, 3), sized(64, 64), {0, 0, 0}),
               InvalidInputError);
  // A mesh with no extent (one point) is still framed.
  Mesh point;
  point.vertices = Points3f::Zero(3, 3);
  point.faces.resize(1, 3);
  point.faces << 0, 1, 2;
  EXPECT_EQ(draw(point, sized(10, 10)).width, 10);
}

}  // namespace
}  // namespace colonflat::testing
