// Road planning: the A* road keeps its grade where the straight line cannot,
// avoids water, shares existing roads, is deterministic and says where it got
// stuck; the thesis's tile heuristic reaches, checks and fails as described.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <span>
#include <stdexcept>

#include "terrain/noise.h"
#include "roads/plan.h"
#include "roads/profile.h"
#include "roads/spline.h"

using namespace worldsmith;
using roads::Vec2;

namespace {

// 257 x 257 samples, 2 m apart: a 512 m square with its origin at (0, 0).
mesh::Heightfield make_field(const std::function<double(double, double)>& z, int n = 257, double spacing = 2.0) {
  mesh::Heightfield f(n, n, spacing, 0.0, 0.0);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) f.at(i, j) = float(z(i * spacing, j * spacing));
  return f;
}

// Bilinear ground height, written out here rather than taken from the planner.
double ground(const mesh::Heightfield& f, double x, double y) {
  const double fx = std::clamp(x / f.spacing(), 0.0, f.width() - 1.0),
               fy = std::clamp(y / f.spacing(), 0.0, f.height() - 1.0);
  const int i = std::min(int(fx), f.width() - 2), j = std::min(int(fy), f.height() - 2);
  const double u = fx - i, v = fy - j;
  return (f.at(i, j) * (1 - u) + f.at(i + 1, j) * u) * (1 - v) +
         (f.at(i, j + 1) * (1 - u) + f.at(i + 1, j + 1) * u) * v;
}

struct Along {
  std::vector<roads::SplineSample> s;
  std::vector<double> z;
};
Along along(const mesh::Heightfield& f, const std::vector<Vec2>& ctrl) {
  Along a;
  a.s = roads::CatmullRom(ctrl).sample(1.0);
  for (const auto& p : a.s) a.z.push_back(ground(f, p.position[0], p.position[1]));
  return a;
}

// The steepest raw ground grade along the road's spline over `baseline` metres.
double max_grade(const mesh::Heightfield& f, const std::vector<Vec2>& ctrl, double baseline) {
  const Along a = along(f, ctrl);
  const auto b = std::size_t(std::lround(baseline));
  double g = 0;
  for (std::size_t i = 0; i + b < a.z.size(); ++i)
    g = std::max(g, std::fabs(a.z[i + b] - a.z[i]) / (a.s[i + b].distance - a.s[i].distance));
  return g;
}

// The deepest cut or fill road_profile needs along the spline.
double max_cut_fill(const mesh::Heightfield& f, const std::vector<Vec2>& ctrl, double grade) {
  const Along a = along(f, ctrl);
  const auto z = roads::road_profile(a.z, 1.0, grade, 16.0);
  double m = 0;
  for (std::size_t i = 0; i < z.size(); ++i) m = std::max(m, std::fabs(z[i] - a.z[i]));
  return m;
}

std::vector<Vec2> plan(const mesh::Heightfield& f, Vec2 a, Vec2 b, const roads::PlanCosts& c = {}) {
  const std::vector<Vec2> through{a, b};
  return roads::plan_astar({&f, {}, {}}, through, c);
}

// North-south ridges 30 m high and 128 m apart (flanks 74 % steep), flattened in a pass
// around y = 400. The lines x = 64 and x = 448 sit at mid-height, level along y.
double ridges(double x, double y) {
  return 15.0 * std::sin(2 * M_PI * x / 128.0) * (1.0 - std::exp(-(y - 400.0) * (y - 400.0) / 3600.0));
}

// Gentle fBm hills: three Perlin octaves from a 256 m wavelength, about +-15 m.
double hills(std::uint32_t seed, double x, double y) {
  double z = 0, amp = 15.0, freq = 1.0 / 256.0;
  for (int o = 0; o < 3; ++o, amp *= 0.5, freq *= 2.0)
    z +=
        amp * terrain::noise_at(terrain::NoiseBasis::perlin, seed + std::uint32_t(o), float(x * freq), float(y * freq));
  return z;
}

// The planner's promise (plan.h): over one cell (2 m here) the spline's ground grade
// exceeds max_grade by at most 10 % where the grid path kept the limit. The extra
// 0.002 covers sampling the spline at other points than the planner did.
constexpr double kGrade = 0.08;
constexpr double kGradeTolerance = 0.1 * kGrade + 0.002;

}  // namespace

