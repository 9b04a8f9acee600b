// The viewing side of a precomputed phantom study, against truth.json: the rectangle ↔ body
// links, polyps visible in the flattened image, behind-fold polyps that a fly-through camera
// misses, the endoluminal view of a polyp, and the GPU against the CPU reference.
#include "core/study/study_scene.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <iostream>
#include <optional>

#include "core/common/errors.hpp"
#include "core/phantom/phantom_truth.hpp"
#include "core/render/flat_band.hpp"
#include "core/render/renderer.hpp"
#include "tests/support/study_cache.hpp"
#include "tests/support/temp_dir.hpp"

namespace colonflat {
namespace {
namespace fs = std::filesystem;
using Eigen::Vector3d;

class StudyViews : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    view_ = new StudyView(open_study(testing::small_study_dir()));
    truth_ =
        new phantom::PhantomTruth(phantom::read_truth(testing::small_phantom_dir() / "truth.json"));
  }
  static void TearDownTestSuite() {
    delete view_;
    delete truth_;
  }
  static const StudySegmentView& seg() { return view_->segments.front(); }
  static double voxel_mm() { return view_->ct->geometry().spacing.minCoeff(); }
  static int hu_at(const Vector3d& lps) {
    const Vector3d ijk = view_->ct->geometry().lps_to_index(lps);
    return view_->ct->at(std::lround(ijk.x()), std::lround(ijk.y()), std::lround(ijk.z()));
  }
  static StudyView* view_;
  static phantom::PhantomTruth* truth_;
};
StudyView* StudyViews::view_ = nullptr;
phantom::PhantomTruth* StudyViews::truth_ = nullptr;

// Mean RGB of the pixels of `image` (covering the flat region `r`) within / beyond mm radii of
// (u, v).
Eigen::Vector3d mean_rgb(const render::RgbaImage& image, const render::FlatRequest& r,
                         const Eigen::Vector2d& uv, double from_mm, double to_mm) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  int n = 0;
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) {
      const double u = r.u0 + (x + 0.5) * (r.u1 - r.u0) / image.width;
      const double v = r.v0 + (y + 0.5) * (r.v1 - r.v0) / image.height;
      const double d = (Eigen::Vector2d(u, v) - uv).norm();
      if (d < from_mm || d >= to_mm) continue;
      const uint8_t* p = image.at(x, y);
      sum += Eigen::Vector3d(p[0], p[1], p[2]);
      ++n;
    }
  return n ? Eigen::Vector3d(sum / n) : sum;
}

// A square tile of the rectangle around (u, v), clipped to it.
render::FlatRequest tile_around(const render::RenderScene& s, const Eigen::Vector2d& uv,
                                double half_mm, int px) {
  render::FlatRequest r;
  r.u0 = std::max(0.0, uv.x() - half_mm);
  r.u1 = std::min(s.mesh.width_mm, uv.x() + half_mm);
  r.v0 = std::max(0.0, uv.y() - half_mm);
  r.v1 = std::min(s.mesh.height_mm, uv.y() + half_mm);
  r.width = px;
  r.height = px;
  return r;
}

TEST_F(StudyViews, EachPolypsPlaceInTheRectangleLeadsBackIntoThePolyp) {
  for (const auto& p : truth_->polyps) {
    SCOPED_TRACE("polyp " + std::to_string(p.id));
    const render::WallPoint near = seg().locator->nearest(p.center_lps);
    const auto back = seg().locator->at_uv(near.uv.x(), near.uv.y());
    ASSERT_TRUE(back.has_value());
    EXPECT_LE((back->position_lps - p.center_lps).norm(), p.radius_mm + 1.0);
    // Round trip 3D → (u, v) → 3D: within half a voxel.
    EXPECT_LT((back->position_lps - near.position_lps).norm(), 0.5 * voxel_mm());
    // The normal points into the lumen: air in front of the wall point, tissue behind it.
    EXPECT_LT(hu_at(back->position_lps + 2.0 * back->normal_lps),
              hu_at(back->position_lps - 2.0 * back->normal_lps));
    EXPECT_NEAR(back->camera_s_mm, p.arclength_mm, 40.0);
  }
}

