// MPR on procedural volumes whose truth is known: asymmetric markers pin down each plane's
// display convention, a sphere its position and scale, a constant region the window mapping,
// an axis-permuted grid and the rotated cylinder the resampling in patient space.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <set>

#include "core/common/errors.hpp"
#include "core/render/mpr.hpp"
#include "tests/core/render/render_test_support.hpp"

namespace colonflat::testing {
namespace {

using render::MprPlane;
using render::MprRequest;
using render::RgbaImage;

constexpr MprPlane kPlanes[] = {MprPlane::kAxial, MprPlane::kCoronal, MprPlane::kSagittal};

// An identity-direction grid of 1 mm voxels centred on the LPS origin, spanning ±half mm.
VolumeGeometry centred_geometry(int half) {
  VolumeGeometry g;
  g.dims = {2 * half + 1, 2 * half + 1, 2 * half + 1};
  g.origin = Eigen::Vector3d::Constant(-half);
  return g;
}

Volume make_volume(const VolumeGeometry& g, const std::function<double(Eigen::Vector3d)>& hu) {
  Volume v(g, int16_t(0));
  for (int64_t k = 0; k < g.dims[2]; ++k)
    for (int64_t j = 0; j < g.dims[1]; ++j)
      for (int64_t i = 0; i < g.dims[0]; ++i)
        v.at(i, j, k) = clamp_to_int16(hu(g.index_to_lps(Eigen::Vector3d(i, j, k))));
  return v;
}

int grey(const RgbaImage& im, int x, int y) { return im.at(x, y)[0]; }

bool is_yellow(const RgbaImage& im, int x, int y) {
  const uint8_t* p = im.at(x, y);
  return p[0] == 255 && p[1] == 255 && p[2] == 0;
}

MprRequest request(MprPlane plane, Eigen::Vector3d centre, double field_mm, int size) {
  MprRequest r;
  r.plane = plane;
  r.center_lps = centre;
  r.field_mm = field_mm;
  r.size_px = size;
  r.crosshair = false;
  return r;
}

TEST(MprNames, RoundTripAndRejectUnknown) {
  for (const MprPlane p : kPlanes) EXPECT_EQ(render::parse_mpr_plane(render::to_string(p)), p);
  EXPECT_EQ(render::to_string(MprPlane::kCoronal), "coronal");
  EXPECT_THROW(render::parse_mpr_plane("oblique"), InvalidInputError);
  EXPECT_THROW(render::parse_mpr_plane("Axial"), InvalidInputError);
  EXPECT_THROW(render::parse_mpr_plane(""), InvalidInputError);
}

TEST(MprWindowPresets, ValuesAndRejectUnknown) {
  auto expect = [](const char* name, double w, double l) {
    const render::WindowLevel wl = render::window_preset(name);
    EXPECT_EQ(wl.width, w) << name;
    EXPECT_EQ(wl.level, l) << name;
  };
  expect("lung", 1500, -200);
  expect("soft-tissue", 400, 40);
  expect("bone", 1800, 400);
  expect("colon", 2000, -200);
  EXPECT_THROW(render::window_preset("brain"), InvalidInputError);
  EXPECT_THROW(render::window_preset("Lung"), InvalidInputError);
}

// Three 7 mm cubes, each with its own HU, at the patient's left, anterior and superior, 30 mm
// from the centre; window W2000/L500 maps them to distinct greys.
struct Marker {
  Eigen::Vector3d centre;
  int hu, grey;
};
const Marker kLeft{{30, 0, 0}, 400, 115}, kAnterior{{0, -30, 0}, 800, 166},
    kSuperior{{0, 0, 30}, 1200, 217};
constexpr int kBackgroundGrey = 64;  // 0 HU

const Volume& marker_volume() {
  static const Volume v = make_volume(centred_geometry(50), [](const Eigen::Vector3d& p) {
    for (const Marker& m : {kLeft, kAnterior, kSuperior})
      if ((p - m.centre).cwiseAbs().maxCoeff() <= 3.0) return double(m.hu);
    return 0.0;
  });
  return v;
}

// Where each marker must appear (1 mm pixels, target pixel 64), or nowhere if off the plane.
struct Expectation {
  MprPlane plane;
  std::vector<std::pair<Marker, Eigen::Vector2i>> shown;
  std::vector<Marker> absent;
};

TEST(MprConventions, MarkersAppearWhereRadiologistsExpect) {
  const std::vector<Expectation> cases = {
      // Seen from the feet: the patient's left on the image right, anterior up.
      {MprPlane::kAxial, {{kLeft, {94, 64}}, {kAnterior, {64, 34}}}, {kSuperior}},
      // Seen from the front: the patient's left on the image right, superior up.
      {MprPlane::kCoronal, {{kLeft, {94, 64}}, {kSuperior, {64, 34}}}, {kAnterior}},
      // Seen from the patient's left: anterior on the image left, superior up.
      {MprPlane::kSagittal, {{kAnterior, {34, 64}}, {kSuperior, {64, 34}}}, {kLeft}},
  };
  for (const Expectation& e : cases) {
    SCOPED_TRACE(render::to_string(e.plane));
    MprRequest r = request(e.plane, {0, 0, 0}, 128, 128);
    r.window = {2000, 500};
    const RgbaImage im = render::render_mpr(marker_volume(), r);
    dump_image("mpr_markers_" + render::to_string(e.plane), im);
    for (const auto& [m, px] : e.shown) {
      EXPECT_EQ(grey(im, px.x(), px.y()), m.grey);
      EXPECT_EQ(grey(im, 128 - px.x(), 128 - px.y()), kBackgroundGrey);  // the mirror image
      double distance = 1;
      const Eigen::Vector2d at = render::mpr_pixel(r, m.centre, &distance);
      EXPECT_EQ(at, (px.cast<double>() + Eigen::Vector2d(0.5, 0.5)).eval());
      EXPECT_EQ(distance, 0.0);
    }
    for (const Marker& m : e.absent)
      for (int y = 0; y < 128; ++y)
        for (int x = 0; x < 128; ++x) ASSERT_NE(grey(im, x, y), m.grey) << x << "," << y;
  }
}

TEST(MprGeometry, OffCentreSphereAtItsPixelAndScale) {
  const Eigen::Vector3d sphere(20, -15, 10);
  const double radius = 10;
  const Volume ct = make_volume(centred_geometry(50), [&](const Eigen::Vector3d& p) {
    return (p - sphere).norm() <= radius ? 1000.0 : -1000.0;
  });
  // Each plane through the sphere's centre, the target elsewhere; 0.5 mm pixels.
  const std::pair<MprPlane, Eigen::Vector3d> views[] = {{MprPlane::kAxial, {0, 0, 10}},
                                                        {MprPlane::kCoronal, {0, -15, 0}},
                                                        {MprPlane::kSagittal, {20, 0, 0}}};
  for (const auto& [plane, centre] : views) {
    SCOPED_TRACE(render::to_string(plane));
    MprRequest r = request(plane, centre, 100, 200);
    r.window = {2000, 0};
    const RgbaImage im = render::render_mpr(ct, r);
    double sx = 0, sy = 0, n = 0;
    for (int y = 0; y < im.height; ++y)
      for (int x = 0; x < im.width; ++x)
        if (grey(im, x, y) > 128) sx += x + 0.5, sy += y + 0.5, ++n;
    double distance = 1;
    const Eigen::Vector2d expected = render::mpr_pixel(r, sphere, &distance);
    EXPECT_NEAR(distance, 0.0, 1e-12);
    EXPECT_NEAR(sx / n, expected.x(), 0.25);
    EXPECT_NEAR(sy / n, expected.y(), 0.25);
    EXPECT_NEAR(n, kPi * 20 * 20, 0.04 * kPi * 20 * 20);  // radius 10 mm = 20 px
  }
}

TEST(MprWindow, GreyFollowsWindowLevelExactlyOnAConstantRegion) {
  struct Case {
    render::WindowLevel window;
    int hu, grey;
  };
  const Case cases[] = {
      {render::window_preset("soft-tissue"), 100, 166},  // (100 + 160) / 400 = 0.65
      {render::window_preset("lung"), -650, 51},         // (−650 + 950) / 1500 = 0.2
      {render::window_preset("colon"), 40, 158},         // (40 + 1200) / 2000 = 0.62
      {render::window_preset("bone"), 2000, 255},        // above the window
      {render::window_preset("soft-tissue"), -500, 0},   // below it
      {{1, 7}, 7, 128},                                  // a 1 HU window, at its level: 0.5
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.hu);
    const Volume ct(centred_geometry(20), int16_t(c.hu));
    for (const MprPlane plane : kPlanes) {
      MprRequest r = request(plane, {0.3, -0.2, 0.7}, 30, 48);
      r.window = c.window;
      const RgbaImage im = render::render_mpr(ct, r);
      for (int y = 0; y < im.height; ++y)
        for (int x = 0; x < im.width; ++x) {
          const uint8_t* p = im.at(x, y);
          ASSERT_TRUE(p[0] == c.grey && p[1] == c.grey && p[2] == c.grey && p[3] == 255)
              << x << "," << y << ": " << int(p[0]);
        }
    }
  }
}

// HU varying along every axis, with a cross term, so that any axis mix-up shows.
double ramp_hu(const Eigen::Vector3d& p) {
  return 10 * p.x() - 7 * p.y() + 3 * p.z() + 0.1 * p.x() * p.y();
}

TEST(MprGeometry, PermutedAndFlippedGridGivesTheIdentityGridsImage) {
  // Identity grid: x ∈ [−20, 20] (1 mm), y ∈ [−30, 30] (1.5 mm), z ∈ [−40, 40] (2 mm).
  VolumeGeometry ga;
  ga.dims = {41, 41, 41};
  ga.spacing = {1.0, 1.5, 2.0};
  ga.origin = {-20, -30, -40};
  const Volume a = make_volume(ga, ramp_hu);
  // The same voxel centres with i along −y, j along +z, k along −x.
  VolumeGeometry gb;
  gb.dims = {41, 41, 41};
  gb.spacing = {1.5, 2.0, 1.0};
  gb.direction.col(0) = -Eigen::Vector3d::UnitY();
  gb.direction.col(1) = Eigen::Vector3d::UnitZ();
  gb.direction.col(2) = -Eigen::Vector3d::UnitX();
  gb.origin = {20, 30, -40};
  Volume b(gb, int16_t(0));
  for (int k = 0; k < 41; ++k)
    for (int j = 0; j < 41; ++j)
      for (int i = 0; i < 41; ++i) b.at(i, j, k) = a.at(40 - k, 40 - i, j);
  ASSERT_EQ(b.sample_lps({3, -4.5, 6}), a.sample_lps({3, -4.5, 6}));  // the construction itself
  for (const MprPlane plane : kPlanes) {
    SCOPED_TRACE(render::to_string(plane));
    // A field wider than the grid: the black beyond it must match too.
    MprRequest r = request(plane, {1.3, -2.7, 3.1}, 100, 96);
    r.window = {600, 0};
    r.crosshair = true;
    const RgbaImage ia = render::render_mpr(a, r), ib = render::render_mpr(b, r);
    int worst = 0, black = 0;
    std::set<int> greys;
    for (int y = 0; y < 96; ++y)
      for (int x = 0; x < 96; ++x) {
        worst = std::max(worst, std::abs(grey(ia, x, y) - grey(ib, x, y)));
        black += grey(ia, x, y) == 0 && !is_yellow(ia, x, y);
        greys.insert(grey(ia, x, y));
      }
    EXPECT_LE(worst, 1);  // only rounding of a trilinear sum taken in another order
    EXPECT_GT(black, 100);
    EXPECT_GT(greys.size(), 50u);
  }
}

TEST(MprGeometry, RotatedAnisotropicGridShowsTheCylinderRing) {
  // The render tests' cylinder: its grid is rotated 30° about z with 0.75 × 0.75 × 1 mm voxels;
  // the lumen (radius 15 mm) is air, the wall 40 HU, the grid ends 21 mm from the axis.
  const auto ct = default_cylinder_scene()->ct;
  MprRequest r = request(MprPlane::kAxial, {0, 0, 20}, 100, 200);
  r.window = render::window_preset("colon");
  const RgbaImage im = render::render_mpr(*ct, r);
  dump_image("mpr_cylinder_axial", im);
  for (int a = 0; a < 32; ++a) {
    const double t = 2 * kPi * a / 32;
    auto at = [&](double radius) {
      const Eigen::Vector2d px = render::mpr_pixel(r, {radius * cos(t), radius * sin(t), 20});
      return grey(im, int(px.x()), int(px.y()));
    };
    EXPECT_LE(at(10), 30) << a;        // air: (−1000 + 1200) / 2000 · 255 = 25.5
    EXPECT_NEAR(at(18), 158, 2) << a;  // wall: 0.62 · 255
    EXPECT_EQ(at(35), 0) << a;         // beyond the grid
  }
}

TEST(MprCrosshair, YellowOnTheCentreRowAndColumnWithAGap) {
  const Volume ct(centred_geometry(30), int16_t(40));
  for (const int size : {128, 129, 512}) {
    SCOPED_TRACE(size);
    MprRequest r = request(MprPlane::kCoronal, {0, 0, 0}, 50, size);
    r.crosshair = true;
    const RgbaImage im = render::render_mpr(ct, r);
    const int c = size / 2, gap = std::max(2, size / 64);
    int yellow = 0;
    for (int y = 0; y < size; ++y)
      for (int x = 0; x < size; ++x) {
        const bool on_line = (x == c || y == c) && std::max(std::abs(x - c), std::abs(y - c)) > gap;
        ASSERT_EQ(is_yellow(im, x, y), on_line) << x << "," << y;
        yellow += on_line;
      }
    EXPECT_EQ(yellow, 2 * (size - 2 * gap - 1));
    EXPECT_EQ(grey(im, c, c), 128);  // the target's own HU (W400/L40 at 40 HU)
    r.crosshair = false;
    const RgbaImage plain = render::render_mpr(ct, r);
    EXPECT_FALSE(is_yellow(plain, c + gap + 1, c));
  }
}

TEST(MprPixel, CentreIsTheImageCentreAndDistanceIsAlongTheNormal) {
  MprRequest r = request(MprPlane::kAxial, {12, -5, 33}, 200, 511);
  EXPECT_EQ(render::mpr_pixel(r, r.center_lps), Eigen::Vector2d(255.5, 255.5));  // = 511 / 2
  r.size_px = 512;
  EXPECT_EQ(render::mpr_pixel(r, r.center_lps), Eigen::Vector2d(256.5, 256.5));
  // Normals point away from the viewer: superior, posterior, the patient's right.
  const std::pair<MprPlane, Eigen::Vector3d> normals[] = {{MprPlane::kAxial, {0, 0, 1}},
                                                          {MprPlane::kCoronal, {0, 1, 0}},
                                                          {MprPlane::kSagittal, {-1, 0, 0}}};
  for (const auto& [plane, n] : normals) {
    r.plane = plane;
    double distance = 0;
    const Eigen::Vector2d px = render::mpr_pixel(r, r.center_lps + 7 * n, &distance);
    EXPECT_DOUBLE_EQ(distance, 7) << render::to_string(plane);
    EXPECT_NEAR((px - Eigen::Vector2d(256.5, 256.5)).norm(), 0, 1e-9);
  }
  // 10 mm to the patient's left is 10 mm / (200 / 512 mm) pixels to the right in an axial.
  r.plane = MprPlane::kAxial;
  const Eigen::Vector2d left = render::mpr_pixel(r, r.center_lps + Eigen::Vector3d(10, 0, 0));
  EXPECT_NEAR(left.x(), 256.5 + 25.6, 1e-9);
  EXPECT_NEAR(left.y(), 256.5, 1e-9);
}

TEST(MprRequests, RejectsBadRequests) {
  const Volume ct(centred_geometry(5), int16_t(0));
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = INFINITY;
  const std::function<void(MprRequest&)> bad[] = {
      [](MprRequest& r) { r.size_px = 0; },
      [](MprRequest& r) { r.size_px = 4097; },
      [](MprRequest& r) { r.size_px = -3; },
      [](MprRequest& r) { r.field_mm = 0; },
      [](MprRequest& r) { r.field_mm = -10; },
      [&](MprRequest& r) { r.field_mm = nan; },
      [&](MprRequest& r) { r.field_mm = inf; },
      [](MprRequest& r) { r.window.width = 0; },
      [](MprRequest& r) { r.window.width = -400; },
      [&](MprRequest& r) { r.window.width = nan; },
      [&](MprRequest& r) { r.window.level = inf; },
      [&](MprRequest& r) { r.center_lps.y() = nan; },
      [&](MprRequest& r) { r.center_lps.z() = -inf; },
      [](MprRequest& r) { r.plane = MprPlane(3); },
  };
  for (size_t i = 0; i < std::size(bad); ++i) {
    MprRequest r = request(MprPlane::kAxial, {0, 0, 0}, 20, 16);
    bad[i](r);
    EXPECT_THROW((void)render::render_mpr(ct, r), InvalidInputError) << i;
    EXPECT_THROW((void)render::mpr_pixel(r, {0, 0, 0}), InvalidInputError) << i;
  }
  EXPECT_THROW((void)render::render_mpr(Volume(), request(MprPlane::kAxial, {0, 0, 0}, 20, 16)),
               InvalidInputError);
  MprRequest edge = request(MprPlane::kSagittal, {0, 0, 0}, 20, 1);
  EXPECT_EQ(render::render_mpr(ct, edge).width, 1);
}

}  // namespace
}  // namespace colonflat::testing