TEST(PlanAstar, RidgesTakeThePassWhereTheStraightLineCannot) {
  const auto f = make_field(ridges);
  const Vec2 a{64, 100}, b{448, 100};
  const auto road = plan(f, a, b);
  const double planned = max_grade(f, road, 2.0), straight = max_grade(f, {a, b}, 2.0);
  EXPECT_LE(planned, kGrade + kGradeTolerance);
  EXPECT_GT(straight, 0.6);
  double north = 0;
  for (const auto& s : roads::CatmullRom(road).sample(1.0)) north = std::max(north, s.position[1]);
  EXPECT_GT(north, 380.0);  // it went over the pass
  EXPECT_LT(north, 420.0);
  EXPECT_LT(max_cut_fill(f, road, kGrade), 1.0);
  EXPECT_GT(max_cut_fill(f, {a, b}, kGrade), 10.0);
}

// A cheap strip along the south edge draws the road onto the border; with a
// margin the whole road (deck, verges, shoulders) keeps off it.
TEST(PlanAstar, KeepsItsMarginFromTheWorldsEdge) {
  const auto f = make_field([](double, double) { return 0.0; });
  auto penalty = [](int j, std::span<float> row) { std::fill(row.begin(), row.end(), j < 3 ? 1.0f : 20.0f); };
  const std::vector<Vec2> through{{40, 40}, {470, 40}};
  auto nearest_edge = [&](const roads::PlanCosts& c) {
    double d = 1e300;
    for (const auto& s : roads::CatmullRom(roads::plan_astar({&f, penalty, {}}, through, c)).sample(0.5))
      d = std::min({d, s.position[0], s.position[1], 512.0 - s.position[0], 512.0 - s.position[1]});
    return d;
  };
  roads::PlanCosts c;
  EXPECT_LT(nearest_edge(c), 4.0);
  c.edge_margin = 9.0;
  EXPECT_GE(nearest_edge(c), 9.0);
}

TEST(PlanAstar, AnEdgeOverAThinWallIsNotFlat) {
  // A 3 m wall, 2 m thick, along x = 250 for y < 400; start and end level on either side.
  // A (2, 1) move at 2 m cells spans the wall: only the sampled sub-steps see it.
  const auto f = make_field([](double x, double y) { return std::fabs(x - 250) <= 1.0 && y < 400 ? 3.0 : 0.0; });
  const auto road = plan(f, {100, 100}, {400, 100});
  double highest = 0;
  for (double z : along(f, road).z) highest = std::max(highest, z);
  EXPECT_LT(highest, 0.5);
}

TEST(PlanAstar, FbmRoadsKeepTheGradeAlongTheirSplines) {
  const std::vector<std::pair<Vec2, Vec2>> legs{
      {{20, 20}, {490, 490}}, {{20, 490}, {490, 20}}, {{256, 10}, {256, 500}}};
  for (std::uint32_t seed : {2u, 3u}) {
    const auto f = make_field([&](double x, double y) { return hills(seed * 10, x, y); });
    for (int coarse : {1, 4}) {  // single level, and 8 m cells steering 2 m cells
      roads::PlanCosts c;
      c.coarse_factor = coarse;
      for (const auto& [a, b] : legs) {
        const auto road = plan(f, a, b, c);
        EXPECT_LE(max_grade(f, road, 2.0), kGrade + kGradeTolerance) << "seed " << seed << " coarse " << coarse;
        EXPECT_LT(max_cut_fill(f, road, kGrade), 1.0) << "seed " << seed << " coarse " << coarse;
      }
    }
  }
}

TEST(PlanAstar, AvoidsWaterWhenItIsExpensive) {
  // A shallow bowl 0.6 m deep, 80 m in radius, flooded below -0.3 m (57 m in radius).
  const auto f = make_field([](double x, double y) {
    const double r2 = ((x - 256) * (x - 256) + (y - 256) * (y - 256)) / 6400.0;
    return -0.6 * std::max(0.0, 1.0 - r2);
  });
  auto wet_fraction = [&](double penalty) {
    roads::PlanCosts c;
    c.water_level = -0.3;
    c.water_penalty = penalty;
    const Along a = along(f, plan(f, {40, 256}, {472, 256}, c));
    return double(std::count_if(a.z.begin(), a.z.end(), [](double z) { return z < -0.3; })) / double(a.z.size());
  };
  EXPECT_EQ(wet_fraction(50.0), 0.0);
  EXPECT_GT(wet_fraction(1.0), 0.2);  // neutral water: straight across
}

