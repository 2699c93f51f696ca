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

MaskRows flow_mask_rows(const Drainage& d, double spacing, int width, std::size_t n) {
  const double a0 = spacing * spacing, decades = std::max(1e-9, std::log10(a0 * double(n) / a0));
  return {{"flow",
           "drainage area: the ground whose water passes each sample (steepest descent over the "
           "depression-filled surface; across its flats, towards their outlets)",
           "log scale: area = spacing² * 10^(value / 65535 * " + std::to_string(decades) +
               "), from one sample's area to the whole world's",
           {}},
          [&d, a0, decades, width](int j, std::uint16_t* out) {
            for (int i = 0; i < width; ++i)
              out[i] =
                  d.drained.empty()
                      ? 0
                      : to16(65535.0 * std::log10(d.area(std::size_t(j) * std::size_t(width) + std::size_t(i)) / a0) /
                             decades);
          }};
}

namespace {

// Erosion and deposition from the metres removed and added at each sample (f(k) -> {removed, added}).
template <class Depths>
std::vector<MaskRows> depth_rows(int w, Depths depths) {
  auto row = [=](int which) {
    return [=](int j, std::uint16_t* out) {
      for (int i = 0; i < w; ++i)
        out[i] = to16(depths(std::size_t(j) * std::size_t(w) + std::size_t(i))[which] / kDepthStep);
    };
  };
  return {{{"erosion", "ground removed by erosion (rivers, creep, scree)", "metres = value * 0.01", {}}, row(0)},
          {{"deposition",
            "ground added by erosion (alluvium, fans, scree aprons, filled pits)",
            "metres = value * 0.01",
            {}},
           row(1)}};
}

// A mask's every row made into its values.
Mask filled(const MaskRows& m, int w, int h) {
  Mask out = m.info;
  out.values.resize(std::size_t(w) * std::size_t(h));
  tbb::parallel_for(0, h, [&](int j) { m.row(j, out.values.data() + std::size_t(j) * std::size_t(w)); });
  return out;
}

}  // namespace

std::vector<MaskRows> depth_mask_rows(const mesh::Heightfield& blended, const mesh::Heightfield& eroded) {
  return depth_rows(eroded.width(), [&blended, &eroded](std::size_t k) {
    const double dz = double(eroded.data()[k]) - double(blended.data()[k]);  // as erosion_result's floats
    return std::array<float, 2>{float(std::max(0.0, -dz)), float(std::max(0.0, dz))};
  });
}

std::vector<MaskRows> shape_mask_rows(const mesh::Heightfield& h) {
  const int w = h.width(), ht = h.height();
  const double s2 = h.spacing() * h.spacing();
  return {{{"slope", "steepest slope at the sample (central differences)", "degrees = value * 90 / 65535", {}},
           [&h, w](int j, std::uint16_t* out) {
             for (int i = 0; i < w; ++i) out[i] = to16(std::atan(double(slope_at(h, i, j))) / (M_PI / 2) * 65535.0);
           }},
          {{"curvature",
            "Laplacian of the heights: above 32768 concave (valleys, hollows), below convex (ridges)",
            "1/m = (value - 32768) * 0.0001",
            {}},
           [&h, w, ht, s2](int j, std::uint16_t* out) {
             for (int i = 0; i < w; ++i) {
               const double c = h.at(i, j);
               const double lap = (double(h.at(std::min(i + 1, w - 1), j)) + h.at(std::max(i - 1, 0), j) +
                                   h.at(i, std::min(j + 1, ht - 1)) + h.at(i, std::max(j - 1, 0)) - 4.0 * c) /
                                  s2;
               out[i] = to16(32768.0 + lap / kCurvatureStep);
             }
           }}};
}

std::vector<Mask> terrain_masks(const mesh::Heightfield& h, const ErosionResult& e) {
  std::vector<Mask> masks{
      filled(flow_mask_rows(e.surface.drainage, h.spacing(), h.width(), h.size()), h.width(), h.height())};
  const bool none = e.eroded.empty();
  for (const auto& m : depth_rows(h.width(), [&](std::size_t k) {
         return none ? std::array<float, 2>{} : std::array<float, 2>{e.eroded[k], e.deposited[k]};
       }))
    masks.push_back(filled(m, h.width(), h.height()));
  for (const auto& m : shape_mask_rows(h)) masks.push_back(filled(m, h.width(), h.height()));
  return masks;
}

}  // namespace worldsmith::terrain
