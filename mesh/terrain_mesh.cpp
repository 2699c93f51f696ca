#include "mesh/terrain_mesh.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <map>
#include <mutex>
#include <stdexcept>

namespace worldsmith::mesh {

Rect MeshTiling::tile(int tx, int ty) const {
  const int x0 = tx * tile_quads, y0 = ty * tile_quads;
  return {x0, y0, std::min(x0 + tile_quads, width - 1) + 1, std::min(y0 + tile_quads, height - 1) + 1};
}

MeshTiling mesh_tiling(int width, int height, int tile_quads) {
  if (width < 2 || height < 2 || tile_quads < 1) throw std::invalid_argument("mesh_tiling: too small");
  MeshTiling t{width, height, tile_quads, 0, 0};
  t.nx = (width - 2) / tile_quads + 1;
  t.ny = (height - 2) / tile_quads + 1;
  return t;
}

double LodMesh::max_error() const {
  double e = 0.0;
  for (const auto& t : tiles) e = std::max(e, t.max_error);
  return e;
}

std::size_t LodMesh::triangles() const {
  std::size_t n = 0;
  for (const auto& t : tiles) n += t.surface_triangles;
  return n;
}

LodMesh mesh_lod(const Heightfield& field, const MeshTiling& tiling, double max_error, float skirt_depth,
                 const std::function<void(double)>& progress, const AwaitSamples& await, const Holes* holes,
                 HeightGrid grid) {
  const int nx = tiling.nx, ny = tiling.ny;
  if (holes && holes->empty()) holes = nullptr;
  // Outline vertices on a tile line: the crossings its edges must keep.
  std::map<int, std::vector<BorderPoint>> on_row, on_column;  // by row j: t = x; by column i: t = y
  if (holes)
    for (const auto& loop : holes->loops)
      for (const auto& p : loop) {
        if (p[1] == std::floor(p[1]) && (int(p[1]) % tiling.tile_quads == 0 || int(p[1]) == tiling.height - 1))
          on_row[int(p[1])].push_back({p[0], float(p[2])});
        if (p[0] == std::floor(p[0]) && (int(p[0]) % tiling.tile_quads == 0 || int(p[0]) == tiling.width - 1))
          on_column[int(p[0])].push_back({p[1], float(p[2])});
      }
  auto crossings = [](const std::map<int, std::vector<BorderPoint>>& lines, int line, int from, int to) {
    std::vector<BorderPoint> out;
    if (auto it = lines.find(line); it != lines.end())
      for (const auto& b : it->second)
        if (b.t >= from && b.t <= to) out.push_back({b.t - from, b.z});
    std::sort(out.begin(), out.end(), [](const BorderPoint& a, const BorderPoint& b) { return a.t < b.t; });
    out.erase(
        std::unique(out.begin(), out.end(), [](const BorderPoint& a, const BorderPoint& b) { return a.t == b.t; }),
        out.end());
    return out;
  };
  auto side = [&](std::span<const float> heights, std::vector<BorderPoint> cross, double fixed, double from, bool row) {
    const auto near = !holes ? std::vector<std::size_t>{}
                      : row  ? holes->near(from, fixed, from + double(heights.size() - 1), fixed)
                             : holes->near(fixed, from, fixed, from + double(heights.size() - 1));
    if (near.empty() && cross.empty()) {  // no road near this side
      std::vector<BorderPoint> out;
      for (int k : simplify_profile(heights, max_error, grid))
        out.push_back({double(k), grid.snap(heights[std::size_t(k)])});
      return out;
    }
    const std::function<bool(double)> in_hole = [&](double t) {
      return row ? holes->inside(from + t, fixed, near) : holes->inside(fixed, from + t, near);
    };
    return simplify_side(heights, cross, in_hole, max_error, nullptr, grid);
  };
  // Row line k is the south side of tile row k (the north side of row k - 1);
  // column lines likewise. Each edge is simplified once, by whichever of its
  // two tiles gets there first: the same vector for both.
  const std::size_t row_count = std::size_t((ny + 1) * nx), column_count = std::size_t((nx + 1) * ny);
  std::vector<std::vector<BorderPoint>> row_edges(row_count), column_edges(column_count);
  std::vector<std::once_flag> row_once(row_count), column_once(column_count);
  auto row_edge = [&](int line_y, int tx) -> const std::vector<BorderPoint>& {
    const std::size_t e = std::size_t(line_y * nx + tx);
    std::call_once(row_once[e], [&] {
      const Rect r = tiling.tile(tx, std::min(line_y, ny - 1));
      const int j = line_y < ny ? r.y0 : r.y1 - 1;
      const auto heights = field.row(j).subspan(std::size_t(r.x0), std::size_t(r.width()));
      row_edges[e] = side(heights, crossings(on_row, j, r.x0, r.x1 - 1), j, r.x0, true);
    });
    return row_edges[e];
  };
  auto column_edge = [&](int line_x, int ty) -> const std::vector<BorderPoint>& {
    const std::size_t e = std::size_t(line_x * ny + ty);
    std::call_once(column_once[e], [&] {
      const Rect r = tiling.tile(std::min(line_x, nx - 1), ty);
      const int i = line_x < nx ? r.x0 : r.x1 - 1;
      std::vector<float> line;
      for (int j = r.y0; j < r.y1; ++j) line.push_back(field.at(i, j));
      column_edges[e] = side(line, crossings(on_column, i, r.y0, r.y1 - 1), i, r.y0, false);
    });
    return column_edges[e];
  };

  LodMesh lod;
  lod.error_bound = max_error;
  lod.tiles.resize(std::size_t(nx * ny));
  std::atomic<int> done{0};
  tbb::parallel_for(tbb::blocked_range<int>(0, nx * ny, 1), [&](const tbb::blocked_range<int>& range) {
    for (int k = range.begin(); k != range.end(); ++k) {
      const int tx = k % nx, ty = ny - 1 - k / nx;  // north row first
      const Rect rect = tiling.tile(tx, ty);
      if (await) await(rect);
      const TileBorders b{row_edge(ty, tx), row_edge(ty + 1, tx), column_edge(tx, ty), column_edge(tx + 1, ty)};
      TileMesh m = triangulate_tile(field, rect, b, max_error, holes, grid);
      m.tile_x = tx, m.tile_y = ty;
      if (skirt_depth > 0.0f) add_skirt(m, skirt_depth);
      lod.tiles[std::size_t(ty * nx + tx)] = std::move(m);
      if (progress) progress(double(++done) / double(nx * ny));
    }
  });
  return lod;
}

std::array<float, 3> normal_at(const Heightfield& field, double x, double y) {
  const int i = std::clamp(int(std::floor(x)), 0, field.width() - 2),
            j = std::clamp(int(std::floor(y)), 0, field.height() - 2);
  const double a = std::clamp(x - i, 0.0, 1.0), b = std::clamp(y - j, 0.0, 1.0);
  std::array<double, 3> n{0, 0, 0};
  const double weights[4] = {(1 - a) * (1 - b), a * (1 - b), (1 - a) * b, a * b};
  for (int k = 0; k < 4; ++k) {
    const auto s = sample_normal(field, i + (k & 1), j + (k >> 1));
    for (int d = 0; d < 3; ++d) n[std::size_t(d)] += weights[k] * s[std::size_t(d)];
  }
  const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  return {float(n[0] / len), float(n[1] / len), float(n[2] / len)};
}

std::array<float, 3> sample_normal(const Heightfield& field, int i, int j) {
  const int il = std::max(i - 1, 0), ir = std::min(i + 1, field.width() - 1);
  const int jl = std::max(j - 1, 0), jr = std::min(j + 1, field.height() - 1);
  const double dzdx = (double(field.at(ir, j)) - double(field.at(il, j))) / (double(ir - il) * field.spacing());
  const double dzdy = (double(field.at(i, jr)) - double(field.at(i, jl))) / (double(jr - jl) * field.spacing());
  const double len = std::sqrt(dzdx * dzdx + dzdy * dzdy + 1.0);
  return {float(-dzdx / len), float(-dzdy / len), float(1.0 / len)};
}

}  // namespace worldsmith::mesh