TEST_F(StudyViews, RoundTripFromTheRectangleIsUnderHalfAVoxelEverywhere) {
  const auto& mesh = seg().scene->mesh;
  int checked = 0;
  double worst = 0;
  for (double v = 5; v < mesh.height_mm - 5; v += 37.3)
    for (double u = 1; u < mesh.width_mm - 1; u += 9.7) {
      const auto a = seg().locator->at_uv(u, v);
      if (!a) continue;
      const render::WallPoint b = seg().locator->nearest(a->position_lps);
      const auto c = seg().locator->at_uv(b.uv.x(), b.uv.y());
      ASSERT_TRUE(c.has_value());
      worst = std::max(worst, (c->position_lps - a->position_lps).norm());
      ++checked;
    }
  EXPECT_GT(checked, 200);
  EXPECT_LT(worst, 0.5 * voxel_mm());
}

// The polyp's image in the rectangle: centre and radius (mm) of the uv positions of the flat mesh
// vertices on its head (within its radius + 1 mm of its centre, as test_flat_map counts them).
std::pair<Eigen::Vector2d, double> footprint_in_uv(const render::FlatMesh& mesh,
                                                   const phantom::PolypTruth& p,
                                                   const Eigen::Vector2d& near_uv) {
  std::vector<Eigen::Vector2d> uv;
  for (Eigen::Index v = 0; v < mesh.positions.rows(); ++v)
    if ((mesh.positions.row(v).cast<double>().transpose() - p.center_lps).norm() <=
        p.radius_mm + 1.0) {
      Eigen::Vector2d q = mesh.uv.row(v).cast<double>().transpose();
      q.x() -= mesh.width_mm * std::round((q.x() - near_uv.x()) / mesh.width_mm);
      uv.push_back(q);
    }
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  for (const auto& q : uv) centre += q / double(uv.size());
  double radius = 0;
  for (const auto& q : uv) radius = std::max(radius, (q - centre).norm());
  return {centre, radius};
}

TEST_F(StudyViews, PolypsStandOutFromTheWallAroundThemInTheFlattenedImage) {
  render::Renderer renderer;
  renderer.set_scene(seg().scene);
  const auto& mesh = seg().scene->mesh;
  for (const auto& p : truth_->polyps) {
    SCOPED_TRACE("polyp " + std::to_string(p.id));
    const auto [centre, radius] = footprint_in_uv(mesh, p, seg().locator->nearest(p.center_lps).uv);
    ASSERT_GT(radius, 0.0);
    // Zoomed so that the footprint spans a fifth of the tile, as a reader would look at it.
    Eigen::Vector2d c = centre;
    c.x() = std::clamp(c.x(), 0.0, mesh.width_mm);
    // Visible in at least one reading mode: flat polyps, low over the wall, stand out in the
    // translucent (electronic biopsy) or curvature view rather than in the shaded wall.
    double best = 0;
    std::string seen;
    for (auto mode : {render::RenderMode::kEndoluminal, render::RenderMode::kTranslucent,
                      render::RenderMode::kCurvature}) {
      render::FlatRequest r = tile_around(*seg().scene, c, 5 * radius, 100);
      r.mode = mode;
      const render::RgbaImage image = renderer.render_flat(r);
      const double contrast = (mean_rgb(image, r, centre, 0, 0.5 * radius) -
                               mean_rgb(image, r, centre, 1.5 * radius, 3 * radius))
                                  .norm();
      seen += render::to_string(mode) + " " + std::to_string(contrast) + "; ";
      best = std::max(best, contrast);
    }
    EXPECT_GT(best, 20.0) << seen;
  }
}

// Standard deviation of the luma of `image`'s pixels within [from_mm, to_mm) of (u, v).
double luma_spread(const render::RgbaImage& image, const render::FlatRequest& r,
                   const Eigen::Vector2d& uv, double from_mm, double to_mm) {
  double sum = 0, sq = 0;
  int n = 0;
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) {
      const Eigen::Vector2d q(r.u0 + (x + 0.5) * (r.u1 - r.u0) / image.width,
                              r.v0 + (y + 0.5) * (r.v1 - r.v0) / image.height);
      const double d = (q - uv).norm();
      if (d < from_mm || d >= to_mm) continue;
      const uint8_t* p = image.at(x, y);
      const double l = 0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2];
      sum += l, sq += l * l, ++n;
    }
  return n > 1 ? std::sqrt(std::max(0.0, sq / n - (sum / n) * (sum / n))) : 0.0;
}

