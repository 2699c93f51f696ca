// Drainage of a height grid: where every cell's water goes (D8 receivers over
// a filled surface, so that every cell reaches the grid's edge), the drainage
// area, and the order that visits each cell after its receiver.
//
// Grids are row-major, `width * height` cells of `cell` metres; row 0 south,
// like mesh::Heightfield. The edge cells are the outlets. Every function is
// deterministic, the same bits at any thread count: ties go to the lower cell index.
#pragma once
#include <bit>
#include <cmath>
#include <cstdint>
#include <span>
#include <vector>

#include "mesh/huge_pages.h"

namespace worldsmith::terrain {

// The 8 neighbours: the four sides first, then the diagonals (the tie order).
inline constexpr int kD8x[8] = {1, -1, 0, 0, 1, -1, 1, -1};
inline constexpr int kD8y[8] = {0, 0, 1, -1, 1, 1, -1, -1};

struct Drainage {
  int width = 0, height = 0;
  double cell = 1.0;  // metres
  // Where each cell's water goes as one byte: k for the neighbour (kD8x[k],
  // kD8y[k]), kOutlet where it stays (an outlet is its own receiver). A big
  // world's drainage is held world-wide; a cell index would take 4 bytes.
  static constexpr std::uint8_t kOutlet = 8;
  std::vector<std::uint8_t> direction;
  std::size_t size() const { return direction.size(); }
  std::uint32_t receiver(std::size_t i) const {
    const std::uint8_t k = direction[i];
    if (k == kOutlet) return std::uint32_t(i);
    return std::uint32_t(std::int64_t(i) + std::int64_t(kD8y[k]) * width + kD8x[k]);
  }
  // The cells draining through each cell, its own included: a count, so the
  // area is exact whatever the order of the sums, in 4 bytes a cell.
  std::vector<std::uint32_t> drained;
  double area(std::size_t i) const { return double(drained[i]) * (cell * cell); }  // m²
  // Metres to the receiver (0 at an outlet).
  float length(std::size_t i) const {
    const std::uint8_t k = direction[i];
    if (k == kOutlet) return 0.0f;
    return float(k >= 4 ? cell * std::sqrt(2.0) : cell);
  }
};

// The surface with every depression filled to its spill height, each filled
// cell a hair (the next float) above the one it drains to, so that flow
// directions exist everywhere (Barnes, Lehman & Mulla 2014, Priority-Flood+ε).
// O(n log n); heights below the edges' lowest drain to the nearest outlet.
template <typename Real>
mesh::BigVector<Real> priority_flood(std::span<const Real> heights, int width, int height);

// The surface with every depression filled exactly to its spill height, flat
// (Barnes, Lehman & Mulla 2014, Priority-Flood). Unlike the ε fill it is the
// one surface with no depressions that no order of flooding changes.
template <typename Real>
mesh::BigVector<Real> fill_depressions(std::span<const Real> heights, int width, int height);

// The same surface by tiles of `tile` to 2 * tile - 1 cells a side, flooded
// in parallel and joined by the levels their watersheds meet at (Barnes,
// Lehman & Mulla 2016): the same bits whatever the tiles.
mesh::BigVector<float> fill_depressions_tiled(std::span<const float> heights, int width, int height, int tile);

// Receivers by steepest descent over a filled surface, and across its flats
// (filled depressions, level ground) down a gradient towards their outlets
// and away from the higher ground round them, so flow gathers as it would
// in a lake and not in parallel lines; and the cells each drains. O(n) after
// the fill; 6 bytes a cell at its peak, and 13 a cell of the largest flat.
template <typename Real>
Drainage drain(std::span<const Real> filled, int width, int height, double cell);

// Every cell after its receiver (Braun & Willett 2013): outlets in index
// order, each followed depth-first by its donors.
std::vector<std::uint32_t> stack_order(const Drainage& d);

// A cell the fill raised, and its height before.
struct RaisedCell {
  std::uint32_t cell;
  float ground;
};

// An exactly filled surface where it differs from the ground: the raised
// cells as a bit a cell, their levels in cell order. The whole surface would
// take 4 bytes a cell; this takes a fifth of one, and 4 a raised cell.
class FilledSurface {
 public:
  FilledSurface() = default;
  // `filled` at the cells of `raised` (any order); nothing else is read.
  FilledSurface(std::size_t n, std::span<const RaisedCell> raised, std::span<const float> filled);
  bool raised(std::size_t i) const { return (bits_[i >> 6] >> (i & 63)) & 1u; }
  // The level of a raised cell.
  float level(std::size_t i) const {
    const std::uint64_t below = bits_[i >> 6] & ((std::uint64_t(1) << (i & 63)) - 1);
    return levels_[before_[i >> 6] + std::uint32_t(std::popcount(below))];
  }
  // The filled surface at cell i, whose ground is `ground`.
  float at(std::size_t i, float ground) const { return raised(i) ? level(i) : ground; }
  std::size_t raised_cells() const { return levels_.size(); }

 private:
  mesh::BigVector<std::uint64_t> bits_;
  mesh::BigVector<std::uint32_t> before_;  // the raised cells before each word of bits
  mesh::BigVector<float> levels_;
};

// A heightfield's exactly filled surface and its drainage, as the masks, the
// landform measures and the water read them.
struct SurfaceDrainage {
  FilledSurface filled;
  Drainage drainage;
};
// The heights are filled in place while they are read, then put back, so
// nothing world-sized is held twice.
FilledSurface fill_surface_in_place(std::span<float> heights, int width, int height);
SurfaceDrainage drain_surface_in_place(std::span<float> heights, int width, int height, double cell);
SurfaceDrainage drain_surface(std::span<const float> heights, int width, int height, double cell);  // on a copy

}  // namespace worldsmith::terrain
