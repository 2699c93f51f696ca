// Water from the drainage: a valley with a basin on its floor holds one lake
// at its spill level, whose outline is where the ground meets that level; the
// valley's river enters and leaves it, never rises, and sits above its carved
// bed; small pits are filled; the same input gives the same bits.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "mesh/bilinear.h"
#include "mesh/distance.h"
#include "mesh/error.h"
#include "qa/mesh_checks.h"
#include "water/water.h"

using namespace worldsmith;

namespace {

// A V-shaped valley falling south to the world's edge, a round basin 3 m deep
// on its floor, and a 1 m pit on a flank.
mesh::Heightfield valley(int n = 161) {
  mesh::Heightfield h(n, n, 1.0, 0.0, 0.0);
  const double c = (n - 1) / 2.0;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const double r = std::hypot(i - c, j - 100.0);
      double z = 0.05 * j + 0.1 * std::abs(i - c) - (r < 20 ? 3.0 * (1 - (r / 20) * (r / 20)) : 0.0);
      if (std::hypot(i - 30.0, j - 40.0) < 2.0) z -= 1.0;
      h.at(i, j) = float(z);
    }
  return h;
}

water::WaterParams params() {
  water::WaterParams p;
  p.lake_min_area = 300;
  p.river_min_area = 1000;
  return p;
}

double ground(const mesh::Heightfield& h, double x, double y) {
  return mesh::bilinear([&](int i, int j) { return double(h.at(i, j)); }, x, y, h.width(), h.height());
}

}  // namespace

TEST(Water, AValleyBasinHoldsAFlatLakeWhoseOutlineIsWhereTheGroundMeetsIt) {
  mesh::Heightfield h = valley();
  const mesh::Heightfield before = h;
  const water::Water w = water::build_water(h, params());
  ASSERT_EQ(w.lakes.size(), 1u);
  const water::Lake& lake = w.lakes[0];
  EXPECT_FALSE(lake.sea);
  // The spill level: where the valley floor leaves the basin (j = 80, 0.05 * 80 = 4 m).
  EXPECT_NEAR(lake.level, 4.0, 0.06);
  EXPECT_GT(lake.max_depth, 2.0);
  ASSERT_FALSE(lake.outline.empty());
  double worst = 0;
  auto river_sample = [&](int i, int j) {
    const std::size_t k = std::size_t(j) * std::size_t(h.width()) + std::size_t(i);
    return w.at(k) && w.at(k)->surface != float(lake.level);
  };
  for (const auto& ring : lake.outline)
    for (const auto& q : ring) {
      const int i = int(q[0]), j = int(q[1]);
      if (river_sample(i, j) || river_sample(i + 1, j) || river_sample(i, j + 1) || river_sample(i + 1, j + 1))
        continue;  // where a river's carved bed leaves the lake
      worst = std::max(worst, std::abs(ground(h, q[0], q[1]) - lake.level));
    }
  EXPECT_LT(worst, 0.05);  // within the 1/32-sample corner margin and the 1/256 m grid
  // Every sample under the lake's surface is water at that one level.
  std::size_t wet = 0;
  for (std::size_t k = 0; k < h.size(); ++k)
    if (w.at(k) && w.at(k)->surface == float(lake.level)) {
      ++wet;
      EXPECT_LE(h.data()[k], lake.level);
    }
  EXPECT_GT(double(wet), 0.8 * lake.area);
  // The pit on the flank is filled, and no closed depression deeper than 0.5 m is left outside water.
  EXPECT_GE(w.filled_pits, 1u);
  EXPECT_GT(h.at(30, 40), before.at(30, 40) + 0.5f);
  EXPECT_EQ(w.pit_area_outside_water, 0.0);
}

