// Heightfield: the regular grid of terrain heights every stage reads, and tiles over it.
#pragma once
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <span>
#include <utility>
#include <vector>

#include "mesh/huge_pages.h"

namespace worldsmith::mesh {

// A half-open rectangle of sample indices: columns [x0, x1), rows [y0, y1).
struct Rect {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  int width() const { return x1 - x0; }
  int height() const { return y1 - y0; }
  bool empty() const { return x1 <= x0 || y1 <= y0; }
  bool operator==(const Rect&) const = default;
};

// Row-major float heights in metres. Sample (i, j) — column i, row j — sits at
// world position origin + (i, j) * spacing; X east, Y north, Z up.
class Heightfield {
 public:
  Heightfield() = default;
  Heightfield(int width, int height, double spacing, double origin_x, double origin_y);

  int width() const { return width_; }
  int height() const { return height_; }
  double spacing() const { return spacing_; }
  double origin_x() const { return origin_x_; }
  double origin_y() const { return origin_y_; }
  std::size_t size() const { return heights_.size(); }

  float& at(int i, int j) { return heights_[index(i, j)]; }
  float at(int i, int j) const { return heights_[index(i, j)]; }
  std::span<float> row(int j) { return {heights_.data() + index(0, j), std::size_t(width_)}; }
  std::span<const float> row(int j) const { return {heights_.data() + index(0, j), std::size_t(width_)}; }
  std::span<float> data() { return heights_; }
  std::span<const float> data() const { return heights_; }

  double x_of(int i) const { return origin_x_ + double(i) * spacing_; }
  double y_of(int j) const { return origin_y_ + double(j) * spacing_; }
  // The index (row-major) of the sample nearest world (x, y), clamped to the field.
  std::size_t nearest(double x, double y) const {
    const long i = std::clamp(std::lround((x - origin_x_) / spacing_), 0L, long(width_) - 1);
    const long j = std::clamp(std::lround((y - origin_y_) / spacing_), 0L, long(height_) - 1);
    return index(int(i), int(j));
  }

  // Smallest and largest height; (0, 0) when empty.
  std::pair<float, float> range() const;

 private:
  std::size_t index(int i, int j) const { return std::size_t(j) * std::size_t(width_) + std::size_t(i); }
  int width_ = 0, height_ = 0;
  double spacing_ = 1.0, origin_x_ = 0.0, origin_y_ = 0.0;
  BigVector<float> heights_;
};

// A tile: a core rectangle of a heightfield plus a halo of neighbouring samples,
// clipped to the field. A view, never a copy: indices stay the field's own.
struct Tile {
  int index = 0;  // position in the row-major tile order
  Rect core;
  Rect with_halo;
};

// The row-major grid of tiles of `tile_size` samples covering a width x height field.
std::vector<Tile> tile_grid(int width, int height, int tile_size, int halo = 0);

}  // namespace worldsmith::mesh
