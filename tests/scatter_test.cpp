// The scatter core on a small synthetic ground: rules, exact collisions
// (checked with CGAL, independently of Embree), priority, seeds, determinism.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <map>

#include "qa/mesh_checks.h"
#include "scatter/scatter.h"

namespace {

using namespace worldsmith;
using scatter::Instance;

constexpr int kSize = 161;  // samples, 1 m apart

double hills(double x, double y) { return 8.0 * std::sin(x * 0.05) * std::cos(y * 0.04) + 0.02 * x; }

mesh::Heightfield field() {
  mesh::Heightfield f(kSize, kSize, 1.0, 100.0, -50.0);
  for (int j = 0; j < kSize; ++j)
    for (int i = 0; i < kSize; ++i) f.at(i, j) = float(hills(f.x_of(i), f.y_of(j)));
  return f;
}

// Two triangles per grid cell, counter-clockwise from above.
scatter::TriangleSoup grid_soup(const mesh::Heightfield& f) {
  scatter::TriangleSoup s;
  for (int j = 0; j < f.height(); ++j)
    for (int i = 0; i < f.width(); ++i) s.positions.push_back({f.x_of(i), f.y_of(j), double(f.at(i, j))});
  for (int j = 0; j + 1 < f.height(); ++j)
    for (int i = 0; i + 1 < f.width(); ++i) {
      const auto a = std::uint32_t(j * f.width() + i), b = a + 1, c = a + std::uint32_t(f.width()), d = c + 1;
      s.triangles.push_back({a, b, d});
      s.triangles.push_back({a, d, c});
    }
  return s;
}

// A 6 m wide road strip 5 cm above the ground (at its vertices) along y = 30, across the world.
scatter::TriangleSoup road_strip(const mesh::Heightfield& f) {
  scatter::TriangleSoup s;
  for (int i = 0; i < f.width(); ++i)
    for (const double y : {27.0, 33.0}) s.positions.push_back({f.x_of(i), y, hills(f.x_of(i), y) + 0.05});
  for (std::uint32_t i = 0; i + 1 < std::uint32_t(f.width()); ++i)
    s.triangles.push_back({2 * i, 2 * i + 2, 2 * i + 3}), s.triangles.push_back({2 * i, 2 * i + 3, 2 * i + 1});
  return s;
}

// The ground height and normal of the grid triangle under (x, y), found without Embree.
std::pair<double, std::array<double, 3>> grid_ground(const mesh::Heightfield& f, double x, double y) {
  const double u = x - f.origin_x(), v = y - f.origin_y();
  const int i = std::min(int(u), f.width() - 2), j = std::min(int(v), f.height() - 2);
  const double a = u - i, b = v - j;
  const double z00 = f.at(i, j), z10 = f.at(i + 1, j), z01 = f.at(i, j + 1), z11 = f.at(i + 1, j + 1);
  // Triangles (00, 10, 11) below the diagonal, (00, 11, 01) above it.
  const bool lower = a >= b;
  const double dzdx = lower ? z10 - z00 : z11 - z01, dzdy = lower ? z11 - z10 : z01 - z00;
  const double z = z00 + dzdx * a + dzdy * b;
  const double len = std::sqrt(dzdx * dzdx + dzdy * dzdy + 1.0);
  return {z, {-dzdx / len, -dzdy / len, 1.0 / len}};
}

struct World {
  mesh::Heightfield heights = field();
  scatter::TriangleSoup terrain = grid_soup(heights), road;
  std::unique_ptr<scatter::GroundScene> ground;
  explicit World(bool with_road = false) {
    if (with_road) road = road_strip(heights);
    ground = std::make_unique<scatter::GroundScene>(terrain, road,
                                                    std::array<double, 2>{heights.origin_x(), heights.origin_y()});
  }
  scatter::ScatterInput input() const {
    scatter::ScatterInput in;
    in.heights = &heights;
    in.ground = ground.get();
    return in;
  }
};

scatter::SpeciesRules rocks(double density_per_m2, double spacing) {
  scatter::SpeciesRules r;
  r.name = "rocks";
  r.asset = 0;
  r.density = density_per_m2;
  r.spacing = spacing;
  r.scale = {0.6, 1.4};
  r.align = 1.0;
  r.seed = 11;
  return r;
}

// Every instance's collision mesh in world metres, tagged with its instance.
void world_meshes(const scatter::ScatterInput& in, const std::vector<Instance>& inst,
                  std::vector<std::array<double, 3>>& pos, std::vector<mesh::Triangle>& tris,
                  std::vector<std::size_t>& owner) {
  for (std::size_t k = 0; k < inst.size(); ++k) {
    const auto& m = in.assets[std::size_t(in.species[std::size_t(inst[k].species)].asset)].collision;
    const auto base = std::uint32_t(pos.size());
    const auto& r = inst[k].rotation;
    for (const auto& p : m.positions) {
      const double x = p[0] * inst[k].scale, y = p[1] * inst[k].scale, z = p[2] * inst[k].scale;
      pos.push_back({inst[k].position[0] + r[0] * x + r[3] * y + r[6] * z,
                     inst[k].position[1] + r[1] * x + r[4] * y + r[7] * z,
                     inst[k].position[2] + r[2] * x + r[5] * y + r[8] * z});
    }
    for (const auto& t : m.triangles) tris.push_back({t[0] + base, t[1] + base, t[2] + base}), owner.push_back(k);
  }
}

// Pairs of different instances whose collision meshes cross, by CGAL.
std::size_t crossing_pairs(const scatter::ScatterInput& in, const std::vector<Instance>& inst) {
  std::vector<std::array<double, 3>> pos;
  std::vector<mesh::Triangle> tris;
  std::vector<std::size_t> owner;
  world_meshes(in, inst, pos, tris, owner);
  std::size_t n = 0;
  for (const auto& [a, b] : qa::self_intersections(pos, tris)) n += owner[a] != owner[b];
  return n;
}

TEST(Scatter, DenseRocksNeverIntersectAndSitOnTheGround) {
  World w;
  auto in = w.input();
  in.assets.push_back(*scatter::builtin_asset("rock"));
  in.species.push_back(rocks(0.6, 0.3));  // far denser than rocks of radius ~1 m can hold
  const auto res = scatter::scatter(in);
  const auto& st = res.stats[0];
  ASSERT_GT(st.placed, 500u);
  EXPECT_GT(st.rejected[int(scatter::Reason::collision)], 1000u) << "the exact test must have been exercised";
  EXPECT_EQ(crossing_pairs(in, res.instances), 0u);
  // And without the collision test, the same candidates do intersect: the check can fail.
  in.species[0].collide = false;
  auto loose = scatter::scatter(in).instances;
  loose.resize(std::min<std::size_t>(loose.size(), 1500));
  EXPECT_GT(crossing_pairs(in, loose), 100u);
  for (const auto& i : res.instances) {
    const auto [z, n] = grid_ground(w.heights, i.position[0], i.position[1]);
    ASSERT_NEAR(i.position[2], z, 1e-6);
    // align 1: the asset's up is the ground normal.
    EXPECT_NEAR(i.rotation[6] * n[0] + i.rotation[7] * n[1] + i.rotation[8] * n[2], 1.0, 1e-9);
  }
}

TEST(Scatter, SpacingSlopeAltitudeAndRoadRulesHoldForEveryInstance) {
  World w(true);
  auto in = w.input();
  in.assets.push_back(*scatter::builtin_asset("bush"));
  auto s = rocks(0.3, 2.5);
  s.slope_deg = {2.0, 12.0};
  s.altitude = {-3.0, 6.0};
  s.road_distance = {2.0, 1e300};
  s.yaw_deg = {10.0, 80.0};
  in.species.push_back(s);
  const auto res = scatter::scatter(in);
  ASSERT_GT(res.instances.size(), 200u);
  EXPECT_GT(res.stats[0].rejected[int(scatter::Reason::slope)], 0u);
  EXPECT_GT(res.stats[0].rejected[int(scatter::Reason::altitude)], 0u);
  EXPECT_GT(res.stats[0].rejected[int(scatter::Reason::road)], 0u);
  EXPECT_GT(res.stats[0].rejected[int(scatter::Reason::spacing)], 0u);
  for (std::size_t a = 0; a < res.instances.size(); ++a) {
    const auto& i = res.instances[a];
    const auto [z, n] = grid_ground(w.heights, i.position[0], i.position[1]);
    ASSERT_NEAR(i.position[2], z, 1e-6);
    const double slope = std::acos(n[2]) * 180.0 / M_PI;
    EXPECT_GE(slope, 2.0 - 1e-6);
    EXPECT_LE(slope, 12.0 + 1e-6);
    EXPECT_GE(i.position[2], -3.0);
    EXPECT_LE(i.position[2], 6.0);
    EXPECT_GE(std::min(std::abs(i.position[1] - 27.0), std::abs(i.position[1] - 33.0)), 2.0);
    EXPECT_FALSE(i.position[1] > 27.0 && i.position[1] < 33.0);
    const double yaw = std::atan2(i.rotation[1], i.rotation[0]) * 180.0 / M_PI;  // align 1 tilts X a little
    EXPECT_GT(yaw, 10.0 - 8.0);
    EXPECT_LT(yaw, 80.0 + 8.0);
    for (std::size_t b = a + 1; b < res.instances.size(); ++b)
      ASSERT_GE(std::hypot(i.position[0] - res.instances[b].position[0], i.position[1] - res.instances[b].position[1]),
                2.5);
  }
}

TEST(Scatter, AssetsStayOffTheRoadDeck) {
  World w(true);
  auto in = w.input();
  in.assets.push_back(*scatter::builtin_asset("rock"));
  auto s = rocks(0.2, 1.0);
  s.road_distance = {0.0, 1e300};  // bases off the deck; the bodies must not reach over it either
  in.species.push_back(s);
  const auto res = scatter::scatter(in);
  EXPECT_GT(res.stats[0].rejected[int(scatter::Reason::collision)], 0u);
  std::vector<std::array<double, 3>> pos = w.road.positions;
  std::vector<mesh::Triangle> tris(w.road.triangles.begin(), w.road.triangles.end());
  std::vector<std::size_t> owner(tris.size(), SIZE_MAX);
  world_meshes(in, res.instances, pos, tris, owner);
  for (const auto& [a, b] : qa::self_intersections(pos, tris))
    EXPECT_FALSE((owner[a] == SIZE_MAX) != (owner[b] == SIZE_MAX)) << "an instance crosses the road";
}

TEST(Scatter, PriorityClaimsSpaceAndLowerSpeciesNeverMoveHigherOnes) {
  World w;
  auto in = w.input();
  in.assets.push_back(*scatter::builtin_asset("tree"));
  in.assets.push_back(*scatter::builtin_asset("bush"));
  auto trees = rocks(0.02, 5.0);
  trees.name = "trees", trees.asset = 0, trees.priority = 1, trees.priority_radius = 3.0, trees.align = 0.0;
  auto bushes = rocks(0.2, 1.5);
  bushes.name = "bushes", bushes.asset = 1, bushes.seed = 5;
  in.species = {bushes, trees};  // listed first, placed second
  const auto both = scatter::scatter(in);
  auto only = in;
  only.species = {trees};
  only.species[0].asset = 0;
  const auto alone = scatter::scatter(only);
  std::vector<Instance> trees_both;
  for (const auto& i : both.instances)
    if (i.species == 1) trees_both.push_back(i);
  ASSERT_EQ(trees_both.size(), alone.instances.size());
  for (std::size_t k = 0; k < trees_both.size(); ++k) EXPECT_EQ(trees_both[k].position, alone.instances[k].position);
  EXPECT_GT(both.stats[0].rejected[int(scatter::Reason::priority)], 0u);
  for (const auto& b : both.instances) {
    if (b.species != 0) continue;
    for (const auto& t : trees_both)
      ASSERT_GE(std::hypot(b.position[0] - t.position[0], b.position[1] - t.position[1]), 3.0);
  }
  EXPECT_EQ(crossing_pairs(in, both.instances), 0u);

  // A new seed for the bushes moves no tree; the bushes' own candidates depend on their seed alone.
  in.species[0].seed = 99;
  const auto reseeded = scatter::scatter(in);
  std::vector<Instance> trees_again;
  for (const auto& i : reseeded.instances)
    if (i.species == 1) trees_again.push_back(i);
  ASSERT_EQ(trees_again.size(), trees_both.size());
  for (std::size_t k = 0; k < trees_both.size(); ++k) EXPECT_EQ(trees_again[k].position, trees_both[k].position);
}

TEST(Scatter, SameInstancesAtAnyThreadCount) {
  World w(true);
  auto in = w.input();
  in.assets.push_back(*scatter::builtin_asset("rock"));
  in.assets.push_back(*scatter::builtin_asset("grass"));
  in.species.push_back(rocks(0.5, 0.4));
  auto grass = rocks(2.0, 0.3);
  grass.name = "grass", grass.asset = 1, grass.seed = 3;
  in.species.push_back(grass);
  std::vector<std::vector<Instance>> runs;
  for (const int threads : {1, 2}) {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, std::size_t(threads));
    runs.push_back(scatter::scatter(in).instances);
  }
  ASSERT_EQ(runs[0].size(), runs[1].size());
  for (std::size_t k = 0; k < runs[0].size(); ++k) {
    ASSERT_EQ(runs[0][k].position, runs[1][k].position);
    ASSERT_EQ(runs[0][k].rotation, runs[1][k].rotation);
    ASSERT_EQ(runs[0][k].scale, runs[1][k].scale);
  }
}

