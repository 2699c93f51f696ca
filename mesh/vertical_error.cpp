#include <cmath>

#include "mesh/error_scan.h"
#include "mesh/raster.h"
#include "mesh/tin.h"

namespace worldsmith::mesh {

double max_vertical_error(const Heightfield& field, std::span<const std::array<double, 3>> positions,
                          std::span<const Triangle> triangles) {
  const Rect all{0, 0, field.width(), field.height()};
  double worst = 0.0;
  for (const Triangle& t : triangles) {
    std::array<std::array<double, 2>, 3> p;
    std::array<double, 3> z;
    for (int k = 0; k < 3; ++k) {
      const auto& q = positions[t[std::size_t(k)]];
      p[std::size_t(k)] = {(q[0] - field.origin_x()) / field.spacing(), (q[1] - field.origin_y()) / field.spacing()};
      z[std::size_t(k)] = q[2];
    }
    const Plane plane(p, z);
    if (plane.degenerate) continue;
    for_each_row_span(p, all, [&](int y, int x0, int x1) {
      const double c = plane.at(0.0, y);
      worst = std::max(worst, row_max_error(field.row(y).data() + x0, x1 - x0 + 1, c, plane.dzdx, x0));
    });
  }
  return worst;
}

}  // namespace worldsmith::mesh
