// Road decks, carving, and terrain meshes that conform to them.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "exporters/png.h"
#include "mesh/error.h"
#include "mesh/terrain_mesh.h"
#include "roads/carve.h"
#include "roads/road.h"
#include "roads/spline.h"
#include "test_util.h"

namespace fs = std::filesystem;
using json = nlohmann::json;
using namespace worldsmith;

namespace {

// Rolling hills: 30 m of relief over 160 m waves, steeper than any road may be.
mesh::Heightfield hills(int size) {
  mesh::Heightfield f(size, size, 1.0, 0.0, 0.0);
  for (int j = 0; j < size; ++j)
    for (int i = 0; i < size; ++i) f.at(i, j) = float(15.0 * std::sin(i / 25.0) * std::cos(j / 31.0) + 0.02 * i);
  return f;
}

roads::RoadParams params(double width = 6.0) {
  roads::RoadParams p;
  p.name = "test";
  p.planner = "manual";
  p.width = width;
  p.max_grade = 0.06;
  return p;
}

roads::TileLines lines_of(const mesh::MeshTiling& t, const mesh::Heightfield& f) {
  roads::TileLines l;
  for (int i = t.tile_quads; i < f.width() - 1; i += t.tile_quads) l.x.push_back(f.x_of(i));
  for (int j = t.tile_quads; j < f.height() - 1; j += t.tile_quads) l.y.push_back(f.y_of(j));
  return l;
}

double segment_distance(const roads::Vec2& p, const roads::Vec3& a, const roads::Vec3& b) {
  const double dx = b[0] - a[0], dy = b[1] - a[1];
  const double t = std::clamp(((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / (dx * dx + dy * dy), 0.0, 1.0);
  return std::hypot(p[0] - a[0] - t * dx, p[1] - a[1] - t * dy);
}

}  // namespace

// A deck is a valid strip: counter-clockwise, no degenerate triangles, no
// repeated vertices, and its open edges are exactly its outline, each once.
void expect_valid_deck(const roads::Road& r) {
  const auto& m = r.mesh;
  std::set<std::array<double, 3>> unique(m.positions.begin(), m.positions.end());
  EXPECT_EQ(unique.size(), m.positions.size()) << r.params.name << ": repeated vertices";
  std::map<std::pair<std::uint32_t, std::uint32_t>, int> uses;
  for (const auto& t : m.triangles) {
    const auto &a = m.positions[t[0]], &b = m.positions[t[1]], &c = m.positions[t[2]];
    EXPECT_GT((b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1]), 1e-9)
        << r.params.name << ": flipped or degenerate at " << a[0] << "," << a[1];
    for (int e = 0; e < 3; ++e)
      ++uses[{std::min(t[std::size_t(e)], t[std::size_t((e + 1) % 3)]),
              std::max(t[std::size_t(e)], t[std::size_t((e + 1) % 3)])}];
  }
  std::size_t open = 0;
  for (const auto& [e, n] : uses) {
    EXPECT_LE(n, 2);
    open += n == 1;
  }
  EXPECT_EQ(open, r.outline.points.size()) << r.params.name;
}

TEST(Roads, ProfileNeverExceedsTheGradeAndTheRoadPassesThroughItsPoints) {
  const auto f = hills(257);
  const std::vector<roads::Vec2> pts{{20, 20}, {90, 140}, {200, 120}, {236, 230}};
  const auto r = roads::build_road(f, params(), pts, {});
  EXPECT_GT(r.ground_max_grade, 0.3);  // the ground is much steeper than the road
  EXPECT_LE(r.profile_max_grade, 0.06 + 1e-9);
  for (std::size_t k = 1; k < r.centerline.size(); ++k)
    ASSERT_LE(std::fabs(r.centerline[k][2] - r.centerline[k - 1][2]) / r.spacing, 0.06 + 1e-9) << k;
  for (const auto& p : pts) {
    double d = 1e300;
    for (std::size_t k = 1; k < r.centerline.size(); ++k)
      d = std::min(d, segment_distance(p, r.centerline[k - 1], r.centerline[k]));
    EXPECT_LT(d, 0.01) << p[0] << "," << p[1];
  }
  EXPECT_GT(r.max_cut, 1.0);
  EXPECT_GT(r.max_fill, 1.0);
  EXPECT_NEAR(r.spacing, 1.0, 0.01);
}

TEST(Roads, DeckMeshIsOneCounterClockwiseStripWithinTolerance) {
  const auto f = hills(257);
  const auto tiling = mesh::mesh_tiling(257, 257, 64);
  const auto r = roads::build_road(f, params(), {{20, 30}, {120, 60}, {230, 220}}, lines_of(tiling, f));
  expect_valid_deck(r);
  const auto& m = r.mesh;
  ASSERT_GT(m.triangles.size(), 10u);
  std::map<std::pair<std::uint32_t, std::uint32_t>, int> uses;
  for (const auto& t : m.triangles) {
    const auto &a = m.positions[t[0]], &b = m.positions[t[1]], &c = m.positions[t[2]];
    EXPECT_GT((b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1]),
              1e-6);  // counter-clockwise, not degenerate
    for (int e = 0; e < 3; ++e)
      ++uses[{std::min(t[std::size_t(e)], t[std::size_t((e + 1) % 3)]),
              std::max(t[std::size_t(e)], t[std::size_t((e + 1) % 3)])}];
  }
  // Open edges: exactly the outline's segments, each once.
  std::size_t open = 0;
  for (const auto& [e, n] : uses) {
    EXPECT_LE(n, 2);
    open += n == 1;
  }
  EXPECT_EQ(open, r.outline.points.size());
  // Every tile line the deck crosses has an outline vertex on it.
  std::set<double> crossed;
  for (const auto& p : r.outline.points)
    for (double x : lines_of(tiling, f).x)
      if (p[0] == x) crossed.insert(x);
  EXPECT_FALSE(crossed.empty());
  EXPECT_LE(r.deck_error, 0.02 + 1e-9);
  EXPECT_LT(r.sections.size(), r.centerline.size() / 2);  // sections are adaptive, not one per metre
  // u runs across 0..1, v along in metres.
  for (const auto& uv : m.uvs) EXPECT_TRUE(uv[0] >= 0.0f && uv[0] <= 1.0f);
  float v_max = 0;
  for (const auto& uv : m.uvs) v_max = std::max(v_max, uv[1]);
  EXPECT_NEAR(v_max, r.length, 0.01);
}

