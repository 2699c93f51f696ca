// Tile borders: the profile simplification both neighbours share, and skirts.
#include <algorithm>
#include <cmath>

#include "mesh/tin.h"

namespace worldsmith::mesh {

std::vector<int> simplify_profile(std::span<const float> heights, double max_error) {
  const int n = int(heights.size());
  if (n == 0) return {};
  if (n == 1) return {0};
  std::vector<char> keep(std::size_t(n), 0);
  keep[0] = keep[std::size_t(n - 1)] = 1;
  std::vector<std::pair<int, int>> todo{{0, n - 1}};
  while (!todo.empty()) {
    auto [a, b] = todo.back();
    todo.pop_back();
    const double ha = heights[std::size_t(a)], hb = heights[std::size_t(b)];
    double worst = max_error;
    int split = -1;
    for (int k = a + 1; k < b; ++k) {
      const double t = double(k - a) / double(b - a);
      const double e = std::fabs(double(heights[std::size_t(k)]) - (ha + (hb - ha) * t));
      if (e > worst) worst = e, split = k;
    }
    if (split < 0) continue;
    keep[std::size_t(split)] = 1;
    todo.push_back({a, split});
    todo.push_back({split, b});
  }
  std::vector<int> kept;
  for (int k = 0; k < n; ++k)
    if (keep[std::size_t(k)]) kept.push_back(k);
  return kept;
}

void add_skirt(TileMesh& tile, float depth) {
  const Rect r = tile.samples;
  // The surface boundary, counter-clockwise from the south-west corner.
  auto on_side = [&](const TinVertex& v) { return v.i == r.x0 || v.i == r.x1 - 1 || v.j == r.y0 || v.j == r.y1 - 1; };
  auto perimeter_position = [&](const TinVertex& v) -> long {
    const long w = r.width() - 1, h = r.height() - 1;
    const long x = v.i - r.x0, y = v.j - r.y0;
    if (y == 0) return x;
    if (x == w) return w + y;
    if (y == h) return w + h + (w - x);
    return 2 * w + h + (h - y);
  };
  std::vector<std::uint32_t> loop;
  for (std::uint32_t k = 0; k < tile.surface_vertices; ++k)
    if (on_side(tile.vertices[k])) loop.push_back(k);
  std::sort(loop.begin(), loop.end(), [&](auto a, auto b) {
    return perimeter_position(tile.vertices[a]) < perimeter_position(tile.vertices[b]);
  });
  const auto first_skirt = std::uint32_t(tile.vertices.size());
  for (auto k : loop) tile.vertices.push_back({tile.vertices[k].i, tile.vertices[k].j, depth});
  const std::size_t n = loop.size();
  for (std::size_t s = 0; s < n; ++s) {
    const std::uint32_t a = loop[s], b = loop[(s + 1) % n];
    const std::uint32_t a_low = first_skirt + std::uint32_t(s), b_low = first_skirt + std::uint32_t((s + 1) % n);
    tile.triangles.push_back({a, a_low, b});
    tile.triangles.push_back({b, a_low, b_low});
  }
}

}  // namespace worldsmith::mesh