// A declared level (a biotope's water_level) holds its own lake at that level,
// below the basin's spill; one that would spill off the world is refused by name.
TEST(Water, ADeclaredLevelHoldsALakeThereAndOneRunningOffTheWorldIsRefused) {
  mesh::Heightfield natural = valley();
  const water::Water nw = water::build_water(natural, params());
  ASSERT_EQ(nw.lakes.size(), 1u);
  mesh::Heightfield h = valley();
  water::WaterParams p = params();
  p.declared.push_back({"w.json: /biotopes/1/water_level", 3.0, {std::uint32_t(100 * h.width() + 80)}});
  const water::Water w = water::build_water(h, p);
  ASSERT_EQ(w.lakes.size(), 1u);
  EXPECT_EQ(w.lakes[0].level, 3.0);
  EXPECT_LT(w.lakes[0].area, nw.lakes[0].area);
  EXPECT_GT(w.lakes[0].area, 100.0);
  for (std::size_t k = 0; k < h.size(); ++k)
    if (w.at(k) && w.at(k)->surface == 3.0f) EXPECT_LE(h.data()[k], 3.0f);
  mesh::Heightfield high = valley();
  p.declared[0].level = 8.0;  // above the valley's mouth at the south edge
  try {
    water::build_water(high, p);
    FAIL() << "a lake running off the world was made";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("w.json: /biotopes/1/water_level: a lake at 8.0"), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("would run off the world's edge at ("), std::string::npos) << e.what();
  }
}

TEST(Water, RiversDescendSitAboveTheirBedsAndEndInTheLakeOrAtTheEdge) {
  mesh::Heightfield h = valley();
  const water::Water w = water::build_water(h, params());
  ASSERT_FALSE(w.rivers.empty());
  bool into_lake = false, from_lake_to_edge = false;
  for (const auto& r : w.rivers) {
    ASSERT_GE(r.points.size(), 2u);
    for (std::size_t k = 1; k < r.points.size(); ++k) {
      EXPECT_LE(r.points[k].position[2], r.points[k - 1].position[2]);
      EXPECT_GE(r.points[k].width, r.points[k - 1].width - 1e-9);  // wider downstream
    }
    for (const auto& q : r.points) EXPECT_GE(q.position[2], ground(h, q.position[0], q.position[1]) - 1e-3);
    if (r.end == water::River::End::lake) {
      into_lake = true;
      EXPECT_DOUBLE_EQ(r.points.back().position[2], w.lakes[std::size_t(r.into)].level);
    }
    if (r.end == water::River::End::edge) {
      from_lake_to_edge |= r.points.front().position[1] < 100 && r.points.front().position[1] > 70;
      EXPECT_LT(r.points.back().position[1], 1.5);  // the valley's mouth is the south edge
    }
  }
  EXPECT_TRUE(into_lake);
  EXPECT_TRUE(from_lake_to_edge);
}

TEST(Water, MeshesFaceUpAndTheSameInputGivesTheSameBits) {
  mesh::Heightfield a = valley(), b = valley();
  const water::Water wa = water::build_water(a, params()), wb = water::build_water(b, params());
  EXPECT_EQ(a.data().size(), b.data().size());
  EXPECT_TRUE(std::equal(a.data().begin(), a.data().end(), b.data().begin()));
  EXPECT_EQ(wa.mask, wb.mask);
  const auto meshes = water::water_meshes(wa);
  ASSERT_EQ(meshes.size(), wa.lakes.size() + wa.rivers.size());
  for (const auto& m : meshes) {
    ASSERT_FALSE(m.triangles.empty()) << m.name;
    for (const auto& t : m.triangles) {
      const auto &p = m.positions[t[0]], &q = m.positions[t[1]], &r = m.positions[t[2]];
      EXPECT_GT((q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0]), 0.0) << m.name;
    }
  }
}

TEST(Water, GroundBelowSeaLevelOpenToTheEdgeIsSeaAndRiversEndInIt) {
  mesh::Heightfield h = valley();
  water::WaterParams p = params();
  p.sea_level = 1.0;  // the valley's mouth, 20 m inland
  const water::Water w = water::build_water(h, p);
  ASSERT_FALSE(w.lakes.empty());
  EXPECT_TRUE(w.lakes[0].sea);
  EXPECT_GT(w.lakes[0].area, 0.0);
  bool to_sea = false;
  for (const auto& r : w.rivers) to_sea |= r.end == water::River::End::sea;
  EXPECT_TRUE(to_sea);
  for (const auto& m : water::water_meshes(w)) EXPECT_FALSE(m.triangles.empty()) << m.name;
}