// A road ending on another: it stops at the other's deck edge at that edge's
// height, and the two decks share the junction's vertices with no overlap.
TEST(Roads, TJunctionSharesTheEdgeOfTheRoadItEndsOn) {
  const auto f = hills(257);
  const auto tiling = mesh::mesh_tiling(257, 257, 64);
  auto p = params(7);
  p.max_grade = 0.3;
  roads::Road main = roads::build_road(f, p, {{20, 120}, {130, 128}, {236, 110}}, lines_of(tiling, f));
  const std::size_t before = main.outline.points.size();
  p.name = "branch";
  p.width = 5;
  const roads::Road branch =
      roads::build_road(f, p, {{120, 236}, {126, 190}, {128, 126}}, lines_of(tiling, f), 0.02, {}, &main);
  expect_valid_deck(main);
  expect_valid_deck(branch);
  EXPECT_EQ(main.outline.points.size(), before + 3);  // the branch's corners and crown
  // The branch's end cap is made of the main road's outline points.
  std::set<std::array<double, 3>> main_pts(main.outline.points.begin(), main.outline.points.end());
  std::size_t shared = 0;
  for (const auto& q : branch.outline.points) shared += main_pts.count(q);
  EXPECT_GE(shared, 3u);
  EXPECT_TRUE(main_pts.count(branch.centerline.back()));
  EXPECT_LE(branch.profile_max_grade, 0.3 + 1e-9);
  // No overlap: the decks share no sample.
  std::vector<roads::Road> both{main, branch};
  auto g = f;
  EXPECT_NO_THROW(roads::carve_roads(g, both));
}

