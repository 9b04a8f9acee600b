// Guards: inconsistent scenes and bad requests are rejected with InvalidInputError and a message
// that says what is wrong, on both backends, before anything is allocated or drawn.
#include <gtest/gtest.h>

#include <functional>
#include <limits>

#include "core/common/errors.hpp"
#include "tests/core/render/render_test_support.hpp"

namespace colonflat::testing {
namespace {

using render::Backend;
using render::EndoluminalRequest;
using render::FlatRequest;
using render::RenderMode;
using render::RenderScene;

const CylinderSpec kSpec;
const double kW = 2 * kPi * kSpec.radius_mm;
const double kNaN = std::numeric_limits<double>::quiet_NaN();

// Expects `fn` to throw InvalidInputError whose message contains `needle`.
void expect_invalid(const std::function<void()>& fn, const std::string& needle) {
  try {
    fn();
    ADD_FAILURE() << "accepted; expected a rejection mentioning \"" << needle << "\"";
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

FlatRequest good_flat() {
  FlatRequest r;
  r.u0 = 10, r.u1 = 20, r.v0 = 30, r.v1 = 40;
  r.width = r.height = 16;
  return r;
}

EndoluminalRequest good_endo() {
  EndoluminalRequest r;
  r.camera_lps = {0, 0, 40};
  r.target_lps = {0, 0, 80};
  r.width = r.height = 16;
  return r;
}

TEST(RenderScene, AcceptsTheCylinder) {
  EXPECT_NO_THROW(render::validate_scene(*make_cylinder_scene()));
}

TEST(RenderScene, RejectsInconsistentScenes) {
  const RenderScene good = *make_cylinder_scene();
  auto check = [&](const std::function<void(RenderScene&)>& mutate, const std::string& needle) {
    RenderScene s = good;
    mutate(s);
    expect_invalid([&] { render::validate_scene(s); }, needle);
  };
  check([](RenderScene& s) { s.ct.reset(); }, "no CT");
  check([](RenderScene& s) { s.mesh.uv.conservativeResize(10, 2); }, "uv has 10 rows");
  check([](RenderScene& s) { s.mesh.camera_s.conservativeResize(5); }, "camera_s");
  check([](RenderScene& s) { s.mesh.faces(3, 1) = int32_t(s.mesh.positions.rows()); },
        "face index");
  check([](RenderScene& s) { s.mesh.faces(0, 0) = -1; }, "face index");
  check([](RenderScene& s) { s.mesh.positions(7, 2) = std::nanf(""); },
        "positions holds a non-finite");
  check([](RenderScene& s) { s.mesh.width_mm = 0; }, "positive, finite width");
  check([](RenderScene& s) { s.mesh.height_mm = INFINITY; }, "positive, finite width");
  check([](RenderScene& s) { s.camera_path.resize(0, 3); }, "camera path is empty");
  check([](RenderScene& s) { s.mesh.scalars["K"].conservativeResize(3); }, "scalar \"K\"");
  check([](RenderScene& s) { s.mesh.faces.resize(0, 3); }, "at least 3 vertices and 1 face");
}

TEST(RenderRequest, RejectsBadFlatRequests) {
  const RenderScene scene = *make_cylinder_scene();
  auto check = [&](const std::function<void(FlatRequest&)>& mutate, const std::string& needle) {
    FlatRequest r = good_flat();
    mutate(r);
    expect_invalid([&] { render::validate_flat_request(scene, r); }, needle);
  };
  EXPECT_NO_THROW(render::validate_flat_request(scene, good_flat()));
  check([](FlatRequest& r) { r.u1 = r.u0; }, "is empty");
  check([](FlatRequest& r) { std::swap(r.v0, r.v1); }, "is empty");
  check([](FlatRequest& r) { r.u0 = kNaN; }, "not finite");
  // u may leave [0, W] by up to a period (the overlap band across the cut), no further.
  EXPECT_NO_THROW(render::validate_flat_request(scene, [] {
    FlatRequest r = good_flat();
    r.u0 = -kW, r.u1 = 2 * kW;
    return r;
  }()));
  check([](FlatRequest& r) { r.u0 = -kW - 1; }, "outside the rectangle");
  check([](FlatRequest& r) { r.u1 = 2 * kW + 0.5; }, "outside the rectangle");
  check([](FlatRequest& r) { r.v1 = kSpec.length_mm + 1; }, "outside the rectangle");
  check([](FlatRequest& r) { r.v0 = 200, r.v1 = 300; }, "outside the rectangle");
  check([](FlatRequest& r) { r.width = 0; }, "is empty");
  check([](FlatRequest& r) { r.height = -5; }, "is empty");
  check([](FlatRequest& r) { r.width = 16385; }, "per side");
  check([](FlatRequest& r) { r.width = r.height = 9000; }, "pixels");  // 81 Mpixel
  check([](FlatRequest& r) { r.mode = RenderMode::kDistortion; }, "needs shading.overlay");
  check(
      [](FlatRequest& r) {
        r.mode = RenderMode::kDistortion;
        r.shading.overlay = "beltrami";
      },
      "no per-vertex scalar \"beltrami\"");
  check([](FlatRequest& r) { r.shading.search_step_mm = 0; }, "search_step_mm");
  check(
      [](FlatRequest& r) {
        r.shading.search_forward_mm = 50;
        r.shading.search_step_mm = 0.02f;
      },
      "steps (at most 1024)");
  check([](FlatRequest& r) { r.shading.bisection_steps = 100; }, "bisection_steps");
  check([](FlatRequest& r) { r.shading.wall_threshold_hu = std::nanf(""); }, "wall_threshold_hu");
  check([](FlatRequest& r) { r.shading.biopsy_samples = 0; }, "biopsy_samples");
  check([](FlatRequest& r) { r.shading.tissue_rgb[1] = 2; }, "tissue colour");
  check([](FlatRequest& r) { r.shading.search_back_max_mm = r.shading.search_back_mm / 2; },
        "search_back_max_mm");
}

TEST(RenderRequest, RejectsBadEndoluminalRequests) {
  auto check = [&](const std::function<void(EndoluminalRequest&)>& mutate,
                   const std::string& needle) {
    EndoluminalRequest r = good_endo();
    mutate(r);
    expect_invalid([&] { render::validate_endoluminal_request(r); }, needle);
  };
  EXPECT_NO_THROW(render::validate_endoluminal_request(good_endo()));
  check([](EndoluminalRequest& r) { r.target_lps = r.camera_lps; }, "coincides with the camera");
  check([](EndoluminalRequest& r) { r.camera_lps.x() = kNaN; }, "finite");
  check([](EndoluminalRequest& r) { r.fov_deg = 0; }, "field of view");
  check([](EndoluminalRequest& r) { r.fov_deg = 175; }, "field of view");
  check([](EndoluminalRequest& r) { r.up_lps = {0, 0, 1}; }, "parallel");
  check([](EndoluminalRequest& r) { r.mode = RenderMode::kDistortion; }, "flat mesh");
  check([](EndoluminalRequest& r) { r.width = 0; }, "is empty");
  check([](EndoluminalRequest& r) { r.height = 20000; }, "per side");
  check([](EndoluminalRequest& r) { r.step_mm = 0; }, "step_mm");
  check([](EndoluminalRequest& r) { r.max_distance_mm = -1; }, "max_distance_mm");
  check([](EndoluminalRequest& r) { r.shading.curvature_range_per_mm = 0; },
        "curvature_range_per_mm");
}

TEST(RenderRequest, LimitsAreConfigurable) {
  const RenderScene scene = *make_cylinder_scene();
  render::ImageLimits small;
  small.max_side = 8;
  small.max_pixels = 40;
  FlatRequest r = good_flat();
  r.width = r.height = 8;
  expect_invalid([&] { render::validate_flat_request(scene, r, small); }, "exceeds 40 pixels");
  r.width = r.height = 6;
  EXPECT_NO_THROW(render::validate_flat_request(scene, r, small));
}

class RendererGuards : public ::testing::TestWithParam<Backend> {};

TEST_P(RendererGuards, RejectBadRequestsBeforeRendering) {
  render::Renderer& r = cylinder_renderer(GetParam());
  if (GetParam() != Backend::kCpu) COLONFLAT_REQUIRE_GPU(r);
  FlatRequest flat = good_flat();
  flat.u0 = -kW - 3;  // beyond the periodic repeat
  EXPECT_THROW((void)r.render_flat(flat), InvalidInputError);
  flat = good_flat();
  flat.width = 1 << 15;
  EXPECT_THROW((void)r.render_flat(flat), InvalidInputError);
  EndoluminalRequest endo = good_endo();
  endo.fov_deg = 180;
  EXPECT_THROW((void)r.render_endoluminal(endo), InvalidInputError);
  // A rejected request leaves the renderer usable, on the same backend.
  const Backend before = r.backend();
  EXPECT_NO_THROW((void)r.render_flat(good_flat()));
  EXPECT_EQ(r.backend(), before);
}

INSTANTIATE_TEST_SUITE_P(Backends, RendererGuards, kBothBackends, backend_name);

TEST(RenderRequest, RendererWithoutSceneRefuses) {
  render::RendererOptions options;
  options.software_cpu_from_mm_per_pixel = 0;  // hold the GPU path itself to the CPU
  options.backend = Backend::kCpu;
  render::Renderer r(options);
  EXPECT_THROW((void)r.render_flat(good_flat()), Error);
  EXPECT_THROW(r.set_scene(nullptr), InvalidInputError);
}

TEST(RenderRequest, ModeNamesRoundTrip) {
  for (const RenderMode m : {RenderMode::kEndoluminal, RenderMode::kTranslucent,
                             RenderMode::kCurvature, RenderMode::kDistortion})
    EXPECT_EQ(render::parse_render_mode(render::to_string(m)), m);
  EXPECT_THROW(render::parse_render_mode("xray"), InvalidInputError);
}

}  // namespace
}  // namespace colonflat::testing
