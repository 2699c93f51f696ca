// Catmull-Rom centerlines: interpolation, the thesis's tension form, the
// centripetal form's freedom from loops, arc-length sampling and frames.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "roads/profile.h"
#include "roads/spline.h"

using namespace worldsmith::roads;

namespace {

bool segments_cross(Vec2 a, Vec2 b, Vec2 c, Vec2 d) {
  auto o = [](Vec2 p, Vec2 q, Vec2 r) { return (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0]); };
  return o(a, b, c) * o(a, b, d) < 0 && o(c, d, a) * o(c, d, b) < 0;
}

bool self_intersects(const CatmullRom& c, int segment) {
  std::vector<Vec2> p;
  for (int k = 0; k <= 400; ++k) p.push_back(c.position(segment, k / 400.0));
  for (std::size_t i = 0; i + 1 < p.size(); ++i)
    for (std::size_t j = i + 2; j + 1 < p.size(); ++j)
      if (segments_cross(p[i], p[i + 1], p[j], p[j + 1])) return true;
  return false;
}

}  // namespace

TEST(Spline, PassesThroughEveryPoint) {
  const std::vector<Vec2> pts{{0, 0}, {40, 10}, {70, 60}, {130, 55}, {160, 0}};
  for (double alpha : {0.0, 0.5, 1.0}) {
    const CatmullRom c(pts, {alpha});
    ASSERT_EQ(c.segments(), 4);
    for (int s = 0; s < 4; ++s) {
      EXPECT_NEAR(c.position(s, 0.0)[0], pts[std::size_t(s)][0], 1e-9);
      EXPECT_NEAR(c.position(s, 0.0)[1], pts[std::size_t(s)][1], 1e-9);
      EXPECT_NEAR(c.position(s, 1.0)[0], pts[std::size_t(s + 1)][0], 1e-9);
      EXPECT_NEAR(c.position(s, 1.0)[1], pts[std::size_t(s + 1)][1], 1e-9);
    }
  }
}

TEST(Spline, ThesisMatrixFormWithTensionHalfIsClassicCatmullRom) {
  const std::vector<Vec2> p{{0, 0}, {1, 2}, {3, 3}, {4, 1}};
  SplineOptions o;
  o.alpha = 0.0;
  o.ends = SplineOptions::Ends::guides;  // the thesis: first and last points only steer
  const CatmullRom c(p, o);
  ASSERT_EQ(c.segments(), 1);
  const Vec2 mid = c.position(0, 0.5);
  EXPECT_NEAR(mid[0], (-p[0][0] + 9 * p[1][0] + 9 * p[2][0] - p[3][0]) / 16, 1e-12);
  EXPECT_NEAR(mid[1], (-p[0][1] + 9 * p[1][1] + 9 * p[2][1] - p[3][1]) / 16, 1e-12);
  // Tangent at the start: tau * (p2 - p0).
  EXPECT_NEAR(c.derivative(0, 0.0)[0], 0.5 * (p[2][0] - p[0][0]), 1e-12);
  o.tension = 0.0;  // no tension: a straight segment between p1 and p2
  const Vec2 straight = CatmullRom(p, o).position(0, 0.5);
  EXPECT_NEAR(straight[0], 2.0, 1e-12);
  EXPECT_NEAR(straight[1], 2.5, 1e-12);
}

TEST(Spline, CentripetalHasNoLoopWhereUniformLoops) {
  // Two close middle points between far ones: the uniform form loops there.
  const std::vector<Vec2> p{{0, 0}, {0, 3}, {0.2, 3}, {3, 0}};
  SplineOptions o;
  o.ends = SplineOptions::Ends::guides;
  o.alpha = 0.0;
  EXPECT_TRUE(self_intersects(CatmullRom(p, o), 0));
  o.alpha = 0.5;
  EXPECT_FALSE(self_intersects(CatmullRom(p, o), 0));
}

