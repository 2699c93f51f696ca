// Terrain TINs: the error bound is a true maximum, tiles meet exactly, output is canonical.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <set>

#include "mesh/terrain_mesh.h"
#include "qa/topology.h"
#include "mesh_check.h"

using namespace worldsmith;
using mesh::Heightfield;
using wstest::brute_force_error;
using wstest::fbm_field;

TEST(Tin, ProfileSimplificationKeepsEveryPointWithinTheBound) {
  std::vector<float> h;
  for (int k = 0; k < 500; ++k) h.push_back(float(20.0 * std::sin(k * 0.05) + 3.0 * std::sin(k * 0.7)));
  for (double e : {0.01, 0.5, 2.0, 100.0}) {
    const auto kept = mesh::simplify_profile(h, e);
    ASSERT_EQ(kept.front(), 0);
    ASSERT_EQ(kept.back(), 499);
    for (std::size_t s = 1; s < kept.size(); ++s)
      for (int k = kept[s - 1] + 1; k < kept[s]; ++k) {
        const double t = double(k - kept[s - 1]) / double(kept[s] - kept[s - 1]);
        EXPECT_LE(std::fabs(h[std::size_t(k)] - (h[std::size_t(kept[s - 1])] * (1 - t) + h[std::size_t(kept[s])] * t)),
                  e + 1e-9);
      }
    if (e == 100.0) {
      EXPECT_EQ(kept.size(), 2u);
    }
  }
}

TEST(Tin, ErrorBoundIsATrueMaximumOverEverySample) {
  const Heightfield f = fbm_field(193, 120.0, 7);
  const auto tiling = mesh::mesh_tiling(193, 193, 64);
  for (double bound : {0.25, 1.0, 4.0}) {
    const auto lod = mesh::mesh_lod(f, tiling, bound, 0.0f);
    ASSERT_EQ(lod.tiles.size(), 9u);
    for (const auto& t : lod.tiles) {
      const double brute = brute_force_error(f, t);
      EXPECT_LE(brute, bound + 1e-9) << "tile " << t.tile_x << "," << t.tile_y;
      EXPECT_NEAR(brute, t.max_error, 1e-9) << "the reported error is the measured one";
      std::vector<std::array<double, 3>> world;
      for (const auto& v : t.vertices) world.push_back({f.x_of(int(v.x)), f.y_of(int(v.y)), v.z});
      EXPECT_NEAR(mesh::max_vertical_error(f, world, t.triangles), brute, 1e-9);
    }
  }
}

TEST(Tin, SmallerBoundsNeedMoreTrianglesAndFlatGroundTwo) {
  const Heightfield f = fbm_field(129, 80.0, 3);
  const auto tiling = mesh::mesh_tiling(129, 129, 128);
  std::size_t previous = 0;
  for (double bound : {16.0, 4.0, 1.0, 0.25}) {
    const auto n = mesh::mesh_lod(f, tiling, bound, 0.0f).triangles();
    EXPECT_GT(n, previous);
    previous = n;
  }
  Heightfield flat(129, 129, 1.0, 0, 0);
  EXPECT_EQ(mesh::mesh_lod(flat, tiling, 0.01, 0.0f).triangles(), 2u);
}

TEST(Tin, NeighbouringTilesShareTheirBorderVerticesExactly) {
  const Heightfield f = fbm_field(161, 60.0, 11);
  const auto tiling = mesh::mesh_tiling(161, 161, 50);  // the last row and column of tiles are narrower
  ASSERT_EQ(tiling.nx, 4);
  const auto lod = mesh::mesh_lod(f, tiling, 0.5, 0.0f);
  auto on_line = [](const mesh::TileMesh& t, bool vertical, int line) {
    std::set<std::pair<int, int>> s;
    for (std::size_t k = 0; k < t.surface_vertices; ++k) {
      const auto& v = t.vertices[k];
      if ((vertical ? v.x : v.y) == line) s.insert({int(v.x), int(v.y)});
    }
    return s;
  };
  std::map<std::pair<int, int>, int> edge_count;  // undirected surface edges over the whole LOD, by sample index
  for (int ty = 0; ty < tiling.ny; ++ty)
    for (int tx = 0; tx < tiling.nx; ++tx) {
      const auto& t = lod.tiles[std::size_t(ty * tiling.nx + tx)];
      if (tx + 1 < tiling.nx) {
        const auto& e = lod.tiles[std::size_t(ty * tiling.nx + tx + 1)];
        EXPECT_EQ(on_line(t, true, t.samples.x1 - 1), on_line(e, true, e.samples.x0));
      }
      if (ty + 1 < tiling.ny) {
        const auto& n = lod.tiles[std::size_t((ty + 1) * tiling.nx + tx)];
        EXPECT_EQ(on_line(t, false, t.samples.y1 - 1), on_line(n, false, n.samples.y0));
      }
      for (std::size_t k = 0; k < t.surface_triangles; ++k)
        for (int e = 0; e < 3; ++e) {
          const auto& a = t.vertices[t.triangles[k][std::size_t(e)]];
          const auto& b = t.vertices[t.triangles[k][std::size_t((e + 1) % 3)]];
          const int ia = int(a.y) * 161 + int(a.x), ib = int(b.y) * 161 + int(b.x);
          ++edge_count[{std::min(ia, ib), std::max(ia, ib)}];
        }
    }
  // No T-junctions or cracks: in the union of all tiles, every edge is shared by
  // two triangles except those on the outline of the world.
  for (const auto& [edge, count] : edge_count) {
    const int ai = edge.first % 161, aj = edge.first / 161, bi = edge.second % 161, bj = edge.second / 161;
    const bool outline = (ai == bi && (ai == 0 || ai == 160)) || (aj == bj && (aj == 0 || aj == 160));
    EXPECT_EQ(count, outline ? 1 : 2) << "edge " << ai << "," << aj << " - " << bi << "," << bj;
  }
}