// Banked curves: the inside edge lies lower than the outside, by the bank, and carving follows it.
TEST(Roads, BankTiltsTheDeckTowardsTheInsideOfCurves) {
  mesh::Heightfield f(257, 257, 1.0, 0.0, 0.0);  // flat: any tilt is the bank's
  auto p = params(8);
  p.cross_fall = 0.0;
  p.bank = 0.06;
  p.bank_radius = 100;
  // A left-hand arc of radius 80 m around (128, 40).
  std::vector<roads::Vec2> arc;
  for (int k = 0; k <= 8; ++k)
    arc.push_back({128 + 80 * std::cos(-0.3 + 0.25 * k), 40 + 80 * std::sin(-0.3 + 0.25 * k)});
  std::vector<roads::Road> rs{roads::build_road(f, p, arc, {})};
  const auto& r = rs[0];
  const std::size_t mid = r.centerline.size() / 2;
  EXPECT_NEAR(r.superelevation[mid], 0.06, 1e-3);  // radius 80 < 100: the full bank, falling to the left (inside)
  const auto& o = r.outline;
  double left = 0, right = 0;
  for (std::size_t k = 0; k < o.points.size(); ++k) {
    if (o.section[k] != double(r.sections.size() / 2)) continue;
    if (o.side[k] == 1) left = o.points[k][2];
    if (o.side[k] == -1) right = o.points[k][2];
  }
  EXPECT_NEAR(right - left, 0.06 * 8, 0.02);
  auto g = f;
  roads::carve_roads(g, rs);
  const auto& c = r.centerline[mid];
  const roads::Vec2 n{-r.tangents[mid][1], r.tangents[mid][0]};
  const double inner = roads::ground_height(g, c[0] + 3 * n[0], c[1] + 3 * n[1]),
               outer = roads::ground_height(g, c[0] - 3 * n[0], c[1] - 3 * n[1]);
  EXPECT_NEAR(outer - inner, 0.06 * 6, 0.05);
}

// Verges: shoulder strips of the road mesh outside the deck, falling away; the
// outline (and the terrain's hole) is their outer edge, also at a junction.
TEST(Roads, VergesWidenTheRoadMeshAndJoinToo) {
  const auto f = hills(257);
  const auto tiling = mesh::mesh_tiling(257, 257, 64);
  auto p = params(7);
  p.max_grade = 0.3;
  p.verge = 1.5;
  p.verge_fall = 0.05;
  roads::Road main = roads::build_road(f, p, {{20, 120}, {130, 128}, {236, 110}}, lines_of(tiling, f));
  expect_valid_deck(main);
  // The outline lies 3.5 + 1.5 m from the centerline; the verge edge is 7.5 cm below the deck edge.
  const auto& c = main.centerline[std::size_t(main.sections[main.sections.size() / 2])];  // a cross-section's crown
  double nearest = 1e300;
  for (const auto& q : main.outline.points) nearest = std::min(nearest, std::hypot(q[0] - c[0], q[1] - c[1]));
  EXPECT_NEAR(nearest, 5.0, 0.01);
  EXPECT_NEAR(roads::deck_height(p, 10.0, 3.5) - roads::deck_height(p, 10.0, 5.0), 1.5 * 0.05, 1e-12);
  float u_min = 1, u_max = 0;
  for (const auto& uv : main.mesh.uvs) u_min = std::min(u_min, uv[0]), u_max = std::max(u_max, uv[0]);
  EXPECT_EQ(u_min, 0.0f);
  EXPECT_EQ(u_max, 1.0f);
  p.name = "branch";
  p.width = 5;
  p.verge = 1.0;
  const roads::Road branch =
      roads::build_road(f, p, {{120, 236}, {126, 190}, {128, 126}}, lines_of(tiling, f), 0.02, {}, &main);
  expect_valid_deck(main);
  expect_valid_deck(branch);
  std::vector<roads::Road> both{main, branch};
  auto g = f;
  EXPECT_NO_THROW(roads::carve_roads(g, both));
}