// The smooth (B-spline) reconstruction must not trade lesions for smoothness: the polyps of 6 mm
// or more keep their shading contrast against the wall around them (as the test above measures
// it) on average, each at least 85 % of it (the trilinear terraces add contrast of their own),
// and their contrast-to-wall-texture ratio (contrast over the luma spread of the wall ring
// around each) does not fall on average.
TEST_F(StudyViews, SmoothReconstructionKeepsThePolypsVisible) {
  render::Renderer renderer;
  renderer.set_scene(seg().scene);
  const auto& mesh = seg().scene->mesh;
  double sum_before = 0, sum_after = 0, cnr_before = 0, cnr_after = 0;
  int counted = 0;
  for (const auto& p : truth_->polyps) {
    if (2 * p.radius_mm < 6) continue;
    SCOPED_TRACE("polyp " + std::to_string(p.id));
    const auto [centre, radius] = footprint_in_uv(mesh, p, seg().locator->nearest(p.center_lps).uv);
    Eigen::Vector2d c = centre;
    c.x() = std::clamp(c.x(), 0.0, mesh.width_mm);
    double contrast[2], cnr[2];
    for (int k = 0; k < 2; ++k) {
      render::FlatRequest r = tile_around(*seg().scene, c, 5 * radius, 200);
      r.shading.reconstruction =
          k == 0 ? render::Reconstruction::kTrilinear : render::Reconstruction::kCubicBSpline;
      const render::RgbaImage image = renderer.render_flat(r);
      contrast[k] = (mean_rgb(image, r, centre, 0, 0.5 * radius) -
                     mean_rgb(image, r, centre, 1.5 * radius, 3 * radius))
                        .norm();
      cnr[k] = contrast[k] / std::max(1.0, luma_spread(image, r, centre, 1.5 * radius, 3 * radius));
    }
    std::cout << "polyp " << p.id << " (" << 2 * p.radius_mm << " mm"
              << (p.kind == phantom::PolypKind::kFlat ? ", flat" : "") << "): contrast "
              << contrast[0] << " -> " << contrast[1] << ", contrast/wall texture " << cnr[0]
              << " -> " << cnr[1] << "\n";
    EXPECT_GE(contrast[1], 0.85 * contrast[0]);
    sum_before += contrast[0], sum_after += contrast[1];
    cnr_before += cnr[0], cnr_after += cnr[1];
    ++counted;
  }
  ASSERT_GT(counted, 3);
  std::cout << "polyps >= 6 mm: mean contrast " << sum_before / counted << " (trilinear) -> "
            << sum_after / counted << " (cubic B-spline); mean contrast/wall texture "
            << cnr_before / counted << " -> " << cnr_after / counted << "\n";
  EXPECT_GE(sum_after, sum_before);
  EXPECT_GE(cnr_after, cnr_before);
}

