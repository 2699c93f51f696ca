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
                    std::span<const PreviewDot> rejected = {});

}  // namespace worldsmith::exporters