TEST(Spline, SamplesAreEvenlySpacedAlongTheArc) {
  const CatmullRom c({{0, 0}, {100, 30}, {180, 140}, {260, 150}, {300, 60}});
  double fine = 0.0;  // the length of a dense polyline
  for (int s = 0; s < c.segments(); ++s)
    for (int k = 0; k < 20000; ++k) {
      const Vec2 a = c.position(s, k / 20000.0), b = c.position(s, (k + 1) / 20000.0);
      fine += std::hypot(b[0] - a[0], b[1] - a[1]);
    }
  EXPECT_NEAR(c.length(), fine, 1e-6 * fine);
  const auto samples = c.sample(2.0);
  ASSERT_GT(samples.size(), 100u);
  EXPECT_NEAR(samples.back().distance, c.length(), 1e-9);
  for (std::size_t k = 1; k + 1 < samples.size(); ++k) {
    EXPECT_NEAR(samples[k].distance - samples[k - 1].distance, 2.0, 1e-9);
    const double chord = std::hypot(samples[k].position[0] - samples[k - 1].position[0],
                                    samples[k].position[1] - samples[k - 1].position[1]);
    EXPECT_LE(chord, 2.0 + 1e-6);
    EXPECT_GT(chord, 1.99);
    EXPECT_NEAR(std::hypot(samples[k].tangent[0], samples[k].tangent[1]), 1.0, 1e-9);
    EXPECT_NEAR(samples[k].tangent[0] * samples[k].normal[0] + samples[k].tangent[1] * samples[k].normal[1], 0.0,
                1e-12);
  }
}

TEST(Spline, CurvatureOfACircleIsOneOverItsRadius) {
  std::vector<Vec2> p;
  for (int k = 0; k <= 36; ++k)
    p.push_back({100 * std::cos(k * M_PI / 36), 100 * std::sin(k * M_PI / 36)});  // every 5 degrees
  const CatmullRom c(p);
  for (double s : {0.3, 0.5, 0.7}) {
    const auto q = c.at_distance(s * c.length());
    EXPECT_NEAR(q.curvature, 0.01, 0.0005);  // counter-clockwise: turning left
    // The normal points to the centre.
    EXPECT_LT(q.normal[0] * q.position[0] + q.normal[1] * q.position[1], 0.0);
  }
}

TEST(Spline, RefusesTooFewOrRepeatedPoints) {
  EXPECT_THROW(CatmullRom({{0, 0}}), std::invalid_argument);
  EXPECT_THROW(CatmullRom({{0, 0}, {1, 1}, {1, 1}}), std::invalid_argument);
  SplineOptions o;
  o.ends = SplineOptions::Ends::guides;
  EXPECT_THROW(CatmullRom({{0, 0}, {1, 1}, {2, 0}}, o), std::invalid_argument);
  EXPECT_THROW(CatmullRom({{0, 0}, {1, 1}}).sample(0.0), std::invalid_argument);
}

TEST(RoadProfile, NeverSteeperThanTheGradeAndCloseToGentleGround) {
  std::vector<double> bumpy, gentle;
  for (int k = 0; k < 500; ++k) {
    bumpy.push_back(40.0 * std::sin(k * 0.02) + 3.0 * std::sin(k * 0.9) + (k % 7 == 0 ? 5.0 : 0.0));
    gentle.push_back(0.03 * k * 2.0);  // 3 % over samples 2 m apart
  }
  const auto z = road_profile(bumpy, 2.0, 0.08, 20.0);
  ASSERT_EQ(z.size(), bumpy.size());
  for (std::size_t k = 1; k < z.size(); ++k) EXPECT_LE(std::fabs(z[k] - z[k - 1]) / 2.0, 0.08 + 1e-12) << k;
  double ground_grade = 0.0;
  for (std::size_t k = 1; k < bumpy.size(); ++k)
    ground_grade = std::max(ground_grade, std::fabs(bumpy[k] - bumpy[k - 1]) / 2.0);
  EXPECT_GT(ground_grade, 0.5);  // the ground itself is far steeper
  const auto g = road_profile(gentle, 2.0, 0.08, 20.0);
  for (std::size_t k = 0; k < g.size(); ++k) EXPECT_NEAR(g[k], gentle[k], 1e-9);  // a plane stays a plane
  const std::vector<double> flat(10, 7.0);
  EXPECT_EQ(road_profile(flat, 1.0, 0.0, 5.0), flat);
  EXPECT_THROW(road_profile(flat, 0.0, 0.1, 5.0), std::invalid_argument);
}

// A curve a rounding error longer than a whole number of steps ends on its last
// sample, not on one more a hair beyond it (a river ribbon on a real DEM got a
// zero-area quad from that).
TEST(Spline, NoTwoSamplesARoundingErrorApart) {
  const CatmullRom c({{0, 0}, {20 + 5e-9, 0}});
  const auto s = c.sample(10.0);
  ASSERT_EQ(s.size(), 3u);
  EXPECT_DOUBLE_EQ(s.back().distance, c.length());
  for (std::size_t k = 1; k < s.size(); ++k) EXPECT_GT(s[k].distance - s[k - 1].distance, 5.0);
}