// Coarse tiles read their wall points from the surface image (a 0.25 mm grid resampled from the
// flat mesh) instead of rasterising the mesh: at 0.3 mm a pixel every polyp of 6 mm or more keeps
// its contrast against the wall around it (each ≥ 85 %, the mean ≥ 95 % of the mesh's), and the
// whole rectangle at that zoom is the same image (PSNR ≥ 45 dB), on the GPU and the CPU.
TEST_F(StudyViews, CoarseTilesFromTheSurfaceImageShowThePolypsAsTheMeshDoes) {
  const auto& mesh = seg().scene->mesh;
  for (const render::Backend backend : {render::Backend::kAuto, render::Backend::kCpu}) {
    render::RendererOptions from_image, from_mesh;
    from_image.backend = from_mesh.backend = backend;
    from_mesh.flat_surface_image = false;
    render::Renderer image_renderer(from_image), mesh_renderer(from_mesh);
    image_renderer.set_scene(seg().scene);
    mesh_renderer.set_scene(seg().scene);
    SCOPED_TRACE(image_renderer.device());
    constexpr double kPixelMm = 0.3;
    double sum_mesh = 0, sum_image = 0;
    for (const auto& p : truth_->polyps) {
      if (2 * p.radius_mm < 6) continue;
      SCOPED_TRACE("polyp " + std::to_string(p.id));
      const auto [centre, radius] =
          footprint_in_uv(mesh, p, seg().locator->nearest(p.center_lps).uv);
      Eigen::Vector2d c = centre;
      c.x() = std::clamp(c.x(), 0.0, mesh.width_mm);
      const double half = std::max(5 * radius, 6.0);
      render::FlatRequest r = tile_around(*seg().scene, c, half, 1);
      r.width = std::max(8, int(std::round((r.u1 - r.u0) / kPixelMm)));
      r.height = std::max(8, int(std::round((r.v1 - r.v0) / kPixelMm)));
      double contrast[2];
      render::Renderer* renderers[] = {&mesh_renderer, &image_renderer};
      for (int k = 0; k < 2; ++k) {
        const render::RgbaImage image = renderers[k]->render_flat(r);
        contrast[k] = (mean_rgb(image, r, centre, 0, 0.5 * radius) -
                       mean_rgb(image, r, centre, 1.5 * radius, 3 * radius))
                          .norm();
      }
      std::cout << (image_renderer.backend() == render::Backend::kGpu ? "gpu" : "cpu") << " polyp "
                << p.id << ": contrast at " << kPixelMm << " mm/px, mesh " << contrast[0]
                << ", surface image " << contrast[1] << "\n";
      EXPECT_GE(contrast[1], 0.85 * contrast[0]);
      sum_mesh += contrast[0], sum_image += contrast[1];
    }
    EXPECT_GE(sum_image, 0.95 * sum_mesh);
    render::FlatRequest whole;
    whole.u1 = mesh.width_mm;
    whole.v1 = mesh.height_mm;
    whole.width = int(std::round(mesh.width_mm / kPixelMm));
    whole.height = int(std::round(mesh.height_mm / kPixelMm));
    const render::RgbaImage a = image_renderer.render_flat(whole),
                            b = mesh_renderer.render_flat(whole);
    double se = 0;
    for (size_t i = 0; i < a.pixels.size(); ++i)
      if (i % 4 != 3) se += std::pow(double(a.pixels[i]) - double(b.pixels[i]), 2);
    const double psnr = 10 * std::log10(255.0 * 255.0 * double(a.pixels.size()) * 0.75 / se);
    std::cout << "whole rectangle at " << kPixelMm << " mm/px: surface image vs mesh PSNR " << psnr
              << " dB\n";
    EXPECT_GE(psnr, 45.0);
  }
}

// How far ahead of the camera a fly-through reader looks for the wall.
constexpr double kFlyThroughLead = 40.0;

// Whether a fly-through from the rectum sees the polyp: the camera kFlyThroughLead mm before it
// on the centerline, looking along the centerline towards the cecum; the ray towards the polyp's
// centre must not hit anything well before the polyp. nullopt: the polyp is outside the view.
std::optional<bool> fly_through_sees(render::Renderer& renderer, const Centerline& c,
                                     const phantom::PolypTruth& p) {
  const double s = std::max(0.0, c.nearest(p.center_lps).first - kFlyThroughLead);
  render::EndoluminalRequest e;
  e.camera_lps = c.point_at(s);
  e.target_lps = c.point_at(s + 10);
  e.fov_deg = 120;
  e.width = e.height = 256;
  e.mark_target = false;
  Eigen::Vector2d px;
  if (!render::project_to_image(e, p.center_lps, px) || px.x() < 0 || px.y() < 0 ||
      px.x() >= e.width || px.y() >= e.height)
    return std::nullopt;
  const render::EndoluminalImage view = renderer.render_endoluminal(e);
  const float depth = view.depth_mm[size_t(int(px.y())) * e.width + size_t(int(px.x()))];
  return depth >= (p.center_lps - e.camera_lps).norm() - p.radius_mm - 2;
}

TEST_F(StudyViews, BehindFoldPolypsShowInTheFlatImageButHideFromAFlyThroughCamera) {
  render::Renderer renderer;
  renderer.set_scene(seg().scene);
  int behind = 0, open_seen = 0, open_in_view = 0;
  for (const auto& p : truth_->polyps) {
    SCOPED_TRACE("polyp " + std::to_string(p.id));
    const std::optional<bool> seen = fly_through_sees(renderer, seg().centerline, p);
    if (!p.behind_fold) {
      if (seen && !p.submerged) open_seen += *seen, ++open_in_view;
      continue;
    }
    ++behind;
    ASSERT_TRUE(seen.has_value()) << "the polyp is outside the fly-through's field of view";
    EXPECT_FALSE(*seen) << "the fold does not hide it";
    // Yet the flat image shows it: its footprint lies in the rectangle, covered by faces.
    const render::WallPoint w = seg().locator->nearest(p.center_lps);
    EXPECT_LT(w.distance_mm, p.radius_mm);
    EXPECT_TRUE(seg().locator->at_uv(w.uv.x(), w.uv.y()).has_value());
  }
  EXPECT_GT(behind, 0) << "the phantom has no behind-fold polyp to test";
  // The difference: the same camera sees most polyps that are not behind a fold.
  EXPECT_GT(2 * open_seen, open_in_view) << open_seen << " of " << open_in_view << " seen";
}

