#include "mesh/heightfield.h"

#include <algorithm>

namespace worldsmith::mesh {

Heightfield::Heightfield(int width, int height, double spacing, double origin_x, double origin_y)
    : width_(width),
      height_(height),
      spacing_(spacing),
      origin_x_(origin_x),
      origin_y_(origin_y),
      heights_(std::size_t(width) * std::size_t(height), 0.0f) {}

std::pair<float, float> Heightfield::range() const {
  if (heights_.empty()) return {0.0f, 0.0f};
  auto [lo, hi] = std::minmax_element(heights_.begin(), heights_.end());
  return {*lo, *hi};
}

std::vector<Tile> tile_grid(int width, int height, int tile_size, int halo) {
  std::vector<Tile> tiles;
  if (width <= 0 || height <= 0 || tile_size <= 0) return tiles;
  for (int y = 0; y < height; y += tile_size) {
    for (int x = 0; x < width; x += tile_size) {
      Tile t;
      t.index = int(tiles.size());
      t.core = {x, y, std::min(x + tile_size, width), std::min(y + tile_size, height)};
      t.with_halo = {std::max(0, x - halo), std::max(0, y - halo), std::min(t.core.x1 + halo, width),
                     std::min(t.core.y1 + halo, height)};
      tiles.push_back(t);
    }
  }
  return tiles;
}

}  // namespace worldsmith::mesh
