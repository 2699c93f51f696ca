// Preview images: a hillshade tinted by biotope colour, and the biotope layout map.
#pragma once
#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "exporters/files.h"
#include "mesh/heightfield.h"

namespace worldsmith::exporters {

// A scattered instance as the preview draws it: a disc of its footprint.
struct PreviewDot {
  double x = 0.0, y = 0.0, radius_m = 0.0;  // world metres
  std::array<std::uint8_t, 3> rgb{};
};

// The previews before the instances: preview/preview.png's hillshade tinted
// by biotope colour, with the water and roads, and preview/biotopes.png's
// layout map; north up, at most max_size pixels on a side (integer box
// downsampling). layers are per-biotope 8-bit weights in sample order (row 0 =
// south); road_mask and water_mask (same order) may be empty. Made once the
// heights are final, so that a big world need not hold the masks until the
// scatter has run.
struct PreviewMaps {
  int width = 0, height = 0, factor = 1;  // pixels; samples per pixel side
  double pixel_m = 1.0, origin_x = 0.0, north_y = 0.0;
  std::vector<std::uint8_t> shaded, biotopes;  // RGB8, rows north first
};
PreviewMaps preview_maps(const mesh::Heightfield& heights, const std::vector<std::array<std::uint8_t, 3>>& colors,
                         const std::vector<std::vector<std::uint8_t>>& layers, int max_size,
                         const std::vector<std::uint8_t>& road_mask = {},
                         const std::vector<std::uint8_t>& water_mask = {});

// Writes them with the dots drawn over preview.png in order, at least one
// pixel each. With rejected dots, preview/rejected.png is the same map with
// those instead (the candidates the scatter rules refused).
void write_previews(OutputDir& out, PreviewMaps maps, std::span<const PreviewDot> dots = {},
                    std::span<const PreviewDot> rejected = {});

// The terrain meshes' base colour: the biotope colours (sRGB) blended by the
// layer weights, side x side texels (RGB8, row 0 = north), each sampled
// bilinearly at its centre, so that texel (tx, ty) sits at UV ((tx + 0.5) /
// side, (ty + 0.5) / side) of the terrain's UVs (0..1 over the world, v = 0
// at the north edge).
std::vector<std::uint8_t> biotope_color_texture(const mesh::Heightfield& heights,
                                                const std::vector<std::array<std::uint8_t, 3>>& colors,
                                                const std::vector<std::vector<std::uint8_t>>& layers, int side);

}  // namespace worldsmith::exporters