// Grown in place, in a square: what a look round each sample gives, for
// radii from none to more than the grid, on grids down to one sample wide.
TEST(Water, MaskGrowsInPlaceAsABruteForceLookRound) {
  std::uint32_t x = 777;
  for (const auto& [w, h] : std::vector<std::pair<int, int>>{{37, 23}, {1, 9}, {9, 1}, {64, 65}, {3, 3}})
    for (const int radius : {0, 1, 2, 5, 40}) {
      std::vector<std::uint8_t> mask(std::size_t(w) * std::size_t(h));
      for (auto& m : mask) x = x * 1664525u + 1013904223u, m = (x >> 24) < 4 ? std::uint8_t(1 + (x & 7)) : 0;
      auto grown = mask;
      mesh::grow_mask(grown, w, h, radius);
      for (int j = 0; j < h; ++j)
        for (int i = 0; i < w; ++i) {
          std::uint8_t any = 0;
          for (int b = std::max(0, j - radius); b <= std::min(h - 1, j + radius); ++b)
            for (int a = std::max(0, i - radius); a <= std::min(w - 1, i + radius); ++a)
              any |= mask[std::size_t(b) * std::size_t(w) + std::size_t(a)] != 0;
          ASSERT_EQ(grown[std::size_t(j) * std::size_t(w) + std::size_t(i)], any)
              << w << " x " << h << " radius " << radius << " at " << i << ", " << j;
        }
    }
}

TEST(Water, DistanceTransformIsExactAgainstBruteForce) {
  const int w = 37, h = 23;
  std::vector<std::uint8_t> mask(std::size_t(w) * h, 0);
  std::uint32_t x = 12345;
  for (auto& m : mask) x = x * 1664525u + 1013904223u, m = (x >> 24) < 6;  // about 2 % set
  const auto d = mesh::distance_to_mask(mask, w, h, 2.0);
  for (int j = 0; j < h; ++j)
    for (int i = 0; i < w; ++i) {
      double best = std::numeric_limits<double>::infinity();
      for (int b = 0; b < h; ++b)
        for (int a = 0; a < w; ++a)
          if (mask[std::size_t(b) * w + std::size_t(a)]) best = std::min(best, 2.0 * std::hypot(a - i, b - j));
      EXPECT_FLOAT_EQ(d[std::size_t(j) * w + std::size_t(i)], float(best)) << i << " " << j;
    }
  EXPECT_TRUE(std::isinf(mesh::distance_to_mask(std::vector<std::uint8_t>(6, 0), 3, 2, 1.0)[0]));
  // The band test gives what the distances give, bounds included (the bands
  // below fall on distances that occur: 2, 2 sqrt 2, 4, ...).
  for (const auto& [lo, hi] : std::vector<std::pair<double, double>>{{0, 4}, {2, 1e300}, {-1e300, 0}, {4, 4}}) {
    const auto in = mesh::within_distance(mask, w, h, 2.0, lo, hi);
    std::size_t inside = 0;
    for (std::size_t k = 0; k < d.size(); ++k) {
      ASSERT_EQ(in[k], d[k] >= lo && d[k] <= hi) << k << " in [" << lo << ", " << hi << "]";
      inside += in[k];
    }
    EXPECT_GT(inside, 0u) << lo << " " << hi;
  }
  // Rows longer than 2-byte steps hold: the same distances, row by row. Two
  // set samples 66,000 apart in the first row, and none in the other two.
  const int long_w = 70000;
  std::vector<std::uint8_t> wide(std::size_t(long_w) * 3, 0);
  wide[100] = wide[66100] = 1;
  const auto dw = mesh::distance_to_mask(wide, long_w, 3, 0.5);
  for (const int i : {0, 100, 33099, 33100, 33101, 66100, long_w - 1})
    for (int j = 0; j < 3; ++j) {
      const double a = std::hypot(i - 100, j), b = std::hypot(i - 66100, j);
      EXPECT_FLOAT_EQ(dw[std::size_t(j) * long_w + std::size_t(i)], float(0.5 * std::min(a, b))) << i << " " << j;
    }
}