TEST_F(StudyViews, EndoluminalViewFacingAPolypShowsItAtTheCentre) {
  render::Renderer renderer;
  renderer.set_scene(seg().scene);
  for (const auto& p : truth_->polyps) {
    if (p.submerged) continue;  // under tagged fluid, cleansed away from the air
    SCOPED_TRACE("polyp " + std::to_string(p.id));
    render::EndoluminalRequest e;
    e.camera_lps = p.center_lps + 12.0 * p.normal_lps;
    e.target_lps = p.center_lps;
    e.width = e.height = 128;
    e.fov_deg = 60;
    const render::EndoluminalImage view = renderer.render_endoluminal(e);
    Eigen::Vector2d px;
    ASSERT_TRUE(render::project_to_image(e, p.center_lps, px));
    EXPECT_NEAR(px.x(), 64, 1.0);
    EXPECT_NEAR(px.y(), 64, 1.0);
    // The centre ray hits the polyp: nearer than the wall around it, and in front of its centre.
    const float depth = view.depth_mm[64 * 128 + 64];
    std::vector<float> ring;
    const int ring_px =
        std::min(48, int(std::lround(64.0 * 2.0 * p.radius_mm / (12.0 * std::tan(M_PI / 6)))));
    for (int a = 0; a < 32; ++a) {
      const int x = 64 + int(std::lround(ring_px * std::cos(a * M_PI / 16)));
      const int y = 64 + int(std::lround(ring_px * std::sin(a * M_PI / 16)));
      if (x >= 0 && y >= 0 && x < 128 && y < 128)
        ring.push_back(view.depth_mm[size_t(y) * 128 + x]);
    }
    ASSERT_FALSE(ring.empty());
    std::nth_element(ring.begin(), ring.begin() + ring.size() / 2, ring.end());
    EXPECT_LT(depth, ring[ring.size() / 2] - 0.5) << "centre depth " << depth;
    EXPECT_LE(depth, 12.0 + 0.5);
  }
}

TEST_F(StudyViews, GpuAndCpuAgreeOnThePhantom) {
  render::RendererOptions gpu_options;
  gpu_options.backend = render::Backend::kGpu;
  gpu_options.software_cpu_from_mm_per_pixel = 0;  // the GPU path itself
  std::unique_ptr<render::Renderer> gpu;
  try {
    gpu = std::make_unique<render::Renderer>(gpu_options);
  } catch (const Error& e) {
    GTEST_SKIP() << "no OpenGL 4.5 through EGL here: " << e.what();
  }
  render::RendererOptions cpu_options;
  cpu_options.backend = render::Backend::kCpu;
  render::Renderer cpu(cpu_options);
  gpu->set_scene(seg().scene);
  cpu.set_scene(seg().scene);
  const auto& p = truth_->polyps.front();
  for (auto mode : {render::RenderMode::kEndoluminal, render::RenderMode::kTranslucent}) {
    render::FlatRequest r =
        tile_around(*seg().scene, seg().locator->nearest(p.center_lps).uv, 30, 128);
    r.mode = mode;
    const render::RgbaImage a = gpu->render_flat(r), b = cpu.render_flat(r);
    double mse = 0;
    for (size_t i = 0; i < a.pixels.size(); ++i)
      if (i % 4 != 3) mse += std::pow(double(a.pixels[i]) - double(b.pixels[i]), 2);
    mse /= double(a.pixels.size()) * 0.75;
    const double psnr = mse > 0 ? 10 * std::log10(255.0 * 255.0 / mse) : 99;
    EXPECT_GE(psnr, 35.0) << render::to_string(mode);
  }
}

