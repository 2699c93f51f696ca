#include "mesh/terrain_mesh.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>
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
                 const std::function<void(double)>& progress, const AwaitSamples& await) {
  const int nx = tiling.nx, ny = tiling.ny;
  // Row line k is the south side of tile row k (the north side of row k - 1);
  // column lines likewise. Each edge is simplified once, by whichever of its
  // two tiles gets there first: the same vector for both.
  const std::size_t row_count = std::size_t((ny + 1) * nx), column_count = std::size_t((nx + 1) * ny);
  std::vector<std::vector<int>> row_edges(row_count), column_edges(column_count);
  std::vector<std::once_flag> row_once(row_count), column_once(column_count);
  auto row_edge = [&](int line_y, int tx) -> const std::vector<int>& {
    const std::size_t e = std::size_t(line_y * nx + tx);
    std::call_once(row_once[e], [&] {
      const Rect r = tiling.tile(tx, std::min(line_y, ny - 1));
      const int j = line_y < ny ? r.y0 : r.y1 - 1;
      const auto heights = field.row(j).subspan(std::size_t(r.x0), std::size_t(r.width()));
      row_edges[e] = simplify_profile(heights, max_error);
    });
    return row_edges[e];
  };
  auto column_edge = [&](int line_x, int ty) -> const std::vector<int>& {
    const std::size_t e = std::size_t(line_x * ny + ty);
    std::call_once(column_once[e], [&] {
      const Rect r = tiling.tile(std::min(line_x, nx - 1), ty);
      const int i = line_x < nx ? r.x0 : r.x1 - 1;
      std::vector<float> line;
      for (int j = r.y0; j < r.y1; ++j) line.push_back(field.at(i, j));
      column_edges[e] = simplify_profile(line, max_error);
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
      TileMesh m = triangulate_tile(field, rect, b, max_error);
      m.tile_x = tx, m.tile_y = ty;
      if (skirt_depth > 0.0f) add_skirt(m, skirt_depth);
      lod.tiles[std::size_t(ty * nx + tx)] = std::move(m);
      if (progress) progress(double(++done) / double(nx * ny));
    }
  });
  return lod;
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