TEST(Roads, BadRoadsAreRefusedByName) {
  const auto f = hills(129);
  EXPECT_THROW(roads::build_road(f, params(), {{10, 2}, {120, 2}}, {}), InputError);  // the deck leaves the world
  try {
    roads::build_road(f, params(20), {{40, 40}, {60, 42}, {40, 44}}, {});  // a hairpin tighter than the deck
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("road \"test\""), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("radius"), std::string::npos) << e.what();
  }
}

TEST(Roads, CarvingFollowsTheDeckAndStrengthAndShoulderChangeIt) {
  const auto ground = hills(257);
  auto carve = [&](double strength, double shoulder) {
    auto f = ground;
    auto p = params();
    p.strength = strength;
    p.shoulder = shoulder;
    std::vector<roads::Road> rs{roads::build_road(f, p, {{20, 128}, {236, 128}}, {})};
    const auto d = roads::carve_roads(f, rs);
    return std::tuple{f, rs.front(), d.active_voxels()};
  };
  const auto [full, road, voxels] = carve(1.0, 8.0);
  EXPECT_GT(voxels, 216u * 6u);
  // On the deck: the road's own surface (crown minus cross fall), here along a straight east-west road.
  for (int i = 30; i < 226; i += 7) {
    const double crown = road.centerline[std::size_t(std::lround((i - 20) / road.spacing))][2];
    EXPECT_NEAR(full.at(i, 128), crown, 0.2) << i;
    EXPECT_NEAR(full.at(i, 130), roads::deck_height(road.params, crown, 2.0), 0.2) << i;
  }
  // Far from the road nothing moves.
  EXPECT_EQ(full.at(100, 200), ground.at(100, 200));
  EXPECT_EQ(full.at(100, 140), ground.at(100, 140));  // 12 m off the centre: past deck and shoulder
  // A weaker carve and a narrower shoulder change the shoulders, not the deck.
  const auto [weak, r2, v2] = carve(0.3, 8.0);
  const auto [narrow, r3, v3] = carve(1.0, 3.0);
  double weak_diff = 0, narrow_diff = 0, deck_diff = 0;
  for (int i = 30; i < 226; ++i) {
    weak_diff = std::max(weak_diff, double(std::fabs(weak.at(i, 134) - full.at(i, 134))));
    narrow_diff = std::max(narrow_diff, double(std::fabs(narrow.at(i, 135) - full.at(i, 135))));
    deck_diff = std::max(deck_diff, double(std::fabs(weak.at(i, 128) - full.at(i, 128))));
  }
  EXPECT_GT(weak_diff, 0.5);
  EXPECT_GT(narrow_diff, 0.5);
  EXPECT_EQ(deck_diff, 0.0);
}

TEST(Roads, OverlappingDecksAreRefusedWhenCarved) {
  auto f = hills(257);
  std::vector<roads::Road> rs{roads::build_road(f, params(), {{20, 128}, {236, 128}}, {}),
                              roads::build_road(f, params(), {{128, 20}, {128, 236}}, {})};
  rs[1].params.name = "other";
  try {
    roads::carve_roads(f, rs);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("\"test\" and \"other\" overlap"), std::string::npos) << e.what();
  }
}

