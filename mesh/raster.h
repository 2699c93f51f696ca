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
// included; nothing for a triangle flat in XY.
template <class RowFn>
void for_each_row_span(const std::array<std::array<double, 2>, 3>& p, Rect clip, RowFn&& row) {
  constexpr double eps = 1e-7;
  const double ylo = std::min({p[0][1], p[1][1], p[2][1]}), yhi = std::max({p[0][1], p[1][1], p[2][1]});
  const int y_first = std::max(clip.y0, int(std::ceil(ylo - eps)));
  const int y_last = std::min(clip.y1 - 1, int(std::floor(yhi + eps)));
  const double area2 = (p[1][0] - p[0][0]) * (p[2][1] - p[0][1]) - (p[2][0] - p[0][0]) * (p[1][1] - p[0][1]);
  if (std::fabs(area2) < 1e-12) return;
  for (int y = y_first; y <= y_last; ++y) {
    double xl = 1e300, xr = -1e300;
    for (int e = 0; e < 3; ++e) {
      const auto& a = p[std::size_t(e)];
      const auto& b = p[std::size_t((e + 1) % 3)];
      if (a[1] == b[1]) {
        if (std::fabs(double(y) - a[1]) <= eps) xl = std::min({xl, a[0], b[0]}), xr = std::max({xr, a[0], b[0]});
        continue;
      }
      if (double(y) < std::min(a[1], b[1]) - eps || double(y) > std::max(a[1], b[1]) + eps) continue;
      const double t = std::clamp((double(y) - a[1]) / (b[1] - a[1]), 0.0, 1.0);
      const double x = a[0] + t * (b[0] - a[0]);
      xl = std::min(xl, x), xr = std::max(xr, x);
    }
    const int x_first = std::max(clip.x0, int(std::ceil(xl - eps)));
    const int x_last = std::min(clip.x1 - 1, int(std::floor(xr + eps)));
    if (x_first <= x_last) row(y, x_first, x_last);
  }
}

}  // namespace worldsmith::mesh
