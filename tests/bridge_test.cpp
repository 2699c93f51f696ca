// Bridges: where a road's deck would lie over water, stretches of ground road
// pinned to a closed bridge solid between them, and the planner crossing
// water straight and where the crossing is short.
#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "mesh/distance.h"
#include "mesh/error.h"
#include "roads/bridge.h"
#include "roads/plan.h"

namespace {

using namespace worldsmith;
using roads::Vec2;
using roads::Vec3;

// A plain at 10 m with a river flowing east along y = 80: its channel is
// `half` metres either side, its water 1 m below the plain.
struct River {
  double y = 80, half = 3, level = 9;
  mesh::Heightfield field(int n = 161) const {
    mesh::Heightfield h(n, n, 1.0, 0.0, 0.0);
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const double d = std::abs(j - y) / (half + 1);
        h.at(i, j) = float(d < 1 ? 10.0 - 3.0 * (1 - d * d) : 10.0);
      }
    return h;
  }
  roads::WaterProbe probe() const {
    return [*this](double, double py, double radius) -> std::optional<double> {
      if (std::abs(py - y) <= half + radius) return level;
      return std::nullopt;
    };
  }
};

struct Built {
  roads::BridgePlan plan;
  std::vector<roads::Road> stretches;
  std::vector<roads::Bridge> bridges;
};

Built build(const mesh::Heightfield& f, const roads::RoadParams& p, const std::vector<Vec2>& pts,
            const roads::WaterProbe& probe) {
  roads::RoadParts parts;
  auto [stretches, bridges] = roads::build_bridged_road(f, p, pts, {}, {}, nullptr, &probe, parts);
  return {roads::plan_bridges(f, p, pts, {}, probe), std::move(stretches), std::move(bridges)};
}

// Every edge of the welded mesh is used once in each direction (closed and
// consistently wound), and the enclosed volume is positive (facing out).
void expect_closed_and_outward(const roads::RoadMesh& m) {
  std::map<Vec3, std::uint32_t> weld;
  std::vector<std::uint32_t> id;
  for (const auto& p : m.positions) id.push_back(weld.emplace(p, std::uint32_t(weld.size())).first->second);
  std::map<std::pair<std::uint32_t, std::uint32_t>, int> directed;
  double volume = 0;
  for (const auto& t : m.triangles) {
    for (int e = 0; e < 3; ++e) ++directed[{id[t[std::size_t(e)]], id[t[std::size_t((e + 1) % 3)]]}];
    const Vec3 &a = m.positions[t[0]], &b = m.positions[t[1]], &c = m.positions[t[2]];
    volume +=
        (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) + a[2] * (b[0] * c[1] - b[1] * c[0])) /
        6.0;
  }
  std::size_t open = 0, doubled = 0;
  for (const auto& [e, n] : directed) {
    if (n > 1) ++doubled;
    if (!directed.count({e.second, e.first})) ++open;
  }
  EXPECT_EQ(open, 0u);
  EXPECT_EQ(doubled, 0u);
  EXPECT_GT(volume, 0.0);
}

}  // namespace

TEST(Bridge, ARoadOverARiverCrossesOnAClosedBridgeWhoseDeckMeetsBothStretchesExactly) {
  const River river;
  const auto f = river.field();
  roads::RoadParams p;
  p.name = "ford";
  p.width = 6;
  p.verge = 1;
  p.shoulder = 5;
  const auto b = build(f, p, {{70, 10}, {80, 80}, {90, 150}}, river.probe());
  ASSERT_EQ(b.bridges.size(), 1u);
  const roads::Bridge& br = b.bridges[0];
  // The abutments lie where the deck and its shoulders are clear of the water.
  const double reach = p.outer() + p.shoulder + 1.0;
  EXPECT_LT(br.start[1], river.y - river.half - reach + 1.5);
  EXPECT_GT(br.end[1], river.y + river.half + reach - 1.5);
  EXPECT_GE(br.clearance, p.bridge_clearance - 1e-9);
  EXPECT_GE(b.plan.deck_z(br.span, 0.5 * (br.span.from + br.span.to)),
            river.level + p.bridge_clearance + p.bridge_thickness - 1e-9);
  // The stretches stay within the grade limit, end at the bridge's heights, and no deck lies over water.
  ASSERT_EQ(b.stretches.size(), 2u);
  EXPECT_DOUBLE_EQ(b.stretches[0].centerline.back()[2], br.span.from_z);
  EXPECT_DOUBLE_EQ(b.stretches[1].centerline.front()[2], br.span.to_z);
  for (const auto& r : b.stretches) {
    EXPECT_LE(r.profile_max_grade, p.max_grade + 1e-9);
    for (const auto& q : r.mesh.positions) EXPECT_GT(std::abs(q[1] - river.y), river.half + p.shoulder);
  }
  // The bridge's deck holds every vertex of both caps.
  auto has = [&](const Vec3& q) {
    return std::find(br.mesh.positions.begin(), br.mesh.positions.end(), q) != br.mesh.positions.end();
  };
  std::size_t on_caps = 0;
  for (const auto* r : {&b.stretches[0], &b.stretches[1]})
    for (const auto& q : r->outline.points)
      if (has(q)) ++on_caps;
  EXPECT_EQ(on_caps, 2u * 5u);  // corners, deck edges and crown of each cap (with verges)
  expect_closed_and_outward(br.mesh);
  // The same input gives the same bits.
  const auto again = build(f, p, {{70, 10}, {80, 80}, {90, 150}}, river.probe());
  EXPECT_EQ(again.bridges[0].mesh.positions, br.mesh.positions);
  EXPECT_EQ(again.bridges[0].mesh.triangles, br.mesh.triangles);
}