// The terrain of every LOD leaves a hole exactly where the deck is: the hole's
// edges are the outline's segments, vertex for vertex, no terrain triangle lies
// on the deck, and the error bound still holds everywhere else.
TEST(Roads, TerrainTilesConformToTheDeckAtEveryLod) {
  auto f = hills(257);
  const auto tiling = mesh::mesh_tiling(257, 257, 64);
  std::vector<roads::Road> rs{
      roads::build_road(f, params(), {{15, 30}, {100, 90}, {160, 60}, {240, 200}}, lines_of(tiling, f))};
  roads::carve_roads(f, rs);
  std::vector<std::array<double, 3>> loop;
  for (const auto& p : rs[0].outline.points) loop.push_back(p);  // spacing 1, origin 0: sample units are metres
  const mesh::Holes holes({loop});
  std::set<std::pair<std::array<double, 2>, std::array<double, 2>>> outline;
  for (std::size_t k = 0; k < loop.size(); ++k) {
    std::array<double, 2> a{loop[k][0], loop[k][1]}, b{loop[(k + 1) % loop.size()][0], loop[(k + 1) % loop.size()][1]};
    outline.insert({std::min(a, b), std::max(a, b)});
  }
  for (double e : {0.05, 0.5, 4.0}) {
    const auto lod = mesh::mesh_lod(f, tiling, e, 0.0f, {}, {}, &holes);
    std::set<std::pair<std::array<double, 2>, std::array<double, 2>>> hole_edges;
    for (const auto& t : lod.tiles) {
      std::map<std::pair<std::uint32_t, std::uint32_t>, int> uses;
      std::vector<std::array<double, 3>> world;
      for (const auto& v : t.vertices) world.push_back({v.x, v.y, v.z});
      for (const auto& tri : t.triangles) {
        const auto &a = t.vertices[tri[0]], &b = t.vertices[tri[1]], &c = t.vertices[tri[2]];
        const double cx = (a.x + b.x + c.x) / 3, cy = (a.y + b.y + c.y) / 3;
        ASSERT_FALSE(holes.inside(cx, cy, {0})) << "terrain triangle on the deck at " << cx << "," << cy;
        for (int k = 0; k < 3; ++k) {
          const auto p = tri[std::size_t(k)], q = tri[std::size_t((k + 1) % 3)];
          ++uses[{std::min(p, q), std::max(p, q)}];
        }
      }
      const mesh::Rect r = t.samples;
      for (const auto& [edge, n] : uses) {
        if (n != 1) continue;
        const auto &a = t.vertices[edge.first], &b = t.vertices[edge.second];
        const bool side =
            (a.x == b.x && (a.x == r.x0 || a.x == r.x1 - 1)) || (a.y == b.y && (a.y == r.y0 || a.y == r.y1 - 1));
        if (side) continue;
        std::array<double, 2> p{a.x, a.y}, q{b.x, b.y};
        hole_edges.insert({std::min(p, q), std::max(p, q)});
      }
      // The bound, over every sample outside the hole, measured independently of the mesher.
      EXPECT_LE(mesh::max_vertical_error(f, world, t.triangles), e + 1e-4);
    }
    EXPECT_EQ(hole_edges, outline) << "bound " << e;
  }
}