TEST(Tin, OutputIsCanonicalAndIndependentOfThreads) {
  const Heightfield f = fbm_field(129, 50.0, 5);
  const auto tiling = mesh::mesh_tiling(129, 129, 32);
  const auto a = mesh::mesh_lod(f, tiling, 0.3, 2.0f);
  const auto b = mesh::mesh_lod(f, tiling, 0.3, 2.0f);
  ASSERT_EQ(a.tiles.size(), b.tiles.size());
  for (std::size_t t = 0; t < a.tiles.size(); ++t) {
    EXPECT_EQ(a.tiles[t].vertices, b.tiles[t].vertices);
    EXPECT_EQ(a.tiles[t].triangles, b.tiles[t].triangles);
  }
}

TEST(Tin, SkirtHangsBelowTheWholeBoundary) {
  const Heightfield f = fbm_field(65, 30.0, 9);
  const auto lod = mesh::mesh_lod(f, mesh::mesh_tiling(65, 65, 64), 0.5, 3.0f);
  const auto& t = lod.tiles[0];
  std::size_t boundary = 0;
  for (std::size_t k = 0; k < t.surface_vertices; ++k) {
    const auto& v = t.vertices[k];
    boundary += (v.x == 0 || v.x == 64 || v.y == 0 || v.y == 64);
  }
  EXPECT_EQ(t.vertices.size() - t.surface_vertices, boundary);
  EXPECT_EQ(t.triangles.size() - t.surface_triangles, 2 * boundary);
  for (std::size_t k = t.surface_vertices; k < t.vertices.size(); ++k) EXPECT_EQ(t.vertices[k].drop, 3.0f);
}

TEST(Tin, EveryTileIsAManifoldWithOneBoundaryLoopAndNoBadTriangles) {
  const Heightfield f = fbm_field(129, 90.0, 21);
  const auto tiling = mesh::mesh_tiling(129, 129, 40);
  for (float skirt : {0.0f, 5.0f})
    for (double bound : {0.2, 2.0, 50.0}) {
      for (const auto& t : mesh::mesh_lod(f, tiling, bound, skirt).tiles) {
        std::vector<std::array<double, 3>> p;
        for (const auto& v : t.vertices) p.push_back({f.x_of(int(v.x)), f.y_of(int(v.y)), double(v.z) - v.drop});
        const auto r = qa::check_topology(p, t.triangles, std::array<double, 3>{0, 0, 1}, t.surface_triangles);
        EXPECT_TRUE(r.manifold()) << r.summary();
        EXPECT_EQ(r.boundary_loops, 1u) << r.summary();
        EXPECT_EQ(r.degenerate_faces, 0u) << r.summary();
        EXPECT_EQ(r.flipped_faces, 0u) << r.summary();
        EXPECT_EQ(r.isolated_vertices, 0u) << r.summary();
      }
    }
}

TEST(Tin, TopologyCheckFindsWhatItLooksFor) {
  // Two triangles of a square, then the same with one flipped and one duplicated.
  const std::vector<std::array<double, 3>> p{{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  const std::vector<mesh::Triangle> good{{0, 1, 2}, {0, 2, 3}};
  const auto ok = qa::check_topology(p, good, std::array<double, 3>{0, 0, 1});
  EXPECT_TRUE(ok.manifold());
  EXPECT_EQ(ok.boundary_loops, 1u);
  const std::vector<mesh::Triangle> flipped{{0, 1, 2}, {0, 3, 2}};
  const auto bad = qa::check_topology(p, flipped, std::array<double, 3>{0, 0, 1});
  EXPECT_EQ(bad.flipped_faces, 1u);
  EXPECT_EQ(bad.rejected_faces, 1u);  // winding disagrees across the shared edge
  const std::vector<mesh::Triangle> fan{{0, 1, 2}, {0, 2, 3}, {0, 2, 1}};
  EXPECT_FALSE(qa::check_topology(p, fan).manifold());
}