TEST(Scatter, CountAndDensityMapAreHonoured) {
  World w;
  auto in = w.input();
  in.assets.push_back(*scatter::builtin_asset("bush"));
  auto s = rocks(0.0, 1.0);
  s.count = 300;
  in.species.push_back(s);
  // Density only in the east half.
  std::vector<float> map(std::size_t(kSize) * kSize, 0.0f);
  for (int j = 0; j < kSize; ++j)
    for (int i = kSize / 2 + 1; i < kSize; ++i) map[std::size_t(j) * kSize + std::size_t(i)] = 1.0f;
  in.density = [&](std::size_t) -> scatter::DensityRow {
    return [&](int j, int i0, int i1, float* out) {
      std::copy(map.begin() + j * kSize + i0, map.begin() + j * kSize + i1, out);
    };
  };
  const auto res = scatter::scatter(in);
  EXPECT_EQ(res.instances.size(), 300u);
  for (const auto& i : res.instances) EXPECT_GE(i.position[0], w.heights.x_of(kSize / 2));
}

}  // namespace

namespace {

// Candidates are counted in cells of sqrt(4 / density) metres, and the choice
// runs in rank order over the whole world: near saturation, the instances'
// positions within those cells must still be uniform (no grid shows).
TEST(Scatter, NoCellGridShowsEvenAtSaturation) {
  World w;
  auto in = w.input();
  in.assets.push_back(*scatter::builtin_asset("grass"));
  auto s = rocks(2.0, 0.55);  // about 80 % of what random packing at 0.55 m holds
  s.collide = false;
  in.species.push_back(s);
  const auto res = scatter::scatter(in);
  ASSERT_GT(res.instances.size(), 20000u);
  const double g = std::sqrt(4.0 / 2.0);
  std::array<std::size_t, 10> bx{}, by{};
  for (const auto& i : res.instances) {
    const double fx = std::fmod((i.position[0] - w.heights.origin_x()) / g, 1.0),
                 fy = std::fmod((i.position[1] - w.heights.origin_y()) / g, 1.0);
    ++bx[std::min<std::size_t>(9, std::size_t(fx * 10))];
    ++by[std::min<std::size_t>(9, std::size_t(fy * 10))];
  }
  const double mean = double(res.instances.size()) / 10.0;
  for (int k = 0; k < 10; ++k) {
    EXPECT_NEAR(double(bx[std::size_t(k)]), mean, 0.05 * mean) << "x bin " << k;
    EXPECT_NEAR(double(by[std::size_t(k)]), mean, 0.05 * mean) << "y bin " << k;
  }
}

}  // namespace