TEST(Roads, WorldWithRoadsBuildsValidFilesDeterministically) {
  const auto dir = wstest::scratch("roads-world");
  std::string spec = wstest::plains_beside_mountains(R"({"width": 100})", 253);
  spec.insert(spec.rfind('}'), R"(, "export": {"meshes": {"tile_quads": 63, "lods": [0.2, 2]}},
    "roads": [{"name": "west", "points": [[20, 30], [60, 120], [40, 230]], "width": 5, "shoulder": 4},
              {"name": "east", "points": [[120, 20], [230, 60], [200, 200]], "width": 7, "max_grade": 0.05},
              {"name": "planned", "planner": "astar", "points": [[90, 240], [100, 140]], "width": 4, "max_grade": 0.6, "headings": 32}])");
  wstest::write_file(dir / "w.json", spec);
  const auto a = wstest::run("build " + (dir / "w.json").string() + " -q -o " + (dir / "a").string() + " --threads 1");
  const auto b = wstest::run("build " + (dir / "w.json").string() + " -q -o " + (dir / "b").string() +
                             " --threads 2 --tile-size 50");
  ASSERT_EQ(a.status, 0) << a.output;
  ASSERT_EQ(b.status, 0) << b.output;
  for (const char* f : {"meshes/roads.glb", "roads/roads.json", "landscape/layers/road_mask.png",
                        "meshes/terrain_lod0.glb", "landscape/heightmap.png", "preview/preview.png"})
    EXPECT_EQ(wstest::read_file(dir / "a" / f), wstest::read_file(dir / "b" / f)) << f;
  const json m = json::parse(wstest::read_file(dir / "a/manifest.json"));
  EXPECT_TRUE(m["qa"]["passed"].get<bool>());
  ASSERT_EQ(m["roads"].size(), 3u);
  EXPECT_EQ(m["meshes"]["roads"], "meshes/roads.glb");
  const json r = json::parse(wstest::read_file(dir / "a/roads/roads.json"));
  ASSERT_EQ(r["roads"].size(), 3u);
  for (const auto& road : r["roads"]) {
    EXPECT_LE(road["profile_max_grade"].get<double>(), road["max_grade"].get<double>() + 1e-6);
    const auto& c = road["centerline"];
    ASSERT_GT(c.size(), 100u);
    for (std::size_t k = 1; k < c.size(); ++k) {
      const double d = std::hypot(c[k][0].get<double>() - c[k - 1][0].get<double>(),
                                  c[k][1].get<double>() - c[k - 1][1].get<double>());
      ASSERT_LT(d, 1.5);
    }
    if (road["planner"] == "manual") {
      EXPECT_EQ(road["control_points"].size(), 3u);
    }
  }
  EXPECT_EQ(r["roads"][0]["name"], "west");
  EXPECT_EQ(r["roads"][0]["width_m"], 5);
  const auto mask = exporters::read_png((dir / "a/landscape/layers/road_mask.png").string());
  EXPECT_EQ(mask.width, 253);
  EXPECT_EQ(mask.bit_depth, 8);
  std::size_t on = 0;
  for (auto v : mask.values) on += v == 255;
  EXPECT_GT(on, 500u);
  // The QA report checked the seams at both LODs.
  const json qa = json::parse(wstest::read_file(dir / "a/qa/report.json"));
  int seams = 0;
  for (const auto& f : qa["files"])
    for (const auto& c : f["file_checks"])
      if (c["name"] == "road_seams") seams += c["passed"].get<bool>();
  EXPECT_EQ(seams, 2);
  const auto v = wstest::node_tool(
      "validate.mjs", (dir / "a/meshes/roads.glb").string() + " " + (dir / "a/meshes/terrain_lod0.glb").string());
  EXPECT_EQ(v.status, 0) << v.output;
  const auto t = wstest::shell(WORLDSMITH_SOURCE_DIR "/tools/node_modules/.bin/gltf-transform validate " +
                               (dir / "a/meshes/roads.glb").string());
  EXPECT_EQ(t.status, 0) << t.output;
  fs::remove_all(dir);
}

// Every planner end to end through the CLI, on the plains, with the QA of the files it writes.
TEST(Roads, PlannedRoadsBuildThroughTheCli) {
  const auto dir = wstest::scratch("roads-planned");
  // Gentle downs: 6 m of relief over 100 m waves.
  std::string spec =
      R"({"size": 253, "biotopes": [{"name": "downs", "noise": {"octaves": 3, "amplitude": 3, "frequency": 0.01}}]})";
  spec.insert(spec.rfind('}'), R"(, "export": {"meshes": {"tile_quads": 63, "lods": [0.25]}},
    "roads": [{"name": "planned", "planner": "astar", "points": [[75, 20], [100, 110], [75, 230]], "max_grade": 0.08, "width": 5},
              {"name": "heuristic", "planner": "thesis", "points": [[25, 20], [25, 230]], "tile": 24, "seed": 7, "max_grade": 0.3, "width": 5},
              {"name": "jittered", "points": [[150, 20], [140, 120]], "tangent_jitter": 30, "seed": 3, "width": 4}])");
  wstest::write_file(dir / "w.json", spec);
  const auto r = wstest::run("build " + (dir / "w.json").string() + " -q -o " + (dir / "out").string());
  ASSERT_EQ(r.status, 0) << r.output;
  const json m = json::parse(wstest::read_file(dir / "out/manifest.json"));
  EXPECT_TRUE(m["qa"]["passed"].get<bool>());
  const json roads = json::parse(wstest::read_file(dir / "out/roads/roads.json"))["roads"];
  ASSERT_EQ(roads.size(), 3u);
  EXPECT_EQ(roads[0]["planner"], "astar");
  EXPECT_EQ(roads[1]["planner"], "thesis");
  for (const auto& road : roads)
    EXPECT_LE(road["profile_max_grade"].get<double>(), road["max_grade"].get<double>()) << road["name"];
  // The planned road starts and ends where asked.
  const auto& c = roads[0]["centerline"];
  EXPECT_NEAR(c.front()[0].get<double>(), 75, 1e-3);
  EXPECT_NEAR(c.back()[1].get<double>(), 230, 1e-3);
  // Jittered end tangents: the guides are listed first and last, the road runs between the user's points.
  EXPECT_EQ(roads[2]["control_points"].size(), 4u);
  EXPECT_NEAR(roads[2]["centerline"].front()[0].get<double>(), 150, 1e-3);
  fs::remove_all(dir);
}

