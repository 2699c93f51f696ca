#include "exporters/preview.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "exporters/png.h"
#include "mesh/image.h"

namespace worldsmith::exporters {

PreviewMaps preview_maps(const mesh::Heightfield& hf, const std::vector<std::array<std::uint8_t, 3>>& colors,
                         const std::vector<std::vector<std::uint8_t>>& layers, int max_size,
                         const std::vector<std::uint8_t>& road_mask, const std::vector<std::uint8_t>& water_mask) {
  const int w = hf.width(), h = hf.height();
  const int f = std::max(1, (std::max(w, h) + max_size - 1) / max_size);
  const int pw = (w + f - 1) / f, ph = (h + f - 1) / f;
  PreviewMaps maps;
  maps.width = pw, maps.height = ph;
  maps.factor = f, maps.pixel_m = hf.spacing() * f, maps.origin_x = hf.origin_x(), maps.north_y = hf.y_of(h - 1);
  auto& shade_rgb = maps.shaded;
  auto& map_rgb = maps.biotopes;
  shade_rgb.resize(std::size_t(pw) * std::size_t(ph) * 3), map_rgb.resize(shade_rgb.size());
  // Light from the north-west, 45 degrees up (the cartographic convention).
  const double lx = -0.5, ly = 0.5, lz = std::sqrt(0.5);
  const double d = 2.0 * hf.spacing() * f;
  tbb::parallel_for(0, ph, [&](int py) {
    for (int px = 0; px < pw; ++px) {
      // The block's centre sample (image rows north first).
      const int i = std::min(px * f + f / 2, w - 1), j = mesh::grid_row(std::min(py * f + f / 2, h - 1), h);
      const int j0 = std::max(0, j - f), j1 = std::min(h - 1, j + f), i0 = std::max(0, i - f),
                i1 = std::min(w - 1, i + f);
      const double dzdx = (hf.at(i1, j) - hf.at(i0, j)) / (d * (i1 - i0) / (2.0 * f));
      const double dzdy = (hf.at(i, j1) - hf.at(i, j0)) / (d * (j1 - j0) / (2.0 * f));
      const double len = std::sqrt(dzdx * dzdx + dzdy * dzdy + 1.0);
      const double lit = std::max(0.0, (-dzdx * lx - dzdy * ly + lz) / len);
      const double shade = 0.3 + 0.7 * lit;
      // Biotope colour: the box average of the weight-blended colours.
      double rgb[3] = {0, 0, 0}, n = 0, road = 0, wet = 0;
      for (int sj = py * f; sj < std::min(h, py * f + f); ++sj)
        for (int si = px * f; si < std::min(w, px * f + f); ++si, ++n) {
          const std::size_t k = std::size_t(mesh::grid_row(sj, h)) * std::size_t(w) + std::size_t(si);
          for (std::size_t b = 0; b < layers.size(); ++b)
            for (int c = 0; c < 3; ++c) rgb[c] += layers[b][k] * double(colors[b][std::size_t(c)]) / 255.0;
          if (!road_mask.empty()) road += road_mask[k] / 255.0;
          if (!water_mask.empty()) wet += water_mask[k] / 255.0;
        }
      // Roads in asphalt grey over the hillshade; thin ones stay visible when downsampled.
      const double cover = std::min(1.0, 2.0 * road / n);
      constexpr double asphalt[3] = {58, 58, 64};
      // Water in its own blue, a little lit so the lake beds and channels still read.
      const double water = std::min(1.0, 2.0 * wet / n);
      constexpr double blue[3] = {46, 96, 150};
      const std::size_t o = (std::size_t(py) * std::size_t(pw) + std::size_t(px)) * 3;
      for (int c = 0; c < 3; ++c) {
        const double base = rgb[c] / n;
        map_rgb[o + std::size_t(c)] = std::uint8_t(std::clamp(std::lround(base), 0L, 255L));
        const double ground = base * shade * (1 - water) + blue[c] * (0.85 + 0.15 * shade) * water;
        const double lit_base = ground * (1 - cover) + asphalt[c] * (0.6 + 0.4 * shade) * cover;
        shade_rgb[o + std::size_t(c)] = std::uint8_t(std::clamp(std::lround(lit_base), 0L, 255L));
      }
    }
  });
  return maps;
}

void write_previews(OutputDir& out, PreviewMaps maps, std::span<const PreviewDot> dots,
                    std::span<const PreviewDot> rejected) {
  const int pw = maps.width, ph = maps.height;
  // Pixel (px, py) covers samples [px f, px f + f) east and rows [py f, py f + f) from the north.
  auto draw = [&](std::span<const PreviewDot> list, std::vector<std::uint8_t>& rgb) {
    for (const auto& d : list) {
      const double cx = (d.x - maps.origin_x) / maps.pixel_m + 0.5 / maps.factor,
                   cy = (maps.north_y - d.y) / maps.pixel_m + 0.5 / maps.factor;
      const double r = std::max(0.5, d.radius_m / maps.pixel_m);
      const int x0 = std::max(0, int(std::floor(cx - r))), x1 = std::min(pw - 1, int(std::floor(cx + r)));
      const int y0 = std::max(0, int(std::floor(cy - r))), y1 = std::min(ph - 1, int(std::floor(cy + r)));
      for (int y = y0; y <= y1; ++y)
        for (int x = x0; x <= x1; ++x) {
          const double dx = x + 0.5 - cx, dy = y + 0.5 - cy;
          if (dx * dx + dy * dy > r * r && !(x == int(cx) && y == int(cy))) continue;
          std::copy_n(d.rgb.data(), 3, rgb.data() + (std::size_t(y) * std::size_t(pw) + std::size_t(x)) * 3);
        }
    }
  };
  if (!rejected.empty()) {
    std::vector<std::uint8_t> culled = maps.shaded;
    draw(rejected, culled);
    out.write("preview/rejected.png", encode_png_rgb8(pw, ph, culled));
  }
  draw(dots, maps.shaded);
  out.write("preview/preview.png", encode_png_rgb8(pw, ph, maps.shaded));
  out.write("preview/biotopes.png", encode_png_rgb8(pw, ph, maps.biotopes));
}

std::vector<std::uint8_t> biotope_color_texture(const mesh::Heightfield& hf,
                                                const std::vector<std::array<std::uint8_t, 3>>& colors,
                                                const std::vector<std::vector<std::uint8_t>>& layers, int side) {
  const int w = hf.width(), h = hf.height();
  auto color_at = [&](int i, int j, int c) {  // sample (i, j), row j from the south
    const std::size_t k = std::size_t(j) * std::size_t(w) + std::size_t(i);
    double v = 0;
    for (std::size_t b = 0; b < layers.size(); ++b) v += layers[b][k] * double(colors[b][std::size_t(c)]);
    return v / 255.0;
  };
  std::vector<std::uint8_t> rgb(std::size_t(side) * std::size_t(side) * 3);
  tbb::parallel_for(0, side, [&](int ty) {
    const double fy = (ty + 0.5) / side * (h - 1);  // samples from the north
    const int j0 = std::min(int(fy), h - 2);
    const double v = fy - j0;
    for (int tx = 0; tx < side; ++tx) {
      const double fx = (tx + 0.5) / side * (w - 1);
      const int i0 = std::min(int(fx), w - 2);
      const double u = fx - i0;
      for (int c = 0; c < 3; ++c) {
        const double north =
            color_at(i0, mesh::grid_row(j0, h), c) * (1 - u) + color_at(i0 + 1, mesh::grid_row(j0, h), c) * u;
        const double south = color_at(i0, h - 2 - j0, c) * (1 - u) + color_at(i0 + 1, h - 2 - j0, c) * u;
        rgb[(std::size_t(ty) * std::size_t(side) + std::size_t(tx)) * 3 + std::size_t(c)] =
            std::uint8_t(std::clamp(std::lround(north * (1 - v) + south * v), 0L, 255L));
      }
    }
  });
  return rgb;
}

}  // namespace worldsmith::exporters