// A river ribbon round a hairpin and a corner tighter than its half-width,
// and through a zigzag, neither folds over itself (the QA's exact self-intersection test)
// nor turns a triangle over; away from the bends it is the full width.
TEST(Water, RiverRibbonsDoNotFoldInBendsTighterThanTheirWidth) {
  water::Water w;
  auto add = [&](const std::vector<water::Vec2>& line, double width) {
    water::River& r = w.rivers.emplace_back();
    double distance = 0.0;
    for (std::size_t k = 0; k < line.size(); ++k) {
      const auto& a = line[k == 0 ? 0 : k - 1];
      const auto& b = line[k + 1 < line.size() ? k + 1 : k];
      const double len = std::hypot(b[0] - a[0], b[1] - a[1]);
      if (k > 0) distance += std::hypot(line[k][0] - line[k - 1][0], line[k][1] - line[k - 1][1]);
      water::RiverPoint p;
      p.position = {line[k][0], line[k][1], 5.0};
      p.tangent = {(b[0] - a[0]) / len, (b[1] - a[1]) / len};
      p.distance = distance, p.width = width;
      r.points.push_back(p);
    }
  };
  std::vector<water::Vec2> hairpin, corner, zigzag;
  for (int k = 0; k <= 20; ++k) hairpin.push_back({double(k), 0.0}), corner.push_back({double(k), 0.0});
  for (int k = 1; k < 16; ++k) hairpin.push_back({20 + 3 * std::sin(k * M_PI / 16), 3 - 3 * std::cos(k * M_PI / 16)});
  for (int k = 20; k >= 0; --k) hairpin.push_back({double(k), 6.0});
  for (int k = 1; k < 8; ++k) corner.push_back({20 + 3 * std::sin(k * M_PI / 16), 3 - 3 * std::cos(k * M_PI / 16)});
  for (int k = 0; k <= 20; ++k) corner.push_back({23.0, 3.0 + k});
  for (int k = 0; k < 40; ++k) zigzag.push_back({2.0 * k, k % 2 ? 1.5 : 0.0});
  // A turn of 127 degrees within one 2 m step, as a river's spline made one
  // (build_water now cuts the corners of its control points that make them).
  const std::vector<water::Vec2> cusp = {{1452.055, 1821.662}, {1450.475, 1820.441}, {1449.001, 1819.089},
                                         {1447.358, 1817.979}, {1446.291, 1819.411}, {1446.109, 1821.401},
                                         {1446.038, 1823.400}};
  add(hairpin, 10.0), add(corner, 10.0), add(zigzag, 8.0), add(cusp, 1.63);
  for (const auto& m : water::water_meshes(w)) {
    std::vector<qa::Vec> positions;
    for (const auto& p : m.positions) positions.push_back({p[0], p[1], p[2]});
    std::vector<mesh::Triangle> triangles;
    for (const auto& t : m.triangles) {
      triangles.push_back({t[0], t[1], t[2]});
      const auto &p = m.positions[t[0]], &q = m.positions[t[1]], &r = m.positions[t[2]];
      EXPECT_GT((q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0]), 0.0) << m.name;
    }
    EXPECT_TRUE(qa::self_intersections(positions, triangles).empty()) << m.name;
  }
  const auto corner_mesh = water::water_meshes(w)[1];
  EXPECT_NEAR(corner_mesh.positions[1][1] - corner_mesh.positions[0][1], 10.0, 1e-9);  // the straight start: full width
}