TEST_F(StudyViews, LocatorRefusesPointsOutsideTheImage) {
  const auto& mesh = seg().scene->mesh;
  const double band = render::flat_band_mm(mesh.width_mm);
  EXPECT_THROW((void)seg().locator->at_uv(-band - 1, 10), InvalidInputError);
  EXPECT_THROW((void)seg().locator->at_uv(mesh.width_mm + band + 1, 10), InvalidInputError);
  EXPECT_THROW((void)seg().locator->at_uv(10, mesh.height_mm + 1), InvalidInputError);
  EXPECT_THROW((void)seg().locator->at_uv(NAN, 10), InvalidInputError);
  EXPECT_THROW((void)seg().locator->nearest(Vector3d(NAN, 0, 0)), InvalidInputError);
}

// The overlap band shows the wall across the cut: every point of it is its twin's wall point,
// map(u) = map(u ± W), to float precision (the flat mesh stores float positions). (The cut line
// itself, u = 0 and u = W, is two copies of the mesh's cut vertices, whose faces at the
// rectangle's corners may differ: it is not sampled.)
TEST_F(StudyViews, TheBandMapsToTheSameWallPointsAsTheirTwins) {
  const auto& mesh = seg().scene->mesh;
  int checked = 0;
  double worst = 0;
  for (double v = 2; v < mesh.height_mm - 2; v += 11.3)
    for (double u = 0.05; u <= mesh.width_mm; u += 0.61) {
      const auto twin = render::flat_twin_u(u, mesh.width_mm);
      if (!twin) continue;
      const auto a = seg().locator->at_uv(u, v), b = seg().locator->at_uv(*twin, v);
      ASSERT_EQ(a.has_value(), b.has_value()) << u << " " << v;
      if (!a) continue;
      worst = std::max(worst, (a->position_lps - b->position_lps).norm());
      ++checked;
    }
  std::printf("band vs twin: %d points, largest 3D difference %.2g mm\n", checked, worst);
  EXPECT_GT(checked, 2000);
  EXPECT_LT(worst, 1e-4);  // float's resolution at the phantom's ~300 mm coordinates is 3e-5 mm
}

// Every polyp's footprint (its head's image: the flat mesh vertices on it, and at least its
// radius) lies whole inside the image u ∈ [−b, W + b] at least once; those the cut splits
// within the rectangle [0, W] are whole in the band.
TEST_F(StudyViews, EveryPolypAppearsWholeInTheImageWithItsBand) {
  const auto& mesh = seg().scene->mesh;
  const double w = mesh.width_mm, band = render::flat_band_mm(w);
  int split_by_the_cut = 0;
  for (const auto& p : truth_->polyps) {
    const Eigen::Vector2d base = seg().locator->nearest(p.base_lps).uv;
    auto [centre, radius] = footprint_in_uv(mesh, p, base);
    radius = std::max(radius, p.radius_mm);
    const double c = render::flat_wrap_u(centre.x(), w);
    const bool split = c - radius < 0 || c + radius > w;
    split_by_the_cut += split;
    bool whole = false;
    for (const double shift : {-w, 0.0, w})
      whole = whole || (c + shift - radius >= -band && c + shift + radius <= w + band);
    std::printf("polyp %d: u %.1f ± %.1f mm of [0, %.1f], band %.1f mm%s\n", p.id, c, radius, w,
                band, split ? ": split by the cut, whole in the band" : "");
    EXPECT_TRUE(whole) << "polyp " << p.id << " at u " << c << " ± " << radius;
  }
  EXPECT_GE(split_by_the_cut, 1) << "no polyp of the phantom lies on the cut: the test shows "
                                    "nothing about the band";
}

TEST(StudyScene, RefusesWhatIsNotAViewableStudy) {
  testing::TempDir tmp;
  EXPECT_THROW(open_study(tmp.path()), InvalidInputError);
  std::ofstream(tmp.path() / "study.json") << "{not json";
  EXPECT_THROW(open_study(tmp.path()), InvalidInputError);
  std::ofstream(tmp.path() / "study.json") << R"({"format": "colonflat-study/1"})";
  EXPECT_THROW(open_study(tmp.path()), InvalidInputError);  // no input, no segments
  StudyDocument doc = read_study_document(testing::small_study_dir() / "study.json");
  write_study_document(tmp.path() / "study.json", doc);
  try {
    (void)open_study(tmp.path());
    ADD_FAILURE() << "a study without its CT opened";
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("cleansed.nii"), std::string::npos) << e.what();
  }
  for (auto& s : doc.segments) s.map.reset();
  write_study_document(tmp.path() / "study.json", doc);
  try {
    (void)open_study(tmp.path());
    ADD_FAILURE() << "a study without a flattened segment opened";
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("no flattened segment"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace colonflat