TEST(PlanAstar, SecondRoadSharesTheFirstRoadsTrunk) {
  const auto f = make_field([](double, double) { return 0.0; });
  const auto first = plan(f, {20, 300}, {490, 300});
  const auto trunk = roads::CatmullRom(first).sample(1.0);
  std::vector<std::uint8_t> existing(f.size(), 0);
  for (const auto& s : trunk)  // a 5 m wide road
    for (int j = -2; j <= 2; ++j)
      for (int i = -2; i <= 2; ++i) {
        const int x = int(std::lround(s.position[0] / 2)) + i, y = int(std::lround(s.position[1] / 2)) + j;
        if (x >= 0 && y >= 0 && x < f.width() && y < f.height() && i * i + j * j <= 2)
          existing[std::size_t(y) * f.width() + x] = 1;
      }
  auto shared = [&](double reuse) {
    roads::PlanCosts c;
    c.reuse_factor = reuse;
    const std::vector<Vec2> through{{20, 240}, {490, 240}};
    const auto a = along(f, roads::plan_astar({&f, {}, existing}, through, c));
    double on = 0;  // samples of the second road on a cell of the first
    for (const auto& s : a.s)
      on += existing[std::size_t(std::lround(s.position[1] / 2)) * f.width() +
                     std::size_t(std::lround(s.position[0] / 2))];
    return on / double(a.s.size());
  };
  EXPECT_GT(shared(0.5), 0.5);  // up 60 m, along the trunk at half price, down again
  EXPECT_EQ(shared(1.0), 0.0);  // no discount: straight
}

TEST(PlanAstar, DeterministicWithExactEndsAndWaypoints) {
  const auto f = make_field([](double x, double y) { return hills(7, x, y); });
  const std::vector<Vec2> through{{13.7, 21.3}, {250.5, 301.25}, {497.1, 60.9}};
  const auto one = roads::plan_astar({&f, {}, {}}, through, {});
  const auto two = roads::plan_astar({&f, {}, {}}, through, {});
  EXPECT_EQ(one, two);
  ASSERT_GE(one.size(), 3u);
  EXPECT_EQ(one.front(), through[0]);
  EXPECT_EQ(one.back(), through[2]);
  EXPECT_NE(std::find(one.begin(), one.end(), through[1]), one.end());
  for (std::size_t k = 1; k < one.size(); ++k)
    EXPECT_GT(std::hypot(one[k][0] - one[k - 1][0], one[k][1] - one[k - 1][1]), 1e-6);
}

TEST(PlanAstar, UnreachableMesaTopThrowsWithWhereItGotStuck) {
  // A mesa 30 m high, 40 m in radius, with 4 m of cliff: 750 % steep.
  const auto f = make_field([](double x, double y) {
    const double r = std::hypot(x - 256, y - 256);
    return 30.0 * std::clamp((44.0 - r) / 4.0, 0.0, 1.0);
  });
  try {
    plan(f, {40, 40}, {256, 256});
    FAIL() << "expected a PlanError";
  } catch (const roads::PlanError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("8% grade limit"), std::string::npos) << what;
    EXPECT_NE(what.find("stuck at ("), std::string::npos) << what;
    EXPECT_GT(e.distance_to_goal, 40.0);  // at the cliff foot, not on top
    EXPECT_LT(e.distance_to_goal, 48.0);
    EXPECT_NEAR(std::hypot(e.closest[0] - 256, e.closest[1] - 256), e.distance_to_goal, 1e-9);
  }
}

TEST(PlanAstar, RejectsBadInput) {
  const auto f = make_field([](double, double) { return 0.0; });
  EXPECT_THROW(plan(f, {-1, 10}, {100, 100}), std::invalid_argument);
  EXPECT_THROW(plan(f, {10, 10}, {100, 600}), std::invalid_argument);
  EXPECT_THROW(plan(f, {10, 10}, {10, 10}), std::invalid_argument);
  const std::vector<Vec2> through{{10, 10}, {100, 100}};
  for (const float bad : {0.0f, -1.0f, std::numeric_limits<float>::quiet_NaN()}) {
    auto penalty = [&](int j, std::span<float> row) { std::fill(row.begin(), row.end(), j == 200 ? bad : 1.0f); };
    EXPECT_THROW(roads::plan_astar({&f, penalty, {}}, through, {}), std::invalid_argument) << bad;
  }
  const std::vector<std::uint8_t> short_mask(10, 0);
  EXPECT_THROW(roads::plan_astar({&f, {}, short_mask}, through, {}), std::invalid_argument);
  EXPECT_THROW(roads::plan_astar({&f, {}, {}, short_mask}, through, {}), std::invalid_argument);
  roads::PlanInputs negative{&f, {}, {}, {}, -1};
  EXPECT_THROW(roads::plan_astar(negative, through, {}), std::invalid_argument);
}

