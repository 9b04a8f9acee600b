// The wall chart on an analytic wall: a straight cylinder of radius R and length L flattened to
// its exact rectangle 2πR × L (u = R θ, v = s), charted back to (θ, colon mm).
#include "core/exam/wall_chart.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/common/errors.hpp"

namespace colonflat::exam {
namespace {
using Eigen::Vector3d;
constexpr double kPi = std::numbers::pi;

// A cylinder along +z from z0, its rectangle, and its centerline; `start` the colon mm of its
// rectum end (a second segment after a gap).
StudyWall::Segment cylinder(int id, double radius, double length, double z0, int around = 64) {
  StudyWall::Segment seg;
  seg.id = id;
  FlatMeshFile& f = seg.flat;
  f.width_mm = 2 * kPi * radius;
  f.height_mm = length;
  const int along = int(length) + 1;
  for (int i = 0; i < along; ++i)
    for (int j = 0; j <= around; ++j) {
      const double theta = 2 * kPi * j / around, s = length * i / (along - 1);
      f.position_lps.emplace_back(float(radius * std::cos(theta)), float(radius * std::sin(theta)),
                                  float(z0 + s));
      f.uv.emplace_back(float(radius * theta), float(s));
      f.arclength_mm.push_back(float(s));
      f.qc.push_back(1);
      f.log_area.push_back(0);
    }
  for (int i = 0; i + 1 < along; ++i)
    for (int j = 0; j < around; ++j) {
      const int a = i * (around + 1) + j, b = a + 1, c = a + around + 1, d = c + 1;
      f.triangles.push_back({a, b, d});
      f.triangles.push_back({a, d, c});
    }
  std::vector<Vector3d> points;
  std::vector<double> radii;
  for (int i = 0; i < along; ++i) points.emplace_back(0, 0, z0 + length * i / (along - 1));
  radii.assign(points.size(), radius);
  seg.centerline = Centerline(points, radii);
  return seg;
}

StudyWall wall_of(std::vector<StudyWall::Segment> segments) {
  StudyWall wall;
  std::vector<Centerline> centerlines;
  std::vector<int> ids;
  for (const auto& s : segments) centerlines.push_back(s.centerline), ids.push_back(s.id);
  wall.colon.layout = colon_layout(centerlines, ids, std::vector<bool>(ids.size(), true));
  wall.segments = std::move(segments);
  return wall;
}

TEST(WallChart, ChartsACylinderOntoItsAnglesAndLengths) {
  const double radius = 20, length = 200;
  const WallChart chart = wall_chart(wall_of({cylinder(1, radius, length, 0)}));
  EXPECT_EQ(chart.rows(), 201);
  EXPECT_EQ(chart.columns(), 128);
  double worst = 0;
  for (double c : {0.5, 37.2, 100.0, 199.0})
    for (double theta : {0.1, 1.0, 3.0, 6.2}) {
      const auto p = chart.position_lps({theta, c});
      ASSERT_TRUE(p) << theta << " " << c;
      worst = std::max(
          worst, (*p - Vector3d(radius * std::cos(theta), radius * std::sin(theta), c)).norm());
      const auto in = chart.inward_lps({theta, c});
      ASSERT_TRUE(in);
      EXPECT_NEAR(in->dot(Vector3d(-std::cos(theta), -std::sin(theta), 0)), 1, 1e-3);
    }
  // the chord of a 2.8° column and of the 64-gon's faces: well under a millimetre
  EXPECT_LT(worst, 0.3);
  for (int r = 0; r < chart.rows(); r += 17) {
    EXPECT_NEAR(chart.radius()[r], radius, 0.1);
    for (int c = 0; c < chart.columns(); c += 9) EXPECT_NEAR(chart.relief(r, c), 0, 0.01);
  }
}

TEST(WallChart, NamesTheRectanglePointOfEveryChartPointAndBack) {
  const WallChart chart = wall_chart(wall_of({cylinder(1, 15, 120, 0)}));
  const ChartSegment& s = chart.segments().front();
  EXPECT_NEAR(s.end_mm, 120, 1e-6);
  const ChartPoint p = chart.chart_point(1, 0.25 * s.width_mm, 80);
  EXPECT_NEAR(p.theta, kPi / 2, 1e-9);
  EXPECT_NEAR(p.colon_mm, 80, 0.01);
  EXPECT_NEAR(s.v_at_colon(p.colon_mm), 80, 0.01);
  EXPECT_THROW((void)chart.chart_point(2, 0, 0), InvalidInputError);
  EXPECT_THROW((void)chart.chart_point(1, std::nan(""), 0), InvalidInputError);
}

TEST(WallChart, LeavesACollapsedGapWithoutWall) {
  // two segments 40 mm apart along z: the layout counts the gap; the chart shows no wall there
  const WallChart chart = wall_chart(wall_of({cylinder(1, 15, 100, 0), cylinder(2, 15, 100, 140)}));
  ASSERT_EQ(chart.segments().size(), 2u);
  EXPECT_NEAR(chart.segments()[1].start_mm, 140, 1e-6);
  EXPECT_EQ(chart.segment_at(120), nullptr);
  EXPECT_FALSE(chart.covered(120, 5));
  EXPECT_FALSE(chart.position_lps({1.0, 120}));
  ASSERT_NE(chart.segment_at(150), nullptr);
  EXPECT_EQ(chart.segment_at(150)->id, 2);
  const auto p = chart.position_lps({0.5, 190});
  ASSERT_TRUE(p);
  EXPECT_NEAR(p->z(), 190, 0.3);
}

TEST(WallChart, FramesTheTubeAlongAroundAndIntoTheLumen) {
  const double radius = 20;
  const WallChart chart = wall_chart(wall_of({cylinder(1, radius, 200, 0)}));
  // the ends included: one-sided there, and a point within a row of the last one is its wall
  for (double c : {0.0, 55.5, 199.7, 200.4})
    for (double theta : {0.3, 2.0, 4.4}) {
      const auto f = chart.frame_lps({theta, c});
      ASSERT_TRUE(f) << theta << " " << c;
      EXPECT_NEAR(f->col(0).dot(Vector3d::UnitZ()), 1, 1e-4);
      EXPECT_NEAR(f->col(2).dot(Vector3d(-std::cos(theta), -std::sin(theta), 0)), 1, 1e-3);
      EXPECT_NEAR(f->determinant(), 1, 1e-9);
      EXPECT_LT((f->transpose() * *f - Eigen::Matrix3d::Identity()).norm(), 1e-9);
    }
  EXPECT_NEAR(chart.position_lps({1.0, 200.4})->z(), 200, 0.3);
}

TEST(WallChart, RefusesOptionsThatChartNothing) {
  const StudyWall wall = wall_of({cylinder(1, 15, 50, 0)});
  EXPECT_THROW((void)wall_chart(wall, {0, 128}), InvalidInputError);
  EXPECT_THROW((void)wall_chart(wall, {1, 4}), InvalidInputError);
  EXPECT_THROW((void)wall_chart_from_relief({1, 2, 3}, 2, 8, 1), InvalidInputError);
}

}  // namespace
}  // namespace colonflat::exam
