// Mesh checks shared by the tests, written independently of the code under test.
#pragma once
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "mesh/tin.h"
#include "terrain/noise.h"

namespace wstest {
using namespace worldsmith;

// Perlin fBm with about `relief` metres between lowest and highest.
inline mesh::Heightfield fbm_field(int size, double relief, std::uint32_t seed, double spacing = 1.0) {
  mesh::Heightfield f(size, size, spacing, -100.0, 250.0);
  for (int j = 0; j < size; ++j)
    for (int i = 0; i < size; ++i) {
      double z = 0, amp = 0.5, freq = 4.0 / size;
      for (int o = 0; o < 8; ++o, amp *= 0.5, freq *= 2.0)
        z += amp *
             terrain::noise_at(terrain::NoiseBasis::perlin, seed + std::uint32_t(o), float(i * freq), float(j * freq));
      f.at(i, j) = float(relief * z);
    }
  return f;
}

// Independent of the mesher's rasteriser: exact integer inside tests over the
// bounding box, barycentric interpolation. Returns the largest error and fails
// if any sample of the tile is covered by no triangle.
inline double brute_force_error(const mesh::Heightfield& f, const mesh::TileMesh& t) {
  const mesh::Rect r = t.samples;
  std::vector<char> covered(std::size_t(r.width() * r.height()), 0);
  double worst = 0;
  for (std::size_t k = 0; k < t.surface_triangles; ++k) {
    const auto& tri = t.triangles[k];
    // Terrain without holes: every vertex is on a sample.
    struct Grid {
      int i, j;
    };
    auto grid = [&](const mesh::TinVertex& v) {
      EXPECT_TRUE(v.on_sample());
      return Grid{int(v.x), int(v.y)};
    };
    const Grid a = grid(t.vertices[tri[0]]), b = grid(t.vertices[tri[1]]), c = grid(t.vertices[tri[2]]);
    const long area = long(b.i - a.i) * (c.j - a.j) - long(c.i - a.i) * (b.j - a.j);
    EXPECT_GT(area, 0) << "triangle " << k << " of tile " << t.tile_x << "," << t.tile_y << " is flipped or degenerate";
    if (area <= 0) continue;
    for (int y = std::min({a.j, b.j, c.j}); y <= std::max({a.j, b.j, c.j}); ++y)
      for (int x = std::min({a.i, b.i, c.i}); x <= std::max({a.i, b.i, c.i}); ++x) {
        const long w0 = long(b.i - x) * (c.j - y) - long(c.i - x) * (b.j - y);
        const long w1 = long(c.i - x) * (a.j - y) - long(a.i - x) * (c.j - y);
        const long w2 = area - w0 - w1;
        if (w0 < 0 || w1 < 0 || w2 < 0) continue;
        const double z =
            (w0 * double(f.at(a.i, a.j)) + w1 * double(f.at(b.i, b.j)) + w2 * double(f.at(c.i, c.j))) / double(area);
        worst = std::max(worst, std::fabs(double(f.at(x, y)) - z));
        covered[std::size_t((y - r.y0) * r.width() + (x - r.x0))] = 1;
      }
  }
  for (std::size_t s = 0; s < covered.size(); ++s)
    if (!covered[s]) {
      ADD_FAILURE() << "sample " << s << " of tile " << t.tile_x << "," << t.tile_y << " is not covered";
      break;
    }
  return worst;
}

// The same check for any triangles in world metres (X east, Y north, Z up)
// whose corners stand on samples: the largest error over every sample, and a
// failure for a corner off the sample grid or a sample no triangle covers.
// Vertical triangles (skirts) cover nothing.
inline double brute_force_error_world(const mesh::Heightfield& f, const std::vector<std::array<double, 3>>& p,
                                      const std::vector<mesh::Triangle>& tris) {
  std::vector<std::array<long, 2>> g(p.size());
  for (std::size_t k = 0; k < p.size(); ++k) {
    const double i = (p[k][0] - f.origin_x()) / f.spacing(), j = (p[k][1] - f.origin_y()) / f.spacing();
    g[k] = {std::lround(i), std::lround(j)};
    EXPECT_NEAR(i, double(g[k][0]), 1e-6) << "vertex " << k << " is off the sample grid";
    EXPECT_NEAR(j, double(g[k][1]), 1e-6) << "vertex " << k << " is off the sample grid";
  }
  std::vector<char> covered(f.size(), 0);
  double worst = 0;
  for (const auto& t : tris) {
    const auto &a = g[t[0]], &b = g[t[1]], &c = g[t[2]];
    const long area = (b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1]);
    if (area == 0) continue;
    EXPECT_GT(area, 0) << "a triangle faces down";
    if (area < 0) continue;
    for (long y = std::min({a[1], b[1], c[1]}); y <= std::max({a[1], b[1], c[1]}); ++y)
      for (long x = std::min({a[0], b[0], c[0]}); x <= std::max({a[0], b[0], c[0]}); ++x) {
        const long w0 = (b[0] - x) * (c[1] - y) - (c[0] - x) * (b[1] - y);
        const long w1 = (c[0] - x) * (a[1] - y) - (a[0] - x) * (c[1] - y);
        const long w2 = area - w0 - w1;
        if (w0 < 0 || w1 < 0 || w2 < 0) continue;
        const double z = (double(w0) * p[t[0]][2] + double(w1) * p[t[1]][2] + double(w2) * p[t[2]][2]) / double(area);
        worst = std::max(worst, std::fabs(double(f.at(int(x), int(y))) - z));
        covered[std::size_t(y) * std::size_t(f.width()) + std::size_t(x)] = 1;
      }
  }
  EXPECT_EQ(std::count(covered.begin(), covered.end(), 0), 0) << "samples no triangle covers";
  return worst;
}

}  // namespace wstest
