// Tile borders: the profile simplification both neighbours share, and skirts.
#include <algorithm>
#include <cmath>
#include <map>

#include "mesh/tin.h"

namespace worldsmith::mesh {

std::vector<int> simplify_profile(std::span<const float> heights, double max_error, HeightGrid grid) {
  const int n = int(heights.size());
  if (n == 0) return {};
  if (n == 1) return {0};
  std::vector<char> keep(std::size_t(n), 0);
  keep[0] = keep[std::size_t(n - 1)] = 1;
  std::vector<std::pair<int, int>> todo{{0, n - 1}};
  while (!todo.empty()) {
    auto [a, b] = todo.back();
    todo.pop_back();
    const double ha = grid.snap(heights[std::size_t(a)]), hb = grid.snap(heights[std::size_t(b)]);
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

std::vector<BorderPoint> simplify_side(std::span<const float> heights, std::span<const BorderPoint> crossings,
                                       const std::function<bool(double)>& in_hole, double max_error, double* error,
                                       HeightGrid grid) {
  const int n = int(heights.size());
  if (error) *error = 0.0;
  if (n == 0) return {};
  // Stations: every sample, and the crossings (which replace a sample they land on).
  struct Station {
    double t;
    double z;   // the sample's (or crossing's) height
    double zv;  // its height as a vertex: on the grid
    bool forced;
  };
  std::vector<Station> st;
  st.reserve(std::size_t(n) + crossings.size());
  std::size_t c = 0;
  for (int k = 0; k < n; ++k) {
    for (; c < crossings.size() && crossings[c].t < double(k); ++c)
      st.push_back({crossings[c].t, crossings[c].z, crossings[c].z, true});
    if (c < crossings.size() && crossings[c].t == double(k))
      st.push_back({double(k), crossings[c].z, crossings[c].z, true}), ++c;
    else
      st.push_back({double(k), double(heights[std::size_t(k)]), double(grid.snap(heights[std::size_t(k)])),
                    k == 0 || k == n - 1});
  }
  std::vector<char> keep(st.size(), 0);
  auto interpolate_error = [&](std::size_t a, std::size_t b, std::size_t k) {
    const double u = (st[k].t - st[a].t) / (st[b].t - st[a].t);
    return std::fabs(st[k].z - (st[a].zv + (st[b].zv - st[a].zv) * u));
  };
  double worst_all = 0.0;
  std::size_t a = 0;
  keep[0] = 1;
  for (std::size_t b = 1; b < st.size(); ++b) {
    if (!st[b].forced) continue;
    keep[b] = 1;
    if (b > a + 1 && !in_hole(0.5 * (st[a].t + st[b].t))) {
      std::vector<std::pair<std::size_t, std::size_t>> todo{{a, b}};
      while (!todo.empty()) {
        auto [p, q] = todo.back();
        todo.pop_back();
        double worst = max_error;
        std::size_t split = 0;
        for (std::size_t k = p + 1; k < q; ++k)
          if (const double e = interpolate_error(p, q, k); e > worst) worst = e, split = k;
        if (split == 0) continue;
        keep[split] = 1;
        todo.push_back({p, split});
        todo.push_back({split, q});
      }
      std::size_t prev = a;
      for (std::size_t k = a + 1; k <= b; ++k) {
        if (!keep[k]) continue;
        for (std::size_t m = prev + 1; m < k; ++m) worst_all = std::max(worst_all, interpolate_error(prev, k, m));
        prev = k;
      }
    }
    a = b;
  }
  if (error) *error = worst_all;
  std::vector<BorderPoint> out;
  for (std::size_t k = 0; k < st.size(); ++k)
    if (keep[k]) out.push_back({st[k].t, float(st[k].zv)});
  return out;
}

Holes::Holes(std::vector<std::vector<std::array<double, 3>>> l) : loops(std::move(l)) {
  for (const auto& loop : loops) {
    std::array<double, 4> b{1e300, 1e300, -1e300, -1e300};
    for (const auto& p : loop)
      b = {std::min(b[0], p[0]), std::min(b[1], p[1]), std::max(b[2], p[0]), std::max(b[3], p[1])};
    boxes.push_back(b);
  }
}

std::vector<std::size_t> Holes::near(double x0, double y0, double x1, double y1) const {
  std::vector<std::size_t> out;
  for (std::size_t k = 0; k < boxes.size(); ++k)
    if (boxes[k][0] <= x1 && boxes[k][2] >= x0 && boxes[k][1] <= y1 && boxes[k][3] >= y0) out.push_back(k);
  return out;
}

bool inside_loop(std::span<const std::array<double, 3>> loop, double x, double y) {
  int winding = 0;
  for (std::size_t i = 0, n = loop.size(); i < n; ++i) {
    const auto& p = loop[i];
    const auto& q = loop[(i + 1) % n];
    const double cross = (q[0] - p[0]) * (y - p[1]) - (x - p[0]) * (q[1] - p[1]);
    if (p[1] <= y) {
      if (q[1] > y && cross > 0) ++winding;
    } else if (q[1] <= y && cross < 0) {
      --winding;
    }
  }
  return winding != 0;
}

bool Holes::inside(double x, double y, const std::vector<std::size_t>& candidates) const {
  for (std::size_t k : candidates) {
    const auto& b = boxes[k];
    if (x >= b[0] && x <= b[2] && y >= b[1] && y <= b[3] && inside_loop(loops[k], x, y)) return true;
  }
  return false;
}

void add_skirt(TileMesh& tile, float depth) {
  const Rect r = tile.samples;
  const double x0 = r.x0, y0 = r.y0, x1 = r.x1 - 1, y1 = r.y1 - 1;
  // Boundary edges (used by one surface triangle) that lie on a tile side get
  // a skirt quad; edges around holes do not.
  auto side_of = [&](const TinVertex& v) {
    return (v.y == y0 ? 1 : 0) | (v.x == x1 ? 2 : 0) | (v.y == y1 ? 4 : 0) | (v.x == x0 ? 8 : 0);
  };
  std::map<std::pair<std::uint32_t, std::uint32_t>, int> uses;
  for (std::size_t k = 0; k < tile.surface_triangles; ++k) {
    const auto& t = tile.triangles[k];
    for (int e = 0; e < 3; ++e) {
      const std::uint32_t a = t[std::size_t(e)], b = t[std::size_t((e + 1) % 3)];
      ++uses[{std::min(a, b), std::max(a, b)}];
    }
  }
  std::vector<std::pair<std::uint32_t, std::uint32_t>> edges;  // directed as in their triangle
  for (std::size_t k = 0; k < tile.surface_triangles; ++k) {
    const auto& t = tile.triangles[k];
    for (int e = 0; e < 3; ++e) {
      const std::uint32_t a = t[std::size_t(e)], b = t[std::size_t((e + 1) % 3)];
      if (uses[{std::min(a, b), std::max(a, b)}] == 1 && (side_of(tile.vertices[a]) & side_of(tile.vertices[b])) != 0)
        edges.push_back({a, b});
    }
  }
  std::sort(edges.begin(), edges.end());
  std::map<std::uint32_t, std::uint32_t> low;
  for (const auto& [a, b] : edges) low[a], low[b];
  for (auto& [v, l] : low) {
    l = std::uint32_t(tile.vertices.size());
    TinVertex s = tile.vertices[v];
    s.drop = depth;
    tile.vertices.push_back(s);
  }
  for (const auto& [a, b] : edges) {
    tile.triangles.push_back({a, low[a], b});
    tile.triangles.push_back({b, low[a], low[b]});
  }
}

}  // namespace worldsmith::mesh
