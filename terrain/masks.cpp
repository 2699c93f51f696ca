#include "terrain/masks.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>

#include "terrain/landform.h"

namespace worldsmith::terrain {

namespace {

std::uint16_t to16(double v) { return std::uint16_t(std::lround(std::clamp(v, 0.0, 65535.0))); }

constexpr double kDepthStep = 0.01;      // metres per unit of the erosion and deposition masks
constexpr double kCurvatureStep = 1e-4;  // 1/m per unit of the curvature mask, around 32768

}  // namespace

Mask flow_mask(const Drainage& d, double spacing, std::size_t n) {
  const double a0 = spacing * spacing, decades = std::max(1e-9, std::log10(a0 * double(n) / a0));
  Mask m{"flow",
         "drainage area: the ground whose water passes each sample (steepest descent over the "
         "depression-filled surface)",
         "log scale: area = spacing² * 10^(value / 65535 * " + std::to_string(decades) +
             "), from one sample's area to the whole world's",
         std::vector<std::uint16_t>(n, 0)};
  if (!d.drained.empty())
    tbb::parallel_for(std::size_t(0), n,
                      [&](std::size_t k) { m.values[k] = to16(65535.0 * std::log10(d.area(k) / a0) / decades); });
  return m;
}

namespace {

// Erosion and deposition from the metres removed and added at each sample (f(k) -> {removed, added}).
template <class Depths>
std::vector<Mask> depth_masks_of(std::size_t n, Depths depths) {
  std::vector<Mask> masks{{"erosion", "ground removed by erosion (rivers, creep, scree)", "metres = value * 0.01",
                           std::vector<std::uint16_t>(n, 0)},
                          {"deposition", "ground added by erosion (alluvium, fans, scree aprons, filled pits)",
                           "metres = value * 0.01", std::vector<std::uint16_t>(n, 0)}};
  tbb::parallel_for(std::size_t(0), n, [&](std::size_t k) {
    const auto [removed, added] = depths(k);
    masks[0].values[k] = to16(removed / kDepthStep), masks[1].values[k] = to16(added / kDepthStep);
  });
  return masks;
}

}  // namespace

std::vector<Mask> depth_masks(const mesh::Heightfield& blended, const mesh::Heightfield& eroded) {
  return depth_masks_of(eroded.size(), [&](std::size_t k) {
    const double dz = double(eroded.data()[k]) - double(blended.data()[k]);  // as erosion_result's floats
    return std::array<float, 2>{float(std::max(0.0, -dz)), float(std::max(0.0, dz))};
  });
}

std::vector<Mask> shape_masks(const mesh::Heightfield& h) {
  const int w = h.width(), ht = h.height();
  std::vector<Mask> masks{
      {"slope", "steepest slope at the sample (central differences)", "degrees = value * 90 / 65535",
       std::vector<std::uint16_t>(h.size())},
      {"curvature", "Laplacian of the heights: above 32768 concave (valleys, hollows), below convex (ridges)",
       "1/m = (value - 32768) * 0.0001", std::vector<std::uint16_t>(h.size())}};
  const double s2 = h.spacing() * h.spacing();
  tbb::parallel_for(0, ht, [&](int j) {
    for (int i = 0; i < w; ++i) {
      const std::size_t k = std::size_t(j) * std::size_t(w) + std::size_t(i);
      masks[0].values[k] = to16(std::atan(double(slope_at(h, i, j))) / (M_PI / 2) * 65535.0);
      const double c = h.at(i, j);
      const double lap = (double(h.at(std::min(i + 1, w - 1), j)) + h.at(std::max(i - 1, 0), j) +
                          h.at(i, std::min(j + 1, ht - 1)) + h.at(i, std::max(j - 1, 0)) - 4.0 * c) /
                         s2;
      masks[1].values[k] = to16(32768.0 + lap / kCurvatureStep);
    }
  });
  return masks;
}

std::vector<Mask> terrain_masks(const mesh::Heightfield& h, const ErosionResult& e) {
  std::vector<Mask> masks{flow_mask(e.surface.drainage, h.spacing(), h.size())};
  const bool none = e.eroded.empty();
  for (auto& m : depth_masks_of(h.size(), [&](std::size_t k) {
         return none ? std::array<float, 2>{} : std::array<float, 2>{e.eroded[k], e.deposited[k]};
       }))
    masks.push_back(std::move(m));
  for (auto& m : shape_masks(h)) masks.push_back(std::move(m));
  return masks;
}

}  // namespace worldsmith::terrain