namespace {

// The thesis's test, written out: from a control point, every point along the straight
// segment every metre rises or falls at most max_grade times its distance.
bool thesis_along_ok(const mesh::Heightfield& f, Vec2 p, Vec2 q, double g) {
  const double l = std::hypot(q[0] - p[0], q[1] - p[1]), zp = ground(f, p[0], p[1]);
  for (int k = 1; k <= int(l); ++k) {
    const double t = k / l;
    if (std::fabs(ground(f, p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])) - zp) > g * k + 1e-6) return false;
  }
  return true;
}

double gentle(double x, double y) { return 0.01 * x + 1.5 * std::sin(x / 40.0) * std::sin(y / 50.0); }

}  // namespace

TEST(PlanThesis, ReachesTheEndOnGentleTerrainKeepingItsSlopeTest) {
  const auto f = make_field(gentle);
  const Vec2 a{30, 30}, b{480, 470};
  const roads::ThesisOptions o;
  const auto road = roads::plan_thesis(f, a, b, o);
  ASSERT_GE(road.size(), 3u);
  EXPECT_EQ(road.front(), a);
  EXPECT_EQ(road.back(), b);
  for (std::size_t k = 1; k < road.size(); ++k) EXPECT_TRUE(thesis_along_ok(f, road[k - 1], road[k], o.max_grade)) << k;
  // Consecutive points lie in neighbouring tiles.
  for (std::size_t k = 1; k < road.size(); ++k) {
    EXPECT_LE(std::fabs(std::floor(road[k][0] / o.tile_m) - std::floor(road[k - 1][0] / o.tile_m)), 1.0);
    EXPECT_LE(std::fabs(std::floor(road[k][1] / o.tile_m) - std::floor(road[k - 1][1] / o.tile_m)), 1.0);
  }
}

TEST(PlanThesis, DeterministicBySeed) {
  const auto f = make_field(gentle);
  roads::ThesisOptions o;
  o.seed = 42;
  const auto one = roads::plan_thesis(f, {30, 30}, {480, 470}, o);
  EXPECT_EQ(one, roads::plan_thesis(f, {30, 30}, {480, 470}, o));
  bool differs = false;
  for (std::uint64_t s = 0; s < 4 && !differs; ++s) {
    o.seed = s;
    differs = roads::plan_thesis(f, {30, 30}, {480, 470}, o) != one;
  }
  EXPECT_TRUE(differs);
}

TEST(PlanThesis, ThrowsWhenBoxedIn) {
  // The start sits in a crater: a ring wall 20 m high between 30 and 40 m from it.
  const auto f = make_field([](double x, double y) {
    const double r = std::hypot(x - 256, y - 256);
    return r > 30 && r < 40 ? 20.0 : 0.0;
  });
  try {
    roads::plan_thesis(f, {256, 256}, {480, 480}, {});
    FAIL() << "expected a PlanError";
  } catch (const roads::PlanError& e) {
    EXPECT_NE(std::string(e.what()).find("8%"), std::string::npos) << e.what();
    EXPECT_LT(std::hypot(e.closest[0] - 256, e.closest[1] - 256), 31.0);  // never left the crater
  }
}

TEST(PlanThesis, ItsSlopeTestMissesNarrowRidgesThatAstarRespects) {
  // Ridges 2 m high and a few metres wide every 40 m, with a gap at 400 < y < 440. The
  // thesis's test compares every point with the current control point only, so a ridge
  // 25 m or more ahead passes it; the road then climbs flanks ~50 % steep.
  const auto f = make_field([](double x, double y) {
    const double u = std::fmod(x, 40.0) - 20.0;
    return y > 400 && y < 440 ? 0.0 : 2.0 * std::exp(-u * u / 8.0);
  });
  const Vec2 a{30, 100}, b{490, 100};
  int reached = 0;
  for (std::uint64_t seed = 0; seed < 8; ++seed) {
    roads::ThesisOptions o;
    o.seed = seed;
    try {
      const auto road = roads::plan_thesis(f, a, b, o);
      ++reached;
      EXPECT_GT(max_grade(f, road, 2.0), 0.3) << "seed " << seed;
    } catch (const roads::PlanError&) {  // the heuristic often fails here: it is random
    }
  }
  EXPECT_GE(reached, 1);
  EXPECT_LE(max_grade(f, plan(f, a, b), 2.0), kGrade + kGradeTolerance);  // A* takes the gap
}