// Roads that end on another road (one at its end, one at its start) or cross
// it build into files whose seams QA checks at every LOD.
TEST(Roads, TJunctionsBuildThroughTheCli) {
  const auto dir = wstest::scratch("roads-junction");
  wstest::write_file(
      dir / "w.json",
      R"({"size": 253, "biotopes": [{"name": "downs", "noise": {"octaves": 3, "amplitude": 3, "frequency": 0.01}}],
    "export": {"meshes": {"tile_quads": 63, "lods": [0.1, 1]}},
    "roads": [{"name": "main", "points": [[20, 120], [130, 128], [236, 110]], "width": 7, "verge": 1.5},
              {"name": "branch", "points": [[120, 236], [126, 190], [128, 126]], "width": 5},
              {"name": "spur", "points": [[200, 118], [190, 60], [220, 20]], "width": 4},
              {"name": "cross", "points": [[60, 236], [70, 180], [75, 60], [60, 20]], "width": 5, "verge": 1}]})");
  const auto r = wstest::run("build " + (dir / "w.json").string() + " -q -o " + (dir / "out").string());
  ASSERT_EQ(r.status, 0) << r.output;
  const json m = json::parse(wstest::read_file(dir / "out/manifest.json"));
  EXPECT_TRUE(m["qa"]["passed"].get<bool>());
  const json qa = json::parse(wstest::read_file(dir / "out/qa/report.json"));
  int seams = 0;
  for (const auto& f : qa["files"])
    for (const auto& c : f["file_checks"])
      if (c["name"] == "road_seams") seams += c["passed"].get<bool>();
  EXPECT_EQ(seams, 2);
  // The crossing road became two, each ending on main.
  const json roads = json::parse(wstest::read_file(dir / "out/roads/roads.json"))["roads"];
  ASSERT_EQ(roads.size(), 5u);
  EXPECT_EQ(roads[3]["name"], "cross");
  EXPECT_EQ(roads[4]["name"], "cross#2");
  const auto v = wstest::node_tool("validate.mjs", (dir / "out/meshes/roads.glb").string());
  EXPECT_EQ(v.status, 0) << v.output;
  fs::remove_all(dir);
}

