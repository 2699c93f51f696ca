// Rasterising triangles over a sample grid: which samples a triangle covers,
// and the plane through its corners.
#pragma once
#include <algorithm>
#include <array>
#include <cmath>

#include "mesh/heightfield.h"

namespace worldsmith::mesh {

// z = z0 + dzdx * (x - x0) + dzdy * (y - y0) through three points (x, y in sample units).
struct Plane {
  double x0 = 0, y0 = 0, z0 = 0, dzdx = 0, dzdy = 0;
  bool degenerate = false;  // vertical or flat in XY
  Plane(const std::array<std::array<double, 2>, 3>& p, const std::array<double, 3>& z) {
    const double ax = p[1][0] - p[0][0], ay = p[1][1] - p[0][1];
    const double bx = p[2][0] - p[0][0], by = p[2][1] - p[0][1];
    const double det = ax * by - bx * ay;
    x0 = p[0][0], y0 = p[0][1], z0 = z[0];
    if (std::fabs(det) < 1e-12) {
      degenerate = true;
      return;
    }
    const double az = z[1] - z[0], bz = z[2] - z[0];
    dzdx = (az * by - bz * ay) / det;
    dzdy = (bz * ax - az * bx) / det;
  }
  double at(double x, double y) const { return z0 + dzdx * (x - x0) + dzdy * (y - y0); }
};

// Calls row(y, x_first, x_last) for every grid row y inside `clip` with the
// inclusive span of grid columns inside the triangle p (sample units), edges
// included; nothing for a triangle flat in XY. The 1e-7 tolerance includes
// samples on edges; a sample off an edge whose corners are on the grid is at
// least 1 / (triangle height) away from it.
template <class RowFn>
void for_each_row_span(std::array<std::array<double, 2>, 3> p, Rect clip, RowFn&& row) {
  constexpr double eps = 1e-7;
  std::sort(p.begin(), p.end(), [](const auto& a, const auto& b) { return a[1] < b[1]; });
  const auto& [x0, y0] = p[0];
  const auto& [x1, y1] = p[1];
  const auto& [x2, y2] = p[2];
  const double det = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0);
  if (std::fabs(det) < 1e-12 || y2 - y0 < 1e-12) return;
  const bool middle_left = det < 0.0;  // the middle corner is left of the long edge p0 -> p2
  const double long_slope = (x2 - x0) / (y2 - y0);
  const double low_slope = y1 - y0 > 1e-12 ? (x1 - x0) / (y1 - y0) : 0.0;
  const double high_slope = y2 - y1 > 1e-12 ? (x2 - x1) / (y2 - y1) : 0.0;
  const int y_first = std::max(clip.y0, int(std::ceil(y0 - eps)));
  const int y_last = std::min(clip.y1 - 1, int(std::floor(y2 + eps)));
  for (int y = y_first; y <= y_last; ++y) {
    const double yy = std::clamp(double(y), y0, y2);
    const double x_long = x0 + (yy - y0) * long_slope;
    const double x_short = yy < y1 ? x0 + (yy - y0) * low_slope : x1 + (yy - y1) * high_slope;
    const double xl = middle_left ? x_short : x_long, xr = middle_left ? x_long : x_short;
    const int x_first = std::max(clip.x0, int(std::ceil(xl - eps)));
    const int x_last = std::min(clip.x1 - 1, int(std::floor(xr + eps)));
    if (x_first <= x_last) row(y, x_first, x_last);
  }
}

}  // namespace worldsmith::mesh
