// Bilinear interpolation between grid samples: the one blend that density
// maps, planning grids, road distances and density masks share.
#pragma once
#include <algorithm>
#include <cmath>

namespace worldsmith::mesh {

// The blend of one cell: corners at(i0, j0), at(i1, j0), at(i0, j1), at(i1, j1),
// a and b the position's fractions across it. Output bytes depend on this exact
// grouping; the lerp form v00 + a * (v10 - v00) rounds differently.
template <class At>
double bilinear_cell(const At& at, int i0, int j0, int i1, int j1, double a, double b) {
  const double v00 = at(i0, j0), v10 = at(i1, j0), v01 = at(i0, j1), v11 = at(i1, j1);
  return (1 - b) * ((1 - a) * v00 + a * v10) + b * ((1 - a) * v01 + a * v11);
}

// at(i, j) on a w x h grid at (u, v) in sample units (sample (i, j) sits at
// (i, j); callers map metres first). (u, v) is clamped to the grid and the last
// row and column are reached from the cell before them at fraction 1, so at is
// only called inside the grid; a grid one sample wide repeats it. In double,
// four calls of at and a dozen flops.
template <class At>
double bilinear(const At& at, double u, double v, int w, int h) {
  u = std::clamp(u, 0.0, double(w - 1));
  v = std::clamp(v, 0.0, double(h - 1));
  const int i = std::min(int(u), w - 2 < 0 ? 0 : w - 2), j = std::min(int(v), h - 2 < 0 ? 0 : h - 2);
  return bilinear_cell(at, i, j, std::min(i + 1, w - 1), std::min(j + 1, h - 1), u - i, v - j);
}

// The same on a grid without bounds (at answers everywhere, e.g. with a
// background value): the cell at (floor u, floor v), nothing clamped.
template <class At>
double bilinear(const At& at, double u, double v) {
  const int i = int(std::floor(u)), j = int(std::floor(v));
  return bilinear_cell(at, i, j, i + 1, j + 1, u - i, v - j);
}

}  // namespace worldsmith::mesh
