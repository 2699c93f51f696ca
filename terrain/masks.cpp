#include "terrain/masks.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "terrain/landform.h"

namespace worldsmith::terrain {

namespace {

std::uint16_t to16(double v) { return std::uint16_t(std::lround(std::clamp(v, 0.0, 65535.0))); }

constexpr double kDepthStep = 0.01;      // metres per unit of the erosion and deposition masks
constexpr double kCurvatureStep = 1e-4;  // 1/m per unit of the curvature mask, around 32768

}  // namespace

std::vector<Mask> terrain_masks(const mesh::Heightfield& h, const ErosionResult& e) {
  const int w = h.width(), ht = h.height();
  const std::size_t n = h.size();
  std::vector<Mask> masks(5);
  for (auto& m : masks) m.values.resize(n);
  const double a0 = h.spacing() * h.spacing(), world = a0 * double(n);
  const double decades = std::max(1e-9, std::log10(world / a0));
  masks[0] = {"flow",
              "drainage area: the ground whose water passes each sample (steepest descent over the "
              "depression-filled surface)",
              "log scale: area = spacing² * 10^(value / 65535 * " + std::to_string(decades) +
                  "), from one sample's area to the whole world's",
              std::move(masks[0].values)};
  masks[1] = {"erosion", "ground removed by erosion (rivers, creep, scree)", "metres = value * 0.01",
              std::move(masks[1].values)};
  masks[2] = {"deposition", "ground added by erosion (alluvium, fans, scree aprons, filled pits)",
              "metres = value * 0.01", std::move(masks[2].values)};
  masks[3] = {"slope", "steepest slope at the sample (central differences)", "degrees = value * 90 / 65535",
              std::move(masks[3].values)};
  masks[4] = {"curvature", "Laplacian of the heights: above 32768 concave (valleys, hollows), below convex (ridges)",
              "1/m = (value - 32768) * 0.0001", std::move(masks[4].values)};
  const std::vector<float> slope = slope_grid(h);
  const auto& area = e.surface.drainage.area;
  const double s2 = h.spacing() * h.spacing();
  tbb::parallel_for(0, ht, [&](int j) {
    for (int i = 0; i < w; ++i) {
      const std::size_t k = std::size_t(j) * std::size_t(w) + std::size_t(i);
      masks[0].values[k] = area.empty() ? 0 : to16(65535.0 * std::log10(area[k] / a0) / decades);
      masks[1].values[k] = e.eroded.empty() ? 0 : to16(e.eroded[k] / kDepthStep);
      masks[2].values[k] = e.deposited.empty() ? 0 : to16(e.deposited[k] / kDepthStep);
      masks[3].values[k] = to16(std::atan(double(slope[k])) / (M_PI / 2) * 65535.0);
      const double c = h.at(i, j);
      const double lap = (double(h.at(std::min(i + 1, w - 1), j)) + h.at(std::max(i - 1, 0), j) +
                          h.at(i, std::min(j + 1, ht - 1)) + h.at(i, std::max(j - 1, 0)) - 4.0 * c) /
                         s2;
      masks[4].values[k] = to16(32768.0 + lap / kCurvatureStep);
    }
  });
  return masks;
}

}  // namespace worldsmith::terrain