TEST(Roads, BadRoadSpecsExitTwoNamingTheField) {
  const auto dir = wstest::scratch("roads-bad");
  const std::string base = wstest::plains_beside_mountains(R"({"width": 100})", 253);
  auto attempt = [&](const std::string& roads, const std::string& expected) {
    std::string spec = base;
    spec.insert(spec.rfind('}'), ", \"roads\": " + roads);
    wstest::write_file(dir / "w.json", spec);
    const auto r = wstest::run("build " + (dir / "w.json").string() + " -q -o " + (dir / "out").string());
    EXPECT_EQ(r.status, 2) << roads << "\n" << r.output;
    EXPECT_NE(r.output.find(expected), std::string::npos) << roads << "\n" << r.output;
    EXPECT_FALSE(fs::exists(dir / "out")) << roads;
  };
  attempt(R"([{"name": "a", "points": [[20, 20]]}])", "/roads/0/points: expected an array of at least 2 points");
  attempt(R"([{"name": "a", "points": [[20, 20], [400, 20]]}])",
          "/roads/0/points/1: expected a point inside the world");
  attempt(R"([{"name": "a", "points": [[20, 20], [100, 20]], "width": 0}])",
          "/roads/0/width: expected a width in metres > 0");
  attempt(R"([{"name": "a", "points": [[20, 20], [100, 20]], "width": -2}])", "/roads/0/width");
  attempt(R"([{"name": "a", "points": [[20, 20], [100, 20]], "planner": "smart"}])",
          "/roads/0/planner: expected one of");
  attempt(R"([{"name": "a", "points": [[20, 20], [100, 20]]}, {"name": "a", "points": [[20, 50], [100, 50]]}])",
          "/roads/1/name: expected a unique name");
  attempt(R"([{"name": "a", "points": [[20, 120], [230, 120]]}, {"name": "b", "points": [[20, 125], [230, 125]]}])",
          "roads \"a\" and \"b\" overlap");
  attempt(R"([{"name": "a", "points": [[20, 60], [230, 60]]}, {"name": "b", "points": [[20, 180], [230, 180]]},
              {"name": "c", "points": [[120, 20], [120, 230]]}])",
          "/roads/2 (\"c\"): has a stretch between roads");
  attempt(R"([{"name": "a", "points": [[20, 20], [100, 20]], "max_grade": 0}])", "/roads/0/max_grade");
  {  // seams need the samples on the outline grid
    std::string spec =
        R"({"size": 253, "spacing": 0.7, "biotopes": [{"name": "a", "noise": {"amplitude": 2}}], "roads": [{"name": "a", "points": [[20, 20], [100, 20]]}]})";
    wstest::write_file(dir / "w.json", spec);
    const auto r = wstest::run("build " + (dir / "w.json").string() + " -q -o " + (dir / "out").string());
    EXPECT_EQ(r.status, 2) << r.output;
    EXPECT_NE(r.output.find("/spacing: expected a multiple of 1/256 m"), std::string::npos) << r.output;
  }
  attempt(R"([{"name": "loop", "points": [[40, 40], [200, 200], [200, 60], [40, 200]]}])",
          "road \"loop\" crosses itself near");
  attempt(R"([{"name": "a", "points": [[20, 20], [100, 20]], "planner": "astar", "headings": 20}])",
          "/roads/0/headings: expected 16, 32, 48 or 80");
  attempt(R"([{"name": "a", "points": [[20, 20], [60, 20], [100, 20]], "planner": "thesis"}])", "exactly 2 points");
  attempt(R"([{"name": "a", "points": [[20, 20], [100, 20]], "planner": "astar", "avoid": {"lakes": 5}}])",
          "/roads/0/avoid/lakes: expected the name of a biotope");
  // Into the mountains at 1 %: no way up, and the message says where the search stopped.
  attempt(R"([{"name": "climb", "planner": "astar", "points": [[20, 120], [230, 120]], "max_grade": 0.01}])",
          "/roads/0 (\"climb\"): cannot be planned: road plan: no path from (20.0, 120.0) to (230.0, 120.0) m within "
          "the 1% grade limit; the search got stuck at");
  fs::remove_all(dir);
}

// Tiles of one LOD quantise alike even when the last row and column are
// narrower (17 quads into 126: Draco once gave the narrow tiles fewer bits and
// their shared corner vertices decoded an ulp apart), down to the smallest
// tile a world with roads accepts.
TEST(Roads, UnevenAndSmallTilesKeepTheirSharedBorders) {
  const auto dir = wstest::scratch("roads-tiles");
  for (const int quads : {12, 17, 33}) {
    wstest::write_file(
        dir / "w.json",
        R"({"size": 127, "biotopes": [{"name": "a", "noise": {"octaves": 3}}], "layout": {"type": "random_voronoi", "count": 4},
      "export": {"meshes": {"tile_quads": )" +
            std::to_string(quads) + R"(}}, "roads": [{"name": "r", "points": [[20, 20], [100, 100]]}]})");
    fs::remove_all(dir / "out");
    const auto r = wstest::run("build " + (dir / "w.json").string() + " -q -o " + (dir / "out").string());
    EXPECT_EQ(r.status, 0) << quads << " quads: " << r.output;
  }
  fs::remove_all(dir);
}