namespace {

// Parity of a ray's crossings with the triangles (Moller-Trumbore, double), written here
// without Embree: is p inside the closed mesh?
bool inside_mesh(const std::vector<std::array<double, 3>>& v, const std::vector<mesh::Triangle>& tris,
                 const std::array<double, 3>& p) {
  const double d[3] = {0.5773, 0.6123, 0.5401};
  int n = 0;
  for (const auto& t : tris) {
    const auto &a = v[t[0]], &b = v[t[1]], &c = v[t[2]];
    const double e1[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, e2[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    const double h[3] = {d[1] * e2[2] - d[2] * e2[1], d[2] * e2[0] - d[0] * e2[2], d[0] * e2[1] - d[1] * e2[0]};
    const double det = e1[0] * h[0] + e1[1] * h[1] + e1[2] * h[2];
    if (std::abs(det) < 1e-15) continue;
    const double s[3] = {p[0] - a[0], p[1] - a[1], p[2] - a[2]};
    const double u = (s[0] * h[0] + s[1] * h[1] + s[2] * h[2]) / det;
    const double q[3] = {s[1] * e1[2] - s[2] * e1[1], s[2] * e1[0] - s[0] * e1[2], s[0] * e1[1] - s[1] * e1[0]};
    const double w = (d[0] * q[0] + d[1] * q[1] + d[2] * q[2]) / det;
    const double t2 = (e2[0] * q[0] + e2[1] * q[1] + e2[2] * q[2]) / det;
    n += u >= 0 && w >= 0 && u + w <= 1 && t2 > 0;
  }
  return n % 2 == 1;
}

// Crossing triangles are not the only collision: a small asset wholly inside a
// big closed one crosses none of its triangles, and must be refused too.
TEST(Scatter, NothingHidesWhollyInsideAClosedAsset) {
  World w;
  auto in = w.input();
  in.assets.push_back(*scatter::builtin_asset("rock"));
  in.assets.push_back(*scatter::builtin_asset("bush"));
  auto boulders = rocks(0.01, 8.0);
  boulders.priority = 1, boulders.scale = {3.0, 4.0}, boulders.align = 0.0;
  auto pebbles = rocks(1.0, 0.5);
  pebbles.name = "pebbles", pebbles.asset = 1, pebbles.scale = {0.2, 0.3}, pebbles.seed = 8;
  in.species = {boulders, pebbles};
  const auto res = scatter::scatter(in);
  std::vector<Instance> big, small;
  for (const auto& i : res.instances) (i.species == 0 ? big : small).push_back(i);
  ASSERT_GT(big.size(), 50u);
  ASSERT_GT(small.size(), 1000u);
  std::vector<std::array<double, 3>> pos;
  std::vector<mesh::Triangle> tris;
  std::vector<std::size_t> owner;
  world_meshes(in, big, pos, tris, owner);
  std::size_t hidden = 0;
  for (const auto& s : small) {
    const auto& first = in.assets[1].collision.positions.front();
    const auto& r = s.rotation;
    const double x = first[0] * s.scale, y = first[1] * s.scale, z = first[2] * s.scale;
    const std::array<double, 3> p{s.position[0] + r[0] * x + r[3] * y + r[6] * z,
                                  s.position[1] + r[1] * x + r[4] * y + r[7] * z,
                                  s.position[2] + r[2] * x + r[5] * y + r[8] * z};
    hidden += inside_mesh(pos, tris, p);
  }
  EXPECT_EQ(hidden, 0u);
}

}  // namespace
