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

// Writes preview/preview.png and preview/biotopes.png, north up, at most max_size
// pixels on a side (integer box downsampling). layers are per-biotope 8-bit
// weights in sample order (row 0 = south); road_mask (same order, may be
// empty) draws the roads on preview.png; dots are drawn over it in order, at
// least one pixel each. With rejected dots, preview/rejected.png is the same
// map with those instead (the candidates the scatter rules refused).
void write_previews(OutputDir& out, const mesh::Heightfield& heights,
                    const std::vector<std::array<std::uint8_t, 3>>& colors,
                    const std::vector<std::vector<std::uint8_t>>& layers, int max_size,
                    const std::vector<std::uint8_t>& road_mask = {}, std::span<const PreviewDot> dots = {},
                    std::span<const PreviewDot> rejected = {}, const std::vector<std::uint8_t>& water_mask = {});

// The terrain meshes' base colour: the biotope colours (sRGB) blended by the
// layer weights, side x side texels (RGB8, row 0 = north), each sampled
// bilinearly at its centre, so that texel (tx, ty) sits at UV ((tx + 0.5) /
// side, (ty + 0.5) / side) of the terrain's UVs (0..1 over the world, v = 0
// at the north edge).
std::vector<std::uint8_t> biotope_color_texture(const mesh::Heightfield& heights,
                                                const std::vector<std::array<std::uint8_t, 3>>& colors,
                                                const std::vector<std::vector<std::uint8_t>>& layers, int side);

}  // namespace worldsmith::exporters