TEST(Bridge, AWideRiverGetsPiersDownIntoItsBedAndEachIsClosed) {
  River river;
  river.half = 30;
  river.level = 7.5;
  const auto f = river.field(201);
  roads::RoadParams p;
  p.name = "causeway";
  p.bridge_pier_spacing = 20;
  const auto b = build(f, p, {{100, 10}, {100, 190}}, river.probe());
  ASSERT_EQ(b.bridges.size(), 1u);
  const auto& br = b.bridges[0];
  EXPECT_EQ(br.piers, int(std::ceil(br.length / 20.0)) - 1);
  EXPECT_GE(br.piers, 3);
  // The lowest vertex is a pier's foot, a metre into the bed under the water.
  double lowest = 1e300;
  for (const auto& q : br.mesh.positions) lowest = std::min(lowest, q[2]);
  EXPECT_LT(lowest, river.level - 1.0);
  expect_closed_and_outward(br.mesh);
}

TEST(Bridge, ACrossingLongerThanTheLimitAndARoadStartingOverWaterAreRefusedByName) {
  const River river;
  const auto f = river.field();
  roads::RoadParams p;
  p.name = "long_way";
  p.bridge_max_length = 10;
  try {
    roads::plan_bridges(f, p, {{80, 10}, {80, 150}}, {}, river.probe());
    FAIL() << "a bridge over the limit was built";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("road \"long_way\": crosses water near (80.0, "), std::string::npos) << what;
    EXPECT_NE(what.find("longer than its bridge_max_length of 10.0 m"), std::string::npos) << what;
  }
  p.bridge_max_length = 300;
  try {
    roads::plan_bridges(f, p, {{80, 80}, {80, 150}}, {}, river.probe());
    FAIL() << "a road starting in the river was built";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("its start (80.0, 80.0) lies over water"), std::string::npos) << e.what();
  }
  // Away from water: no bridge, and the same road as without a probe.
  EXPECT_TRUE(roads::plan_bridges(f, p, {{10, 10}, {150, 20}}, {}, river.probe()).spans.empty());
}

// The planner: a river that is wide in the west and narrow in the east, a road
// from south-west to north-west: it crosses where the river is narrow, square
// to it, although that is the longer way round.
TEST(Bridge, ThePlannerCrossesWaterStraightAndWhereItIsNarrow) {
  const int n = 241;
  mesh::Heightfield f(n, n, 1.0, 0.0, 0.0);
  std::vector<std::uint8_t> water(f.size(), 0);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const double half = i < 160 ? 40.0 : 3.0;
      f.at(i, j) = 10.0f;
      if (std::abs(j - 120.0) <= half) water[std::size_t(j) * n + std::size_t(i)] = 1;
    }
  roads::PlanInputs in{&f, {}, {}, water};
  roads::PlanCosts c;
  c.max_grade = 0.1;
  const std::vector<Vec2> through{{40, 20}, {40, 220}};
  const auto pts = roads::plan_astar(in, through, c);
  const roads::CatmullRom spline(pts);
  std::vector<Vec2> wet;
  for (const auto& s : spline.sample(1.0))
    if (water[f.nearest(s.position[0], s.position[1])]) wet.push_back(s.position);
  ASSERT_FALSE(wet.empty());
  for (const auto& q : wet) EXPECT_GE(q[0], 160.0 - 1.0);  // never over the wide part
  // Square to the river: the crossing runs north within 10 degrees.
  const double dx = wet.back()[0] - wet.front()[0], dy = wet.back()[1] - wet.front()[1];
  EXPECT_LT(std::abs(std::atan2(dx, dy)) * 180 / 3.14159265358979, 10.0) << dx << " " << dy;
  EXPECT_LT(std::hypot(dx, dy), 12.0);
}

// The deck's reach over water (water_reach) plans as the water mask grown by
// it would, on one planning level and on two, without growing the mask.
TEST(Bridge, ThePlannersWaterReachIsTheGrownMask) {
  const int n = 301;
  mesh::Heightfield f(n, n, 1.0, 0.0, 0.0);
  std::vector<std::uint8_t> water(f.size(), 0);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      f.at(i, j) = float(0.02 * i + 2.0 * std::sin(i / 30.0) * std::cos(j / 40.0));
      if (std::abs(j - 150.0 - 25.0 * std::sin(i / 35.0)) <= (i < 150 ? 4.0 : 1.0))
        water[std::size_t(j) * n + std::size_t(i)] = 1;
    }
  const std::vector<Vec2> through{{30, 20}, {270, 280}};
  for (const int coarse : {1, 4}) {
    roads::PlanCosts c;
    c.max_grade = 0.1;
    c.coarse_factor = coarse;
    c.cell_m = 2.0;
    const int reach = 5;
    auto grown = water;
    mesh::grow_mask(grown, n, n, reach);
    const auto by_mask = roads::plan_astar({&f, {}, {}, grown}, through, c);
    const auto by_reach = roads::plan_astar({&f, {}, {}, water, reach}, through, c);
    EXPECT_EQ(by_reach, by_mask) << coarse;
    EXPECT_NE(roads::plan_astar({&f, {}, {}, water}, through, c), by_mask) << coarse;  // the reach tells
  }
}
